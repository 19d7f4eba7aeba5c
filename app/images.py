"""Texture images named by documents: found, read and decoded one safe way.

A document is a file from anywhere, and so are the images it names. The
renderer (which uploads them) and the glTF exporter (which embeds them in a
file meant to be shared) both go through :func:`load_texture`, so the same
rules hold for both and a file is refused by both with the same words:

- the name resolves only inside the document's folder or the bundled assets
  (:func:`app.document.find_texture`); a refused name says why;
- the file is read with :func:`app.safe_io.read_regular_file` (regular files
  only, never blocking, at most :data:`app.limits.MAX_TEXTURE_BYTES`);
- the size the header declares is checked against
  :data:`app.limits.MAX_IMAGE_SIDE` and :data:`app.limits.MAX_TEXTURE_PIXELS`
  *before* any pixel is decoded: a 10 KB PNG may claim 900 million pixels.
  Pillow's own decompression-bomb check is made an error here too, rather than
  a warning, so that nothing depends on its global ``MAX_IMAGE_PIXELS``;
- the image is decoded completely, so a truncated or corrupt file is an
  error at once rather than half an image.

What comes back is plain RGBA pixels; the exporter encodes them again
(:func:`encode_png`) instead of copying the file, so nothing but the decoded
pixels ever leaves in a ``.glb``.
"""

from __future__ import annotations

import io
import struct
import warnings
from pathlib import Path

import numpy as np

from app.limits import MAX_IMAGE_SIDE, MAX_TEXTURE_BYTES, MAX_TEXTURE_PIXELS

__all__ = ["TextureError", "decode_image", "encode_png", "load_texture", "texture_path"]

_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


class TextureError(ValueError):
    """A texture cannot be used; ``str()`` is the one-line message (object, texture, reason)."""


def texture_path(name: str, base_dir: Path | None, object_name: str) -> Path:
    """The file the document's texture ``name`` resolves to, or :class:`TextureError`.

    A name that leads outside the document's folder is refused with the reason
    (absolute path, ``..``, a symlink pointing out), not reported as missing.
    """
    from app.document import find_texture, texture_candidates, texture_refusal

    path = find_texture(name, base_dir)
    if path is not None:
        return path
    refusal = texture_refusal(name, base_dir)
    if refusal is not None:
        raise TextureError(f"object {object_name!r}: texture {name!r} refused: {refusal}")
    candidates = texture_candidates(name, base_dir)
    odd = next((c for c in candidates if c.exists()), None)  # a FIFO, a device, a folder
    if odd is not None:
        raise TextureError(f"object {object_name!r}: texture {name!r}: {odd} is not a regular "
                           "file")
    looked = ", ".join(str(c.parent) for c in candidates)
    raise TextureError(f"object {object_name!r}: texture {name!r} not found (looked in {looked})")


def load_texture(name: str, base_dir: Path | None, object_name: str) -> tuple[Path, np.ndarray]:
    """Resolve, read and decode a document's texture: ``(path, (h, w, 4) uint8 RGBA)``.

    Rows are top first, as in the file. Raises :class:`TextureError`.
    """
    path = texture_path(name, base_dir, object_name)
    return path, decode_image(path, f"object {object_name!r}: texture {name!r}")


def decode_image(path: str | Path, label: str) -> np.ndarray:
    """The pixels of the image file at ``path`` as (h, w, 4) uint8 RGBA, top row first.

    ``label`` starts every error message (e.g. ``object 'card': texture 'x.png'``).
    """
    from app.safe_io import UnsafePathError, read_regular_file

    try:
        data = read_regular_file(path, MAX_TEXTURE_BYTES, "texture")
    except UnsafePathError as err:
        raise TextureError(f"{label}: {err}") from None
    except OSError as err:
        raise TextureError(f"{label}: cannot read: {err.strerror or err}") from None
    return decode_image_bytes(data, label)


def decode_image_bytes(data: bytes, label: str) -> np.ndarray:
    """Pixels of an image already in memory (e.g. embedded in a glTF), with the same checks.

    The declared size of a PNG is checked before Pillow sees the data at all;
    any other format is checked once Pillow has read its header.
    """
    if len(data) > MAX_TEXTURE_BYTES:
        raise TextureError(f"{label}: {len(data):,} bytes, more than the limit of "
                           f"{MAX_TEXTURE_BYTES:,}")
    declared = _png_size(data)
    if declared is not None:
        _check_size(*declared, label)
    return _decode(data, label)


def _decode(data: bytes, label: str) -> np.ndarray:
    from PIL import Image, UnidentifiedImageError

    # What Pillow raises for files it cannot identify, broken chunks, truncated
    # data or impossible headers, depending on the format and on where it breaks.
    broken = (OSError, SyntaxError, ValueError, EOFError, IndexError, TypeError,
              struct.error, ZeroDivisionError)
    try:
        with warnings.catch_warnings():
            # Pillow only warns between its limit and twice its limit: make it an
            # error so that no caller's warning filter can let a bomb through.
            warnings.simplefilter("error", Image.DecompressionBombWarning)
            with Image.open(io.BytesIO(data)) as image:
                _check_size(image.width, image.height, label)
                image.load()  # decode everything now: truncation is found here
                rgba = np.asarray(image.convert("RGBA"), dtype=np.uint8)
    except TextureError:
        raise
    except (Image.DecompressionBombError, Image.DecompressionBombWarning) as err:
        raise TextureError(f"{label}: more pixels than the limit of {MAX_TEXTURE_PIXELS:,} "
                           f"({err})") from None
    except UnidentifiedImageError:
        raise TextureError(f"{label}: not an image file Pillow can read") from None
    except broken as err:
        reason = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise TextureError(f"{label}: broken image: {reason}") from None
    return np.ascontiguousarray(rgba)


def _check_size(width: int, height: int, label: str) -> None:
    if width <= 0 or height <= 0:
        raise TextureError(f"{label}: the image is empty ({width}x{height} pixels)")
    if width > MAX_IMAGE_SIDE or height > MAX_IMAGE_SIDE:
        raise TextureError(f"{label}: {width}x{height} pixels: a side exceeds the limit of "
                           f"{MAX_IMAGE_SIDE:,}")
    if width * height > MAX_TEXTURE_PIXELS:
        raise TextureError(f"{label}: {width}x{height} pixels exceed the limit of "
                           f"{MAX_TEXTURE_PIXELS:,}")


def _png_size(data: bytes) -> tuple[int, int] | None:
    """Width and height a PNG's IHDR declares, or None for anything else.

    Read here as well as by Pillow so that the message can name both sides even
    when Pillow's own check refuses the file first.
    """
    if len(data) < 24 or not data.startswith(_PNG_SIGNATURE) or data[12:16] != b"IHDR":
        return None
    return struct.unpack(">II", data[16:24])


def encode_png(rgba: np.ndarray) -> bytes:
    """(h, w, 4) uint8 RGBA pixels as PNG bytes (no metadata: nothing but the pixels)."""
    from PIL import Image

    buffer = io.BytesIO()
    pixels = np.ascontiguousarray(rgba, dtype=np.uint8).reshape(*np.shape(rgba)[:2], 4)
    Image.fromarray(pixels).save(buffer, format="PNG")  # (h, w, 4) uint8 is RGBA
    return buffer.getvalue()
