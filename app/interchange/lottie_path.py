"""Follow-path motion as Lottie position keys with spatial tangents (``to`` / ``ti``).

A Lottie position key that carries ``to`` / ``ti`` moves the layer along the
cubic Bézier ``s → s + to → e + ti → e``, at the *arc-length* fraction its
ease gives (lottie-web and rlottie both invert the arc length of that one
curve). The document's follow path places the object at the arc-length
fraction ``path_offset`` of the whole path. The two agree exactly, up to the
players' own arc-length arithmetic, when every key interval lies inside one
path segment, ends where the path offset does, and the path offset is a
cubic Bézier in time over it:

* the path is open (a closed one wraps the offset), its segments cubic
  Béziers (bezier, hermite and catmull-rom paths all are);
* the ``path_offset`` track is Bézier, linear or constant segments over the
  range (:func:`app.interchange.spine_curves.track_pieces`: handles fixed as
  Blender does, extrapolation and cycles unrolled) and stays within 0..1
  (the scene clamps it there, a key would not).

Each track segment is then split exactly (de Casteljau in time) where the
offset turns (so each piece moves one way) and where it crosses a path
segment's end; over a piece the fraction of the piece's arc travelled is the
piece's own value curve normalised, which is a Lottie ease (``o`` / ``i``),
and the piece's path is the path segment cut (de Casteljau in its parameter)
between the two offsets. Anything else is resampled as before (None).

Orientation (``orient``) is not done with Lottie's auto-orient: rlottie turns
an auto-oriented layer by 0° at and beyond the first and last keys, so the
rotation stays a separate, resampled property.
"""

from __future__ import annotations

import numpy as np

from app.interchange.lottie_keys import bezier_ease
from app.interchange.spine_curves import cut_bezier, split_bezier

# Where the offset reaches a level is found to this share of the piece's parameter.
ROOT_TOLERANCE = 1e-12
# A key's curve turns by at most this much (degrees): rlottie measures arc length
# with an approximate distance whose error depends on the direction (VLine::length),
# so along one curve its arc fraction drifts where the direction changes; over a
# nearly straight piece the bias is one factor, which the fraction cancels.
MAX_TURN = 6.0


def _value(P: np.ndarray, u: float) -> float:
    """The value coordinate of ``P`` at ``u`` (Bernstein form)."""
    w = 1.0 - u
    y = P[:, 1]
    return float(w * w * w * y[0] + 3 * w * w * u * y[1] + 3 * w * u * u * y[2] + u**3 * y[3])


def _turns(P: np.ndarray) -> list[float]:
    """Parameters in (0, 1) where the value coordinate of ``P`` has zero slope."""
    y = P[:, 1]
    a = -y[0] + 3 * y[1] - 3 * y[2] + y[3]
    b = 2 * (y[0] - 2 * y[1] + y[2])
    c = y[1] - y[0]
    roots = np.roots([a, b, c]) if abs(a) > 0 else (np.roots([b, c]) if b else [])
    return sorted(float(r.real) for r in np.atleast_1d(roots)
                  if abs(r.imag) < 1e-12 and 1e-9 < r.real < 1 - 1e-9)


def _crossing(P: np.ndarray, level: float) -> float:
    """The parameter where a monotone value curve ``P`` reaches ``level`` (bisection)."""
    lo, hi = 0.0, 1.0
    rising = P[3, 1] > P[0, 1]
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if (_value(P, mid) < level) == rising:
            lo = mid
        else:
            hi = mid
        if hi - lo < ROOT_TOLERANCE:
            break
    return 0.5 * (lo + hi)


def _as_bezier(piece) -> np.ndarray | None:
    if piece[0] == "bezier":
        return np.asarray(piece[1], dtype=np.float64)
    if piece[0] == "linear":
        f0, v0, f1, v1 = piece[1:]
        return np.array([[f0, v0], [f0 + (f1 - f0) / 3, v0 + (v1 - v0) / 3],
                         [f1 - (f1 - f0) / 3, v1 - (v1 - v0) / 3], [f1, v1]])
    return None


