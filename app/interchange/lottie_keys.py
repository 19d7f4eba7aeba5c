"""Lottie keyframes from Blender f-curves (exactly) and from resampled Hermite keys.

A Lottie keyframe eases from its value ``s`` to the next key's with a
cubic-bezier from (0, 0) to (1, 1) whose inner control points are ``o``
(this key's) and ``i`` (the next key's) — x the fraction of time, y the
fraction of the value change (docs: ../shared/reference/formats-lottie-spine.md,
section A "Easing" and C "Mapping one Blender bezier segment"). A Blender
bezier segment is the same parametric cubic in (frame, value), so it maps
exactly once its handles are normalised by the segment's frame and value
span; the ratios survive any affine value map (y flip, ``-rotation``,
``× 100`` for percent), so one mapping serves every property.

What cannot be written as such a key is either split exactly (a segment
between two equal values with a bump: de Casteljau at a parameter where the
value differs) or left to the resampler (easings, cycles): :func:`curve_points`
returns None for those and the caller resamples the property.

Internal form: a list of :class:`Point` (frame, values, ease to the next
point); :func:`lottie_keys` turns it into JSON keyframes for one property.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from spline.vocabulary import cycle_modes

# A segment whose normalised handle height passes this is treated like a
# segment between equal values: players evaluate ``s + (e − s)·y`` in float32
# (rlottie) or float64 (lottie-web), and y of 1e4 loses 4 digits there.
MAX_EASE_Y = 1e4
# Hermite segments are split at most this many times while looking for
# unequal end values (a bump between equal ones needs one split).
MAX_SPLITS = 4

HOLD = "hold"
LINEAR = (0.0, 0.0, 1.0, 1.0)


@dataclass
class Point:
    """A key: ``values`` (d,) at ``frame``; ``ease`` to the next point: HOLD, or
    per-dimension ``(ox, oy, ix, iy)`` tuples (a list of d of them); None on the last."""

    frame: float
    values: np.ndarray
    ease: object = None


# ----------------------------------------------------------------------------
# Exact: Blender f-curve segments
# ----------------------------------------------------------------------------


def _fixed_handles(f0, v0, a0, b0, a1, b1, f1, v1):
    """Blender's evaluation fix: a handle reaching past the other key is scaled about
    its own key so that both handle frames lie in [f0, f1]."""
    d = f1 - f0
    if a0 - f0 > d:
        k = d / (a0 - f0)
        a0, b0 = f0 + k * (a0 - f0), v0 + k * (b0 - v0)
    if f1 - a1 > d:
        k = d / (f1 - a1)
        a1, b1 = f1 - k * (f1 - a1), v1 - k * (v1 - b1)
    return a0, b0, a1, b1


def _split_bezier(p: np.ndarray, u: float) -> tuple[np.ndarray, np.ndarray]:
    """De Casteljau: the (4, 2) control points ``p`` split at ``u`` into two (4, 2)."""
    a = p[:-1] + u * (p[1:] - p[:-1])
    b = a[:-1] + u * (a[1:] - a[:-1])
    c = b[:-1] + u * (b[1:] - b[:-1])
    return np.array([p[0], a[0], b[0], c[0]]), np.array([c[0], b[1], a[2], p[3]])


def bezier_ease(p: np.ndarray):
    """``(ox, oy, ix, iy)`` of one (4, 2) control polygon, or None when its end values
    are equal (or nearly: the ratio would pass :data:`MAX_EASE_Y`)."""
    d = p[3, 0] - p[0, 0]
    dv = p[3, 1] - p[0, 1]
    hy = max(abs(p[1, 1] - p[0, 1]), abs(p[2, 1] - p[0, 1]))
    if dv == 0 or hy > MAX_EASE_Y * abs(dv):
        if hy == 0:
            return LINEAR  # flat: any ease holds the value
        return None
    return ((p[1, 0] - p[0, 0]) / d, (p[1, 1] - p[0, 1]) / dv,
            (p[2, 0] - p[0, 0]) / d, (p[2, 1] - p[0, 1]) / dv)


def _bezier_points(p: np.ndarray) -> list[Point]:
    """Points for one bezier segment (the last point excluded), split where a bump
    between equal values needs it."""
    ease = bezier_ease(p)
    if ease is not None:
        return [Point(float(p[0, 0]), np.array([p[0, 1]]), [ease])]
    for u in (0.5, 0.25):  # an S between equal values has its middle on them
        left, right = _split_bezier(p, u)
        e0, e1 = bezier_ease(left), bezier_ease(right)
        if e0 is not None and e1 is not None:
            return [Point(float(left[0, 0]), np.array([left[0, 1]]), [e0]),
                    Point(float(right[0, 0]), np.array([right[0, 1]]), [e1])]
    raise ValueError("a bezier segment between equal values could not be split")


def _cycle_modes(curve, start: float, end: float, frames: np.ndarray) -> tuple[str, str]:
    """The cycle mode that reaches into the range on each side ("none" if none does)."""
    cycles = getattr(curve, "cycles", None)
    if not cycles:
        return "none", "none"
    before, after = cycle_modes(cycles)
    return (before if start < frames[0] else "none", after if end > frames[-1] else "none")


def _key_points(curve, keys, frames: np.ndarray) -> list[Point] | None:
    """Points of the curve's own segments, first key to last (the last without ease)."""
    handles = np.asarray(curve.handles(), dtype=np.float64)
    points: list[Point] = []
    for k in range(len(keys) - 1):
        f0, f1 = frames[k], frames[k + 1]
        v0, v1 = float(keys[k].value), float(keys[k + 1].value)
        interpolation = keys[k].interpolation
        if interpolation == "constant":
            points.append(Point(f0, np.array([v0]), HOLD))
        elif interpolation == "linear" or (interpolation != "bezier" and v0 == v1):
            points.append(Point(f0, np.array([v0]), [LINEAR]))
        elif interpolation == "bezier":
            a0, b0, a1, b1 = _fixed_handles(f0, v0, *handles[k, 1], *handles[k + 1, 0], f1, v1)
            points += _bezier_points(np.array([[f0, v0], [a0, b0], [a1, b1], [f1, v1]]))
        else:
            return None  # Penner easing: resampled
    points.append(Point(float(frames[-1]), np.array([float(keys[-1].value)])))
    return points


