"""Ballistic arcs as keys: a jump between two contacts under constant gravity.

Under constant gravity the height is a parabola in time,
``y(t) = y0 + v·t − g·t²/2``, and the horizontal position is linear.  A
parabola *is* a cubic Bézier (degree elevation): over a segment of duration
``T`` with its handles at a third of the segment in time (so frame is linear
in the Bézier parameter), the control values

    P0 = y(0),  P1 = y(0) + y'(0)·T/3,  P2 = y(T) − y'(T)·T/3,  P3 = y(T)

reproduce ``y(t)`` exactly.  The keys below are therefore the arc itself, not a
sampled approximation of it: free handles at 1/3 on the take-off, apex and
landing keys for y, and a linear segment for x.  (Evaluated through
:func:`spline.evaluate` the curve carries Blender's float32 rounding, about
1e-7 of the values; the construction itself is exact in double precision.)

Units: frames for time; ``gravity`` in world units per second squared (the
document's ``fps`` converts it), like the physics settings.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Arc:
    """A ballistic jump from ``(frame0, x0, y0)`` to ``(frame1, x1, y1)``.

    ``velocity``: vertical take-off speed (units per frame); ``gravity``: units per
    frame squared (> 0 pulls down).
    """

    frame0: float
    frame1: float
    x0: float
    x1: float
    y0: float
    y1: float
    velocity: float
    gravity: float

    @property
    def duration(self) -> float:
        return self.frame1 - self.frame0

    def y(self, frames) -> np.ndarray:
        t = np.asarray(frames, dtype=np.float64) - self.frame0
        return self.y0 + self.velocity * t - 0.5 * self.gravity * t * t

    def slope(self, frames) -> np.ndarray:
        """dy / dframe."""
        t = np.asarray(frames, dtype=np.float64) - self.frame0
        return self.velocity - self.gravity * t

    def x(self, frames) -> np.ndarray:
        u = (np.asarray(frames, dtype=np.float64) - self.frame0) / self.duration
        return self.x0 + (self.x1 - self.x0) * u

    @property
    def apex_frame(self) -> float | None:
        """The frame of the top, when it lies strictly inside the jump (else None)."""
        if self.gravity <= 0:
            return None
        t = self.velocity / self.gravity
        return self.frame0 + t if 0 < t < self.duration else None


def _check_ends(start, end) -> tuple[float, float, float, float, float, float]:
    (f0, x0, y0), (f1, x1, y1) = (tuple(float(v) for v in p) for p in (start, end))
    values = (f0, x0, y0, f1, x1, y1)
    if not all(math.isfinite(v) for v in values):
        raise ValueError("the contacts must be finite numbers")
    if f1 <= f0:
        raise ValueError(f"the landing frame ({f1:g}) must come after the take-off ({f0:g})")
    return values


def arc_from_gravity(start, end, gravity: float, fps: float) -> Arc:
    """The arc through two contacts ``(frame, x, y)`` under ``gravity`` (units/s²)."""
    f0, x0, y0, f1, x1, y1 = _check_ends(start, end)
    if not (math.isfinite(gravity) and math.isfinite(fps) and fps > 0):
        raise ValueError("gravity and fps must be finite, fps > 0")
    g = gravity / (fps * fps)
    duration = f1 - f0
    velocity = (y1 - y0 + 0.5 * g * duration * duration) / duration
    return Arc(f0, f1, x0, x1, y0, y1, velocity, g)


def arc_from_apex(start, end, apex: float) -> Arc:
    """The arc through two contacts whose top is at height ``apex`` (above both ends).

    Rising ``a = apex − y0`` and falling ``b = apex − y1`` under one gravity take
    times in the ratio √a : √b, which fixes the apex frame, then ``g = 2a / t_up²``.
    """
    f0, x0, y0, f1, x1, y1 = _check_ends(start, end)
    rise, fall = float(apex) - y0, float(apex) - y1
    if not (math.isfinite(apex) and rise > 0 and fall > 0):
        raise ValueError(f"the apex ({apex:g}) must be above both contacts")
    duration = f1 - f0
    t_up = duration * math.sqrt(rise) / (math.sqrt(rise) + math.sqrt(fall))
    g = 2.0 * rise / (t_up * t_up)
    return Arc(f0, f1, x0, x1, y0, y1, g * t_up, g)


def _bezier_key(frame: float, value: float, left: tuple | None, right: tuple | None,
                key_type: str) -> dict:
    """A key dict with free handles where given (``vector`` on a side the arc does not own)."""
    key = {"frame": frame, "value": value, "interpolation": "bezier", "type": key_type}
    for side, handle in (("left", left), ("right", right)):
        if handle is None:
            key[f"handle_{side}_type"] = "vector"
        else:
            key[f"handle_{side}_type"] = "free"
            key[f"handle_{side}"] = [handle[0], handle[1]]
    return key


def arc_keys(arc: Arc, apex_key: bool = True) -> dict[str, list[dict]]:
    """The x and y keys (track JSON key dicts) that reproduce the arc exactly.

    y: take-off and landing keys (plus one at the apex when it lies inside the jump
    and ``apex_key``), each segment's handles at a third of its duration on the
    parabola's tangents.  x: a linear segment from take-off to landing.
    """
    frames = [arc.frame0, arc.frame1]
    apex = arc.apex_frame
    if apex_key and apex is not None:
        frames.insert(1, apex)
    keys = []
    for k, frame in enumerate(frames):
        value, slope = float(arc.y(frame)), float(arc.slope(frame))
        left = right = None
        if k > 0:
            third = (frame - frames[k - 1]) / 3.0
            left = (frame - third, value - slope * third)
        if k < len(frames) - 1:
            third = (frames[k + 1] - frame) / 3.0
            right = (frame + third, value + slope * third)
        contact = k in (0, len(frames) - 1)
        keys.append(_bezier_key(frame, value, left, right,
                                "keyframe" if contact else "generated"))
    x_keys = [
        {"frame": arc.frame0, "value": arc.x0, "interpolation": "linear", "type": "keyframe"},
        {"frame": arc.frame1, "value": arc.x1, "interpolation": "linear", "type": "keyframe"},
    ]
    return {"x": x_keys, "y": keys}


def squash_keys(arc: Arc, amount: float = 0.25, recover: float = 2.0) -> list[dict]:
    """Squash keys as a starting point: squashed by ``amount`` on each contact, round
    again ``recover`` frames into the flight (at most a quarter of it) and after landing."""
    if not (0.0 <= amount < 1.0) or not (math.isfinite(recover) and recover > 0):
        raise ValueError("amount must be in 0..1 and recover > 0")
    lead = min(recover, arc.duration / 4.0)
    flat = 1.0 - amount
    points = [(arc.frame0, flat), (arc.frame0 + lead, 1.0), (arc.frame1 - lead, 1.0),
              (arc.frame1, flat), (arc.frame1 + lead, 1.0)]
    return [{"frame": f, "value": v, "type": "generated" if v == 1.0 else "extreme"}
            for f, v in points]


def ballistic_keys(start, end, *, gravity: float | None = None, apex: float | None = None,
                   fps: float = 24.0, squash: float | None = 0.25) -> dict[str, list[dict]]:
    """Keys for a jump: ``{"x": [...], "y": [...], "squash": [...]}``.

    ``start`` and ``end`` are the contacts ``(frame, x, y)``; give exactly one of
    ``gravity`` (units/s²) or ``apex`` (height of the top).  ``squash`` None leaves
    out the squash keys.
    """
    if (gravity is None) == (apex is None):
        raise ValueError("give either a gravity or an apex height")
    arc = arc_from_gravity(start, end, gravity, fps) if gravity is not None else \
        arc_from_apex(start, end, apex)
    out = arc_keys(arc)
    if squash is not None:
        out["squash"] = squash_keys(arc, squash)
    return out


def contacts_of(x_curve, y_curve, frame0: float, frame1: float):
    """The two contacts ``(frame, x, y)`` an object's x / y curves (FCurve or track) reach
    at ``frame0`` and ``frame1``: what :func:`ballistic_keys` needs from two picked keys."""
    from spline.fcurve import evaluate

    frames = np.array([frame0, frame1], dtype=np.float64)
    xs, ys = evaluate(x_curve, frames), evaluate(y_curve, frames)
    return (frame0, float(xs[0]), float(ys[0])), (frame1, float(xs[1]), float(ys[1]))
