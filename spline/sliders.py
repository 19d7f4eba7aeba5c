"""Blender's Graph Editor slider operators, as pure functions on curves.

Each operator takes a curve, a selection (key indices, ``None``: every key) and the
slider's factor, and returns a new curve (the input is never changed, see
:mod:`spline.curve_edit`).  It works on each run of consecutive selected keys, with
L and R the keys just outside the run (else the run's own first / last key,
:func:`spline.curve_edit.run_neighbours`).  A key's new value moves its handles
with it (Blender's ``BKE_fcurve_keyframe_move_value_with_handles``), then the
curve is updated (automatic handles recalculated).  Key frames, order and types
never change, so the selection stays valid for the returned curve.

The formulas are Blender 4.x's (``graph_slider_ops.cc`` / ``keyframes_general.cc``);
:data:`SLIDERS` gives the labels and slider ranges for a user interface.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass

from .curve_edit import (
    check_number,
    copy_curve,
    move_key_value,
    move_key_values,
    new_key,
    run_neighbours,
    selected_runs,
)
from .fcurve import FCurve

Selection = Iterable[int] | None


def _apply(curve: FCurve, selected: Selection, factor: float,
           values_for: Callable[..., list[float] | None]) -> FCurve:
    """Copy ``curve``, replace each run's values by ``values_for(times, values, run, L, R,
    f)`` (``times`` / ``values``: the whole curve's; ``run``: the run's key indices; L, R:
    indices) and update.  ``values_for`` returns None to leave a run as it is."""
    f = check_number("factor", factor)
    out = copy_curve(curve)
    keys = out.keys
    n = len(keys)
    times = [k.frame for k in keys]
    values = [k.value for k in keys]
    for run in selected_runs(n, selected):
        left, right = run_neighbours(n, run)
        new_values = values_for(times, values, run, left, right, f)
        if new_values is None:
            continue
        move_key_values(keys, run, new_values)
    out.update()
    return out


def _between_neighbours(value_at: Callable[..., float]) -> Callable[..., list[float] | None]:
    """The ``values_for`` of an operator that places each key by its frame between L and R:
    ``value_at(t, v, i, left, right, span, f)`` is key ``i``'s new value, ``span`` = tR − tL.
    A run whose L and R share a frame (a lone key) is left as it is: there is no place."""
    def values(t, v, run, left, right, f):
        span = t[right] - t[left]
        if span == 0.0:
            return None
        return [value_at(t, v, i, left, right, span, f) for i in run]
    return values


def blend_to_neighbor(curve: FCurve, selected: Selection, factor: float) -> FCurve:
    """Blend to Neighbor: f < 0 moves toward L's value, f > 0 toward R's (−1..1)."""
    def values(t, v, run, left, right, f):
        target = v[left] if f < 0 else v[right]
        return [v[i] + (target - v[i]) * abs(f) for i in run]
    return _apply(curve, selected, factor, values)


def breakdown(curve: FCurve, selected: Selection, factor: float) -> FCurve:
    """Breakdown (tween): vL + (vR − vL)(f + 1)/2, whatever the key's own value (−1..1)."""
    def values(t, v, run, left, right, f):
        return [v[left] + (v[right] - v[left]) * (f + 1.0) / 2.0 for _ in run]
    return _apply(curve, selected, factor, values)


def blend_to_default(curve: FCurve, selected: Selection, factor: float,
                     default: float) -> FCurve:
    """Blend to Default: v + (d − v)f, ``d`` the property's default value (0..1)."""
    d = check_number("default", default)

    def values(t, v, run, left, right, f):
        return [v[i] + (d - v[i]) * f for i in run]
    return _apply(curve, selected, factor, values)


def _ease_sigmoid(x: float, width: float, shift: float) -> float:
    s = (x - shift) * width
    return s / math.sqrt(1.0 + s * s)


def ease(curve: FCurve, selected: Selection, factor: float, sharpness: float = 2.0) -> FCurve:
    """Ease: the run's keys placed on a sigmoid from L to R (−1..1; sharpness 0.001..10).

    x = 2(t − tL)/(tR − tL) − 1, y = s/√(1 + s²) with s = (x + f)·sharpness, rescaled
    so that x = −1 gives L's value and x = 1 gives R's.  A run whose L and R share a
    frame (a lone key) is left as it is.
    """
    w = check_number("sharpness", sharpness, minimum=0.001, maximum=10.0)

    def value_at(t, v, i, left, right, span, f):
        y_min, y_max = _ease_sigmoid(-1.0, w, -f), _ease_sigmoid(1.0, w, -f)
        x = 2.0 * (t[i] - t[left]) / span - 1.0
        blend = (_ease_sigmoid(x, w, -f) - y_min) / (y_max - y_min)
        return v[left] + (v[right] - v[left]) * blend
    return _apply(curve, selected, factor, _between_neighbours(value_at))


def blend_offset(curve: FCurve, selected: Selection, factor: float) -> FCurve:
    """Blend Offset: the whole run shifts so its last key moves toward R's value (f > 0)
    or its first key toward L's (f < 0), by |f| of the gap (−1..1)."""
    def values(t, v, run, left, right, f):
        gap = (v[right] - v[run[-1]]) if f > 0 else (v[left] - v[run[0]])
        return [v[i] + gap * abs(f) for i in run]
    return _apply(curve, selected, factor, values)


