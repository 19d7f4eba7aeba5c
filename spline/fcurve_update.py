"""Blender's ``fcurve.update()`` on a list of keys: sort, clamp, merge, recalculate.

:func:`update_keys` is the key part of :meth:`spline.fcurve.FCurve.update`:
keys are sorted by their stored (float32) frame, handles on the wrong side of
their key are swapped or clamped, keys closer than 0.01 frames
(:data:`spline.vocabulary.MERGE_THRESHOLD`) merge, and the
handles are recalculated (:func:`spline.handles.recalc_handles`).  Short
curves go key by key in plain Python, long ones through arrays; both give the
same keys.
"""

from __future__ import annotations

import math
from operator import attrgetter
from typing import TYPE_CHECKING

import numpy as np

from .curve_pack import _FRAME, _VALUE, _points
from .handles import HANDLE_TYPES as _HANDLE_CODE
from .handles import recalc_handles
from .vocabulary import EASINGS, HANDLE_TYPES, INTERPOLATIONS, MERGE_THRESHOLD

if TYPE_CHECKING:
    from .fcurve import Key

_F32 = np.float32
_MERGE_THRESHOLD = _F32(MERGE_THRESHOLD)  # BEZT_BINARYSEARCH_THRESH
_SMALL_CURVE = 16  # up to this many keys, update() works key by key (numpy calls cost more)

_LEFT_TYPE = attrgetter("handle_left_type")
_RIGHT_TYPE = attrgetter("handle_right_type")
_SELECT_LEFT = attrgetter("select_left_handle")
# The key fields with a fixed set of names, checked in this order.
_KEY_CHOICES = (("interpolation", INTERPOLATIONS), ("easing", EASINGS),
                ("handle_left_type", HANDLE_TYPES), ("handle_right_type", HANDLE_TYPES))
_CHOICES = attrgetter(*(name for name, _ in _KEY_CHOICES))
_ALLOWED = tuple(frozenset(names) for _, names in _KEY_CHOICES)


def update_keys(keys: list[Key], extrapolation: str, cyclic: bool, smoothing: str) -> None:
    """Blender's ``fcurve.update()`` on ``keys``, in place.

    The list is sorted by the float32 frame Blender stores, handles are
    swapped or clamped, near-duplicate keys merged (the list gets shorter) and
    the handles recalculated and written into the keys (Blender's float32
    values; stored handles that recalculation reproduces keep their bits).

    Parameters
    ----------
    keys : list of Key
        Rewritten in place.
    extrapolation : {"constant", "linear"}
    cyclic : bool
        The curve cycles with repeat / repeat_offset on both sides
        (BKE_fcurve_is_cyclic): end handles are computed as if it wrapped.
    smoothing : {"none", "cont_accel"}

    Raises
    ------
    ValueError
        Naming the first key field with an unknown choice (``keys`` untouched).
    """
    _check_keys(keys)
    ordered = _sort_by_stored_frame(keys)
    n = len(ordered)
    by_arrays = n > _SMALL_CURVE
    if by_arrays:
        frames = np.fromiter(map(_FRAME, ordered), dtype=np.float64, count=n)
        hl, hr = _swap_and_clamp(ordered, frames)
        f32 = frames.astype(_F32)
        close = (f32[1:] - f32[:-1]) <= _MERGE_THRESHOLD
        if close.any():
            # near-duplicate keys (a dragged key passing over another): only the
            # runs of close keys go through the key-by-key merge
            ordered, frames, hl, hr = _merge_close_runs(ordered, frames, hl, hr, close)
            n = len(ordered)
    else:
        # short curves: cheaper in Python than in numpy calls
        ordered = _merge_duplicates(_clamp_handles(ordered))
        n = len(ordered)
        frames = list(map(_FRAME, ordered))
        hl = [k.handle_left for k in ordered]
        hr = [k.handle_right for k in ordered]
    keys[:] = ordered
    if n >= 2:
        new_l, new_r = recalc_handles(
            frames, list(map(_VALUE, ordered)), hl, hr,
            [_HANDLE_CODE[t] for t in map(_LEFT_TYPE, ordered)],
            [_HANDLE_CODE[t] for t in map(_RIGHT_TYPE, ordered)],
            list(map(_SELECT_LEFT, ordered)),
            extrapolation=extrapolation, cyclic=cyclic, smoothing=smoothing)
        if by_arrays:
            kept_l, kept_r = _keep_if_same(hl, new_l), _keep_if_same(hr, new_r)
            lefts = zip(kept_l[:, 0].tolist(), kept_l[:, 1].tolist(), strict=True)
            rights = zip(kept_r[:, 0].tolist(), kept_r[:, 1].tolist(), strict=True)
        else:
            lefts = map(_keep_point_if_same, hl, new_l.tolist())
            rights = map(_keep_point_if_same, hr, new_r.tolist())
        for k, left, right in zip(ordered, lefts, rights, strict=True):
            k.handle_left = left
            k.handle_right = right
    elif by_arrays:  # merged down to one key: it keeps its clamped handles
        _write_handles(ordered, hl, hr)