def _copy(points: list[Point], m: int, mode: str, x0: float, x1: float) -> list[Point] | None:
    """Cycle copy ``m`` (0 = the keys themselves) of one period's points, as Blender's
    CYCLES modifier plays it: shifted by m periods (plus m value steps for
    repeat_offset), or mirrored in time on odd copies (mirror); None if a
    mirrored copy would hold (a hold keeps the value before a jump, which
    reversed is the value after it)."""
    d = x1 - x0
    if mode != "mirror" or m % 2 == 0:
        step = (points[-1].values - points[0].values) * m if mode == "repeat_offset" else 0.0
        return [Point(p.frame + m * d, p.values + step, p.ease) for p in points]
    if any(p.ease == HOLD for p in points):
        return None
    pivot = 2.0 * x1 + (m - 1) * d  # t = pivot − f
    out = []
    for n in range(len(points) - 1, -1, -1):
        ease = None
        if n > 0:
            ease = [(1.0 - e[2], 1.0 - e[3], 1.0 - e[0], 1.0 - e[1]) for e in points[n - 1].ease]
        out.append(Point(pivot - points[n].frame, points[n].values, ease))
    return out


#: Unrolled cycles stop here (points); past it the curve is resampled.
MAX_UNROLLED_POINTS = 100_000


def curve_points(curve, start: float, end: float) -> list[Point] | None:
    """Points reproducing ``curve`` exactly on ``[start, end]`` (and beyond, as Lottie
    holds the end values), or None when some segment needs resampling.

    Constant segments hold, linear ones ease linearly, bezier segments map their
    handles (after Blender's evaluation fix); linear extrapolation becomes an
    extra linear key at the range end it reaches; cycles (repeat, repeat with
    offset, mirror) are unrolled over the range, one copy of the keys per
    period. Easings (sine … elastic) are not Bézier, nor are jumps at cycle
    boundaries (two keys at one time): None.
    """
    keys = curve.keys
    if not keys:
        return None
    frames = np.array([k.frame for k in keys], dtype=np.float64)
    base = _key_points(curve, keys, frames)
    if base is None:
        return None
    before, after = _cycle_modes(curve, start, end, frames)
    x0, x1 = float(frames[0]), float(frames[-1])
    if (before != "none" or after != "none") and len(keys) > 1:
        jump = base[-1].values[0] != base[0].values[0]
        if (before == "repeat" or after == "repeat") and jump:
            return None
        lo = int(np.floor((start - x0) / (x1 - x0))) if before != "none" else 0
        hi = int(np.ceil((end - x1) / (x1 - x0))) if after != "none" else 0
        if (hi - lo + 1) * len(base) > MAX_UNROLLED_POINTS:
            return None
        points: list[Point] = []
        for m in range(lo, hi + 1):
            copy = _copy(base, m, before if m < 0 else after, x0, x1)
            if copy is None:
                return None
            if points:  # the copies meet on a shared key
                points[-1] = Point(points[-1].frame, points[-1].values, copy[0].ease)
                copy = copy[1:]
            points += copy
        base = points
    linear_ends = getattr(curve, "extrapolation", "constant") == "linear" and len(keys) > 1
    if linear_ends and before == "none" and start < base[0].frame:
        value = float(curve.evaluate(np.array([start]))[0])
        base.insert(0, Point(start, np.array([value]), [LINEAR]))
    if linear_ends and after == "none" and end > base[-1].frame:
        base[-1] = Point(base[-1].frame, base[-1].values, [LINEAR])
        base.append(Point(end, np.array([float(curve.evaluate(np.array([end]))[0])])))
    return base


