"""What the curve tools share: copying a curve, runs of selected keys, moving a key.

The tools of :mod:`spline.sliders`, :mod:`spline.smooth`, :mod:`spline.decimate`,
:mod:`spline.clean`, :mod:`spline.bake`, :mod:`spline.angle_filter` and
:mod:`spline.retime` never change the curve they are given: they work on
:func:`copy_curve`'s copy and return it, updated.  An editor can then preview a
tool by calling it again on the original at every drag, and commit by swapping
the curve in one undo step.

A *selection* is an iterable of key indices into ``curve.keys`` (``None``: every
key).  Blender's Graph Editor tools work on each run of consecutive selected
keys separately (``find_fcurve_segments``); :func:`selected_runs` gives them.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

from .fcurve import FCurve, Key
from .vocabulary import DEFAULT_HANDLE_TYPE, DEFAULT_KEY_TYPE, KEY_TYPES

#: Most samples one tool takes of a curve (a key at frame 1e9 would otherwise make a
#: smoothing pass sample a billion frames): about 2 hours at 24 fps, 10 per frame.
MAX_SAMPLES = 2_000_000


def check_sample_count(count: int, what: str) -> None:
    """ValueError when ``what`` would take more than :data:`MAX_SAMPLES` samples."""
    if count > MAX_SAMPLES:
        raise ValueError(f"{what} would sample the curve {count:,} times (at most "
                         f"{MAX_SAMPLES:,}): the keys span too many frames")


def copy_key(key: Key) -> Key:
    """A shallow copy of ``key`` (every field is immutable: floats, strings, tuples)."""
    return copy_keys((key,))[0]


def copy_keys(keys) -> list[Key]:
    """:func:`copy_key` of every key (one loop, no call per key: tools copy thousands)."""
    new = object.__new__
    out = []
    for k in keys:
        c = new(Key)
        c.__dict__ = k.__dict__.copy()
        out.append(c)
    return out


def copy_curve(curve: FCurve, keys: list[Key] | None = None) -> FCurve:
    """A new curve with copies of ``curve``'s keys (or with ``keys``, used as given) and
    its settings.

    The copy is not updated here: the tool that edits it calls :meth:`FCurve.update`
    once at the end.  A stale ``curve`` (keys without computed handles) is updated
    in the copy first, so tools can read every handle.
    """
    new_keys = copy_keys(curve.keys) if keys is None else keys
    cycles = None if curve.cycles is None else dict(curve.cycles)
    out = FCurve(new_keys, extrapolation=curve.extrapolation, cycles=cycles,
                 auto_smoothing=curve.auto_smoothing)
    if keys is None and (curve.is_stale() or any(
            k.handle_left is None or k.handle_right is None for k in new_keys)):
        out.update()
    return out


def evaluable(curve: FCurve) -> FCurve:
    """``curve`` itself when it is up to date, else an updated copy: a curve to sample
    the original shape from without updating (changing) the caller's curve."""
    return copy_curve(curve) if curve.is_stale() else curve


def key_type_of(key: Key) -> str:
    """The key's type (keyframe, breakdown, ...)."""
    return key.key_type


def set_key_type(key: Key, key_type: str) -> None:
    """Give ``key`` the type ``key_type`` (one of :data:`spline.vocabulary.KEY_TYPES`)."""
    if key_type not in KEY_TYPES:
        raise ValueError(f"key type must be one of {', '.join(KEY_TYPES)}, got {key_type!r}")
    key.key_type = key_type


def new_key(frame: float, value: float, key_type: str = DEFAULT_KEY_TYPE,
            interpolation: str | None = None) -> Key:
    """A key as Blender inserts it (default handle type, handles computed on update)."""
    key = Key(frame=float(frame), value=float(value),
              handle_left_type=DEFAULT_HANDLE_TYPE, handle_right_type=DEFAULT_HANDLE_TYPE)
    if interpolation is not None:
        key.interpolation = interpolation
    set_key_type(key, key_type)
    return key


