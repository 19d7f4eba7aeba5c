"""Writing rendered frames: PNG sequences, an animated GIF, an MP4, a progress bar.

Frames arrive as raw RGB framebuffer reads (bottom row first). PNG encoding runs
in a small thread pool while the GPU renders the next frame: zlib and Pillow's
encoders release the GIL, so a 2-core machine keeps both cores busy. Output is
deterministic: fixed compression settings, no timestamps or text chunks, frames
written under names that depend only on the frame number.

GIF frames share one palette (from the first, middle and last frames) so colours
do not flicker; Pillow merges identical consecutive frames into one longer frame,
keeping the timing. The GIF's frames are held in memory until the end (about
1 MB per 1280x720 frame): for long shots prefer ``--mp4`` or the PNG sequence.

Every file is written atomically (:mod:`app.atomic`): a re-render that fails
half-way (a full disk, a kill) leaves each frame either as it was or complete,
and a planted symlink or device in the output folder is refused, never
written through. :func:`check_outputs` checks every destination before the
first frame is drawn. A GIF of ``-`` goes to standard output.
"""

from __future__ import annotations

import contextlib
import io
import os
import sys
import tempfile
import time
from collections import deque
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path

from app.atomic import (
    STDOUT,
    atomic_write_bytes,
    check_destination,
    remove_stale_temporaries,
    remove_stale_temporaries_in,
)

# Level 1 is about twice as fast as the default 6 on flat animation frames, files ~30 % larger.
PNG_COMPRESS_LEVEL = 1


def frame_file_name(frame: int) -> str:
    """``frame_0012.png`` for frame 12 (at least four digits)."""
    return f"frame_{frame:04d}.png"


def image_from_readback(data: bytes, size: tuple[int, int]):
    """A Pillow RGB image, top row first, from an RGB ``Framebuffer.read`` (bottom row first)."""
    from PIL import Image

    return Image.frombytes("RGB", size, data, "raw", "RGB", 0, -1)


def png_bytes(data: bytes, size: tuple[int, int]) -> bytes:
    """The PNG file of an RGB readback (deterministic: fixed settings, no metadata)."""
    buffer = io.BytesIO()
    image_from_readback(data, size).save(buffer, format="PNG", compress_level=PNG_COMPRESS_LEVEL)
    return buffer.getvalue()


def encode_png(data: bytes, size: tuple[int, int], path: Path) -> None:
    # Frames are cheap to remake: atomic for every reader and after a crash, but
    # without an fsync per frame (that made long renders of small frames 5x slower);
    # the folder is cleaned of stale temporaries once, when the writer starts.
    atomic_write_bytes(path, png_bytes(data, size), durable=False, clean_stale=False)


def gif_durations(count: int, fps: float) -> list[int]:
    """Per-frame GIF delays in milliseconds whose sum is exactly ``count / fps`` seconds
    to the nearest 1/100 s.

    GIF stores delays in 1/100 s, so 24 fps (4.1667 cs a frame) cannot be one
    delay: each frame ends at its rounded exact time (40, 40, 50, 40, 40, 50 ms …)
    as encoders do. At least 20 ms a frame, since browsers slow down faster GIFs.
    """
    ends = [max(2 * (i + 1), round((i + 1) * 100.0 / fps)) for i in range(count)]
    return [10 * (end - start) for start, end in zip([0, *ends[:-1]], ends, strict=True)]


def check_outputs(out_dir, frames, gif=None, mp4=None) -> None:
    """Raise :class:`app.atomic.UnsafeDestinationError` for the first destination of
    a render that may not be replaced (a symlink, a device, a folder), before any
    frame is drawn; ``-`` (standard output) is fine for the GIF."""
    if out_dir is not None:
        out_dir = Path(out_dir)
        for frame in frames:
            check_destination(out_dir / frame_file_name(frame))
    for path in (gif, mp4):
        if path is not None and os.fspath(path) != STDOUT:
            check_destination(path)


