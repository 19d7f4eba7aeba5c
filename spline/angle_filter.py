"""Angle Filter: unwrap rotation curves that jump by more than half a turn between keys.

Blender's Euler Filter adds whole turns to a key (and its handles) while it is half
a turn or more away from the key before it, which is already corrected.  For a 2-D
rotation (one angle) this is exactly ``numpy.unwrap`` of the key values: each key
moves by the whole number of turns that brings its step from the previous corrected
key into [−period/2, period/2); a step of exactly half a turn is left as it is
(numpy's rule, so the result is the same whichever of the two is asked).
"""

from __future__ import annotations

import numpy as np

from .curve_edit import check_number, copy_curve, move_key_values
from .fcurve import FCurve


def unwrap_turns(values, period: float = 360.0) -> np.ndarray:
    """Whole-turn offsets (multiples of ``period``) that unwrap ``values``, one per value."""
    v = np.asarray(values, dtype=np.float64)
    if v.shape[0] < 2:
        return np.zeros(v.shape[0])
    half = period / 2.0
    step = np.diff(v)
    wrapped = np.mod(step + half, period) - half
    # a step of exactly +half would wrap to -half: keep its sign (no correction)
    wrapped[(wrapped == -half) & (step > 0)] = half
    correction = wrapped - step
    correction[np.abs(step) < half] = 0.0
    return np.concatenate([[0.0], np.cumsum(correction)])


def filter_angles(curve: FCurve, period: float = 360.0) -> FCurve:
    """The curve with every jump of more than half a turn between keys unwrapped.

    Parameters
    ----------
    curve : FCurve
        A rotation curve (not changed).
    period : float > 0
        One turn in the curve's unit: 360 for the document's degrees, 2π for radians.

    Returns
    -------
    FCurve
        A new, updated curve: each key moved by whole turns together with its handles.
    """
    turn = check_number("period", period, minimum=0.0, exclusive_minimum=True)
    out = copy_curve(curve)
    values = np.array([k.value for k in out.keys])
    offsets = unwrap_turns(values, turn)
    moved = np.nonzero(offsets)[0]
    move_key_values(out.keys, moved.tolist(), (values[moved] + offsets[moved]).tolist())
    out.update()
    return out


__all__ = ["unwrap_turns", "filter_angles"]
