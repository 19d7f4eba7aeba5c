"""Error-bounded key reduction: a function of time → as few keys as a tolerance allows.

The exporter uses this for every channel it cannot write exactly (easings,
free handles, cycles, follow-path, squash, rotations as quaternions). The
function is only ever seen through a callable ``f(frames) -> (n, d)``, so the
same code serves translations, scales and quaternions.

Why cubic Hermite keys rather than linear ones: with a tolerance of 1e-4 of
the value range, linear keys need a spacing of about ``sqrt(8 tol / |f''|)``,
which for an ordinary ease over 24 frames is *several keys per frame*, worse
than baking. Cubic Hermite segments err by ``O(h⁴ |f''''|)`` (``h⁴/384`` with
the curve's own derivatives as tangents), so the same tolerance is met with
a key every few frames; glTF's CUBICSPLINE sampler is exactly this
interpolant, with separate in- and out-tangents per key. By default each
segment's two tangents are least-squares fitted to its samples (then
reweighted towards the minimax fit), which reaches about 1.7 times further
than derivative tangents on the demos, at the price of velocity steps of
tolerance size at the keys; ``tangents="derivative"`` keeps C1 instead.
Linear fitting is kept for channels whose players interpolate linearly.

Algorithm: candidate key times lie on a grid (``grid`` frames apart) plus the
given ``breakpoints`` (key frames of the source curves, where derivatives may
jump). Each key reaches as far as possible: from key ``i`` the furthest
candidate ``j`` whose segment stays within tolerance at every check sample
(``checks`` per grid step, so sub-frame motion is seen, since players
evaluate continuously) is found by exponential then binary search. A grid
step that cannot be met at all holds a kink or a jump between grid points: a
kink is located from the ratio of second differences and gets one key on it
(in- and out-tangents differ), a jump is located by bisection and gets a ramp
of ``min_width`` frames ending on it; anything else is split where the samples
bend most, recursively.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

# Step for the one-sided derivative estimates, in frames. Curves are evaluated
# at float32-rounded frames (as Blender does), so h must dwarf the float32
# spacing of frame numbers (~4e-6 at frame 50), and it must exceed the 1e-4
# frame window in which a curve snaps to its key's value. A power of two keeps
# t ± h exactly representable when t is on the key grid. The second-order
# one-sided difference then errs by ~h²·|f'''|/3; a poorer tangent only costs
# keys, never accuracy, since every segment is checked against f itself.
DERIVATIVE_STEP = 1.0 / 64.0

# Lawson's algorithm (iteratively reweighted least squares) moves a
# least-squares fit towards the minimax one; a few rounds recover most of the
# gain, and segments whose least-squares error is far above the tolerance are
# not worth reweighting.
LAWSON_ITERATIONS = 6
LAWSON_HOPELESS = 2.0
# Bisected segments are checked this many times more densely than grid steps.
BISECTION_CHECKS = 4
# Zooms locating a kink: each narrows the bracket to 4 sample spacings of 32.
KINK_ZOOMS = 6
# Zooms locating a jump: each narrows the bracket 32-fold (to 1e-9 frame after 6).
JUMP_ZOOMS = 6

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


@dataclass
class _Segment:
    t0: float
    t1: float
    v0: np.ndarray  # (d,)
    v1: np.ndarray
    b0: np.ndarray  # out-tangent at t0 (per frame)
    a1: np.ndarray  # in-tangent at t1


class _Fitter:
    """State of one fit: candidate times, check samples and their values."""

    def __init__(self, f, start, end, tolerance, error, breakpoints, grid, checks, mode,
                 min_width):
        self.f, self.tol, self.error, self.mode = f, tolerance, error, mode
        self.min_width, self.checks = min_width, checks
        self.last_worst = np.inf  # sample error of the last segment tried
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
        if len(cand) > 2 and cand[-2] >= cand[-1] - 1e-6:
            cand = np.delete(cand, -2)
        self.cand = cand
        frac = np.arange(checks) / checks
        widths = np.diff(cand)
        checks_t = (cand[:-1, None] + widths[:, None] * frac).ravel()
        self.times = np.concatenate([checks_t, cand[-1:]])
        self.index = np.arange(len(cand)) * checks  # position of each candidate in times
        self.values = _call(f, self.times)
        if mode == "derivative":
            self.d_in, self.d_out = one_sided_derivatives(f, cand)

    # -- one segment ---------------------------------------------------------

    def segment(self, t, true, d0=None, d1=None) -> _Segment | None:
        """The segment from ``t[0]`` to ``t[-1]`` through the end samples, or None if it
        misses a sample of ``true`` (m, d) by more than the tolerance."""
        t0, t1 = float(t[0]), float(t[-1])
        v0, v1 = true[0], true[-1]
        td = t1 - t0
        s = ((t - t0) / td)[:, None]
        if self.mode == "linear":
            approx = (1 - s) * v0 + s * v1
            b0 = a1 = (v1 - v0) / td
        else:
            s2, s3 = s * s, s * s * s
            base = (2 * s3 - 3 * s2 + 1) * v0 + (-2 * s3 + 3 * s2) * v1
            h10, h11 = td * (s3 - 2 * s2 + s), td * (s3 - s2)
            if self.mode == "fit":
                return self._fitted(true, base, h10, h11, t0, t1, v0, v1)
            b0, a1 = d0, d1
            approx = base + h10 * b0 + h11 * a1
        self.last_worst = float(np.max(self.error(true, approx)))
        if self.last_worst <= self.tol:
            return _Segment(t0, t1, v0, v1, np.asarray(b0), np.asarray(a1))
        return None

    def _fitted(self, true, base, h10, h11, t0, t1, v0, v1) -> _Segment | None:
        """Tangents fitted to the samples: least squares, then Lawson's reweighting
        towards the minimax fit (the tolerance is a maximum, not a mean)."""
        a = np.hstack([h10, h11])
        residual = true - base
        weights = np.ones(len(true))
        for _ in range(LAWSON_ITERATIONS + 1):
            # The 2×2 weighted normal equations, solved in closed form (this runs
            # thousands of times per export; numpy.linalg's overhead would dominate).
            aw = a * weights[:, None]
            g00, g01, g11 = aw[:, 0] @ a[:, 0], aw[:, 0] @ a[:, 1], aw[:, 1] @ a[:, 1]
            det = g00 * g11 - g01 * g01
            if not abs(det) > 1e-300:  # too few samples: a straight segment
                slope = (v1 - v0) / (t1 - t0)
                coef = np.stack([slope, slope])
            else:
                r0, r1 = aw[:, 0] @ residual, aw[:, 1] @ residual
                coef = np.stack([g11 * r0 - g01 * r1, g00 * r1 - g01 * r0]) / det
            err = self.error(true, base + a @ coef)
            worst = self.last_worst = float(np.max(err))
            if worst <= self.tol:
                return _Segment(t0, t1, v0, v1, coef[0], coef[1])
            if worst > LAWSON_HOPELESS * self.tol:
                return None  # far off: reweighting will not bring it within tolerance
            weights = weights * err
            total = weights.sum()
            if not total > 0:
                return None
            weights /= total
        return None

    def grid_segment(self, i: int, j: int) -> _Segment | None:
        lo, hi = self.index[i], self.index[j]
        if self.mode == "derivative":
            return self.segment(self.times[lo : hi + 1], self.values[lo : hi + 1],
                                self.d_out[i], self.d_in[j])
        return self.segment(self.times[lo : hi + 1], self.values[lo : hi + 1])

    # -- bisection of a grid step that cannot be met --------------------------

    def free_segment(self, t0: float, t1: float) -> tuple[_Segment | None, float]:
        """The segment from t0 to t1 (or None), and where to split it if it fails:
        at the sample where the curve bends most (a kink or jump lies within one
        sample of it), so bisection homes in on it eight times faster than halving."""
        # Four times the grid's sample density: these short segments exist because
        # of a kink or jump, whose peak error hides between sparse samples.
        t = np.linspace(t0, t1, BISECTION_CHECKS * self.checks + 1)
        true = _call(self.f, t)
        if self.mode == "derivative":
            d_in, d_out = one_sided_derivatives(self.f, np.array([t0, t1]))
            seg = self.segment(t, true, d_out[0], d_in[1])
        else:
            seg = self.segment(t, true)
        bend = np.max(np.abs(true[2:] - 2 * true[1:-1] + true[:-2]), axis=1)
        return seg, float(t[1 + int(np.argmax(bend))])

    def bisect(self, t0: float, t1: float) -> list[_Segment]:
        """Segments covering ``[t0, t1]``, split until each fits or is ``min_width`` wide.

        A single kink is met exactly by one key placed on it (a key's in- and
        out-tangents may differ); otherwise the interval is split where the
        samples bend most and each part is treated alike.
        """
        seg, split = self.free_segment(t0, t1)
        if seg is not None:
            return [seg]
        if t1 - t0 <= 2 * self.min_width:
            # A jump cannot be met by any cubic: keep the shortest segment through
            # the true end values.
            self.tol_backup, self.tol = self.tol, np.inf
            seg, _ = self.free_segment(t0, t1)
            self.tol = self.tol_backup
            return [seg]
        best = self.kink_split(t0, t1)
        if best is None:
            best = self.jump_split(t0, t1)
        if best is not None:
            return best
        lo, hi = t0 + self.min_width, t1 - self.min_width
        if not lo <= split <= hi:
            split = 0.5 * (t0 + t1)
        return self.bisect(t0, split) + self.bisect(split, t1)

    def kink_split(self, t0: float, t1: float) -> list[_Segment] | None:
        """Two segments meeting at a kink of ``f`` inside ``(t0, t1)``, if both then fit.

        For a kink at p between samples t_i < p < t_{i+1} (spacing h, slope jump
        J) the second differences there are J·(t_{i+1} − p) and J·(p − t_i), so
        their ratio places p; zooming in around the estimate a few times pins it
        to rounding level even when the pieces on either side are curved.
        """
        lo, hi = t0, t1
        p = None
        for _ in range(KINK_ZOOMS):
            t = np.linspace(lo, hi, BISECTION_CHECKS * self.checks + 1)
            y = _call(self.f, t)
            bend = y[2:] - 2 * y[1:-1] + y[:-2]  # (m - 2, d), bend[k] is at sample k + 1
            size = np.max(np.abs(bend), axis=1)
            k = int(np.argmax(size))
            comp = int(np.argmax(np.abs(bend[k])))
            # The kink lies between the peak sample and its larger neighbour.
            left_k = k - 1 if k > 0 and (k == len(size) - 1 or size[k - 1] > size[k + 1]) else k
            b_a, b_b = bend[left_k, comp], bend[min(left_k + 1, len(size) - 1), comp]
            if left_k + 1 >= len(size) or b_a * b_b < 0 or b_a + b_b == 0:
                return None  # no single kink (a jump flips the sign of the bends)
            h = t[1] - t[0]
            p = t[left_k + 1] + h * b_b / (b_a + b_b)
            lo, hi = max(t0, p - 2 * h), min(t1, p + 2 * h)
        if p is None or not t0 + self.min_width <= p <= t1 - self.min_width:
            return None
        left, _ = self.free_segment(t0, p)
        right, _ = self.free_segment(p, t1)
        return [left, right] if left is not None and right is not None else None

    def jump_split(self, t0: float, t1: float) -> list[_Segment] | None:
        """Segments around a jump of ``f`` inside ``(t0, t1)``: smooth up to
        ``min_width`` before it, a ramp of ``min_width``, smooth from the jump on."""
        lo, hi = t0, t1
        first = None
        for _ in range(JUMP_ZOOMS):  # zoom in on the largest step between samples
            t = np.linspace(lo, hi, BISECTION_CHECKS * self.checks + 1)
            steps = np.max(np.abs(np.diff(_call(self.f, t), axis=0)), axis=1)
            k = int(np.argmax(steps))
            first = steps[k] if first is None else first
            if steps[k] < 0.5 * first:
                return None  # the step shrinks with the spacing: steep, not a jump
            lo, hi = t[k], t[k + 1]
        p = hi  # the first time that has the value after the jump (to 1e-9 frame)
        if not t0 + 2 * self.min_width <= p <= t1 - self.min_width:
            return None
        left, _ = self.free_segment(t0, p - self.min_width)
        right, _ = self.free_segment(p, t1)
        if left is None or right is None:
            return None
        saved, self.tol = self.tol, np.inf
        try:
            ramp, _ = self.free_segment(p - self.min_width, p)
        finally:
            self.tol = saved
        return [left, ramp, right]

    # -- the greedy sweep ----------------------------------------------------

    def run(self) -> list[_Segment]:
        last = len(self.cand) - 1
        segments: list[_Segment] = []
        i = 0
        while i < last:
            first = self.grid_segment(i, i + 1)
            if first is None:
                segments += self.bisect(self.cand[i], self.cand[i + 1])
                i += 1
                continue
            good, good_seg, step, bad = i + 1, first, 1, None
            while good < last:  # exponential search for a failing reach
                step *= 2
                j = min(i + step, last)
                seg = self.grid_segment(i, j)
                if seg is None:
                    bad = j
                    break
                good, good_seg = j, seg
            if bad is not None:
                while bad - good > 1:  # binary search between the last success and failure
                    mid = (good + bad) // 2
                    seg = self.grid_segment(i, mid)
                    if seg is None:
                        bad = mid
                    else:
                        good, good_seg = mid, seg
            segments.append(good_seg)
            i = good
        return segments


def _keys_from_segments(segments: list[_Segment]) -> Keys:
    frames = np.array([s.t0 for s in segments] + [segments[-1].t1])
    values = np.array([s.v0 for s in segments] + [segments[-1].v1])
    out_t = np.array([s.b0 for s in segments] + [segments[-1].a1])
    in_t = np.array([segments[0].b0] + [s.a1 for s in segments])
    return Keys(frames, values, in_t, out_t)


def fit_keys(
    f: Callable[[np.ndarray], np.ndarray],
    start: float,
    end: float,
    tolerance: float,
    *,
    error: ErrorFn = max_abs_error,
    breakpoints: np.ndarray | None = None,
    grid: float = 0.25,
    checks: int = 8,
    tangents: str = "fit",
    min_width: float = 1.0 / 64.0,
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
    tangents : {"fit", "derivative", "linear"}
        ``"fit"``: cubic Hermite segments (glTF CUBICSPLINE) whose two end
        tangents are least-squares fitted to the samples of that segment, so
        in- and out-tangents of a key may differ slightly (by tolerance-sized
        amounts) and reach is longest. ``"derivative"``: tangents are the
        curve's one-sided derivatives (C1 wherever ``f`` is). ``"linear"``:
        straight segments (glTF LINEAR).
    min_width : float
        Bisection stops at segments this short (a jump cannot be met at all).

    Returns
    -------
    Keys
    """
    if not end > start:
        raise ValueError("fit_keys needs start < end")
    if tangents not in ("fit", "derivative", "linear"):
        raise ValueError(f"tangents must be fit, derivative or linear (got {tangents!r})")
    fitter = _Fitter(f, float(start), float(end), float(tolerance), error, breakpoints,
                     float(grid), int(checks), tangents, float(min_width))
    return _keys_from_segments(fitter.run())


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
