"""Snapshot-based undo history.

Every entry stores the canonical text of the document (``app.document.dumps``)
before and after one edit. Undo restores the *before* text, so an undone edit
gives back a byte-identical document, whatever the edit did: no per-command
inverse has to be written, and an edit can never be undone "almost".
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class HistoryEntry:
    """One undoable edit: its label and the document text around it."""

    label: str
    before: str
    after: str


class History:
    """A linear undo/redo stack of :class:`HistoryEntry`.

    ``position`` is the number of entries currently applied: entries
    ``[0, position)`` are done, ``[position, len)`` can be redone. Pushing a
    new entry drops the redo tail, as every editor does.
    """

    def __init__(self, limit: int = 256) -> None:
        self.limit = limit
        self.entries: list[HistoryEntry] = []
        self.position = 0

    # -- queries ----------------------------------------------------------
    @property
    def can_undo(self) -> bool:
        return self.position > 0

    @property
    def can_redo(self) -> bool:
        return self.position < len(self.entries)

    @property
    def labels(self) -> list[str]:
        """Labels of every entry, oldest first (for the visible history list)."""
        return [e.label for e in self.entries]

    @property
    def undo_label(self) -> str | None:
        return self.entries[self.position - 1].label if self.can_undo else None

    @property
    def redo_label(self) -> str | None:
        return self.entries[self.position].label if self.can_redo else None

    # -- changes ----------------------------------------------------------
    def push(self, label: str, before: str, after: str) -> bool:
        """Record an edit; returns False (and records nothing) when nothing changed."""
        if before == after:
            return False
        del self.entries[self.position :]
        self.entries.append(HistoryEntry(label, before, after))
        # The oldest entries go first once the limit is reached: memory stays bounded
        # even for long sessions on big documents.
        overflow = len(self.entries) - self.limit
        if overflow > 0:
            del self.entries[:overflow]
        self.position = len(self.entries)
        return True

    def undo(self) -> HistoryEntry | None:
        """Step back one entry; returns it (restore ``entry.before``) or None."""
        if not self.can_undo:
            return None
        self.position -= 1
        return self.entries[self.position]

    def redo(self) -> HistoryEntry | None:
        """Step forward one entry; returns it (restore ``entry.after``) or None."""
        if not self.can_redo:
            return None
        entry = self.entries[self.position]
        self.position += 1
        return entry

    def jump(self, position: int) -> str | None:
        """Move to ``position`` (0..len); returns the document text to restore there."""
        position = max(0, min(position, len(self.entries)))
        if position == self.position:
            return None
        self.position = position
        if position == 0:
            return self.entries[0].before if self.entries else None
        return self.entries[position - 1].after

    def clear(self) -> None:
        self.entries.clear()
        self.position = 0
