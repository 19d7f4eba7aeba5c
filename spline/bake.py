"""Baking: keys sampled from the curve on every frame (or every N frames).

* :func:`bake_keys`: Blender's Key › Bake Keys (Shift+Alt+O): a ``breakdown`` key on
  every whole frame strictly inside each run of selected keys, where there is no key
  yet.  All values are sampled from the curve as it was, before any insertion.
* :func:`bake_channel`: Blender's Channel › Bake Channels: keys at
  ``start + i·step`` up to ``end``, replacing the keys inside the range; keys outside
  stay unless ``remove_outside``.

New keys get Blender's default handles (auto-clamped) and the given interpolation;
kept keys keep their handles and types.  Both return new, updated curves (see
:mod:`spline.curve_edit`).
"""

from __future__ import annotations

import math

import numpy as np

from .curve_edit import check_number, copy_curve, evaluable, new_key, selected_runs
from .fcurve import FCurve
from .vocabulary import DEFAULT_INTERPOLATION, KEY_TYPES, MERGE_THRESHOLD

#: Bake Channels' interpolations (Blender offers these three for baked keys).
BAKE_INTERPOLATIONS = ("bezier", "linear", "constant")
#: The key type of Bake Channels' keys: a tool made them and can make them again.
BAKED_KEY_TYPE = "generated"
#: Most keys one bake may make (a guard against a typo such as a 1e9-frame range).
MAX_BAKED_KEYS = 1_000_000


def bake_keys(curve: FCurve, selected=None) -> FCurve:
    """A ``breakdown`` key on every whole frame strictly between the first and the last
    key of each run of selected keys (None: all keys), except where a key is already."""
    out = copy_curve(curve)
    source = evaluable(curve)
    keys = out.keys
    frames: list[float] = []
    for run in selected_runs(len(keys), selected):
        first, last = keys[run.start].frame, keys[run.stop - 1].frame
        existing = np.array([keys[i].frame for i in run])
        _check_count(len(frames) + max(math.ceil(last) - math.floor(first) - 1, 0))
        whole = np.arange(math.floor(first) + 1, math.ceil(last), dtype=np.float64)
        whole = whole[(whole > first) & (whole < last)]
        if whole.size and existing.size:
            j = np.clip(np.searchsorted(existing, whole), 1, max(existing.size - 1, 1))
            gap = np.minimum(np.abs(whole - existing[j - 1]), np.abs(whole - existing[j]))
            whole = whole[gap > MERGE_THRESHOLD]
        frames.extend(whole.tolist())
    _check_count(len(frames))
    values = source.evaluate(np.asarray(frames, dtype=np.float64)).tolist() if frames else []
    keys.extend(new_key(f, v, "breakdown") for f, v in zip(frames, values, strict=True))
    out.update()
    return out


def _check_count(count: int) -> None:
    if count > MAX_BAKED_KEYS:
        raise ValueError(f"baking would make {count:,} keys (at most {MAX_BAKED_KEYS:,})")


def bake_frames(start: float, end: float, step: float = 1.0) -> np.ndarray:
    """The frames Bake Channels keys: start, start + step, ... up to end (inclusive when
    end lies on the grid, allowing for rounding)."""
    a = check_number("start", start)
    b = check_number("end", end)
    s = check_number("step", step)
    if s <= 0.0:
        raise ValueError(f"step must be greater than 0 frames, got {s:g}")
    if b < a:
        raise ValueError(f"end ({b:g}) must not be before start ({a:g})")
    count = math.floor((b - a) / s + 1e-9) + 1
    _check_count(count)
    return a + s * np.arange(count, dtype=np.float64)


def bake_channel(curve: FCurve, start: float, end: float, step: float = 1.0, *,
                 interpolation: str = DEFAULT_INTERPOLATION, remove_outside: bool = False,
                 key_type: str = BAKED_KEY_TYPE) -> FCurve:
    """Keys sampled at :func:`bake_frames` (start .. end every ``step``), replacing the keys
    within [start, end]; keys outside stay unless ``remove_outside``.

    Raises ValueError for step <= 0, end before start, an interpolation outside
    :data:`BAKE_INTERPOLATIONS` or an unknown key type.
    """
    frames = bake_frames(start, end, step)
    if interpolation not in BAKE_INTERPOLATIONS:
        raise ValueError(f"interpolation must be one of {', '.join(BAKE_INTERPOLATIONS)}, "
                         f"got {interpolation!r}")
    if key_type not in KEY_TYPES:
        raise ValueError(f"key type must be one of {', '.join(KEY_TYPES)}, got {key_type!r}")
    values = evaluable(curve).evaluate(frames).tolist()
    out = copy_curve(curve)
    lo, hi = float(frames[0]), float(end)
    outside = [] if remove_outside else [k for k in out.keys if not lo <= k.frame <= hi]
    baked = [new_key(f, v, key_type, interpolation)
             for f, v in zip(frames.tolist(), values, strict=True)]
    out.keys[:] = outside + baked
    out.update()
    return out


__all__ = ["BAKE_INTERPOLATIONS", "BAKED_KEY_TYPE", "MAX_BAKED_KEYS", "bake_keys",
           "bake_frames", "bake_channel"]