def check_selection(n_keys: int, selected: Iterable[int] | None) -> list[int]:
    """Sorted unique key indices of ``selected`` (``None``: all ``n_keys``).

    Raises
    ------
    ValueError
        For an index that is not an integer within ``0 .. n_keys - 1``.
    """
    if selected is None:
        return list(range(n_keys))
    out = set()
    for i in selected:
        if isinstance(i, bool) or not isinstance(i, int) and not hasattr(i, "__index__"):
            raise ValueError(f"selected: key index must be an integer, got {i!r}")
        i = int(i)
        if not 0 <= i < n_keys:
            raise ValueError(f"selected: key index {i} is out of range (the curve has "
                             f"{n_keys} keys)")
        out.add(i)
    return sorted(out)


def selected_runs(n_keys: int, selected: Iterable[int] | None) -> list[range]:
    """Runs of consecutive selected key indices, in order (Blender's F-curve segments)."""
    runs: list[range] = []
    start = prev = None
    for i in check_selection(n_keys, selected):
        if prev is not None and i == prev + 1:
            prev = i
            continue
        if start is not None:
            runs.append(range(start, prev + 1))
        start = prev = i
    if start is not None:
        runs.append(range(start, prev + 1))
    return runs


def run_neighbours(n_keys: int, run: range) -> tuple[int, int]:
    """Indices of L and R for a run: the key just before it (else the run's first key)
    and the key just after it (else the run's last key), as Blender's sliders."""
    left = run.start - 1 if run.start > 0 else run.start
    right = run.stop if run.stop < n_keys else run.stop - 1
    return left, right


def move_key_value(key: Key, value: float) -> None:
    """Set ``key.value``, moving both its handles by the same amount
    (BKE_fcurve_keyframe_move_value_with_handles)."""
    delta = float(value) - key.value
    key.value = float(value)
    if key.handle_left is not None:
        key.handle_left = (key.handle_left[0], key.handle_left[1] + delta)
    if key.handle_right is not None:
        key.handle_right = (key.handle_right[0], key.handle_right[1] + delta)


def move_key_values(keys: list[Key], indices, values) -> None:
    """:func:`move_key_value` for ``keys[i]`` and ``values`` in pairs (one tight loop: the
    tools move thousands of keys at a time)."""
    for i, value in zip(indices, values, strict=True):
        k = keys[i]
        delta = value - k.value
        k.value = value
        left, right = k.handle_left, k.handle_right
        if left is not None:
            k.handle_left = (left[0], left[1] + delta)
        if right is not None:
            k.handle_right = (right[0], right[1] + delta)


def move_key_frame(key: Key, frame: float) -> None:
    """Set ``key.frame``, moving both its handles by the same number of frames."""
    delta = float(frame) - key.frame
    key.frame = float(frame)
    if key.handle_left is not None:
        key.handle_left = (key.handle_left[0] + delta, key.handle_left[1])
    if key.handle_right is not None:
        key.handle_right = (key.handle_right[0] + delta, key.handle_right[1])


def check_number(name: str, value, *, minimum: float | None = None,
                 maximum: float | None = None, exclusive_minimum: bool = False) -> float:
    """``value`` as a finite float within the bounds, else ValueError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) and not hasattr(
            value, "__float__"):
        raise ValueError(f"{name} must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if minimum is not None and (v <= minimum if exclusive_minimum else v < minimum):
        bound = "greater than" if exclusive_minimum else "at least"
        raise ValueError(f"{name} must be {bound} {minimum:g}, got {v:g}")
    if maximum is not None and v > maximum:
        raise ValueError(f"{name} must be at most {maximum:g}, got {v:g}")
    return v


__all__ = ["MAX_SAMPLES", "check_sample_count", "copy_key", "copy_keys", "copy_curve", "evaluable",
           "key_type_of", "set_key_type", "new_key", "check_selection", "selected_runs",
           "run_neighbours", "move_key_value", "move_key_values", "move_key_frame",
           "check_number"]
