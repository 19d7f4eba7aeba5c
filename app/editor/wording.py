"""How the editor words things for people: text ImGui can draw, failures in one line.

Used by the dialogs, the status bar, the window title and the launcher, so a
file that cannot be opened reads the same in a modal and on the command line.
"""

from __future__ import annotations

#: Longest exception text quoted in a message (characters): a 5,000-digit
#: number or a whole document in an exception must not fill the screen.
MAX_REASON_CHARS = 300


def printable(text: str) -> str:
    """``text`` as ImGui and the window system can take it (UTF-8).

    A lone surrogate (from a hostile document, or a file name that is not
    UTF-8, which Python decodes with ``surrogateescape``) cannot be encoded and
    would make the call that draws it raise; it is shown as a ``\\udXXX`` escape.
    """
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        return text.encode("utf-8", errors="backslashreplace").decode("utf-8")
    return text


def shorten(text: str) -> str:
    """The first line of ``text``, at most :data:`MAX_REASON_CHARS` long."""
    text = text.strip().splitlines()[0] if text.strip() else ""
    if len(text) > MAX_REASON_CHARS:
        text = text[:MAX_REASON_CHARS - 1] + "…"
    return text


def describe(exc: BaseException) -> str:
    """``TypeName: first line of the message``, shortened (for unexpected errors)."""
    text = shorten(str(exc))
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def reason(exc: BaseException, path=None) -> str:
    """What went wrong, as a user reads it: an OS error by its own words. The caller
    names ``path`` already, so a message that starts with it loses that start."""
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror
    text = describe(exc) if not isinstance(exc, OSError) else shorten(str(exc))
    return text.removeprefix(f"{path}: ") if path is not None else text


def write_problem(path, exc: BaseException) -> str:
    """One line for an output that could not be written: ``PATH: cannot write: ...``."""
    return f"{path}: cannot write: {reason(exc, path)}"


def load_problem(source, exc: BaseException) -> str:
    """One line for a document or recovery file that cannot be used: ``SOURCE: ...``."""
    from app.safe_io import UnsafePathError
    from app.validation import DocumentError

    if isinstance(exc, DocumentError):
        # Re-sourced: a check made while building on the document names it
        # "<document being saved>", but the user knows it as this file.
        return str(DocumentError(str(source), exc.path, shorten(exc.reason)))
    if isinstance(exc, UnsafePathError):
        return f"{source}: {shorten(str(exc))}"
    if isinstance(exc, OSError):
        return f"{source}: cannot read: {reason(exc)}"
    return f"{source}: {describe(exc)}"


def save_problem(exc: BaseException, path=None) -> str:
    """Why a save to ``path`` failed, without the path (the caller names the file)."""
    from app.validation import DocumentError

    if isinstance(exc, DocumentError):
        return ": ".join(p for p in (exc.path, shorten(exc.reason)) if p)
    if isinstance(exc, UnicodeEncodeError):
        bad = exc.object[exc.start:exc.end] if isinstance(exc.object, str) else ""
        return f"the document holds text that UTF-8 cannot encode ({ascii(bad)})"
    return reason(exc, path)
