"""Atomic file writing: a crash mid-write never leaves a broken file behind.

The data goes to a temporary file in the destination's directory (same file
system, so the rename is atomic), is flushed and fsynced, then ``os.replace``
puts it in place and the directory is fsynced so the rename itself survives a
power cut. Readers see either the old file or the new one, never a mix.
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from pathlib import Path

__all__ = ["atomic_write_bytes", "atomic_write_text"]


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Replace the file at ``path`` with ``data`` atomically.

    The file keeps the permission bits of the file it replaces (a new file
    gets the usual ``0o666 & ~umask``); a symlink is followed and stays a
    link. On any error the original file is untouched, the temporary file is
    removed and the error propagates.
    """
    # Through a symlink, replace the file it points to rather than the link.
    target = Path(os.path.realpath(path))
    directory = target.parent
    fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=directory)
    try:
        with os.fdopen(fd, "wb") as tmp:
            tmp.write(data)
            tmp.flush()
            os.fsync(tmp.fileno())
        os.chmod(tmp_name, _mode_for(target))
        os.replace(tmp_name, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp_name)
        raise
    _fsync_directory(directory)


def atomic_write_text(path: str | os.PathLike, text: str, encoding: str = "utf-8") -> None:
    """Replace the file at ``path`` with ``text`` atomically (see :func:`atomic_write_bytes`)."""
    atomic_write_bytes(path, text.encode(encoding))


def _mode_for(target: Path) -> int:
    try:
        return stat.S_IMODE(target.stat().st_mode)
    except OSError:
        umask = os.umask(0)  # there is no way to read the umask without setting it
        os.umask(umask)
        return 0o666 & ~umask


def _fsync_directory(directory: Path) -> None:
    # Directories cannot be opened for fsync on every platform (Windows); the
    # rename is still atomic there, only its durability is up to the OS.
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
