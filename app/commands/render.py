"""``inbetween render FILE --out DIR``: headless frames (PNG), GIF and MP4 on EGL.

::

    inbetween render shot.json --out frames/ [--frames A-B] [--size WxH]
        [--overlays paths,handles,bones,ticks,onion,grid] [--gif FILE] [--mp4 FILE]

Frames are named by their frame number (``frame_0012.png`` is frame 12), so jobs
that render different ``--frames`` ranges into the same folder never collide and
the same input always gives the same bytes: a render farm splits a shot into one
job per range and merges the folders.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from app.commands.arguments import image_size, whole_frame_range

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
        raise argparse.ArgumentTypeError(
            f"unknown overlay {', '.join(unknown)} (choose from {', '.join(OVERLAY_NAMES)})"
        )
    return names


def _error(message: str) -> int:
    print(f"inbetween: error: {message}", file=sys.stderr)
    return 2


def run(args) -> int:
    from app.document import DocumentError, load
    from app.render.output import mp4_available

    if args.out is None and args.gif is None and args.mp4 is None:
        return _error("nothing to write: give --out DIR, --gif FILE or --mp4 FILE")
    if args.mp4 is not None and not mp4_available():
        return _error("--mp4 needs the optional 'video' extra: "
                      "pip install 'inbetween-studio[video]' (imageio-ffmpeg)")
    try:
        doc = load(args.file)
    except DocumentError as err:
        return _error(str(err))
    if args.frames is not None:
        first, last = args.frames
    else:
        first = math.ceil(float(doc.frame_start))
        last = max(first, math.floor(float(doc.frame_end)))
    try:
        for target in (args.out, args.gif, args.mp4):
            if target is not None:
                folder = Path(target) if target == args.out else Path(target).parent
                folder.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        return _error(f"cannot create {err.filename}: {err.strerror or err}")

    from app.gl.context import GLUnavailable, create_headless_context

    try:
        ctx = create_headless_context()
    except GLUnavailable as err:
        return _error(str(err))
    import moderngl

    try:
        return render_frames(ctx, doc, Path(args.file).parent, range(first, last + 1),
                             args.size, args.overlays, args.out, args.gif, args.mp4)
    except (ValueError, OSError) as err:
        return _error(f"{args.file}: {err}")
    except moderngl.Error as err:  # e.g. a framebuffer too large for the driver
        first_line = (str(err).strip().splitlines() or ["unknown error"])[0]
        return _error(f"OpenGL failed at {args.size[0]}x{args.size[1]}: {first_line}")
    finally:
        ctx.release()


def render_frames(ctx, doc, base_dir, frames, size, overlays, out=None, gif=None, mp4=None,
                  progress_stream=None, keep_going=None) -> int:
    """Render ``frames`` of ``doc`` and write them; returns the exit status (0).

    ``keep_going(done)``, when given, is asked after each frame; returning False stops
    the render there (the editor's Cancel): the PNGs so far stay, no GIF is written.
    """
    from app.render.output import FrameWriter, Progress, gif_palette, image_from_readback
    from app.render.renderer import Renderer

    frames = list(frames)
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
    stopped = False
    try:
        for done, frame in enumerate(frames, start=1):
            writer.add(frame, draw(frame))
            progress.step()
            if keep_going is not None and not keep_going(done):
                stopped = True
                break
    finally:
        writer.close(finish_gif=not stopped)
        renderer.release()
        target.release()
    written = ", ".join(str(p) for p in (out, gif, mp4) if p is not None)
    progress.finish(f"-> {written}")
    return 0
