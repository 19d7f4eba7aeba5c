"""``inbetween import IN.gltf|IN.glb -o FILE``: a glTF animation as a document.

Nodes become objects (meshes keep their x/y vertices, triangles, colour and
texture), skins become armatures with bones and skinned meshes, node translation /
rotation / scale channels become tracks: STEP → constant keys, LINEAR → linear keys,
CUBICSPLINE → bezier keys with handles at 1/3 (exact). Textures are written as PNG
files beside the document. What the document cannot hold is one warning line each
(``--strict``: an error instead). See docs/interchange.md.
"""

from __future__ import annotations

import sys

from app.commands.arguments import non_negative_int, positive_number


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "import",
        help="import a glTF 2.0 file (.gltf/.glb) as a document",
        description="Read IN (.gltf or .glb) and write an Inbetween document: nodes become "
        "objects, skins become armatures, node translation/rotation/scale channels become "
        "tracks, textures become PNG files beside FILE. What a 2-D document cannot hold "
        "(3-D rotations, morph targets, more than 4 influences, perspective cameras...) is "
        "reported as one warning line each.",
    )
    parser.add_argument("input", metavar="IN", help="the glTF file (.gltf or .glb)")
    parser.add_argument("-o", "--output", required=True, metavar="FILE",
                        help="the document to write (.json); - writes it to standard output")
    parser.add_argument("--fps", type=positive_number, default=None, metavar="F",
                        help="frames per second (default: the exporter's if recorded, else 24)")
    parser.add_argument("--tolerance", type=positive_number, default=None, metavar="T",
                        help="tolerance of resampled channels (cubic rotations, keys closer "
                        "than a document keeps them), a fraction of each one's range "
                        "(default 1e-4)")
    parser.add_argument("--animation", type=non_negative_int, default=None, metavar="N",
                        help="import only animation N of the file (default: all of them, "
                        "merged on one timeline)")
    parser.add_argument("--strict", action="store_true",
                        help="exit with status 2 instead of warning when the import would lose "
                        "anything")
    parser.add_argument("--force", action="store_true",
                        help="overwrite FILE (and its texture files) if they exist")
    parser.set_defaults(func=run)


def _destination_refusal(path: str, force: bool) -> str | None:
    """Why ``path`` may not be written (it exists and there is no --force, or the atomic
    writer would refuse it: a symlink, a device), or None."""
    import os

    from app.atomic import check_destination

    if os.path.lexists(path) and not force:
        return f"{path} already exists (use --force to overwrite it)"
    try:
        check_destination(path)
    except OSError as err:
        return str(err)
    return None


def run(args) -> int:
    import os

    from app.atomic import STDOUT, atomic_write_bytes
    from app.cli import error
    from app.limits import MAX_DOCUMENT_BYTES, MAX_MAGNITUDE

    to_stdout = args.output == STDOUT
    # Refused before the (possibly long) import: an existing file without
    # --force, and destinations the atomic writer would refuse anyway (a
    # symlink, a device) - the same check it makes again when writing.
    if not to_stdout:
        refusal = _destination_refusal(args.output, args.force)
        if refusal:
            return error(refusal)
    if args.fps is not None and args.fps > MAX_MAGNITUDE:
        return error(f"argument --fps: must be at most {MAX_MAGNITUDE:g}")
    if args.tolerance is not None and args.tolerance > 1:
        return error("argument --tolerance: a fraction of the angle range, at most 1")

    from app.document import dumps
    from app.interchange import DEFAULT_TOLERANCE
    from app.interchange.gltf_import import import_gltf, texture_prefix_for
    from app.interchange.gltf_io import GltfError

    try:
        result = import_gltf(args.input, fps=args.fps, animation=args.animation,
                             tolerance=args.tolerance or DEFAULT_TOLERANCE, strict=args.strict,
                             texture_prefix=None if to_stdout else texture_prefix_for(args.output))
    except GltfError as err:
        return error(str(err))
    data = dumps(result.document).encode("utf-8")
    if len(data) > MAX_DOCUMENT_BYTES:  # it could not be opened again
        return error(f"{args.input}: the document would be {len(data):,} bytes, more than the "
                     f"limit of {MAX_DOCUMENT_BYTES:,} for a document")
    # Texture files go beside the document (plain names: never outside its folder),
    # all checked before anything is written.
    folder = os.path.dirname(os.path.abspath(args.output)) if not to_stdout else ""
    images = [(os.path.join(folder, name), png) for name, png in result.images.items()]
    for path, _ in images:
        refusal = _destination_refusal(path, args.force)
        if refusal:
            return error(refusal)
    for path, payload in [*images, (args.output, data)]:
        try:
            atomic_write_bytes(path, payload)
        except OSError as err:  # UnsafeDestinationError's message names the file and says why
            return error(str(err) if err.strerror is None
                         else f"{path}: cannot write: {err.strerror}")
    for warning in result.warnings:
        print(f"inbetween: warning: {args.input}: {warning}", file=sys.stderr)
    note = f" ({len(result.resampled)} resampled)" if result.resampled else ""
    note += f", {len(images)} texture files" if images else ""
    note += f", {len(result.warnings)} warnings" if result.warnings else ""
    # With the document on standard output, the summary goes to standard error.
    print(f"wrote {'standard output' if to_stdout else args.output}: {result.objects} objects, "
          f"{result.tracks} tracks{note}", file=sys.stderr if to_stdout else sys.stdout)
    return 0
