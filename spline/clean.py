"""Clean Keyframes / Clean Channels: delete keys whose point repeats its neighbours'.

Blender's ``clean_fcurve`` (Graph Editor and Dope Sheet › Key › Clean): only key
points are compared (never handles), two numbers being "equal" when they differ by
at most ``threshold``.  Walking the keys in order, the first key is kept; a later key
is kept when its value differs from the last kept key's or from the next key's (the
last key: from the last kept key's only).  A key at the same time as the last kept
key (within the threshold) is kept only when its value differs from it, and when
the next key shares that time too, only the one of the pair farther from the kept
value survives (Blender's rule).  A kept key that lands within Blender's merge
distance (0.01 frames) of the last kept key replaces it, as inserting it would.

Clean Keyframes looks at the selected keys only (the others are kept and compared
against); Clean Channels looks at every key and also deletes a lone remaining key
whose value is the property's default, leaving an empty channel to remove.

Both return new curves (see :mod:`spline.curve_edit`); kept keys keep their handles
and types, and the curve is updated (automatic handles recalculated).
"""

from __future__ import annotations

from .curve_edit import check_number, check_selection, copy_curve
from .fcurve import FCurve
from .vocabulary import MERGE_THRESHOLD


def _equal(a: float, b: float, threshold: float) -> bool:
    return abs(a - b) <= threshold  # Blender's IS_EQT


def _check_threshold(threshold) -> float:
    t = check_number("threshold", threshold)
    if t < 0.0:
        raise ValueError(f"threshold must be 0 or more, got {t:g}")
    return t


def _clean(curve: FCurve, threshold: float, only: set[int] | None) -> FCurve:
    out = copy_curve(curve)
    old = out.keys
    if not old:
        out.update()
        return out
    kept = [old[0]]

    def add(key):
        if abs(key.frame - kept[-1].frame) <= MERGE_THRESHOLD:
            kept[-1] = key  # inserting a key on an existing one replaces it
        else:
            kept.append(key)

    for i in range(1, len(old)):
        cur = old[i]
        if only is not None and i not in only:
            add(cur)
            continue
        nxt = old[i + 1] if i + 1 < len(old) else None
        prev = kept[-1]
        if _equal(cur.frame, prev.frame, threshold):
            if (nxt is not None and _equal(cur.frame, nxt.frame, threshold)
                    and not _equal(nxt.value, prev.value, threshold)):
                if cur.value > nxt.value and not _equal(cur.value, prev.value, threshold):
                    add(cur)
            elif not _equal(cur.value, prev.value, threshold):
                add(cur)
        elif nxt is not None:
            if (not _equal(cur.value, prev.value, threshold)
                    or not _equal(cur.value, nxt.value, threshold)):
                add(cur)
        elif not _equal(cur.value, prev.value, threshold):
            add(cur)
    out.keys[:] = kept
    out.update()
    return out


def clean_keys(curve: FCurve, selected=None, threshold: float = 0.001) -> FCurve:
    """Clean Keyframes: the selected keys (None: all) that repeat their neighbours go.

    Raises ValueError for a negative or non-finite ``threshold``.
    """
    t = _check_threshold(threshold)
    only = None if selected is None else set(check_selection(len(curve.keys), selected))
    return _clean(curve, t, only)


def clean_channel(curve: FCurve, threshold: float = 0.001,
                  default: float | None = None) -> FCurve | None:
    """Clean Channels: every key is looked at; when one key remains and its value equals
    ``default`` (the property's static default; None: no such check), it goes too and
    None is returned: the channel is empty and should be removed."""
    t = _check_threshold(threshold)
    d = None if default is None else check_number("default", default)
    out = _clean(curve, t, None)
    if d is not None and len(out.keys) == 1 and out.keys[0].value == d:
        return None
    return out


__all__ = ["clean_keys", "clean_channel"]
