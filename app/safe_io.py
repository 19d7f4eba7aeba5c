"""Reading files named inside other files, without reaching outside their folder.

A document names its textures and a glTF file its buffers and images by
relative paths. Such a name is trusted only as far as the folder it belongs to:
:func:`resolve_inside` refuses absolute paths, ``..`` escapes and symlinks that
lead out, and :func:`read_regular_file` reads only regular files (never a FIFO,
a device or ``/proc``), checks the size before reading and never blocks on open.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

__all__ = ["UnsafePathError", "read_regular_file", "resolve_inside"]


class UnsafePathError(ValueError):
    """A referenced path is refused; ``str()`` is the reason (without file or JSON path)."""


def resolve_inside(base_dir: str | os.PathLike, name: str) -> Path:
    """``base_dir / name`` when it stays inside ``base_dir`` after following symlinks.

    Raises :class:`UnsafePathError` for an empty name, a NUL byte, an absolute
    path (``/x``, ``C:\\x``, ``\\\\host\\x``), or a path that resolves outside
    ``base_dir`` (``../x``, or a symlink inside the folder that points out).
    The file need not exist.
    """
    if not isinstance(name, str) or not name:
        raise UnsafePathError("is empty")
    if "\0" in name:
        raise UnsafePathError("contains a NUL character")
    if os.path.isabs(name) or name.startswith(("\\", "/")) or (len(name) > 1 and name[1] == ":"):
        raise UnsafePathError(f"'{name}' is an absolute path; only paths relative to the "
                              f"file's folder are allowed")
    base = Path(os.path.realpath(base_dir))
    resolved = Path(os.path.realpath(base / name))
    if resolved != base and base not in resolved.parents:
        raise UnsafePathError(f"'{name}' leads outside the folder {str(base_dir) or '.'}")
    return resolved


def read_regular_file(path: str | os.PathLike, max_bytes: int, what: str = "file") -> bytes:
    """The bytes of the regular file at ``path``, at most ``max_bytes`` of them.

    The file is opened non-blocking (a FIFO cannot hang us) and checked with
    ``fstat`` on the open descriptor (no race with a swap after the check):
    anything but a regular file, or a file larger than ``max_bytes``, raises
    :class:`UnsafePathError`; an unreadable one raises ``OSError``.
    """
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0))
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise UnsafePathError(f"is not a regular {what}")
        if info.st_size > max_bytes:
            raise UnsafePathError(
                f"is {info.st_size:,} bytes, more than the limit of {max_bytes:,} for a {what}"
            )
        chunks, remaining = [], info.st_size
        while remaining > 0:
            chunk = os.read(fd, min(remaining, 1 << 24))
            if not chunk:
                break
            chunks.append(chunk)
            remaining -= len(chunk)
        # One byte more than fstat promised means the size is not what it says:
        # a file that grows while read, or /proc and /sys files that report 0.
        if os.read(fd, 1):
            raise UnsafePathError(f"is not a regular {what} (its size changed while reading)")
        return b"".join(chunks)
    finally:
        os.close(fd)
