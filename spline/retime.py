"""Retiming keys: scale about a pivot, insert or remove time, change the frame rate.

Every function returns a new, updated curve (see :mod:`spline.curve_edit`); values
never change, only frames (and the handles' frames).  Keys keep their types.

* :func:`scale_time`: Blender's S.  ``handles="scale"`` scales the handles' frames
  about the pivot with their keys (the Graph Editor's resize), ``"translate"`` moves
  each handle by its own key's change of frame (the Dope Sheet's TIME_SCALE, which
  translates handles).  Keys that land on an unselected key replace it (Blender: on
  confirm, same-frame keys merge and the selected one wins).
* :func:`insert_time` / :func:`remove_time`: everything at and after a frame shifts.
* :func:`change_fps`: a new frame rate that keeps the timing in seconds (frames and
  handles rescaled about the start frame) or keeps the frame numbers.
"""

from __future__ import annotations

import numpy as np

from .curve_edit import check_number, check_selection, copy_curve, move_key_frame
from .fcurve import FCurve
from .vocabulary import MERGE_THRESHOLD

#: ``scale_time``'s ways to treat handles (Graph Editor, Dope Sheet).
HANDLE_MODES = ("scale", "translate")
#: ``change_fps``'s choices: keep the timing in seconds, or keep the frame numbers.
FPS_KEEP = ("seconds", "frames")


def _check_factor(factor) -> float:
    s = check_number("scale factor", factor)
    if s <= 0.0:
        raise ValueError(f"scale factor must be greater than 0, got {s:g}")
    return s


def _check_amount(amount) -> float:
    a = check_number("amount of time", amount)
    if a <= 0.0:
        raise ValueError(f"amount of time must be greater than 0 frames, got {a:g}")
    return a


def scale_time(curve: FCurve, factor: float, pivot: float, selected=None, *,
               handles: str = "scale") -> FCurve:
    """Scale the selected keys' frames about ``pivot``: frame' = (frame − pivot)·factor + pivot.

    Parameters
    ----------
    factor : float > 0
        Zero or a negative factor is refused (ValueError).
    pivot : float
        The current frame (Dope Sheet) or the median / cursor frame (Graph Editor).
    selected : iterable of int or None
        Key indices (None: every key).
    handles : {"scale", "translate"}
    """
    s = _check_factor(factor)
    p = check_number("pivot", pivot)
    if handles not in HANDLE_MODES:
        raise ValueError(f"handles must be one of {', '.join(HANDLE_MODES)}, got {handles!r}")
    out = copy_curve(curve)
    chosen = set(check_selection(len(out.keys), selected))
    moved = []
    for i in sorted(chosen):
        k = out.keys[i]
        if handles == "translate":
            move_key_frame(k, (k.frame - p) * s + p)
        else:
            k.frame = (k.frame - p) * s + p
            k.handle_left = ((k.handle_left[0] - p) * s + p, k.handle_left[1])
            k.handle_right = ((k.handle_right[0] - p) * s + p, k.handle_right[1])
        moved.append(k.frame)
    _drop_covered(out, chosen, moved)
    out.update()
    return out


def _drop_covered(curve: FCurve, chosen: set[int], frames: list[float]) -> None:
    """Delete the unselected keys that a moved key now sits on (the moved key wins)."""
    if not frames or len(chosen) == len(curve.keys):
        return
    moved = np.sort(np.asarray(frames))
    kept = []
    for i, k in enumerate(curve.keys):
        if i not in chosen:
            j = int(np.searchsorted(moved, k.frame))
            near = [moved[m] for m in (j - 1, j) if 0 <= m < moved.shape[0]]
            if any(abs(f - k.frame) <= MERGE_THRESHOLD for f in near):
                continue
        kept.append(k)
    curve.keys[:] = kept


def median_frame(curve: FCurve, selected=None) -> float:
    """The mean frame of the selected keys: the Graph Editor's "median point" pivot.

    Raises ValueError when nothing is selected (there is no pivot).
    """
    chosen = check_selection(len(curve.keys), selected)
    if not chosen:
        raise ValueError("no keys selected: there is no median frame")
    return sum(curve.keys[i].frame for i in chosen) / len(chosen)


def insert_time(curve: FCurve, frame: float, amount: float) -> FCurve:
    """Insert ``amount`` frames at ``frame``: every key at or after it moves later by
    ``amount`` (with its handles); earlier keys stay."""
    at = check_number("frame", frame)
    a = _check_amount(amount)
    out = copy_curve(curve)
    for k in out.keys:
        if k.frame >= at:
            move_key_frame(k, k.frame + a)
    out.update()
    return out


def remove_time(curve: FCurve, frame: float, amount: float) -> FCurve:
    """Cut the frames [frame, frame + amount) out: keys inside are deleted, keys at or
    after ``frame + amount`` move earlier by ``amount``.  Undoes :func:`insert_time`."""
    at = check_number("frame", frame)
    a = _check_amount(amount)
    out = copy_curve(curve)
    kept = []
    for k in out.keys:
        if at <= k.frame < at + a:
            continue
        if k.frame >= at + a:
            move_key_frame(k, k.frame - a)
        kept.append(k)
    out.keys[:] = kept
    out.update()
    return out


def change_fps(curve: FCurve, old_fps: float, new_fps: float, *, keep: str = "seconds",
               origin: float = 1.0) -> FCurve:
    """The curve for a new frame rate.

    ``keep="seconds"``: frame' = origin + (frame − origin)·new_fps/old_fps, handles
    scaled the same way, so every key plays at the same time in seconds (``origin``
    is the document's start frame, the frame at time 0 s).  ``keep="frames"``: the keys
    stay on their frame numbers (the animation plays faster or slower): a copy.
    """
    old = check_number("old fps", old_fps, minimum=0.0, exclusive_minimum=True)
    new = check_number("new fps", new_fps, minimum=0.0, exclusive_minimum=True)
    if keep not in FPS_KEEP:
        raise ValueError(f"keep must be one of {', '.join(FPS_KEEP)}, got {keep!r}")
    if keep == "frames" or old == new:
        out = copy_curve(curve)
        out.update()
        return out
    return scale_time(curve, new / old, origin, handles="scale")


__all__ = ["HANDLE_MODES", "FPS_KEEP", "scale_time", "median_frame", "insert_time",
           "remove_time", "change_fps"]