def check_choice(where: str, value, allowed: tuple[str, ...]) -> None:
    """Raise ValueError ``WHERE: VALUE is not one of A, B, ...`` unless ``value`` is allowed."""
    if value not in allowed:
        raise ValueError(f"{where}: {value!r} is not one of {', '.join(allowed)}")


def _check_keys(keys: list[Key]) -> None:
    """Raise ValueError naming the first key field with an unknown choice."""
    try:
        combos = set(map(_CHOICES, keys))  # the distinct choices: few, whatever the length
    except TypeError:  # an unhashable value: the loop below names it
        combos = {None}
    if None not in combos and all(all(v in ok for v, ok in zip(combo, _ALLOWED, strict=True))
                                  for combo in combos):
        return
    for i, k in enumerate(keys):
        for name, allowed in _KEY_CHOICES:
            check_choice(f"keys[{i}].{name}", getattr(k, name), allowed)


def _keep_if_same(old: np.ndarray, new: np.ndarray) -> np.ndarray:
    """Keep the stored handles (n, 2) where recalculation reproduces them to rounding.

    Recalculation is idempotent up to the last bit or so (aligned handles are
    re-rotated by a length ratio); keeping the stored bits makes
    load -> save -> load exactly lossless.
    """
    same = (np.abs(old - new) <= 1e-12 * (1.0 + np.abs(new))).all(axis=1)
    return np.where(same[:, None], old, new)


def _keep_point_if_same(old: tuple, new: list) -> tuple:
    """:func:`_keep_if_same` for one point, in plain Python: cheaper for short curves."""
    nx, ny = new
    ox, oy = old
    if abs(ox - nx) <= 1e-12 * (1.0 + abs(nx)) and abs(oy - ny) <= 1e-12 * (1.0 + abs(ny)):
        return old
    return (nx, ny)


