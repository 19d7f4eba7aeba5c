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
is allocated or drawn.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from app.commands.arguments import QUOTE_CHARS, image_size, quoted, whole_frame_range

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
    parser.add_argument("--gif", metavar="FILE", help="also write a looping animated GIF")
    parser.add_argument("--mp4", metavar="FILE",
                        help="also write an H.264 MP4 (needs the 'video' extra: imageio-ffmpeg)")
    parser.set_defaults(func=run)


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
    from app.atomic import STDOUT, UnsafeDestinationError
    from app.cli import error
    from app.document import DocumentError, load
    from app.limits import LimitError, frame_count
    from app.render.output import mp4_available

    if args.out is None and args.gif is None and args.mp4 is None:
        return error("nothing to write: give --out DIR, --gif FILE or --mp4 FILE")
    if args.out == STDOUT:
        return error("--out -: a PNG sequence is many files; give a folder "
                     "(--gif - writes the GIF to standard output)")
    if args.mp4 == STDOUT:
        return error("--mp4 -: an MP4 cannot be streamed to standard output; give a file name")
    if args.mp4 is not None and not mp4_available():
        return error("--mp4 needs the optional 'video' extra: "
                     "pip install 'inbetween-studio[video]' (imageio-ffmpeg)")
    try:
        doc = load(args.file)
    except DocumentError as err:
        return error(str(err))
    if args.frames is not None:
        first, last = args.frames
        what = "--frames"
    else:
        first = math.ceil(float(doc.frame_start))
        last = max(first, math.floor(float(doc.frame_end)))
        what = f"{args.file}: frame_start-frame_end"
    try:
        frame_count(float(first), float(last), 1.0, what)
    except LimitError as err:
        return error(str(err))
    try:
        for target in (args.out, args.gif, args.mp4):
            if target is not None and target != STDOUT:
                folder = Path(target) if target == args.out else Path(target).parent
                folder.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        return error(f"cannot create {err.filename}: {err.strerror or err}")

    from app.gl.context import GLUnavailable, create_headless_context

    try:
        ctx = create_headless_context()
    except GLUnavailable as err:
        return error(str(err))
    import moderngl

    try:
        return render_frames(ctx, doc, Path(args.file).parent, range(first, last + 1),
                             args.size, args.overlays, args.out, args.gif, args.mp4)
    except UnsafeDestinationError as err:  # names the file it refuses
        return error(str(err))
    except OSError as err:  # a full disk, a texture that cannot be read
        where = f"{err.filename}: " if err.filename is not None else "render failed: "
        return error(f"{where}{err.strerror or err}")
    except ValueError as err:
        return error(f"{args.file}: {err}")
    except moderngl.Error as err:  # e.g. a framebuffer too large for the driver
        first_line = (str(err).strip().splitlines() or ["unknown error"])[0]
        return error(f"OpenGL failed at {args.size[0]}x{args.size[1]}: {first_line}")
    finally:
        ctx.release()


def render_frames(ctx, doc, base_dir, frames, size, overlays, out=None, gif=None, mp4=None,
                  progress_stream=None, keep_going=None) -> int:
    """Render ``frames`` of ``doc`` and write them; returns the exit status (0).

    ``keep_going(done)``, when given, is asked after each frame; returning False stops
    the render there (the editor's Cancel): the PNGs so far stay, no GIF or MP4 is
    written. Raises :class:`app.atomic.UnsafeDestinationError` before drawing when a
    destination is a symlink or not a regular file.
    """
    from app.render.output import (
        FrameWriter,
        Progress,
        check_outputs,
        gif_palette,
        image_from_readback,
    )
    from app.render.renderer import Renderer

    frames = list(frames)
    check_outputs(out, frames, gif, mp4)  # refuse a planted symlink before drawing anything
    renderer = Renderer(ctx, doc, base_dir=base_dir)
    target = ctx.framebuffer(color_attachments=[ctx.renderbuffer(size, 3)])

    def draw(frame: int) -> bytes:
        renderer.render(frame, target, size, overlays)
        return target.read(components=3, alignment=1)

    palette = None
    if gif is not None:
        # One palette for the whole GIF from its first, middle and last frames.
        samples = sorted({frames[0], frames[len(frames) // 2], frames[-1]})
        palette = gif_palette(image_from_readback(draw(f), size) for f in samples)
    writer = FrameWriter(out, size, float(doc.fps), gif=gif, mp4=mp4, gif_palette=palette)
    progress = Progress(len(frames), stream=progress_stream)
    finished = False
    try:
        for done, frame in enumerate(frames, start=1):
            writer.add(frame, draw(frame))
            progress.step()
            if keep_going is not None and not keep_going(done):
                break
        else:
            finished = True
    finally:
        # A stopped or failed render writes no GIF or MP4 (they would be short).
        writer.close(finish_gif=finished)
        renderer.release()
        target.release()
    written = ", ".join("standard output" if str(p) == "-" else str(p)
                        for p in (out, gif, mp4) if p is not None)
    progress.finish(f"-> {written}")
    return 0
