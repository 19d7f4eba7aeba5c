"""Spine timeline keys from Inbetween curves: exact Béziers, split until the *played* motion fits.

Spine 4.x stores a Bézier segment per channel as absolute control points
``curve: [cx1, cy1, cx2, cy2]`` (seconds, values), so a Blender Bézier segment
maps onto it exactly (docs/interchange.md, "Spine"). But the runtime does not
play that curve: ``CurveTimeline.setBezier`` samples it at u = 0.1 … 0.9 and
``getBezierValue`` interpolates linearly in time between those nine points, a
10-piece polyline. So every segment is halved exactly (de Casteljau) until the
polyline through its samples stays within the tolerance of the true curve.

A channel is described as *pieces* in document frames covering the exported
range end to end: ``("bezier", P)`` with P the (4, 2) control points
(frame, value), ``("linear", f0, v0, f1, v1)`` and ``("stepped", f0, v0, f1, v1)``
(holds v0 until f1, where it jumps to v1). :func:`spine_keys` turns them
into Spine key dicts through a value map ``g`` (Spine's value = a·v + b).
"""

from __future__ import annotations

import numpy as np

# Spine's polyline: BEZIER_SIZE = 18 floats, i.e. nine points at u = 0.1 … 0.9.
POLYLINE_PIECES = 10
# Samples per segment at which the played polyline is compared with the curve
# (ten a polyline piece, so its worst point is seen to well under 1 % of it).
CHECK_SAMPLES = 101
# A segment is halved at most this many times (1024 pieces): far beyond what a
# smooth curve needs; only a discontinuity could ask for more.
MAX_SPLIT_DEPTH = 10