class FrameWriter:
    """Encode frames in the background: PNG files, and frames for a GIF or an MP4.

    Parameters
    ----------
    out_dir : path or None
        Folder of the PNG sequence (None: no PNGs).
    size : (width, height)
    fps : frames per second of the GIF and MP4.
    gif, mp4 : paths or None
    gif_palette : a Pillow "P" image whose palette all GIF frames share (no flicker).
    workers : encoder threads.
    """

    def __init__(self, out_dir, size, fps: float, gif=None, mp4=None, gif_palette=None,
                 workers: int | None = None):
        self.out_dir = Path(out_dir) if out_dir is not None else None
        self.size = (int(size[0]), int(size[1]))
        self.fps = float(fps)
        self.gif = gif
        self.gif_palette = gif_palette
        workers = workers or max(2, min(4, os.cpu_count() or 2))
        self._pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="encode")
        self._pending: deque[Future] = deque()
        self._max_pending = 2 * workers  # bounds memory: frames waiting to be encoded
        self._gif_frames: list[Future] = []
        self._mp4 = _open_mp4(mp4, self.size, self.fps) if mp4 is not None else None
        if self.out_dir is not None:
            remove_stale_temporaries_in(self.out_dir)

    def add(self, frame: int, data: bytes) -> None:
        """Queue one frame (raw RGB readback, bottom row first)."""
        if self.out_dir is not None:
            self._wait_for_room()
            path = self.out_dir / frame_file_name(frame)
            self._pending.append(self._pool.submit(encode_png, data, self.size, path))
        if self.gif is not None:
            self._gif_frames.append(self._pool.submit(self._gif_frame, data))
        if self._mp4 is not None:
            # ffmpeg reads top row first; the pipe write itself releases the GIL.
            self._mp4.send(image_from_readback(data, self.size).tobytes())

    def _wait_for_room(self) -> None:
        while len(self._pending) >= self._max_pending:
            self._pending.popleft().result()

    def _gif_frame(self, data: bytes):
        from PIL import Image

        image = image_from_readback(data, self.size)
        if self.gif_palette is None:
            return image.quantize(255, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
        return image.quantize(palette=self.gif_palette, dither=Image.Dither.NONE)

    def close(self, finish_gif: bool = True) -> None:
        """Finish every file (raises the first encoding error). ``finish_gif=False`` (a
        render stopped early or failed) writes no GIF and discards the MP4; the PNGs
        written so far stay, each one complete."""
        finished = False
        try:
            while self._pending:
                self._pending.popleft().result()
            if finish_gif and self.gif is not None and self._gif_frames:
                frames = [f.result() for f in self._gif_frames]
                duration = gif_durations(len(frames), self.fps)
                buffer = io.BytesIO()
                frames[0].save(buffer, format="GIF", save_all=True, append_images=frames[1:],
                               duration=duration, loop=0, optimize=False, disposal=1)
                atomic_write_bytes(self.gif, buffer.getvalue())
            finished = finish_gif
        finally:
            self._pool.shutdown(wait=True)
            if self._mp4 is not None:
                self._mp4.close(keep=finished)


def gif_palette(images):
    """One shared 255-colour palette ("P" image) for frames like ``images`` (Pillow RGB)."""
    from PIL import Image

    images = list(images)
    width = max(im.width for im in images)
    sheet = Image.new("RGB", (width, sum(im.height for im in images)))
    y = 0
    for im in images:
        sheet.paste(im, (0, y))
        y += im.height
    # A quarter-size sheet has the same colours and quantizes 16x faster.
    small = sheet.resize((max(1, sheet.width // 4), max(1, sheet.height // 4)),
                         Image.Resampling.BOX)
    return small.quantize(255, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)


def mp4_available() -> bool:
    try:
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        return False
    return True


def _open_mp4(path, size, fps):
    return _Mp4(path, size, fps)


class _Mp4:
    """An MP4 encoded by ffmpeg into a temporary file beside ``path`` and renamed
    over it only when complete (as :mod:`app.atomic` does for files made in memory;
    a movie is too large to hold). The temporary name follows app.atomic's
    ``.NAME.PID-RANDOM.tmp``, so a killed render's leftover is cleaned up later."""

    def __init__(self, path, size, fps):
        import imageio_ffmpeg

        self.path = check_destination(path)
        remove_stale_temporaries(self.path)
        fd, self._tmp = tempfile.mkstemp(prefix=f".{self.path.name}.{os.getpid()}-",
                                         suffix=".tmp", dir=self.path.parent)
        os.close(fd)
        try:
            self._writer = imageio_ffmpeg.write_frames(
                self._tmp, size, fps=fps, codec="libx264", pix_fmt_in="rgb24",
                pix_fmt_out="yuv420p", quality=None, bitrate=None, macro_block_size=2,
                # "-f mp4": the temporary name does not say the format. Same input, same
                # bytes: no encoder tag or creation time, one thread.
                output_params=["-f", "mp4", "-crf", "18", "-map_metadata", "-1",
                               "-fflags", "+bitexact", "-flags:v", "+bitexact",
                               "-threads", "1"],
                ffmpeg_log_level="error",
            )
            self._writer.send(None)  # start the generator
        except BaseException:
            self._discard()
            raise

    def send(self, data: bytes) -> None:
        self._writer.send(data)

    def close(self, keep: bool = True) -> None:
        try:
            self._writer.close()
            if keep:
                fd = os.open(self._tmp, os.O_RDONLY)
                try:
                    os.fsync(fd)  # the frames reach the disk before the name does
                finally:
                    os.close(fd)
                check_destination(self.path)  # again: it may have become a link meanwhile
                os.replace(self._tmp, self.path)
        finally:
            self._discard()

    def _discard(self) -> None:
        with contextlib.suppress(OSError):
            os.unlink(self._tmp)


class Progress:
    """A one-line progress bar on stderr (redrawn in place on a terminal)."""

    def __init__(self, total: int, label: str = "render", stream=None, width: int = 30):
        self.total = max(1, int(total))
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.width = width
        self.done = 0
        self.start = time.perf_counter()
        self._live = hasattr(self.stream, "isatty") and self.stream.isatty()

    def step(self, count: int = 1) -> None:
        self.done += count
        if self._live:
            self.stream.write("\r" + self._line())
            self.stream.flush()

    def finish(self, note: str = "") -> None:
        end = "\n"
        self.stream.write(("\r" if self._live else "") + self._line() + (f" {note}" if note else "")
                          + end)
        self.stream.flush()

    def _line(self) -> str:
        filled = round(self.width * self.done / self.total)
        elapsed = time.perf_counter() - self.start
        rate = self.done / elapsed if elapsed > 0 else 0.0
        bar = "#" * filled + "-" * (self.width - filled)
        return f"{self.label} [{bar}] {self.done}/{self.total} frames  {rate:.1f} frames/s"
