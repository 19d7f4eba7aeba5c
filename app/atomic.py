"""Atomic file writing: a crash mid-write never leaves a broken file behind.

The data goes to a temporary file in the destination's directory (same file
system, so the rename is atomic), is flushed and fsynced, then ``os.replace``
puts it in place and the directory is fsynced so the rename itself survives a
power cut. Readers see either the old file or the new one, never a mix.

Every output of Inbetween (documents, frames, GIFs, glTF, baked JSON, editor
settings) goes through here, so the same rules hold for all of them:

- the destination is never a symlink (writing through one would let a planted
  link redirect a render into any file the user can write) and never anything
  but a regular file (``--baked /dev/null`` must not replace the device);
- ``-`` means standard output;
- temporary files left by a process that was killed mid-save (``.NAME.PID-XXXX.tmp``)
  are removed by the next write to the same destination.
"""

from __future__ import annotations

import contextlib
import os
import stat
import sys
import tempfile
import time
from pathlib import Path

__all__ = ["STDOUT", "UnsafeDestinationError", "atomic_write_bytes", "atomic_write_text",
           "check_destination", "remove_stale_temporaries", "remove_stale_temporaries_in"]

#: The destination name that means standard output.
STDOUT = "-"

#: Temporary files of the naming before PIDs were recorded in it are removed
#: once they are this old (seconds): no save takes that long.
_LEGACY_TEMP_AGE = 600.0


class UnsafeDestinationError(OSError):
    """The destination is a symlink or not a regular file; ``str()`` says which."""


def check_destination(path: str | os.PathLike) -> Path:
    """``path`` as a Path after checking it may be replaced by a regular file.

    Raises :class:`UnsafeDestinationError` when ``path`` is a symlink (even a
    dangling one) or exists as anything but a regular file.
    """
    target = Path(path)
    try:
        info = os.lstat(target)
    except FileNotFoundError:
        return target
    if stat.S_ISLNK(info.st_mode):
        raise UnsafeDestinationError(
            f"{target}: is a symbolic link; refusing to write through it")
    if not stat.S_ISREG(info.st_mode):
        hint = " (use - for standard output)" if str(target).startswith("/dev/") else ""
        raise UnsafeDestinationError(
            f"{target}: is not a regular file; refusing to replace it{hint}")
    return target


def atomic_write_bytes(path: str | os.PathLike, data: bytes, *, durable: bool = True,
                       clean_stale: bool = True) -> None:
    """Replace the file at ``path`` with ``data`` atomically (``-``: write to stdout).

    The file keeps the permission bits of the file it replaces (a new file gets
    the usual ``0o666 & ~umask``). On any error the original file is untouched,
    the temporary file is removed and the error propagates.

    ``durable=False`` skips the fsyncs: the replacement is still atomic for
    every reader and after a crash of the process, only a power cut may lose
    it; for outputs that are cheap to remake, such as thousands of rendered
    frames. ``clean_stale=False`` skips the scan for leftovers of killed writers,
    for a caller that cleans the folder once (:func:`remove_stale_temporaries_in`).
    """
    if os.fspath(path) == STDOUT:
        sys.stdout.flush()
        sys.stdout.buffer.write(data)
        sys.stdout.buffer.flush()
        return
    target = check_destination(path)
    directory = target.parent
    if clean_stale:
        remove_stale_temporaries(target)
    fd, tmp_name = tempfile.mkstemp(
        prefix=f".{target.name}.{os.getpid()}-", suffix=".tmp", dir=directory)
    try:
        with os.fdopen(fd, "wb") as tmp:
            tmp.write(data)
            tmp.flush()
            if durable:
                os.fsync(tmp.fileno())
        os.chmod(tmp_name, _mode_for(target))
        check_destination(target)  # again: it may have become a link meanwhile
        os.replace(tmp_name, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp_name)
        raise
    if durable:
        _fsync_directory(directory)


def atomic_write_text(path: str | os.PathLike, text: str, encoding: str = "utf-8") -> None:
    """Replace the file at ``path`` with ``text`` atomically (see :func:`atomic_write_bytes`).

    ``text`` is encoded before anything is touched, so a string that cannot be
    encoded (a lone surrogate) raises ``UnicodeEncodeError`` with the file intact.
    """
    atomic_write_bytes(path, text.encode(encoding))


def remove_stale_temporaries(target: str | os.PathLike) -> int:
    """Remove temporary files of ours for ``target`` whose writer is gone; return how many.

    A temporary file is ``.NAME.PID-RANDOM.tmp``: it is stale when process PID no
    longer runs. Files of the older naming ``.NAME.RANDOM.tmp`` are stale once
    they are ten minutes old. Errors are ignored: cleaning up must never stop a save.
    """
    target = Path(target)
    return _remove_stale(target.parent, f".{target.name}.", legacy=True)


def remove_stale_temporaries_in(directory: str | os.PathLike) -> int:
    """Remove every stale ``.NAME.PID-RANDOM.tmp`` of ours in ``directory``; return how many.

    For writers of many files into one folder (rendered frames): one scan of the
    folder instead of one per file.
    """
    return _remove_stale(Path(directory), ".", legacy=False)


def _remove_stale(directory: Path, prefix: str, legacy: bool) -> int:
    removed = 0
    try:
        entries = list(os.scandir(directory))
    except OSError:
        return 0
    now = time.time()
    for entry in entries:
        name = entry.name
        if not (name.startswith(prefix) and name.endswith(".tmp")):
            continue
        # the part after the last "." before ".tmp": "PID-RANDOM" or a legacy "RANDOM"
        middle = name[:-len(".tmp")].rpartition(".")[2]
        pid_text, dash, _ = middle.partition("-")
        is_ours = bool(dash) and pid_text.isdigit()
        if not (is_ours or (legacy and len(name) > len(prefix) + len(".tmp"))):
            continue
        try:
            if not entry.is_file(follow_symlinks=False):
                continue
            if is_ours:
                if _process_alive(int(pid_text)):
                    continue
            elif now - entry.stat(follow_symlinks=False).st_mtime < _LEGACY_TEMP_AGE:
                continue
            os.unlink(entry.path)
            removed += 1
        except OSError:
            continue
    return removed


def _process_alive(pid: int) -> bool:
    if pid == os.getpid():
        return True  # possibly another thread of ours, writing right now
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, OSError):
        return True  # someone else's process: leave its file alone
    return True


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
