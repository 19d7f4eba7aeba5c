"""``inbetween export FILE --gltf OUT | --lottie OUT | --spine OUT | --baked OUT``: leave Inbetween.

glTF 2.0 for engines, three.js and Blender; Lottie for apps and the web;
Spine skeleton JSON for game runtimes (curves written exactly where each format
can hold them, resampled within a tolerance elsewhere); or baked per-frame JSON.
See docs/interchange.md.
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
    parser.add_argument("--lottie", metavar="OUT", help="write a Lottie (Bodymovin JSON) "
                        "animation for lottie-web, the mobile players and rlottie; OUT.lottie: "
                        "a dotLottie archive (zip: manifest, animation, images)")
    parser.add_argument("--spine", metavar="OUT", help="write Spine 4.2 skeleton JSON (bones, "
                        "slots, mesh attachments, IK constraints, one animation) for the Spine "
                        "runtimes; textures go to an atlas beside it (OUT.atlas, OUT.png)")
    parser.add_argument("--strict", action="store_true",
                        help="with --lottie / --spine: exit with status 2 instead of warning "
                        "about anything the format cannot hold")
    parser.add_argument("--baked", metavar="OUT", help="write baked per-frame JSON to OUT")
    parser.add_argument("--tolerance", type=positive_number, default=None, metavar="T",
                        help="resampling tolerance. --gltf: the largest world distance (scene "
                        "units) a drawn point may be off, at every sub-frame (default 1e-5 of "
                        "the camera height; with --interpolation linear 1e-4 of it). --lottie "
                        "/ --spine: a fraction of each channel's value range (default 1e-4)")
    parser.add_argument("--interpolation", choices=("auto", "linear"), default="auto",
                        help="--gltf samplers: auto = exact CUBICSPLINE / LINEAR / STEP where "
                        "the curves allow, CUBICSPLINE resampling elsewhere (default); linear = "
                        "LINEAR (and STEP) only, keyed so that slerp and nlerp playback both "
                        "hold the tolerance (Blender's importer drops CUBICSPLINE tangents)")
    parser.add_argument("--verbose", action="store_true",
                        help="--gltf: print every channel's sampler, key count, tolerance and "
                        "measured worst error")
    parser.add_argument("--frames", type=frame_range, default=None, metavar="A-B",
                        help="frame range to export (default: the document's)")
    parser.add_argument("--step", type=positive_number, default=1.0, metavar="S",
                        help="frame step of the baked JSON (default 1)")
    parser.add_argument("--separate-bin", action="store_true",
                        help="with --gltf OUT.gltf: write the buffer to OUT.bin beside it")
    parser.set_defaults(func=run)


def run(args) -> int:
    import sys
    from pathlib import Path

    from app.atomic import STDOUT, UnsafeDestinationError, check_destination
    from app.cli import error

    outputs = [args.gltf, args.lottie, args.spine, args.baked]
    if not any(outputs):
        return error("export: give --gltf OUT.gltf|OUT.glb, --lottie OUT.json, --spine OUT.json "
                     "and/or --baked OUT.json")
    if sum(out == STDOUT for out in outputs) > 1:
        return error("export: only one output can go to standard output (-)")
    if args.gltf and Path(args.gltf).suffix.lower() not in (".gltf", ".glb"):
        return error(f"{args.gltf}: the glTF output must end in .gltf or .glb")
    if args.separate_bin and args.gltf and Path(args.gltf).suffix.lower() == ".glb":
        return error("--separate-bin applies to .gltf output only (a .glb holds its buffer)")
    # Refuse a destination that cannot be written (a device, a symlink) before the work.
    try:
        for out in outputs:
            if out and out != STDOUT:
                check_destination(out)
        if args.gltf and args.separate_bin:
            check_destination(Path(args.gltf).with_suffix(".bin"))
    except UnsafeDestinationError as err:
        return error(str(err))
    # With an output on standard output, the summaries go to stderr instead.
    report = sys.stderr if STDOUT in outputs else sys.stdout

    from app.document import load  # a DocumentError escapes to app.cli (one line, exit 2)
    from app.interchange.baked import bake_frames
    from app.limits import LimitError

    # The baked frames are counted before anything is allocated or written: an
    # explicit range even before the document is read.
    frames = None
    if args.baked and args.frames is not None:
        try:
            frames = bake_frames(*args.frames, args.step)
        except LimitError as err:
            return error(f"--frames/--step: {err}")
    doc = load(args.file)
    if args.baked and frames is None:
        try:
            frames = bake_frames(float(doc.frame_start), float(doc.frame_end), args.step)
        except LimitError as err:  # the document's own range at --step
            return error(f"{args.file}: {err} (give --frames or a larger --step)")
    base_dir = Path(args.file).resolve().parent
    if args.gltf:
        from app.interchange.gltf_export import ExportError, export_gltf

        try:
            result = export_gltf(
                doc, args.gltf, tolerance=args.tolerance, interpolation=args.interpolation,
                frames=args.frames, separate_bin=args.separate_bin, base_dir=base_dir,
                measure=args.verbose,
            )
        except UnsafeDestinationError as err:
            return error(str(err))
        except (ExportError, ValueError) as err:
            return error(f"{args.file}: {err}")
        except OSError as err:
            return error(f"{args.gltf}: cannot write: {err.strerror or err}")
        exact = sum(c.exact for c in result.channels)
        keys = sum(c.keys for c in result.channels)
        print(f"wrote {', '.join(str(f) for f in result.files)}: {len(result.channels)} "
              f"channels ({exact} exact, {len(result.channels) - exact} resampled), {keys} keys "
              f"for frames {result.frame_start:g}-{result.frame_end:g} at {result.fps:g} fps",
              file=report)
        if args.verbose:
            from app.interchange.gltf_writer import channel_lines

            for line in channel_lines(result.channels):
                print(line, file=report)
    for kind in ("lottie", "spine"):
        if getattr(args, kind):
            status = _export_2d(kind, doc, args, base_dir, report)
            if status:
                return status
    if args.baked:
        from app.interchange.baked import write_baked

        try:
            data = write_baked(doc, args.baked, frames)
        except UnsafeDestinationError as err:
            return error(str(err))
        except ValueError as err:
            return error(f"{args.file}: {err}")
        except OSError as err:
            return error(f"{args.baked}: cannot write: {err.strerror or err}")
        print(f"wrote {args.baked if args.baked != STDOUT else 'standard output'}: "
              f"{data['frame_count']} frames, {len(data['tracks'])} tracks, "
              f"{len(data['objects'])} objects", file=report)
    return 0


def _export_2d(kind: str, doc, args, base_dir, report) -> int:
    """``--lottie`` / ``--spine``: write, print each warning as one line, then the summary."""
    import sys

    from app.atomic import STDOUT, UnsafeDestinationError
    from app.cli import error
    from app.interchange import DEFAULT_TOLERANCE

    out = getattr(args, kind)
    if kind == "lottie":
        from app.interchange.lottie import export_lottie as export
    else:
        from app.interchange.spine import export_spine as export
    try:
        result = export(doc, out, base_dir=base_dir, strict=args.strict,
                        tolerance=args.tolerance or DEFAULT_TOLERANCE, frames=args.frames)
    except UnsafeDestinationError as err:
        return error(str(err))
    except ValueError as err:  # LottieError / SpineExportError, limits, overflow: one line
        return error(f"{args.file}: {err}")
    except OSError as err:
        return error(f"{out}: cannot write: {err.strerror or err}")
    for warning in result.warnings:
        print(f"inbetween: warning: {args.file}: {warning}", file=sys.stderr)
    where = out if out != STDOUT else "standard output"
    extra = [str(f) for f in getattr(result, "files", [])[:-1]]  # a Spine atlas and its page
    if extra:
        where = f"{where} (and {', '.join(extra)})"
    if kind == "lottie":
        summary = (f"{result.layers} layers, {result.keys} keys ({result.exact} properties exact, "
                   f"{result.resampled} resampled)")
    else:
        summary = (f"{result.bones} bones, {result.slots} slots, {result.timelines} timelines "
                   f"({result.exact_timelines} exact, {result.resampled_timelines} resampled), "
                   f"{result.keys} keys")
    print(f"wrote {where}: {summary}, {len(result.warnings)} warnings", file=report)
    return 0
