"""Autosave to a recovery file, and the offer to recover after a crash.

While the document has unsaved changes, its text is written every
``interval`` seconds to ``<name>.recovery.json`` beside the document
(``~/.cache/inbetween/untitled.recovery.json`` for a document never saved),
atomically, so a crash or ``kill -9`` at any moment leaves either the
previous recovery file or the new one. Saving deletes it. Opening a document
whose recovery file is newer than the document offers to restore it.
"""

from __future__ import annotations

import contextlib
import os
import time
from pathlib import Path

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
        from app.atomic import atomic_write_text

        target = self.path
        try:
            target.parent.mkdir(parents=True, exist_ok=True)
            atomic_write_text(target, self.state.text())
        except OSError as exc:
            self.last_error = f"autosave failed: {exc.strerror or exc}"
            self._elapsed = 0.0
            return False
        self._elapsed = 0.0
        self._written_revision = self.state.revision
        self.last_written = time.time()
        self.last_error = None
        self.writes += 1
        return True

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

    def recover(self, rec: Path) -> str | None:
        """Replace the document by the recovery file; returns an error message or None."""
        from app.document import DocumentError, loads

        try:
            doc = loads(rec.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError) as exc:
            return f"{rec}: {exc}"
        except DocumentError as exc:
            return str(exc)
        self.state.replace_document(doc, self.state.path, dirty=True)
        self.document_changed()
        return None
