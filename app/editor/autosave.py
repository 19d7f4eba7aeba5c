"""Autosave to a recovery file, and the offer to recover after a crash.

While the document has unsaved changes, its text is written every
``interval`` seconds to ``<name>.recovery.json`` beside the document
(``~/.cache/inbetween/untitled.recovery.json`` for a document never saved),
atomically, so a crash or ``kill -9`` at any moment leaves either the
previous recovery file or the new one. Saving deletes it. Opening a document
whose recovery file is newer than the document offers to restore it.

The recovery file is the last line of defence, so it is written even for a
document that cannot be saved normally (:func:`recovery_bytes`): text that
UTF-8 cannot encode (a lone surrogate) is escaped, and a document the saver
refuses is written as plain JSON with every non-ASCII character escaped.
"""

from __future__ import annotations

import contextlib
import json
import os
import time
from pathlib import Path
from typing import Any

from app.editor.state import EditorState

RECOVERY_SUFFIX = ".recovery.json"


def cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "inbetween"


def recovery_path(doc_path: Path | None, cache_directory: Path | None = None) -> Path:
    """Where the recovery file of ``doc_path`` (None = untitled) lives."""
    if doc_path is None:
        return (cache_directory or cache_dir()) / f"untitled{RECOVERY_SUFFIX}"
    doc_path = Path(doc_path)
    return doc_path.with_name(doc_path.stem + RECOVERY_SUFFIX)


def recovery_bytes(state: EditorState) -> bytes:
    """The document as the bytes of a recovery file, for any document in memory.

    Normally its canonical text. Characters UTF-8 cannot encode can only stand
    inside JSON strings, where ``backslashreplace`` writes them as ``\\uXXXX``
    escapes that read back to the same string. A document the canonical writer
    refuses (it checks before writing) is dumped as it is, ASCII-only, so the
    user's work survives even when something in it is wrong.
    """
    try:
        text = state.text()
    except Exception:
        text = None
    if text is not None:
        return text.encode("utf-8", errors="backslashreplace")
    data = state.doc.to_dict()
    return (json.dumps(data, ensure_ascii=True, allow_nan=True, indent=1, default=_jsonable)
            + "\n").encode("ascii")


def _jsonable(value: Any) -> Any:
    """Numpy scalars and arrays as plain values; anything else by its repr."""
    if hasattr(value, "tolist"):
        return value.tolist()
    return repr(value)


def read_recovery(rec: Path):
    """The document in the recovery file ``rec``; raises what reading or checking
    raises, with messages that name ``rec`` (not ``<string>``)."""
    from app.document import loads
    from app.limits import MAX_DOCUMENT_BYTES
    from app.safe_io import read_regular_file

    data = read_regular_file(rec, MAX_DOCUMENT_BYTES, "recovery file")
    return loads(data, source=str(rec))


class Autosave:
    """Drives autosaving from the frame clock (``tick(dt)``), not a thread.

    Driving it from frame time keeps headless runs deterministic, and the
    document is never read while a panel is half-way through an edit.
    """

    def __init__(self, state: EditorState, interval: float = 30.0,
                 cache_directory: Path | None = None) -> None:
        self.state = state
        self.interval = float(interval)
        self.cache_directory = cache_directory
        self._elapsed = 0.0
        self._written_revision: int | None = None
        self.last_written: float | None = None  # wall clock, for the status bar only
        self.writes = 0
        self.last_error: str | None = None
        self._failed_revision: int | None = None

    @property
    def path(self) -> Path:
        return recovery_path(self.state.path, self.cache_directory)

    def tick(self, dt: float) -> bool:
        """Advance the clock; write when due. Returns True if a file was written."""
        state = self.state
        if not state.dirty or state.dragging:
            # Nothing to protect, or a drag is half-done: wait for a settled document.
            self._elapsed = 0.0 if not state.dirty else self._elapsed + dt
            return False
        self._elapsed += dt
        if self._elapsed < self.interval or self._written_revision == state.revision:
            return False
        return self.write_now()

    def write_now(self) -> bool:
        """Write the recovery file now; never raises (a failure is ``last_error``)."""
        from app.atomic import atomic_write_bytes

        target = self.path
        revision = self.state.revision
        self._elapsed = 0.0
        try:
            data = recovery_bytes(self.state)
            target.parent.mkdir(parents=True, exist_ok=True)
            atomic_write_bytes(target, data)
        except Exception as exc:  # autosave runs inside the frame loop: it must not kill it
            reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
            self.last_error = f"autosave failed: {reason or type(exc).__name__}"
            self._failed_revision = revision
            return False
        self._written_revision = revision
        self._failed_revision = None
        self.last_written = time.time()
        self.last_error = None
        self.writes += 1
        return True

    def rescue(self) -> str:
        """Make sure the unsaved work is in the recovery file (after an internal error).

        Writes unless the file already holds this revision (or writing it failed
        already: no retry every frame). Returns a sentence for the user saying
        where the work is.
        """
        state = self.state
        if not state.dirty:
            return "Nothing unsaved was lost."
        if self._failed_revision != state.revision and self._written_revision != state.revision:
            self.write_now()
        if self._written_revision == state.revision:
            return f"Your unsaved changes are safe in {self.path}."
        return (f"Your unsaved changes could not be written to {self.path} "
                f"({self.last_error}): save them under another name.")

    def status_text(self) -> str:
        if self.last_error:
            return self.last_error
        if self.last_written is None:
            return ""
        return "Autosaved " + time.strftime("%H:%M:%S", time.localtime(self.last_written))

    # -- lifetime of the recovery file ------------------------------------------
    def document_changed(self) -> None:
        """A new document is open: restart the clock."""
        self._elapsed = 0.0
        self._written_revision = None
        self.last_written = None

    def discard(self, path: Path | None = None) -> None:
        """Delete a recovery file (after a save, or when the user declines it)."""
        with contextlib.suppress(OSError):
            (path or self.path).unlink()

    def saved(self, previous_doc_path: Path | None) -> None:
        """The document was saved (maybe under a new name): its recovery files go."""
        self.discard(self.path)
        if previous_doc_path != self.state.path:
            self.discard(recovery_path(previous_doc_path, self.cache_directory))
        self.document_changed()

    def pending_recovery(self) -> Path | None:
        """The recovery file to offer for the current document, if any.

        Offered when it exists and is newer than the document (an older one
        means the document was saved after it by another program).
        """
        rec = self.path
        try:
            rec_mtime = rec.stat().st_mtime
        except OSError:
            return None
        doc_path = self.state.path
        if doc_path is not None:
            try:
                if rec_mtime < Path(doc_path).stat().st_mtime:
                    return None
            except OSError:
                pass  # document gone: the recovery file is all there is
        return rec

    def offer_recovery(self, dialogs) -> None:
        rec = self.pending_recovery()
        if rec is not None:
            dialogs.offer_recovery(rec)