def _swap_and_clamp(keys: list[Key], frames: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The handle part of :func:`_clamp_handles` for sorted keys, as (n, 2) arrays.

    A key without a handle gets a flat one a frame away; handles on the wrong
    side of their key are swapped when both are, else moved onto the key.
    """
    hl = [k.handle_left for k in keys]
    hr = [k.handle_right for k in keys]
    if None in hl or None in hr:
        for i, k in enumerate(keys):
            if hl[i] is None:
                hl[i] = (k.frame - 1.0, k.value)
            if hr[i] is None:
                hr[i] = (k.frame + 1.0, k.value)
    left = _points(hl)
    right = _points(hr)
    # Blender compares the float32 values it stores
    f32 = frames.astype(_F32)
    late_left = left[:, 0].astype(_F32) > f32
    early_right = right[:, 0].astype(_F32) < f32
    swap = late_left & early_right
    if swap.any():
        left[swap], right[swap] = right[swap], left[swap].copy()
    keep = ~swap
    left[:, 0] = np.where(keep & late_left, frames, left[:, 0])
    right[:, 0] = np.where(keep & early_right, frames, right[:, 0])
    return left, right


def _write_handles(keys: list[Key], hl: np.ndarray, hr: np.ndarray) -> None:
    """Store (n, 2) handle rows into the keys as float tuples."""
    lefts = zip(hl[:, 0].tolist(), hl[:, 1].tolist(), strict=True)
    rights = zip(hr[:, 0].tolist(), hr[:, 1].tolist(), strict=True)
    for k, left, right in zip(keys, lefts, rights, strict=True):
        k.handle_left = left
        k.handle_right = right


def _merge_close_runs(keys: list[Key], frames: np.ndarray, hl: np.ndarray, hr: np.ndarray,
                      close: np.ndarray):
    """:func:`_merge_duplicates` on sorted keys with clamped handles, run by run.

    ``close`` (n - 1,) marks keys within the merge threshold of the key before.
    A merge only moves the surviving key back onto the earlier frame, so a key
    farther than the threshold from its predecessor always starts a new run:
    the runs merge independently, and keys outside them are left as they are.
    The keys of the runs get their clamped handles, as the key-by-key path does.

    Returns
    -------
    keys, frames (m,), hl (m, 2), hr (m, 2) : the surviving keys and their rows.
    """
    n = len(keys)
    in_run = np.zeros(n, dtype=bool)
    in_run[1:] |= close
    in_run[:-1] |= close
    members = np.nonzero(in_run)[0]
    _write_handles([keys[i] for i in members.tolist()], hl[members], hr[members])
    keep = np.ones(n, dtype=bool)
    frames, hl, hr = frames.copy(), hl.copy(), hr.copy()
    run: list[int] = []
    for i in members.tolist() + [n]:
        if run and (i == n or not close[i - 1]):
            survivors = {id(k) for k in _merge_duplicates([keys[j] for j in run])}
            for j in run:
                k = keys[j]
                if id(k) in survivors:
                    frames[j] = k.frame
                    hl[j] = k.handle_left
                    hr[j] = k.handle_right
                else:
                    keep[j] = False
            run = []
        run.append(i)
    index = np.nonzero(keep)[0]
    return [keys[i] for i in index.tolist()], frames[index], hl[index], hr[index]


def _sort_by_stored_frame(keys: list[Key]) -> list[Key]:
    """Blender's sort_time_fcurve order: stable by the float32 frame Blender stores.

    Keys whose frames differ only below float32 precision keep their input order.
    """
    stored = np.fromiter(map(_FRAME, keys), dtype=np.float64, count=len(keys)).astype(_F32)
    return [keys[i] for i in np.argsort(stored, kind="stable").tolist()]


def _clamp_handles(keys: list[Key]) -> list[Key]:
    """The rest of sort_time_fcurve on sorted keys: swap or clamp each key's handles.

    The comparisons use float32 values, as Blender's stored numbers are.
    """
    for k in keys:
        x = _F32(k.frame)
        hl = k.handle_left if k.handle_left is not None else (k.frame - 1.0, k.value)
        hr = k.handle_right if k.handle_right is not None else (k.frame + 1.0, k.value)
        late_left, early_right = _F32(hl[0]) > x, _F32(hr[0]) < x
        if late_left and early_right:
            hl, hr = hr, hl
        else:
            if late_left:
                hl = (k.frame, hl[1])
            if early_right:
                hr = (k.frame, hr[1])
        k.handle_left = (float(hl[0]), float(hl[1]))
        k.handle_right = (float(hr[0]), float(hr[1]))
    return keys


def _merge_duplicates(keys: list[Key]) -> list[Key]:
    """BKE_fcurve_deduplicate_keys: keys within 0.01 frames merge, the later one wins.

    The surviving key keeps the earlier key's frame (handles shifted with it)
    unless its own frame is a whole number.
    """
    if len(keys) < 2:
        return keys
    out = [keys[0]]
    for k in keys[1:]:
        prev = out[-1]
        if _F32(_F32(k.frame) - _F32(prev.frame)) <= _MERGE_THRESHOLD:
            x = float(_F32(k.frame))
            if math.floor(x) != x:
                # BKE_fcurve_keyframe_move_time_with_handles, in Blender's float32
                delta = _F32(_F32(prev.frame) - _F32(k.frame))
                k.frame = prev.frame
                k.handle_left = (float(_F32(k.handle_left[0]) + delta), k.handle_left[1])
                k.handle_right = (float(_F32(k.handle_right[0]) + delta), k.handle_right[1])
            out[-1] = k
        else:
            out.append(k)
    return out
