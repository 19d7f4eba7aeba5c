"""``inbetween import IN.gltf|IN.glb -o FILE``: a glTF animation as a document.

Nodes become objects (meshes keep their x/y vertices and triangles), node
translation / rotation / scale channels become tracks: STEP → constant keys,
LINEAR → linear keys, CUBICSPLINE → bezier keys with handles at 1/3 (exact).
See docs/interchange.md.
"""

from __future__ import annotations

from app.commands.arguments import non_negative_int, positive_number


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "import",
        help="import a glTF 2.0 file (.gltf/.glb) as a document",
        description="Read IN (.gltf or .glb) and write an Inbetween document: nodes become "
        "objects, node translation/rotation/scale channels become tracks. Rotations must "
        "turn about z (a 2-D scene).",
    )
    parser.add_argument("input", metavar="IN", help="the glTF file (.gltf or .glb)")
    parser.add_argument("-o", "--output", required=True, metavar="FILE",
                        help="the document to write (.json)")
    parser.add_argument("--fps", type=positive_number, default=None, metavar="F",
                        help="frames per second (default: the exporter's if recorded, else 24)")
    parser.add_argument("--tolerance", type=positive_number, default=None, metavar="T",
                        help="tolerance for resampled cubic rotations, a fraction of the "
                        "angle range (default 1e-4)")
    parser.add_argument("--animation", type=non_negative_int, default=0, metavar="N",
                        help="which animation of the file to import (default 0)")
    parser.add_argument("--force", action="store_true", help="overwrite FILE if it exists")
    parser.set_defaults(func=run)


def run(args) -> int:
    import os

    from app.cli import error

    if os.path.exists(args.output) and not args.force:
        return error(f"{args.output} already exists (use --force to overwrite it)")

    from app.document import save
    from app.interchange import DEFAULT_TOLERANCE
    from app.interchange.gltf_import import import_gltf
    from app.interchange.gltf_io import GltfError

    try:
        result = import_gltf(args.input, fps=args.fps, animation=args.animation,
                             tolerance=args.tolerance or DEFAULT_TOLERANCE)
    except GltfError as err:
        return error(str(err))
    try:
        save(result.document, args.output)
    except OSError as err:
        return error(f"{args.output}: cannot write: {err.strerror or err}")
    note = f" ({len(result.resampled)} cubic rotations resampled)" if result.resampled else ""
    print(f"wrote {args.output}: {result.objects} objects, {result.tracks} tracks{note}")
    return 0
