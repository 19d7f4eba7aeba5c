"""How values are quoted in one-line error messages, for every layer.

A hostile file or argument can hold a 5,000-digit number or a megabyte of
text: quoting it whole would make the one-line error unreadable, so long
values are shortened in the middle. The command line, the loader and the
importers all quote through here (the lowest layer, so that none of them has
to import another's module for it).
"""

from __future__ import annotations

__all__ = ["QUOTE_CHARS", "first_line", "quoted"]

#: Longest value quoted whole in a message (characters).
QUOTE_CHARS = 40


def quoted(text: str) -> str:
    """``repr(text)``, shortened in the middle when longer than :data:`QUOTE_CHARS`."""
    if len(text) <= QUOTE_CHARS:
        return repr(text)
    half = QUOTE_CHARS // 2
    return f"{text[:half]!r}…{text[-half:]!r} ({len(text):,} characters)"


def first_line(exc: BaseException, fallback: str = "unknown error") -> str:
    """The first line of an exception's message (drivers and libraries write several),
    or ``fallback`` for an exception that says nothing."""
    return (str(exc).strip().splitlines() or [fallback])[0]