def push_pull(curve: FCurve, selected: Selection, factor: float) -> FCurve:
    """Push / Pull: scale each key's offset from the straight line L→R by f (0..2; 1 = no
    change).  A run whose L and R share a frame is left as it is."""
    def value_at(t, v, i, left, right, span, f):
        line = v[left] + (v[right] - v[left]) * (t[i] - t[left]) / span
        return line + (v[i] - line) * f
    return _apply(curve, selected, factor, _between_neighbours(value_at))


def scale_average(curve: FCurve, selected: Selection, factor: float) -> FCurve:
    """Scale Average: scale the run's values about their plain mean by f (0..2)."""
    def values(t, v, run, left, right, f):
        mean = sum(v[i] for i in run) / len(run)
        return [mean + (v[i] - mean) * f for i in run]
    return _apply(curve, selected, factor, values)


def _check_side(side: str) -> str:
    if side not in ("left", "right"):
        raise ValueError(f"side must be 'left' or 'right', got {side!r}")
    return side


def scale_from_neighbor(curve: FCurve, selected: Selection, factor: float,
                        side: str = "left") -> FCurve:
    """Scale from Neighbor: scale values about L's (or R's) value by f (0..2)."""
    _check_side(side)

    def values(t, v, run, left, right, f):
        ref = v[left] if side == "left" else v[right]
        return [ref + (v[i] - ref) * f for i in run]
    return _apply(curve, selected, factor, values)


def shear(curve: FCurve, selected: Selection, factor: float, side: str = "left") -> FCurve:
    """Shear: v + (vR − vL)·n·f, n the key's place between L and R measured from L (or
    from R) (−1..1).  A run whose L and R share a frame is left as it is."""
    _check_side(side)

    def value_at(t, v, i, left, right, span, f):
        n = (t[i] - t[left]) / span if side == "left" else (t[right] - t[i]) / span
        return v[i] + (v[right] - v[left]) * n * f
    return _apply(curve, selected, factor, _between_neighbours(value_at))


def tween(curve: FCurve, frame: float, factor: float) -> FCurve:
    """Maya's Tween Machine at ``frame``: the key there (inserted as a ``breakdown`` key
    when there is none) gets v_prev + (v_next − v_prev)(f + 1)/2 (−1..1: −1 = the previous
    key's value, 0 = halfway, 1 = the next key's).  A curve without a key before and after
    ``frame`` is returned unchanged (as a copy)."""
    at = check_number("frame", frame)
    f = check_number("factor", factor)
    out = copy_curve(curve)
    keys = out.keys
    index = next((i for i, k in enumerate(keys) if abs(k.frame - at) < 1e-6), None)
    before = [k for k in keys if k.frame < at - 1e-6]
    after = [k for k in keys if k.frame > at + 1e-6]
    if not before or not after:
        return out
    value = before[-1].value + (after[0].value - before[-1].value) * (f + 1.0) / 2.0
    if index is None:
        keys.append(new_key(at, value, "breakdown"))
    else:
        move_key_value(keys[index], value)
    out.update()
    return out


@dataclass(frozen=True)
class SliderSpec:
    """How a user interface offers a slider operator (Blender's label and range)."""

    label: str
    function: Callable[..., FCurve]
    minimum: float
    maximum: float
    #: The factor at which the slider starts (the curve is then unchanged, except for
    #: Breakdown / Ease, whose neutral value still moves the keys).
    start: float
    #: Whether the slider may go past its range (Blender's overshoot); Ease may not.
    overshoot: bool = True


#: The slider operators by name, in the order of Blender's Key › Blend / Smooth menus.
SLIDERS: dict[str, SliderSpec] = {
    "blend_to_neighbor": SliderSpec("Blend to Neighbor", blend_to_neighbor, -1.0, 1.0, 0.0),
    "breakdown": SliderSpec("Breakdown", breakdown, -1.0, 1.0, 0.0),
    "blend_to_default": SliderSpec("Blend to Default", blend_to_default, 0.0, 1.0, 0.0),
    "ease": SliderSpec("Ease", ease, -1.0, 1.0, 0.0, overshoot=False),
    "blend_offset": SliderSpec("Blend Offset", blend_offset, -1.0, 1.0, 0.0),
    "push_pull": SliderSpec("Push Pull", push_pull, 0.0, 2.0, 1.0),
    "scale_average": SliderSpec("Scale Average", scale_average, 0.0, 2.0, 1.0),
    "scale_from_neighbor": SliderSpec("Scale from Neighbor", scale_from_neighbor, 0.0, 2.0,
                                      1.0),
    "shear": SliderSpec("Shear Keys", shear, -1.0, 1.0, 0.0),
}


def apply_slider(name: str, curve: FCurve, selected: Selection, factor: float,
                 **options) -> FCurve:
    """Run the slider operator ``name`` (a key of :data:`SLIDERS`); ``options`` are its
    extra arguments (``sharpness``, ``default``, ``side``)."""
    spec = SLIDERS.get(name)
    if spec is None:
        raise ValueError(f"unknown slider operator {name!r} (expected one of "
                         f"{', '.join(SLIDERS)})")
    return spec.function(curve, selected, factor, **options)


__all__ = ["blend_to_neighbor", "breakdown", "blend_to_default", "ease", "blend_offset",
           "push_pull", "scale_average", "scale_from_neighbor", "shear", "tween", "SliderSpec",
           "SLIDERS", "apply_slider"]
