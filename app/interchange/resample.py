"""Error-bounded key reduction: a function of time → as few keys as a tolerance allows.

The exporter uses this for every channel it cannot write exactly (easings,
free handles, cycles, follow-path, squash, rotations as quaternions). The
function is only ever seen through a callable ``f(frames) -> (n, d)``, so the
same code serves translations, scales and quaternions.

Why cubic Hermite keys rather than linear ones: with a tolerance of 1e-4 of
the value range, linear keys need a spacing of about ``sqrt(8 tol / |f''|)``,
which for an ordinary ease over 24 frames is *several keys per frame*, worse
than baking. Hermite keys whose tangents are the curve's own one-sided
derivatives err by ``h⁴ |f''''| / 384``, so the same tolerance is met with a
key every few frames; glTF's CUBICSPLINE sampler is exactly this
interpolant, with separate in- and out-tangents, so kinks at breakpoints are
kept sharp. Linear fitting is kept for channels whose players interpolate
linearly.

Algorithm: candidate key times lie on a grid (``grid`` frames apart) plus the
given ``breakpoints`` (key frames of the source curves, where derivatives may
jump). Each key reaches as far as possible: from key ``i`` the furthest
candidate ``j`` whose segment stays within tolerance at every check sample
(``checks`` per grid step, so sub-frame motion is seen, since players
evaluate continuously) is found by exponential then binary search. A grid
step that cannot be met at all (a jump, or a kink between grid points) is
bisected until it fits or is ``min_width`` frames wide.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

# Step for the one-sided derivative estimates, in frames. Second-order
# one-sided differences err by ~h²·f''' (negligible at 1e-4 of a frame) and by
# ~eps·|f|/h from rounding (~1e-12 of the value), both far below any tolerance.
DERIVATIVE_STEP = 1e-4

ErrorFn = Callable[[np.ndarray, np.ndarray], np.ndarray]


@dataclass
class Keys:
    """Keys produced by :func:`fit_keys`.

    Attributes
    ----------
    frames : (n,) float64, strictly increasing
    values : (n, d) float64
    in_tangents, out_tangents : (n, d) float64
        d value / d frame on the left and right of each key (cubic mode; for
        linear mode they are the slopes of the adjacent segments).
    """

    frames: np.ndarray
    values: np.ndarray
    in_tangents: np.ndarray
    out_tangents: np.ndarray


def max_abs_error(true: np.ndarray, approx: np.ndarray) -> np.ndarray:
    """Default error: the largest component difference per sample, (m, d) → (m,)."""
    return np.max(np.abs(true - approx), axis=-1)


def hermite(
    t0: np.ndarray, t1: np.ndarray, v0: np.ndarray, v1: np.ndarray,
    b0: np.ndarray, a1: np.ndarray, t: np.ndarray,
) -> np.ndarray:
    """Cubic Hermite segment, the glTF CUBICSPLINE formula (Specification, Appendix C).

    Parameters
    ----------
    t0, t1 : (m,) segment start and end times
    v0, v1 : (m, d) values at the ends
    b0, a1 : (m, d) out-tangent at the start, in-tangent at the end (value per time unit)
    t : (m,) times inside the segments

    Returns
    -------
    (m, d) interpolated values.
    """
    td = (t1 - t0)[:, None]
    s = ((t - t0)[:, None]) / td
    s2, s3 = s * s, s * s * s
    return (
        (2 * s3 - 3 * s2 + 1) * v0
        + td * (s3 - 2 * s2 + s) * b0
        + (-2 * s3 + 3 * s2) * v1
        + td * (s3 - s2) * a1
    )


def one_sided_derivatives(
    f: Callable[[np.ndarray], np.ndarray], frames: np.ndarray, h: float = DERIVATIVE_STEP
) -> tuple[np.ndarray, np.ndarray]:
    """Left and right derivatives of ``f`` at ``frames`` (n,) → two (n, d) arrays.

    Second-order one-sided differences, so a kink exactly at a frame keeps
    both of its slopes.
    """
    offsets = np.array([-2 * h, -h, 0.0, h, 2 * h])
    samples = _call(f, (frames[:, None] + offsets).ravel()).reshape(len(frames), 5, -1)
    left = (3 * samples[:, 2] - 4 * samples[:, 1] + samples[:, 0]) / (2 * h)
    right = (-3 * samples[:, 2] + 4 * samples[:, 3] - samples[:, 4]) / (2 * h)
    return left, right


def _call(f: Callable[[np.ndarray], np.ndarray], frames: np.ndarray) -> np.ndarray:
    out = np.asarray(f(frames), dtype=np.float64)
    return out.reshape(len(frames), -1)


class _Fitter:
    """State of one fit: candidate times, check samples, values and tangents."""

    def __init__(self, f, start, end, tolerance, error, breakpoints, grid, checks, cubic,
                 min_width):
        self.f, self.tol, self.error, self.cubic = f, tolerance, error, cubic
        self.min_width, self.checks = min_width, checks
        n_steps = max(1, int(np.ceil((end - start) / grid - 1e-9)))
        cand = np.linspace(start, end, n_steps + 1)
        if breakpoints is not None:
            bp = np.asarray(breakpoints, dtype=np.float64)
            cand = np.concatenate([cand, bp[(bp > start) & (bp < end)]])
        cand = np.unique(cand)
        # Merge candidates closer than a millionth of a frame (float noise from callers).
        keep = np.concatenate([[True], np.diff(cand) > 1e-6])
        keep[-1] = True
        cand = cand[keep]
        if len(cand) > 1 and cand[-2] >= cand[-1] - 1e-6:
            cand = np.delete(cand, -2)
        self.cand = cand
        frac = np.arange(checks) / checks
        widths = np.diff(cand)
        checks_t = (cand[:-1, None] + widths[:, None] * frac).ravel()
        self.times = np.concatenate([checks_t, cand[-1:]])
        self.index = np.arange(len(cand)) * checks  # position of each candidate in times
        self.values = _call(f, self.times)
        if cubic:
            self.d_in, self.d_out = one_sided_derivatives(f, cand)

    # -- segment tests -------------------------------------------------------

    def _interp(self, t0, t1, v0, v1, b0, a1, t):
        m = len(t)
        rep = lambda a: np.broadcast_to(a, (m,) + np.shape(a))  # noqa: E731
        if self.cubic:
            return hermite(rep(t0), rep(t1), rep(v0), rep(v1), rep(b0), rep(a1), t)
        s = ((t - t0) / (t1 - t0))[:, None]
        return (1 - s) * v0 + s * v1

    def grid_segment_ok(self, i: int, j: int) -> bool:
        lo, hi = self.index[i], self.index[j]
        t = self.times[lo : hi + 1]
        true = self.values[lo : hi + 1]
        approx = self._interp(
            self.cand[i], self.cand[j], self.values[lo], self.values[hi],
            self.d_out[i] if self.cubic else None, self.d_in[j] if self.cubic else None, t,
        )
        return bool(np.all(self.error(true, approx) <= self.tol))

    # -- bisection of a grid step that cannot be met --------------------------

    def _point(self, t: float):
        value = _call(self.f, np.array([t]))[0]
        if not self.cubic:
            return t, value, None, None
        d_in, d_out = one_sided_derivatives(self.f, np.array([t]))
        return t, value, d_in[0], d_out[0]

    def _free_segment_ok(self, p0, p1) -> bool:
        t = np.linspace(p0[0], p1[0], self.checks + 1)
        approx = self._interp(p0[0], p1[0], p0[1], p1[1], p0[3], p1[2], t)
        return bool(np.all(self.error(_call(self.f, t), approx) <= self.tol))

    def bisect(self, p0, p1) -> list:
        """Interior keys needed between points ``p0`` and ``p1`` (tuples t, v, d_in, d_out)."""
        if p1[0] - p0[0] <= self.min_width or self._free_segment_ok(p0, p1):
            return []
        mid = self._point(0.5 * (p0[0] + p1[0]))
        return self.bisect(p0, mid) + [mid] + self.bisect(mid, p1)

    # -- the greedy sweep ----------------------------------------------------

    def run(self) -> Keys:
        last = len(self.cand) - 1
        points = [self._grid_point(0)]
        i = 0
        while i < last:
            if not self.grid_segment_ok(i, i + 1):
                nxt = self._grid_point(i + 1)
                points += self.bisect(points[-1], nxt) + [nxt]
                i += 1
                continue
            good, step = i + 1, 1
            bad = None
            while True:  # exponential search for a failing reach
                step *= 2
                j = min(i + step, last)
                if self.grid_segment_ok(i, j):
                    good = j
                    if j == last:
                        break
                else:
                    bad = j
                    break
            if bad is not None:
                while bad - good > 1:  # binary search between the last success and failure
                    mid = (good + bad) // 2
                    if self.grid_segment_ok(i, mid):
                        good = mid
                    else:
                        bad = mid
            points.append(self._grid_point(good))
            i = good
        return _keys_from_points(points, self.cubic)

    def _grid_point(self, i: int):
        value = self.values[self.index[i]]
        if not self.cubic:
            return self.cand[i], value, None, None
        return self.cand[i], value, self.d_in[i], self.d_out[i]


def _keys_from_points(points: list, cubic: bool) -> Keys:
    frames = np.array([p[0] for p in points], dtype=np.float64)
    values = np.array([p[1] for p in points], dtype=np.float64)
    if cubic:
        d_in = np.array([p[2] for p in points])
        d_out = np.array([p[3] for p in points])
    else:
        slopes = np.diff(values, axis=0) / np.diff(frames)[:, None]
        d_in = np.vstack([slopes[:1], slopes]) if len(points) > 1 else np.zeros_like(values)
        d_out = np.vstack([slopes, slopes[-1:]]) if len(points) > 1 else np.zeros_like(values)
    return Keys(frames, values, d_in, d_out)


def fit_keys(
    f: Callable[[np.ndarray], np.ndarray],
    start: float,
    end: float,
    tolerance: float,
    *,
    error: ErrorFn = max_abs_error,
    breakpoints: np.ndarray | None = None,
    grid: float = 0.25,
    checks: int = 4,
    cubic: bool = True,
    min_width: float = 1.0 / 256.0,
) -> Keys:
    """Fewest keys (greedy) reproducing ``f`` on ``[start, end]`` within ``tolerance``.

    Parameters
    ----------
    f : callable
        ``f(frames)`` with frames of shape (m,) returns values of shape (m, d) or (m,).
    start, end : float
        Frame range, ``start < end``; both ends always get a key.
    tolerance : float
        Largest allowed ``error(true, approx)`` at every check sample.
    error : callable
        ``error(true (m, d), approx (m, d)) -> (m,)``; e.g. an angle metric for
        quaternions. The default is the largest absolute component difference.
    breakpoints : (k,) array, optional
        Frames offered as key positions besides the grid (source key frames,
        where derivatives jump).
    grid : float
        Spacing of candidate key times, in frames.
    checks : int
        Check samples per grid step (the error is tested at each).
    cubic : bool
        Hermite keys with one-sided derivative tangents (glTF CUBICSPLINE) if
        true, linear keys otherwise.
    min_width : float
        Bisection stops at segments this short (a jump cannot be met at all).

    Returns
    -------
    Keys
    """
    if not end > start:
        raise ValueError("fit_keys needs start < end")
    fitter = _Fitter(f, float(start), float(end), float(tolerance), error, breakpoints,
                     float(grid), int(checks), cubic, float(min_width))
    return fitter.run()


def evaluate_keys(keys: Keys, frames: np.ndarray, *, cubic: bool = True) -> np.ndarray:
    """Evaluate fitted keys at ``frames`` (m,) → (m, d), holding the end values outside.

    This is what a glTF player does with a CUBICSPLINE (or LINEAR) sampler.
    """
    frames = np.asarray(frames, dtype=np.float64)
    kf = keys.frames
    if len(kf) == 1:
        return np.broadcast_to(keys.values[0], (len(frames), keys.values.shape[1])).copy()
    t = np.clip(frames, kf[0], kf[-1])
    k = np.clip(np.searchsorted(kf, t, side="right") - 1, 0, len(kf) - 2)
    if cubic:
        return hermite(kf[k], kf[k + 1], keys.values[k], keys.values[k + 1],
                       keys.out_tangents[k], keys.in_tangents[k + 1], t)
    s = ((t - kf[k]) / (kf[k + 1] - kf[k]))[:, None]
    return (1 - s) * keys.values[k] + s * keys.values[k + 1]