def merge_points(parts: list[list[Point] | float]) -> list[Point] | None:
    """One multi-dimensional point list from per-dimension ones (a float: a constant
    dimension), or None when their key frames or holds differ (then resample)."""
    lists = [p for p in parts if not isinstance(p, float)]
    if not lists:
        return None
    frames = [pt.frame for pt in lists[0]]
    holds = [pt.ease == HOLD for pt in lists[0]]
    for other in lists[1:]:
        if [pt.frame for pt in other] != frames or [pt.ease == HOLD for pt in other] != holds:
            return None
    out = []
    for n, frame in enumerate(frames):
        values, eases = [], []
        for part in parts:
            if isinstance(part, float):
                values.append(part)
                eases.append(LINEAR)
            else:
                values.append(float(part[n].values[0]))
                e = part[n].ease
                eases.append(e[0] if isinstance(e, list) else None)
        ease = HOLD if holds[n] else (None if n == len(frames) - 1 else eases)
        out.append(Point(frame, np.array(values), ease))
    return out


# ----------------------------------------------------------------------------
# Resampled: cubic Hermite keys (app.interchange.resample.Keys)
# ----------------------------------------------------------------------------


def _hermite_at(t0, t1, v0, v1, b0, a1, s):
    """Value and d/dframe of a Hermite segment at fraction ``s`` (vectors (d,))."""
    td = t1 - t0
    h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
    h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
    value = h00 * v0 + td * h10 * b0 + h01 * v1 + td * h11 * a1
    d00, d10 = (6 * s**2 - 6 * s) / td, 3 * s**2 - 4 * s + 1
    d01, d11 = (-6 * s**2 + 6 * s) / td, 3 * s**2 - 2 * s
    return value, d00 * v0 + d10 * b0 + d01 * v1 + d11 * a1


def _hermite_ease(t0, t1, v0, v1, b0, a1):
    """Per-dimension eases of a Hermite segment (its Bézier has time handles at 1/3
    and 2/3, so time is linear in the parameter), or None if a dimension bumps."""
    td = t1 - t0
    eases = []
    for j in range(len(v0)):
        p = np.array([[t0, v0[j]], [t0 + td / 3, v0[j] + b0[j] * td / 3],
                      [t1 - td / 3, v1[j] - a1[j] * td / 3], [t1, v1[j]]])
        ease = bezier_ease(p)
        if ease is None:
            return None
        eases.append(ease)
    return eases


def _hermite_points(t0, t1, v0, v1, b0, a1, depth=0) -> list[Point]:
    eases = _hermite_ease(t0, t1, v0, v1, b0, a1)
    if eases is not None or depth >= MAX_SPLITS:
        if eases is None:  # equal ends with a bump after all splits: drop the bump
            eases = [LINEAR] * len(v0)
        return [Point(float(t0), np.asarray(v0, dtype=np.float64), eases)]
    tm = 0.5 * (t0 + t1)
    vm, dm = _hermite_at(t0, t1, v0, v1, b0, a1, 0.5)
    return (_hermite_points(t0, tm, v0, vm, b0, dm, depth + 1)
            + _hermite_points(tm, t1, vm, v1, dm, a1, depth + 1))


def hermite_points(keys) -> list[Point]:
    """Points for resampled keys (frames, values (n, d), in/out tangents per frame)."""
    out: list[Point] = []
    for k in range(len(keys.frames) - 1):
        out += _hermite_points(keys.frames[k], keys.frames[k + 1], keys.values[k],
                               keys.values[k + 1], keys.out_tangents[k],
                               keys.in_tangents[k + 1])
    out.append(Point(float(keys.frames[-1]), np.asarray(keys.values[-1], dtype=np.float64)))
    return out


# ----------------------------------------------------------------------------
# JSON
# ----------------------------------------------------------------------------


def lottie_keys(points: list[Point], frame_start: float, scale, offset) -> list[dict]:
    """Lottie keyframes for ``points``: times ``frame − frame_start``, values
    ``scale · v + offset`` (per dimension), eases as they are (affine-invariant)."""
    scale = np.broadcast_to(np.asarray(scale, dtype=np.float64), points[0].values.shape)
    offset = np.broadcast_to(np.asarray(offset, dtype=np.float64), points[0].values.shape)
    out = []
    for n, pt in enumerate(points):
        key: dict = {"t": float(pt.frame - frame_start),
                     "s": [float(v) for v in scale * pt.values + offset]}
        if pt.ease == HOLD:
            key["h"] = 1
        elif pt.ease is not None:
            ease = _shared_where_still(pt.ease, pt.values, points[n + 1].values)
            key["o"] = {"x": [float(e[0]) for e in ease], "y": [float(e[1]) for e in ease]}
            key["i"] = {"x": [float(e[2]) for e in ease], "y": [float(e[3]) for e in ease]}
        out.append(key)
    return out


def _shared_where_still(ease: list, v0: np.ndarray, v1: np.ndarray) -> list:
    """The per-dimension eases with every dimension that does not change on the segment
    given the ease of the first one that does: its ease cannot matter to its value,
    and rlottie eases every dimension with the first one's (it reads ``[0]`` only),
    so a scale animated in y alone plays right there too."""
    moving = [j for j in range(len(ease)) if v1[j] != v0[j]]
    if not moving or len(moving) == len(ease):
        return ease
    first = ease[moving[0]]
    return [ease[j] if j in moving else first for j in range(len(ease))]
