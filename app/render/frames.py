"""Rendering a frame sequence to files: PNGs named by frame number, a GIF, an MP4.

One function for both callers, so they cannot drift apart: ``inbetween render``
(which prints a failure as its one-line error) and the editor's Render window
(which shows it in a dialog, rendering on a worker thread). A render that
cannot be done raises :class:`RenderFailed` with the message either shows;
exceptions that are bugs, not the input's or the machine's fault, keep their
own type and traceback.

Importing this module is light: the renderer, moderngl and Pillow load when a
render starts (``inbetween render --help`` must not pay for them).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from pathlib import Path


class RenderFailed(Exception):
    """A render that could not be done, said in one line (file, then reason)."""


def render_frames(ctx, doc, base_dir: Path | None, frames: Iterable[int],
                  size: tuple[int, int], overlays, out=None, gif=None, mp4=None,
                  progress_stream=None, keep_going: Callable[[int], bool] | None = None,
                  source: str | None = None) -> None:
    """Render ``frames`` of ``doc`` at ``size`` with ``overlays`` and write them.

    ``out``: folder of ``frame_NNNN.png``; ``gif`` / ``mp4``: files (a GIF of
    ``-`` goes to standard output). ``keep_going(done)``, when given, is asked
    after each frame; returning False stops the render there (the editor's
    Cancel): the PNGs so far stay, no GIF or MP4 is written. Every destination
    is checked before anything is drawn: a symlink or a non-regular file there
    is refused. ``source`` names the document in messages about its content.

    Raises :class:`RenderFailed` for a destination that is refused or cannot be
    written, a document the renderer cannot draw (a missing texture) and a
    size the OpenGL driver refuses.
    """
    frames = list(frames)
    try:
        _render(ctx, doc, base_dir, frames, size, overlays, out, gif, mp4, progress_stream,
                keep_going)
    except Exception as exc:
        message = failure_message(exc, size, source)
        if message is None:
            raise
        raise RenderFailed(message) from exc


def failure_message(exc: BaseException, size: tuple[int, int], source: str | None = None
                    ) -> str | None:
    """The one-line message for a render that failed with ``exc``; None for a bug."""
    import moderngl

    from app.atomic import UnsafeDestinationError
    from app.messages import first_line

    if isinstance(exc, UnsafeDestinationError):  # names the file it refuses
        return str(exc)
    if isinstance(exc, OSError):  # a full disk, a texture that cannot be read
        where = f"{exc.filename}: " if exc.filename is not None else "render failed: "
        return f"{where}{exc.strerror or exc}"
    if isinstance(exc, ValueError):  # what the document asks for cannot be drawn
        return f"{source}: {exc}" if source is not None else str(exc)
    if isinstance(exc, moderngl.Error):  # e.g. a framebuffer too large for the driver
        return f"OpenGL failed at {size[0]}x{size[1]}: {first_line(exc)}"
    return None


def _render(ctx, doc, base_dir, frames: list[int], size, overlays, out, gif, mp4,
            progress_stream, keep_going) -> None:
    from app.gl.context import make_current
    from app.render.output import (
        FrameWriter,
        Progress,
        check_outputs,
        gif_palette,
        image_from_readback,
    )
    from app.render.renderer import Renderer

    check_outputs(out, frames, gif, mp4)  # refuse a planted symlink before drawing anything
    # The caller may have made or released other contexts since it made ``ctx`` (a farm
    # worker keeps its context between chunks): without this the frames and the programs
    # cached for ``ctx`` would be made in whichever context is current.
    make_current(ctx)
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
