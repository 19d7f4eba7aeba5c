"""``inbetween export FILE --gltf OUT.gltf|OUT.glb | --baked OUT.json``: leave Inbetween.

glTF 2.0 for engines, three.js and Blender (curves written exactly where
glTF can hold them, resampled within a tolerance elsewhere), or baked
per-frame JSON. See docs/interchange.md.
"""

from __future__ import annotations

from app.commands.arguments import frame_range, positive_number


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "export",
        help="export to glTF 2.0 (.gltf/.glb) or to baked per-frame JSON",
        description="Export FILE as glTF 2.0 (node hierarchy, meshes, skins and one "
        "animation; bezier keys with handles at 1/3 of the segment, linear and constant "
        "keys are written exactly, everything else resampled within --tolerance) and/or "
        "as baked JSON (every track and world transform per frame). Time 0 s is the "
        "first exported frame.",
    )
    parser.add_argument("file", metavar="FILE", help="an Inbetween document (.json)")
    parser.add_argument("--gltf", metavar="OUT", help="write glTF: OUT.gltf (buffer embedded) "
                        "or OUT.glb (binary)")
    parser.add_argument("--baked", metavar="OUT", help="write baked per-frame JSON to OUT")
    parser.add_argument("--tolerance", type=positive_number, default=None, metavar="T",
                        help="resampling tolerance as a fraction of each channel's value "
                        "range (default 1e-4; rotations: of the angle range)")
    parser.add_argument("--frames", type=frame_range, default=None, metavar="A-B",
                        help="frame range to export (default: the document's)")
    parser.add_argument("--step", type=positive_number, default=1.0, metavar="S",
                        help="frame step of the baked JSON (default 1)")
    parser.add_argument("--separate-bin", action="store_true",
                        help="with --gltf OUT.gltf: write the buffer to OUT.bin beside it")
    parser.set_defaults(func=run)


def run(args) -> int:
    from pathlib import Path

    from app.cli import error

    if not args.gltf and not args.baked:
        return error("export: give --gltf OUT.gltf|OUT.glb and/or --baked OUT.json")
    if args.gltf and Path(args.gltf).suffix.lower() not in (".gltf", ".glb"):
        return error(f"{args.gltf}: the glTF output must end in .gltf or .glb")
    if args.separate_bin and args.gltf and Path(args.gltf).suffix.lower() == ".glb":
        return error("--separate-bin applies to .gltf output only (a .glb holds its buffer)")

    from app.document import load  # a DocumentError escapes to app.cli (one line, exit 2)
    from app.interchange import DEFAULT_TOLERANCE

    doc = load(args.file)
    base_dir = Path(args.file).resolve().parent
    if args.gltf:
        from app.interchange.gltf_export import ExportError, export_gltf

        try:
            result = export_gltf(
                doc, args.gltf, tolerance=args.tolerance or DEFAULT_TOLERANCE,
                frames=args.frames, separate_bin=args.separate_bin, base_dir=base_dir,
            )
        except (ExportError, ValueError) as err:
            return error(f"{args.file}: {err}")
        except OSError as err:
            return error(f"{args.gltf}: cannot write: {err.strerror or err}")
        exact = sum(c.exact for c in result.channels)
        keys = sum(c.keys for c in result.channels)
        print(f"wrote {', '.join(str(f) for f in result.files)}: {len(result.channels)} "
              f"channels ({exact} exact, {len(result.channels) - exact} resampled), {keys} keys "
              f"for frames {result.frame_start:g}-{result.frame_end:g} at {result.fps:g} fps")
    if args.baked:
        from app.interchange.baked import bake_frames, write_baked

        try:
            start, end = args.frames or (doc.frame_start, doc.frame_end)
            data = write_baked(doc, args.baked, bake_frames(start, end, args.step))
        except ValueError as err:
            return error(f"{args.file}: {err}")
        except OSError as err:
            return error(f"{args.baked}: cannot write: {err.strerror or err}")
        print(f"wrote {args.baked}: {data['frame_count']} frames, {len(data['tracks'])} tracks, "
              f"{len(data['objects'])} objects")
    return 0
