"""``inbetween render FILE --out DIR``: headless frames (PNG), GIF and MP4 on EGL.

::

    inbetween render shot.json --out frames/ [--frames A-B] [--size WxH]
        [--overlays paths,handles,bones,ticks,onion,grid] [--gif FILE] [--mp4 FILE]

Frames are named by their frame number (``frame_0012.png`` is frame 12), so jobs
that render different ``--frames`` ranges into the same folder never collide and
the same input always gives the same bytes: a render farm splits a shot into one
job per range and merges the folders.

Every file is replaced atomically and never through a symlink (see
:mod:`app.render.output`); ``--gif -`` writes the GIF to standard output. At
most :data:`app.limits.MAX_FRAMES_PER_COMMAND` frames, checked before anything
is allocated or drawn. The drawing and writing is
:func:`app.render.frames.render_frames`, shared with the editor's Render window;
this module turns the command line into its arguments and its
:class:`~app.render.frames.RenderFailed` into the one-line error.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from app.commands.arguments import image_size, whole_frame_range
from app.commands.onion_flags import add_onion_flags, apply_onion_flags
from app.messages import QUOTE_CHARS, quoted
from app.render.frames import RenderFailed, render_frames

MAX_SIDE = 16384


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "render",
        help="render frames headless (PNG sequence, GIF, MP4)",
        description="Render FILE without a window (OpenGL on EGL) into DIR/frame_NNNN.png, "
        "one file per frame, named by frame number.",
        epilog="Render farms: give each job its own --frames range (e.g. 1-24, 25-48) and the "
        "same --out; names depend only on the frame number and output is deterministic. "
        "A range starting below zero needs '=': --frames=-12-12.",
    )
    parser.add_argument("file", metavar="FILE", help="an Inbetween document (.json)")
    parser.add_argument("--out", metavar="DIR", help="folder for frame_NNNN.png (created)")
    parser.add_argument("--frames", type=whole_frame_range, metavar="A-B",
                        help="frames to render, inclusive (default: the document's range)")
    parser.add_argument("--size", type=image_size(1, MAX_SIDE), default=(1280, 720),
                        metavar="WxH",
                        help="image size in pixels (default 1280x720)")
    parser.add_argument("--overlays", type=overlay_list, default=(), metavar="LIST",
                        help="comma-separated overlays: paths, handles, bones, ticks, onion, grid")
    add_onion_flags(parser)
    parser.add_argument("--gif", metavar="FILE", help="also write a looping animated GIF")
    parser.add_argument("--mp4", metavar="FILE",
                        help="also write an H.264 MP4 (needs the 'video' extra: imageio-ffmpeg)")
    farm = parser.add_argument_group(
        "cluster render", "Render on a Dask distributed cluster (the 'farm' extra); the "
        "--out folder and the document's folder must be shared with the workers.")
    farm.add_argument("--scheduler", metavar="ADDRESS",
                      help="submit frame chunks to the Dask scheduler at ADDRESS "
                      "(e.g. tcp://10.0.0.5:8786)")
    farm.add_argument("--chunk", type=positive_int, default=None, metavar="N",
                      help="frames per cluster task (default 8)")
    farm.add_argument("--resume", action="store_true",
                      help="skip frames already written in --out for the same document and "
                      "settings (listed in DIR/.inbetween-render.json)")
    parser.set_defaults(func=run)


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number (got {text!r})") from None
    if not 1 <= value <= 100_000:
        raise argparse.ArgumentTypeError(f"must be between 1 and 100000 (got {value})")
    return value


def overlay_list(text: str) -> tuple[str, ...]:
    from app.render import OVERLAY_NAMES

    names = tuple(n.strip() for n in text.split(",") if n.strip())
    unknown = [n for n in names if n not in OVERLAY_NAMES]
    if unknown:
        shown = ", ".join(unknown)
        shown = shown if len(shown) <= QUOTE_CHARS else quoted(shown)
        raise argparse.ArgumentTypeError(
            f"unknown overlay {shown} (choose from {', '.join(OVERLAY_NAMES)})"
        )
    return names


def run(args) -> int:
    from app.cli import error

    problem = _output_problem(args)
    if problem is not None:
        return error(problem)
    from app.document import DocumentError, load
    from app.limits import LimitError, frame_count

    try:
        doc = load(args.file)
        apply_onion_flags(args, doc)
        first, last, what = _frame_range(args, doc)
        frame_count(float(first), float(last), 1.0, what)
    except (DocumentError, LimitError) as err:
        return error(str(err))
    try:
        _make_folders(args)
    except OSError as err:
        return error(f"cannot create {err.filename}: {err.strerror or err}")

    if args.scheduler is not None or args.resume:
        return _render_resumable(args, doc, range(first, last + 1))

    from app.gl.context import GLUnavailable, create_headless_context

    try:
        ctx = create_headless_context()
    except GLUnavailable as err:
        return error(str(err))
    try:
        render_frames(ctx, doc, Path(args.file).parent, range(first, last + 1), args.size,
                      args.overlays, args.out, args.gif, args.mp4, source=args.file)
    except RenderFailed as err:
        return error(str(err))
    finally:
        ctx.release()
    return 0


def _output_problem(args) -> str | None:
    """Why the outputs asked for cannot be written, known before the document is read."""
    from app.atomic import STDOUT
    from app.render.output import mp4_available

    if args.out is None and args.gif is None and args.mp4 is None:
        return "nothing to write: give --out DIR, --gif FILE or --mp4 FILE"
    if args.out == STDOUT:
        return ("--out -: a PNG sequence is many files; give a folder "
                "(--gif - writes the GIF to standard output)")
    if args.mp4 == STDOUT:
        return "--mp4 -: an MP4 cannot be streamed to standard output; give a file name"
    if (args.scheduler is not None or args.resume) and (args.out is None or args.gif or args.mp4):
        return ("--scheduler and --resume render a PNG sequence: give --out DIR and no "
                "--gif / --mp4 (make those from the frames afterwards)")
    if args.chunk is not None and args.scheduler is None:
        return "--chunk sets the frames per cluster task: it needs --scheduler"
    if args.mp4 is not None and not mp4_available():
        return ("--mp4 needs the optional 'video' extra: "
                "pip install 'inbetween-studio[video]' (imageio-ffmpeg)")
    return None


def _render_resumable(args, doc, frames: range) -> int:
    """A render that keeps a manifest in --out: on a cluster (--scheduler) or here (--resume)."""
    from app.atomic import UnsafeDestinationError
    from app.cli import error
    from app.document import dumps
    from app.render import farm

    out, base_dir = Path(args.out), Path(args.file).resolve().parent
    doc_text = dumps(doc)
    try:
        if args.scheduler is not None:
            farm.render_on_cluster(args.scheduler, doc_text, base_dir, out, frames, args.size,
                                   args.overlays, resume=args.resume,
                                   chunk=args.chunk or farm.DEFAULT_CHUNK, source=args.file)
            return 0
        key = farm.settings_key(doc_text, args.size, args.overlays)
        todo = farm.frames_to_render(out, frames, key, resume=True)
        done = sorted(set(frames) - set(todo))
        farm.write_manifest(out, key, done)
        for part in farm.chunks(todo, farm.DEFAULT_CHUNK):  # the manifest grows as we go
            farm.render_chunk(doc_text, str(base_dir), str(out), part, args.size,
                              tuple(args.overlays), args.file)
            done.extend(part)
            farm.write_manifest(out, key, done)
    except farm.FarmFailed as err:
        return error(str(err))
    except RuntimeError as err:  # a local chunk: no OpenGL, a texture, the disk
        return error(str(err))
    except UnsafeDestinationError as err:  # names the file it refuses
        return error(str(err))
    except OSError as err:
        return error(f"{err.filename or args.out}: {err.strerror or err}")
    return 0


def _frame_range(args, doc) -> tuple[int, int, str]:
    """(first, last, what names the range in a refusal): --frames, else the document's."""
    if args.frames is not None:
        first, last = args.frames
        return first, last, "--frames"
    first = math.ceil(float(doc.frame_start))
    last = max(first, math.floor(float(doc.frame_end)))
    return first, last, f"{args.file}: frame_start-frame_end"


def _make_folders(args) -> None:
    from app.atomic import STDOUT

    for target in (args.out, args.gif, args.mp4):
        if target is not None and target != STDOUT:
            folder = Path(target) if target == args.out else Path(target).parent
            folder.mkdir(parents=True, exist_ok=True)