def _monotone_pieces(P: np.ndarray, bounds: np.ndarray) -> list[np.ndarray]:
    """``P`` split where its value turns and where it crosses a segment bound."""
    parts, tail, done = [], P, 0.0
    for u in _turns(P):  # the tail is P over [done, 1]: its parameter is rescaled
        left, tail = split_bezier(tail, (u - done) / (1.0 - done))
        parts.append(left)
        done = u
    parts.append(tail)
    out = []
    for part in parts:
        lo, hi = sorted((part[0, 1], part[3, 1]))
        inner = [b for b in bounds if lo < b < hi]
        if part[3, 1] < part[0, 1]:
            inner = inner[::-1]
        for level in inner:
            u = _crossing(part, level)
            left, part = split_bezier(part, u)
            left[3, 1] = part[0, 1] = level  # exactly on the bound
            out.append(left)
        out.append(part)
    return out


def key_params(path) -> np.ndarray:
    """Path parameters where keys go: every segment end, and inside a segment as many
    evenly spaced ones as keep each piece's turning within :data:`MAX_TURN`."""
    out = [0.0]
    for i in range(path.n_segments):
        u = i + np.linspace(0.0, 1.0 - 1e-12, 65)  # (u = i + 1 is the next segment's)
        d = path.derivative(u)
        angle = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
        turning = float(np.degrees(np.sum(np.abs(np.diff(angle)))))
        k = max(1, int(np.ceil(turning / MAX_TURN)))
        out += list(i + np.arange(1, k + 1) / k)
    return np.array(out)


def follow_path_keys(path, pieces: list, start: float) -> list[dict] | None:
    """Lottie position keys (layer space, y flipped) of an object riding ``path``
    (:class:`spline.path.Path2D`) at the offsets of ``pieces`` (``track_pieces`` of
    its ``path_offset`` over the range); None when not exact (see the module)."""
    if path.closed or not pieces:
        return None
    segments = path.segments  # (n, 4, 2)
    n = len(segments)
    if not path.length > 0:
        return None
    cum = path.arc_length(key_params(path)) / path.length

    def locate(fraction: float) -> tuple[int, float]:
        u = float(path.param_at_fraction(fraction))
        seg = min(int(np.floor(u)), n - 1)
        return seg, u - seg

    def flip(p) -> list[float]:
        return [float(p[0]), -float(p[1])]

    keys: list[dict] = []
    last_value = None
    for piece in pieces:
        if piece[0] == "stepped":
            f0, v0, f1, v1 = piece[1:]
            if not 0.0 <= v0 <= 1.0 or not 0.0 <= v1 <= 1.0:
                return None
            keys.append({"t": float(f0 - start), "s": flip(path.point_at_fraction(v0)),
                         "h": 1})
            last_value = (f1, v1)
            continue
        P = _as_bezier(piece)
        ys = [P[0, 1], P[3, 1]] + [_value(P, u) for u in _turns(P)]
        if min(ys) < 0.0 or max(ys) > 1.0:
            return None  # the scene clamps the offset: a key would not
        for part in _monotone_pieces(P, cum[1:-1]):
            s0, s1 = float(part[0, 1]), float(part[3, 1])
            here = flip(path.point_at_fraction(s0))
            if s0 == s1:
                keys.append({"t": float(part[0, 0] - start), "s": here,
                             "o": {"x": [0.0], "y": [0.0]}, "i": {"x": [1.0], "y": [1.0]},
                             "to": [0.0, 0.0], "ti": [0.0, 0.0]})
                continue
            mid = 0.5 * (s0 + s1)
            seg = locate(mid)[0]
            u0 = min(max(float(path.param_at_fraction(s0)) - seg, 0.0), 1.0)
            u1 = min(max(float(path.param_at_fraction(s1)) - seg, 0.0), 1.0)
            curve = cut_bezier(segments[seg], u0, u1)
            ease = bezier_ease(part)
            if ease is None:
                return None
            a, c1, c2, b = (np.array(flip(p)) for p in curve)
            keys.append({"t": float(part[0, 0] - start), "s": [float(v) for v in a],
                         "o": {"x": [float(ease[0])], "y": [float(ease[1])]},
                         "i": {"x": [float(ease[2])], "y": [float(ease[3])]},
                         "to": [float(v) for v in c1 - a], "ti": [float(v) for v in c2 - b]})
        last_value = (float(P[3, 0]), float(P[3, 1]))
    f1, v1 = last_value
    keys.append({"t": float(f1 - start), "s": flip(path.point_at_fraction(v1))})
    return keys
