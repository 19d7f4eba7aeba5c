"""Strict JSON parsing pieces shared by the document loader and the glTF reader.

Both read files from strangers, so both refuse what Python's ``json`` accepts
by default: ``NaN`` / ``Infinity`` literals, duplicate keys, and nesting deep
enough to exhaust the recursion of every pass after the parse. Each reader wraps
:class:`JsonRefused` in its own error type (with the file name) and adds its own
rule for over-long integer literals (the loader reports them with their JSON
path, the glTF reader refuses them outright).
"""

from __future__ import annotations

from app.messages import quoted

__all__ = ["JsonRefused", "has_digit_run", "nesting_depth", "refuse_constant", "unique_keys"]

#: Bytes scanned per numpy pass by :func:`nesting_depth`.
_SCAN_CHUNK = 1 << 24
_DIGITS_AS_ZERO = bytes.maketrans(b"123456789", b"000000000")
#: Every byte but ``"[]{}``: what :func:`nesting_depth` deletes before counting.
_NOT_STRUCTURE = bytes(b for b in range(256) if b not in b'"[]{}')


class JsonRefused(ValueError):
    """Raised by the parser hooks; ``str()`` is the reason."""


def refuse_constant(name: str):
    """``parse_constant`` hook: ``NaN``, ``Infinity`` and ``-Infinity`` are not JSON numbers."""
    raise JsonRefused(f"{name} is not allowed (numbers must be finite)")


def unique_keys(pairs: list[tuple[str, object]]) -> dict:
    """``object_pairs_hook`` that refuses a key given twice in one object."""
    result = dict(pairs)
    if len(result) != len(pairs):  # rare: find the first repeated key to name it
        seen: set[str] = set()
        for key, _ in pairs:
            if key in seen:
                raise JsonRefused(f"duplicate key {quoted(key)} in a JSON object")
            seen.add(key)
    return result


def nesting_depth(data: bytes) -> int:
    """The deepest nesting of ``[``/``{`` outside strings in JSON text ``data`` (UTF-8).

    Linear and vectorized, so that it costs little next to the parse itself and
    runs *before* it: escaped backslashes and quotes are removed first, after
    which every ``"`` opens or closes a string, and a bracket counts only where an
    even number of quotes precede it. Invalid JSON may give any number (the parser
    refuses it).
    """
    import numpy as np

    if b"\\" in data:  # left to right, as the parser pairs them
        data = data.replace(b"\\\\", b"").replace(b"\\\"", b"")
    data = data.translate(None, _NOT_STRUCTURE)  # keep only quotes and brackets
    deepest = depth = 0
    in_string = False  # whether the chunk starts inside a string
    for start in range(0, len(data), _SCAN_CHUNK):
        chunk = np.frombuffer(data, np.uint8, min(_SCAN_CHUNK, len(data) - start), start)
        inside = np.logical_xor.accumulate(chunk == ord('"')) ^ in_string
        in_string = bool(inside[-1])
        opening = (chunk == ord("[")) | (chunk == ord("{"))
        where = np.flatnonzero((chunk != ord('"')) & ~inside)
        if len(where):
            levels = depth + np.cumsum(np.where(opening[where], 1, -1))
            deepest = max(deepest, int(levels.max()))
            depth = int(levels[-1])
    return deepest


def has_digit_run(data: bytes, length: int) -> bool:
    """Whether ``data`` holds ``length`` ASCII digits in a row (two C passes)."""
    return b"0" * length in data.translate(_DIGITS_AS_ZERO)