def bezier_points(P: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Points of the cubic Bézier with control points ``P`` (4, 2) at parameters ``u`` → (m, 2)."""
    u = np.asarray(u, dtype=np.float64)[:, None]
    w = 1.0 - u
    return (w**3) * P[0] + 3 * (w * w * u) * P[1] + 3 * (w * u * u) * P[2] + (u**3) * P[3]


def split_bezier(P: np.ndarray, u: float) -> tuple[np.ndarray, np.ndarray]:
    """de Casteljau: the two Béziers that together are exactly ``P``, split at parameter ``u``."""
    a, b, c, d = P
    ab, bc, cd = a + (b - a) * u, b + (c - b) * u, c + (d - c) * u
    abc, bcd = ab + (bc - ab) * u, bc + (cd - bc) * u
    m = abc + (bcd - abc) * u
    return np.array([a, ab, abc, m]), np.array([m, bcd, cd, d])


def parameter_at(P: np.ndarray, x: float) -> float:
    """The u where the Bézier's x (time) equals ``x``: x(u) is monotone once the
    handles lie inside the segment (Blender's correction), so bisection is safe."""
    return float(parameters_at(P, np.array([x], dtype=np.float64))[0])


def parameters_at(P: np.ndarray, xs: np.ndarray) -> np.ndarray:
    """:func:`parameter_at` for many times at once (60 halvings of every bracket)."""
    x0, x1, x2, x3 = (float(v) for v in P[:, 0])
    lo, hi = np.zeros(len(xs)), np.ones(len(xs))
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        w = 1.0 - mid
        x = w**3 * x0 + 3 * w * w * mid * x1 + 3 * w * mid * mid * x2 + mid**3 * x3
        below = x < xs
        lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
    return 0.5 * (lo + hi)


def cut_bezier(P: np.ndarray, u0: float, u1: float) -> np.ndarray:
    """The part of ``P`` between parameters ``u0`` and ``u1`` (reversed if u1 < u0)."""
    lo, hi = sorted((u0, u1))
    part = split_bezier(P, hi)[0] if hi < 1.0 else P
    if lo > 0.0:
        part = split_bezier(part, lo / hi)[1]
    return part if u0 <= u1 else part[::-1].copy()


def correct_handles(P: np.ndarray) -> np.ndarray:
    """Blender's evaluation fix (BKE_fcurve_correct_bezpart): a handle reaching
    past the other key in time is scaled about its own key to end there."""
    P = np.array(P, dtype=np.float64)
    d = P[3, 0] - P[0, 0]
    if d <= 0:
        return P
    right, left = P[1, 0] - P[0, 0], P[3, 0] - P[2, 0]
    if right > d:
        P[1] = P[0] + (P[1] - P[0]) * (d / right)
    if left > d:
        P[2] = P[3] + (P[2] - P[3]) * (d / left)
    return P


def _bernstein(u: np.ndarray) -> np.ndarray:
    w = 1.0 - u
    return np.stack([w**3, 3 * w * w * u, 3 * w * u * u, u**3], axis=1)


# Check samples at u = k/100: the k-th lies on polyline piece k // 10 (x(u) is
# monotone, so the time x(u) falls between the knots of that piece).
_CHECK_U = np.linspace(0.0, 1.0, CHECK_SAMPLES)
_CHECK_BASIS = _bernstein(_CHECK_U)
_KNOT_BASIS = _bernstein(np.linspace(0.0, 1.0, POLYLINE_PIECES + 1))
_PIECE = np.minimum((np.arange(CHECK_SAMPLES) * POLYLINE_PIECES) // (CHECK_SAMPLES - 1),
                    POLYLINE_PIECES - 1)


def polyline_errors(P: np.ndarray) -> np.ndarray:
    """Largest gap between each Bézier ``P`` (m, 4, 2) and Spine's 10-piece polyline of it.

    Both are compared at the same times: the true curve at time x(u) has
    value y(u); the polyline interpolates linearly in time between the curve's
    points at u = 0, 0.1, …, 1.
    """
    P = np.asarray(P, dtype=np.float64).reshape(-1, 4, 2)
    knots = _KNOT_BASIS @ P  # (m, 11, 2)
    true = _CHECK_BASIS @ P  # (m, 101, 2)
    x0, y0 = knots[:, _PIECE, 0], knots[:, _PIECE, 1]
    dx = knots[:, _PIECE + 1, 0] - x0
    dy = knots[:, _PIECE + 1, 1] - y0
    stalled = ~np.all(np.diff(knots[:, :, 0], axis=1) > 0, axis=1)
    # Times that stall (a handle of zero length in time) collapse a polyline piece;
    # Spine then divides by zero. Splitting moves the stall to an end.
    with np.errstate(divide="ignore", invalid="ignore"):
        played = y0 + (true[:, :, 0] - x0) / np.where(dx > 0, dx, 1.0) * dy
    err = np.max(np.abs(played - true[:, :, 1]), axis=1)
    return np.where(stalled, np.inf, err)


def polyline_error(P: np.ndarray) -> float:
    """:func:`polyline_errors` of one Bézier (4, 2)."""
    return float(polyline_errors(P)[0])


def split_for_playback(P: np.ndarray, tolerance: float) -> list[np.ndarray]:
    """Exact pieces of the Bézier ``P`` whose played polylines stay within ``tolerance``."""
    return split_many(np.asarray(P, dtype=np.float64)[None], tolerance)


def split_many(P: np.ndarray, tolerance: float) -> list[np.ndarray]:
    """:func:`split_for_playback` of many Béziers (m, 4, 2), halving level by level;
    the pieces come back in order."""
    done: list[tuple[float, np.ndarray]] = []  # (start time, piece)
    todo = P
    for depth in range(MAX_SPLIT_DEPTH + 1):
        if len(todo) == 0:
            break
        ok = polyline_errors(todo) <= tolerance
        if depth == MAX_SPLIT_DEPTH:
            ok[:] = True
        done += [(float(p[0, 0]), p) for p in todo[ok]]
        halves = [h for p in todo[~ok] for h in split_bezier(p, 0.5)]
        todo = np.array(halves).reshape(-1, 4, 2)
    done.sort(key=lambda item: item[0])
    return [p for _, p in done]


def hermite_bezier(f0: float, f1: float, v0, v1, b0, a1) -> np.ndarray:
    """The Bézier of a cubic Hermite segment (value per frame tangents): handles at
    1/3 of the segment in time, so time is linear in the parameter and the curve
    is the Hermite cubic exactly. Scalar components only."""
    td = f1 - f0
    return np.array([[f0, v0], [f0 + td / 3, v0 + b0 * td / 3],
                     [f1 - td / 3, v1 - a1 * td / 3], [f1, v1]], dtype=np.float64)


def refine(pieces: list, tolerance: float) -> list:
    """Every Bézier piece split until Spine plays it within ``tolerance``."""
    beziers = [piece[1] for piece in pieces if piece[0] == "bezier"]
    if not beziers:
        return list(pieces)
    split = split_many(np.array(beziers), tolerance)
    out = [piece for piece in pieces if piece[0] != "bezier"] + [("bezier", p) for p in split]
    out.sort(key=lambda piece: piece_start(piece)[0])  # pieces tile the range in time
    return out


def piece_start(piece) -> tuple[float, float]:
    if piece[0] == "bezier":
        return float(piece[1][0, 0]), float(piece[1][0, 1])
    return float(piece[1]), float(piece[2])


def piece_end(piece) -> tuple[float, float]:
    if piece[0] == "bezier":
        return float(piece[1][3, 0]), float(piece[1][3, 1])
    if piece[0] == "linear":
        return float(piece[3]), float(piece[4])
    return float(piece[3]), float(piece[4])  # stepped: the value it jumps to


def spine_keys(pieces: list, start: float, fps: float, a: float = 1.0,
               b: float = 0.0) -> list[dict]:
    """Spine keys ``{time, value, curve}`` of contiguous ``pieces`` (frames), values
    mapped by ``a·v + b``; time 0 s is frame ``start``.

    The last key closes the last piece.
    """
    def t(f: float) -> float:
        return float((f - start) / fps)

    def g(v: float) -> float:
        return float(a * v + b)

    keys = []
    for piece in pieces:
        f0, v0 = piece_start(piece)
        key = {"time": t(f0), "value": g(v0)}
        if piece[0] == "bezier":
            P = piece[1]
            key["curve"] = [t(P[1, 0]), g(P[1, 1]), t(P[2, 0]), g(P[2, 1])]
        elif piece[0] == "stepped":
            key["curve"] = "stepped"
        keys.append(key)
    if pieces:
        f1, v1 = piece_end(pieces[-1])
        keys.append({"time": t(f1), "value": g(v1)})
    return keys


# ----------------------------------------------------------------------------
# Exact pieces of a document track
# ----------------------------------------------------------------------------


def _clip_bezier(P: np.ndarray, lo: float, hi: float) -> np.ndarray | None:
    """The exact part of ``P`` over frames [lo, hi] (None if it has no length there)."""
    if P[3, 0] <= lo or P[0, 0] >= hi:
        return None
    if P[0, 0] < lo:
        P = split_bezier(P, parameter_at(P, lo))[1]
        P[0, 0] = lo
    if P[3, 0] > hi:
        P = split_bezier(P, parameter_at(P, hi))[0]
        P[3, 0] = hi
    return P


def _cycle_modes(curve) -> tuple[str, str]:
    from spline.vocabulary import cycle_modes

    cycles = getattr(curve, "cycles", None)
    return ("none", "none") if not cycles else tuple(cycle_modes(cycles))


# Cycled curves are unrolled into at most this many pieces (else resampled).
MAX_UNROLLED_PIECES = 4096
# Unrolled cycles are checked against the curve's own evaluation to this share
# of the curve's value scale (float32 evaluation leaves ~1e-7).
UNROLL_CHECK = 1e-6


def _key_pieces(curve) -> list | None:
    """The pieces between the curve's first and last key, or None (an easing)."""
    keys = curve.keys
    frames = [float(k.frame) for k in keys]
    values = [float(k.value) for k in keys]
    handles = np.asarray(curve.handles(), dtype=np.float64)
    pieces: list = []
    for k in range(len(keys) - 1):
        f0, f1, v0, v1 = frames[k], frames[k + 1], values[k], values[k + 1]
        kind = keys[k].interpolation
        if kind == "constant":
            pieces.append(("stepped", f0, v0, f1, v1))
        elif kind == "linear":
            pieces.append(("linear", f0, v0, f1, v1))
        elif kind == "bezier":
            pieces.append(("bezier", correct_handles([[f0, v0], handles[k, 1],
                                                      handles[k + 1, 0], [f1, v1]])))
        elif v0 == v1:
            pieces.append(("linear", f0, v0, f1, v0))
        else:
            return None  # an easing: no Bézier holds it
    return pieces


def _moved(piece, shift: float, offset: float, mirror_about: float | None):
    """``piece`` moved by ``shift`` frames and ``offset`` in value; with
    ``mirror_about`` = a, its time is first reflected (x → a − x)."""
    if piece[0] == "bezier":
        P = piece[1].copy()
        if mirror_about is not None:
            P = P[::-1].copy()
            P[:, 0] = mirror_about - P[:, 0]
        P[:, 0] += shift
        P[:, 1] += offset
        return ("bezier", P)
    if piece[0] == "linear":
        f0, v0, f1, v1 = piece[1:]
        if mirror_about is not None:
            f0, v0, f1, v1 = mirror_about - f1, v1, mirror_about - f0, v0
        return ("linear", f0 + shift, v0 + offset, f1 + shift, v1 + offset)
    if mirror_about is not None:
        return None  # a mirrored step holds its value on the other side of the jump
    f0, v0, f1, v1 = piece[1:]
    return ("stepped", f0 + shift, v0 + offset, f1 + shift, v1 + offset)


def _clip(piece, lo: float, hi: float):
    """The exact part of ``piece`` over frames [lo, hi], or None."""
    f0, f1 = piece_start(piece)[0], piece_end(piece)[0]
    a, b = max(f0, lo), min(f1, hi)
    if b <= a:
        return None
    if piece[0] == "bezier":
        return ("bezier", _clip_bezier(piece[1], lo, hi))
    if piece[0] == "linear":
        v0, v1 = piece[2], piece[4]

        def at(f: float) -> float:
            return v0 + (v1 - v0) * (f - f0) / (f1 - f0)

        return ("linear", a, at(a), b, at(b))
    return ("stepped", a, piece[2], b, piece[4] if b == f1 else piece[2])


def track_pieces(curve, start: float, end: float) -> list | None:
    """Exact pieces of an F-curve over frames [start, end], or None when some part
    of it is no Bézier, line or step (easings), or cycles that do not unroll.

    Extrapolation is a flat or straight piece; a curve with one key is flat or
    straight throughout. Cycles (repeat, repeat with offset, mirror) are unrolled
    into moved copies of the keyed range, which are checked against the curve's
    own evaluation.
    """
    if not end > start or not curve.keys:
        return None
    base = _key_pieces(curve)
    if base is None:
        return None
    x0, x1 = float(curve.keys[0].frame), float(curve.keys[-1].frame)
    y0, y1 = float(curve.keys[0].value), float(curve.keys[-1].value)
    period = x1 - x0
    before, after = _cycle_modes(curve)
    if period <= 0:
        before = after = "none"
    pieces: list = []

    def straight(f0: float, f1: float) -> None:
        if f1 > f0:
            v = np.asarray(curve.evaluate(np.array([f0, f1])), dtype=np.float64)
            pieces.append(("linear", f0, float(v[0]), f1, float(v[1])))

    def copies(first: int, last: int, mode: str) -> bool:
        if (last - first + 1) * max(len(base), 1) > MAX_UNROLLED_PIECES:
            return False
        for k in range(first, last + 1):
            mirrored = mode == "mirror" and k % 2 != 0
            offset = k * (y1 - y0) if mode == "repeat_offset" else 0.0
            for piece in (base[::-1] if mirrored else base):
                moved = _moved(piece, k * period, offset, x0 + x1 if mirrored else None)
                if moved is None:
                    return False
                pieces.append(moved)
        return True

    if start < x0:
        if before == "none":
            straight(start, x0)
        elif not copies(int(np.floor((start - x0) / period)), -1, before):
            return None
    pieces += base
    if end > x1:
        if after == "none":
            straight(x1, end)
        elif not copies(1, int(np.floor((end - x0) / period)), after):
            return None
    clipped = [c for c in (_clip(p, start, end) for p in pieces) if c is not None]
    if not clipped:
        v = float(np.asarray(curve.evaluate(np.array([start])))[0])
        return [("linear", start, v, end, v)]
    if before == "none" and after == "none":
        return clipped
    if not _matches(curve, clipped):
        return None
    return _mend_jumps(clipped)


# A cycle that does not end where it starts jumps there; Spine reaches the jump
# with a stepped key this many frames before it (the value there is held, which
# errs by the slope times this width: ~1e-4 of a frame's change).
JUMP_WIDTH = 1.0 / 4096.0


def _mend_jumps(pieces: list) -> list:
    """Pieces where each jump between two pieces is a step: the piece before it ends
    ``JUMP_WIDTH`` early in a stepped piece (Spine keys give each piece only its
    start value, so the one before would otherwise bend towards the new value)."""
    out: list = []
    for k, piece in enumerate(pieces):
        if k + 1 < len(pieces) and piece[0] != "stepped":
            (b, v_end), v_next = piece_end(piece), piece_start(pieces[k + 1])[1]
            f0 = piece_start(piece)[0]
            jump = abs(v_end - v_next) > 1e-12 * max(1.0, abs(v_end))  # not rounding
            if jump and b - f0 > 2 * JUMP_WIDTH:
                cut = b - JUMP_WIDTH
                head = _clip(piece, f0, cut)
                held = piece_end(head)[1]
                out += [head, ("stepped", cut, held, b, v_next)]
                continue
        out.append(piece)
    return out


def _matches(curve, pieces: list) -> bool:
    """Whether ``pieces`` are the curve, checked inside every piece against its evaluation."""
    frames, values = [], []
    for piece in pieces:
        if piece[0] == "bezier":
            pts = bezier_points(piece[1], np.linspace(0.1, 0.9, 5))
            frames.append(pts[:, 0])
            values.append(pts[:, 1])
        else:
            (f0, v0), f1 = piece_start(piece), piece_end(piece)[0]
            v1 = piece[4] if piece[0] == "linear" else v0
            u = np.linspace(0.1, 0.9, 5)
            frames.append(f0 + (f1 - f0) * u)
            values.append(v0 + (v1 - v0) * u)
    frames, values = np.concatenate(frames), np.concatenate(values)
    actual = np.asarray(curve.evaluate(frames), dtype=np.float64)
    scale = max(1.0, float(np.max(np.abs(values))))
    return bool(np.max(np.abs(actual - values)) <= UNROLL_CHECK * scale)


def is_constant(pieces: list) -> bool:
    """True when the pieces never change value (no timeline is needed)."""
    first = piece_start(pieces[0])[1]
    for piece in pieces:
        if piece[0] == "bezier":
            if np.any(piece[1][:, 1] != first):
                return False
        elif piece_start(piece)[1] != first or piece_end(piece)[1] != first:
            return False
    return True
