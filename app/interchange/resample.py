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
jump). Each key reaches as far as possible: from key ``i`` a candidate ``j``
whose segment stays within tolerance at every check sample (``checks`` per
grid step, so sub-frame motion is seen, since players evaluate continuously)
is searched for as far as it goes. Each try predicts the next from its own
error (a cubic fitted to a smooth function errs like the 4th power of its
length), growing while tries fit and narrowing the bracket once one fails,
until the bracket is within 1/16 of the reach: about three tries a key, where
doubling then halving took eleven. A try that fails by far more than the
tolerance crossed a kink or a jump; the bracket is then halved down to one
grid step, so that the key lands right before it. A grid step that cannot be
met at all holds a kink or a jump between grid points: a kink is located from
the ratio of second differences and gets one key on it (in- and out-tangents
differ), a jump is located by bisection and gets a ramp of ``min_width``
frames ending on it; anything else is split where the samples bend most,
recursively. Every segment kept was tested against every check sample; the
prediction only decides which to try.

Speed: every segment test is array work over its samples, components that
never change are left out, and :func:`fit_many` runs the sweeps of many
functions in lockstep: each round, every unfinished function proposes its
next segment and all of them are fitted together, a cache-sized chunk of
concatenated samples at a time (``np.add.reduceat`` per segment), so ten
thousand channels cost about as many numpy calls as one. Fitting a function
alone or among others gives the same keys. Bisection calls ``f`` itself (a
scene evaluation, whose cost is mostly per call), so it calls it seldom: a
failing grid step is sampled once on the sub-step grid, which serves its free
segment and every sub-step try of a smooth stretch; a smooth stretch skips the
kink and jump searches, and the jump search (which tells a jump on its second
sampling) goes before the kink search.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from app.limits import MAX_FRAMES_PER_COMMAND, LimitError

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
# A smooth grid step that no segment meets is swept again on this many sub-steps.
SUB_STEPS = 8
# A failing segment is split at its sharpest bend when that bend is this many times
# the median one (a kink or jump nearby), else in half.
KINK_CONCENTRATION = 8.0
# Bisected segments are checked this many times more densely than grid steps.
BISECTION_CHECKS = 4
# Zooms locating a kink: the first, on the free segment's samples, narrows the
# bracket to 4 sample spacings of 32, each later one to 4 spacings of
# KINK_ZOOM_DENSITY times as many samples (each call of f may be a scene
# evaluation, whose cost hardly grows with the samples): 8 · 32³ = 2¹⁸ in all.
KINK_ZOOMS = 4
KINK_ZOOM_DENSITY = 4
# Second differences below this share of the largest are rounding noise.
KINK_NOISE = 1e-8
# Zooms locating a jump: each narrows the bracket 32-fold (to 1e-9 frame after 6).
JUMP_ZOOMS = 6
# fit_many samples functions in groups of about this many check times: enough
# to amortise numpy's per-call cost over many functions, few enough to keep
# their samples small (~16 MB of float64 for four components).
BATCH_SAMPLES = 1 << 19
# Bisection remembers this many of its latest samplings of f.
MEMO_SIZE = 8
# Segments are fitted in chunks of about this many samples, so that numpy's
# temporaries stay in cache.
CHUNK_SAMPLES = 1 << 14

ErrorFn = Callable[[np.ndarray, np.ndarray], np.ndarray]

_MODES = ("fit", "derivative", "linear")


class NonFiniteError(ValueError):
    """The function gave a value that is not a finite number; ``frame`` says where."""

    def __init__(self, frame: float):
        super().__init__(f"is not a finite number at frame {frame:g}")
        self.frame = frame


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


@dataclass
class FitProblem:
    """One function to fit; the fields are the arguments of :func:`fit_keys`."""

    f: Callable[[np.ndarray], np.ndarray]
    start: float
    end: float
    tolerance: float
    error: ErrorFn | None = None
    breakpoints: np.ndarray | None = None
    grid: float = 0.25
    checks: int = 8
    tangents: str = "fit"
    min_width: float = 1.0 / 64.0

    def __post_init__(self) -> None:
        self.start, self.end = float(self.start), float(self.end)
        if not self.end > self.start:
            raise ValueError("fit_keys needs start < end")
        if self.tangents not in _MODES:
            raise ValueError(f"tangents must be fit, derivative or linear (got {self.tangents!r})")
        if self.error is None:
            self.error = max_abs_error


def max_abs_error(true: np.ndarray, approx: np.ndarray) -> np.ndarray:
    """Default error: the largest component difference per sample, (m, d) → (m,)."""
    diff = np.abs(np.asarray(true) - np.asarray(approx))
    if diff.ndim == 1:
        return diff
    # Column by column: numpy reduces a short last axis some 30 times slower.
    out = diff[..., 0].copy()
    for k in range(1, diff.shape[-1]):
        np.maximum(out, diff[..., k], out=out)
    return out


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
    out = np.asarray(f(frames), dtype=np.float64).reshape(len(frames), -1)
    if not np.isfinite(out).all():
        # Nothing can be fitted to an overflow (and NaN would make every test fail).
        finite = np.isfinite(out).all(axis=1)
        raise NonFiniteError(float(frames[int(np.argmin(finite))]))
    return out


# ----------------------------------------------------------------------------
# Fitting many segments at once
# ----------------------------------------------------------------------------


def _fit_rows(t, y, starts, lengths, tol, mode, error, d0=None, d1=None):
    """Fit one segment to each row of flat samples.

    Row ``r`` holds samples ``starts[r] … starts[r] + lengths[r] − 1`` of ``t``
    (M,) and ``y`` (M, d); its first and last samples are the segment's ends,
    through which it passes. ``tol`` (R,) is each row's tolerance; ``d0``, ``d1``
    (R, d) the given end tangents in ``"derivative"`` mode.

    Returns
    -------
    ok : (R,) bool, the segment stays within tolerance at every sample
    b0, a1 : (R, d) its out-tangent at the start and in-tangent at the end
    worst : (R,) the largest sample error of the first fit (least squares before
        any reweighting), from which the sweep predicts how far a key reaches
    """
    ends = starts + lengths - 1
    t0, v0, v1 = t[starts], y[starts], y[ends]
    td = t[ends] - t0
    s = (t - np.repeat(t0, lengths)) / np.repeat(td, lengths)
    if mode == "linear":
        slope = (v1 - v0) / td[:, None]
        approx = np.repeat(v0, lengths, axis=0) + s[:, None] * np.repeat(v1 - v0, lengths, axis=0)
        worst = np.maximum.reduceat(error(y, approx), starts)
        return worst <= tol, slope, slope, worst
    s2 = s * s
    s3 = s2 * s
    # Hermite basis: h01 = 3s² − 2s³ (h00 = 1 − h01), h10, h11 scaled by the length.
    h01 = 3 * s2 - 2 * s3
    base = np.repeat(v0, lengths, axis=0) + h01[:, None] * np.repeat(v1 - v0, lengths, axis=0)
    tds = np.repeat(td, lengths)
    h10 = tds * (s3 - 2 * s2 + s)
    h11 = tds * (s3 - s2)
    if mode == "derivative":
        approx = (base + h10[:, None] * np.repeat(d0, lengths, axis=0)
                  + h11[:, None] * np.repeat(d1, lengths, axis=0))
        worst = np.maximum.reduceat(error(y, approx), starts)
        return worst <= tol, d0, d1, worst
    slope = (v1 - v0) / td[:, None]
    return _lawson(y, base, h10, h11, starts, lengths, tol, slope, error)


def _lawson(y, base, h10, h11, starts, lengths, tol, slope, error):
    """Tangents fitted to each row's samples: least squares, then Lawson's
    reweighting towards the minimax fit (the tolerance is a maximum, not a mean).

    Rows leave the iteration as soon as they fit, are hopeless, or their weights
    vanish; the others go on with their samples gathered again, so the work
    shrinks with the rows left.
    """
    n_rows, d = len(starts), y.shape[1]
    ok = np.zeros(n_rows, dtype=bool)
    b0 = np.zeros((n_rows, d))
    a1 = np.zeros((n_rows, d))
    alive = np.arange(n_rows)  # the row each compacted row stands for
    first_worst = None
    residual = y - base
    weights = None  # uniform at first
    tol = np.asarray(tol, dtype=np.float64)
    for iteration in range(LAWSON_ITERATIONS + 1):
        # The 2×2 weighted normal equations of every row, solved in closed form.
        w10, w11 = (h10, h11) if weights is None else (weights * h10, weights * h11)
        g00 = np.add.reduceat(w10 * h10, starts)
        g01 = np.add.reduceat(w10 * h11, starts)
        g11 = np.add.reduceat(w11 * h11, starts)
        r0 = np.add.reduceat(w10[:, None] * residual, starts, axis=0)
        r1 = np.add.reduceat(w11[:, None] * residual, starts, axis=0)
        det = g00 * g11 - g01 * g01
        regular = (np.abs(det) > 1e-300)[:, None]  # else too few samples: a straight segment
        safe = np.where(regular, det[:, None], 1.0)
        c0 = np.where(regular, (g11[:, None] * r0 - g01[:, None] * r1) / safe, slope)
        c1 = np.where(regular, (g00[:, None] * r1 - g01[:, None] * r0) / safe, slope)
        approx = (base + h10[:, None] * np.repeat(c0, lengths, axis=0)
                  + h11[:, None] * np.repeat(c1, lengths, axis=0))
        err = error(base + residual, approx)
        worst = np.maximum.reduceat(err, starts)
        if first_worst is None:
            first_worst = worst
        fits = worst <= tol
        ok[alive[fits]] = True
        b0[alive[fits]], a1[alive[fits]] = c0[fits], c1[fits]
        weights = err if weights is None else weights * err
        total = np.add.reduceat(weights, starts)
        # far off: reweighting will not bring it within tolerance
        going = ~fits & ~(worst > LAWSON_HOPELESS * tol) & (total > 0)
        if iteration == LAWSON_ITERATIONS or not going.any():
            break
        weights = weights / np.repeat(np.where(going, total, 1.0), lengths)
        if not going.all():
            keep = np.flatnonzero(np.repeat(going, lengths))  # (an index gathers faster)
            lengths = lengths[going]
            starts = np.concatenate([[0], np.cumsum(lengths)[:-1]])
            base, residual, h10, h11 = base[keep], residual[keep], h10[keep], h11[keep]
            weights = weights[keep]
            alive, tol, slope = alive[going], tol[going], slope[going]
    return ok, b0, a1, first_worst


def _fit_ranges(times, values, lo, hi, tol, mode, error, d0=None, d1=None):
    """:func:`_fit_rows` for the segments over samples ``lo[r]..hi[r]`` of ``times``
    and ``values``, gathered and fitted a chunk of about :data:`CHUNK_SAMPLES` at
    a time: numpy's temporaries then stay in cache (several times faster per
    sample than one pass over everything)."""
    n_rows = len(lo)
    ok = np.zeros(n_rows, dtype=bool)
    b0 = np.zeros((n_rows, values.shape[1]))
    a1 = np.zeros_like(b0)
    worst = np.zeros(n_rows)
    ends = np.cumsum(hi - lo + 1)  # row r's samples end there in the gathered order
    begin = 0
    while begin < n_rows:
        done = ends[begin - 1] if begin else 0
        stop = max(begin + 1, int(np.searchsorted(ends, done + CHUNK_SAMPLES, side="right")))
        part = slice(begin, stop)  # at least one row, however long
        index, starts, lengths = _gather(lo[part], hi[part])
        ok[part], b0[part], a1[part], worst[part] = _fit_rows(
            times[index], values[index], starts, lengths, tol[part], mode, error,
            None if d0 is None else d0[part], None if d1 is None else d1[part])
        begin = stop
    return ok, b0, a1, worst


def _gather(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Flat indices of the inclusive index ranges ``lo[r]..hi[r]``, their row
    starts in the flat array and their lengths."""
    lengths = hi - lo + 1
    starts = np.concatenate([[0], np.cumsum(lengths)[:-1]])
    index = np.arange(int(lengths.sum())) + np.repeat(lo - starts, lengths)
    return index, starts, lengths


@dataclass
class _Segment:
    t0: float
    t1: float
    v0: np.ndarray  # (d,)
    v1: np.ndarray
    b0: np.ndarray  # out-tangent at t0 (per frame)
    a1: np.ndarray  # in-tangent at t1


def check_times(problem: FitProblem) -> tuple[np.ndarray, np.ndarray]:
    """The candidate key times of ``problem`` and the times its fit samples ``f`` at.

    Candidates are the grid and the breakpoints; ``checks`` samples per step
    between them, the last candidate included. Raises :class:`LimitError` when
    that is more than :data:`app.limits.MAX_FRAMES_PER_COMMAND` samples, before
    anything is allocated.
    """
    start, end, grid, checks = problem.start, problem.end, problem.grid, int(problem.checks)
    n_steps = max(1, int(np.ceil((end - start) / grid - 1e-9)))
    if n_steps * checks + 1 > MAX_FRAMES_PER_COMMAND:
        raise LimitError(
            f"resampling frames {start:g}-{end:g} takes {n_steps * checks + 1:,} "
            f"samples, more than the limit of {MAX_FRAMES_PER_COMMAND:,}")
    cand = np.linspace(start, end, n_steps + 1)
    if problem.breakpoints is not None:
        bp = np.asarray(problem.breakpoints, dtype=np.float64)
        cand = np.concatenate([cand, bp[(bp > start) & (bp < end)]])
    cand = np.unique(cand)
    # Merge candidates closer than a millionth of a frame (float noise from callers).
    keep = np.concatenate([[True], np.diff(cand) > 1e-6])
    keep[-1] = True
    cand = cand[keep]
    if len(cand) > 2 and cand[-2] >= cand[-1] - 1e-6:
        cand = np.delete(cand, -2)
    frac = np.arange(checks) / checks
    widths = np.diff(cand)
    checks_t = (cand[:-1, None] + widths[:, None] * frac).ravel()
    return cand, np.concatenate([checks_t, cand[-1:]])


class _Fitter:
    """State of one fit: candidate times, check samples and their values."""

    def __init__(self, problem: FitProblem, cand: np.ndarray, times: np.ndarray):
        self.f, self.tol, self.error, self.mode = (problem.f, float(problem.tolerance),
                                                   problem.error, problem.tangents)
        self.min_width, self.checks = float(problem.min_width), int(problem.checks)
        self.cand, self.times = cand, times
        values = _call(self.f, self.times)
        # The sweep fits only the components that vary: under the largest-component
        # metric a constant one (z of a 2-D translation, say) adds nothing to any error
        # and gets zero tangents, so leaving it out changes no key and saves its work.
        # Bisection samples between the checks and so keeps every component.
        self.full = values[0].copy()
        self.cols = np.arange(values.shape[1])
        if self.error is max_abs_error and values.shape[1] > 1:
            varying = np.nonzero(np.any(values != values[0], axis=0))[0]
            if len(varying):
                self.cols = varying
        self.values = np.ascontiguousarray(values[:, self.cols])
        if self.mode == "derivative":
            self.d_in, self.d_out = one_sided_derivatives(self.f, cand)
            self.d_in, self.d_out = self.d_in[:, self.cols], self.d_out[:, self.cols]
        self.segments: list[_Segment] = []
        self.memo: dict[bytes, np.ndarray] = {}

    def group(self) -> tuple:
        """Fitters of one group can share a sweep: same mode, metric, checks, dimension."""
        return self.mode, self.error, self.checks, self.values.shape[1]

    def sample(self, t: np.ndarray) -> np.ndarray:
        """``f`` at ``t`` for the bisection, remembering the last few calls: a failed
        free segment, the kink search and the jump search all begin with the same
        samples, and ``f`` may be a whole scene evaluation."""
        key = t.tobytes()
        hit = self.memo.get(key)
        if hit is None:
            if len(self.memo) >= MEMO_SIZE:
                self.memo.pop(next(iter(self.memo)))
            hit = self.memo[key] = _call(self.f, t)
        return hit

    def widen(self, v: np.ndarray, values: bool) -> np.ndarray:
        """A swept row of components (the varying ones) with the others filled in:
        their constant values (``values``) or zero tangents."""
        out = self.full.copy() if values else np.zeros_like(self.full)
        out[self.cols] = v
        return out

    # -- one free segment ------------------------------------------------------

    def segment(self, t, true, d0=None, d1=None, tol=None) -> _Segment | None:
        """The segment from ``t[0]`` to ``t[-1]`` through the end samples, or None if it
        misses a sample of ``true`` (m, d) by more than the tolerance."""
        tol = self.tol if tol is None else tol
        d0 = None if d0 is None else np.asarray(d0).reshape(1, -1)
        d1 = None if d1 is None else np.asarray(d1).reshape(1, -1)
        ok, b0, a1, _ = _fit_rows(np.asarray(t, dtype=np.float64), true, np.array([0]),
                               np.array([len(t)]), np.array([tol]), self.mode, self.error,
                               d0, d1)
        if not ok[0]:
            return None
        return _Segment(float(t[0]), float(t[-1]), true[0], true[-1], b0[0], a1[0])

    # -- bisection of a grid step that cannot be met --------------------------

    def free_segment(self, t0: float, t1: float,
                     tol=None) -> tuple[_Segment | None, float | None]:
        """The segment from t0 to t1 (or None), and where to split it if it fails:
        at the sample where the curve bends most (a kink or jump lies within one
        sample of it), so bisection homes in on it eight times faster than halving;
        None where no sample bends much more than the others (a smooth stretch)."""
        # Four times the grid's sample density: these short segments exist because
        # of a kink or jump, whose peak error hides between sparse samples.
        t = np.linspace(t0, t1, BISECTION_CHECKS * self.checks + 1)
        return self.free_segment_on(t, self.sample(t), tol)

    def free_segment_on(self, t: np.ndarray, true: np.ndarray,
                        tol=None) -> tuple[_Segment | None, float | None]:
        """:meth:`free_segment` over given samples ``t`` (m,) and ``true`` (m, d)."""
        t0, t1 = float(t[0]), float(t[-1])
        if self.mode == "derivative":
            d_in, d_out = one_sided_derivatives(self.f, np.array([t0, t1]))
            seg = self.segment(t, true, d_out[0], d_in[1], tol)
        else:
            seg = self.segment(t, true, tol=tol)
        bend = np.max(np.abs(true[2:] - 2 * true[1:-1] + true[:-2]), axis=1)
        peak = int(np.argmax(bend))
        if bend[peak] <= KINK_CONCENTRATION * np.median(bend):
            # No sample bends much more than the others: a smooth but fast stretch
            # (splitting at the largest bend would peel off thin slivers one at a time).
            return seg, None
        return seg, float(t[1 + peak])

    def forced_segment(self, t0: float, t1: float) -> _Segment:
        """The segment from t0 to t1 through the true end values, whatever its error
        (a jump cannot be met by any cubic)."""
        seg, _ = self.free_segment(t0, t1, tol=np.inf)
        return seg

    def sample_spans(self, *spans: tuple[float, float]) -> None:
        """Sample the free segments over consecutive ``spans`` ((t0, t1), in order) in
        one call of ``f``, for :meth:`sample` to find: the pieces beside a kink or
        a jump are tried together. Their times stay in order, as ``f`` gets them
        elsewhere."""
        times = [np.linspace(a, b, BISECTION_CHECKS * self.checks + 1) for a, b in spans]
        todo = [t for t in times if t.tobytes() not in self.memo]
        if not todo:
            return
        values = _call(self.f, np.concatenate(todo))
        n = len(todo[0])
        for k, t in enumerate(todo):
            if len(self.memo) >= MEMO_SIZE:
                self.memo.pop(next(iter(self.memo)))
            self.memo[t.tobytes()] = values[k * n:(k + 1) * n]

    def presample(self, t0: float, t1: float) -> None:
        """Sample ``[t0, t1]`` once on the grid :meth:`sweep_within` uses, and remember
        every :data:`SUB_STEPS`-th sample as the free segment's own (its times up to
        rounding): a grid step that fails is most often a fast smooth stretch, whose
        bisection then calls ``f`` once instead of twice."""
        per = BISECTION_CHECKS * self.checks
        dense = self.sample(np.linspace(t0, t1, SUB_STEPS * per + 1))
        key = np.linspace(t0, t1, per + 1).tobytes()
        if key not in self.memo:
            self.memo[key] = dense[::SUB_STEPS]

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
            return [self.forced_segment(t0, t1)]
        if split is None:
            # No sharp bend: a fast but smooth stretch (a kink or jump would bend its
            # samples most, as sub-steps show it if one hides in the curvature).
            return self.sweep_within(t0, t1)
        # The jump search first: it tells a jump from anything else on its second
        # sampling, where the kink search zooms several times before a jump shows
        # (and no kink split fits across a jump).
        best = self.jump_split(t0, t1)
        if best is None:
            best = self.kink_split(t0, t1)
        if best is not None:
            return best
        lo, hi = t0 + self.min_width, t1 - self.min_width
        if not lo <= split <= hi:
            split = 0.5 * (t0 + t1)
        return self.bisect(t0, split) + self.bisect(split, t1)

    def sweep_within(self, t0: float, t1: float) -> list[_Segment]:
        """Segments covering a smooth ``[t0, t1]`` that no single segment meets: the
        greedy reach again, on :data:`SUB_STEPS` sub-steps (halving instead leaves
        each half far inside the tolerance, so about twice the keys)."""
        # One sampling serves every try: on a grid SUB_STEPS times finer than a free
        # segment's, the try from sub-step i to j takes every (j − i)-th sample, which
        # are its own BISECTION_CHECKS · checks + 1 samples (up to rounding). Each
        # call of f may be a scene evaluation, so one call beats up to 36; and the
        # tries from one sub-step are fitted together, the furthest that fits kept.
        per = BISECTION_CHECKS * self.checks
        dense_t = np.linspace(t0, t1, SUB_STEPS * per + 1)
        dense = self.sample(dense_t)
        if self.mode == "derivative":
            d_in, d_out = one_sided_derivatives(self.f, dense_t[::per])
        segments: list[_Segment] = []
        i = 0
        while i < SUB_STEPS:
            # Every reach from sub-step i, furthest first (the whole step from 0 is
            # known to fail), each on its own every (reach − i)-th dense sample.
            reach = np.arange(SUB_STEPS - (i == 0), i, -1)
            index = i * per + (reach - i)[:, None] * np.arange(per + 1)  # (tries, per + 1)
            flat = index.ravel()
            d0 = d1 = None
            if self.mode == "derivative":
                d0, d1 = np.repeat(d_out[i:i + 1], len(reach), axis=0), d_in[reach]
            ok, b0, a1, _ = _fit_rows(dense_t[flat], dense[flat],
                                      np.arange(len(reach)) * (per + 1),
                                      np.full(len(reach), per + 1),
                                      np.full(len(reach), self.tol), self.mode, self.error,
                                      d0, d1)
            if ok.any():
                r = int(np.argmax(ok))  # the furthest reach that fits
                lo, hi = index[r, 0], index[r, -1]
                segments.append(_Segment(float(dense_t[lo]), float(dense_t[hi]), dense[lo],
                                         dense[hi], b0[r], a1[r]))
                i = int(reach[r])
            else:
                segments += self.bisect(float(dense_t[i * per]), float(dense_t[(i + 1) * per]))
                i += 1
        return segments

    def kink_split(self, t0: float, t1: float) -> list[_Segment] | None:
        """Two segments meeting at a kink of ``f`` inside ``(t0, t1)``, if both then fit.

        For a kink at p between samples t_i < p < t_{i+1} (spacing h, slope jump
        J) the second differences there are J·(t_{i+1} − p) and J·(p − t_i), so
        their ratio places p; zooming in around the estimate a few times pins it
        to rounding level even when the pieces on either side are curved.
        """
        lo, hi = t0, t1
        p = None
        for zoom in range(KINK_ZOOMS):
            density = 1 if zoom == 0 else KINK_ZOOM_DENSITY
            t = np.linspace(lo, hi, density * BISECTION_CHECKS * self.checks + 1)
            y = self.sample(t)
            bend = y[2:] - 2 * y[1:-1] + y[:-2]  # (m - 2, d), bend[k] is at sample k + 1
            size = np.max(np.abs(bend), axis=1)
            k = int(np.argmax(size))
            comp = int(np.argmax(np.abs(bend[k])))
            # The kink lies between the peak sample and its larger neighbour.
            left_k = k - 1 if k > 0 and (k == len(size) - 1 or size[k - 1] > size[k + 1]) else k
            b_a, b_b = bend[left_k, comp], bend[min(left_k + 1, len(size) - 1), comp]
            # A kink right on a sample leaves rounding noise of either sign beside it:
            # that is no jump (whose bends flip sign at full size).
            noise = KINK_NOISE * max(abs(b_a), abs(b_b))
            b_a, b_b = (0.0 if abs(b) <= noise else b for b in (b_a, b_b))
            if left_k + 1 >= len(size) or b_a * b_b < 0 or b_a + b_b == 0:
                return None  # no single kink (a jump flips the sign of the bends)
            h = t[1] - t[0]
            p = t[left_k + 1] + h * b_b / (b_a + b_b)
            lo, hi = max(t0, p - 2 * h), min(t1, p + 2 * h)
        if p is None or not t0 + self.min_width <= p <= t1 - self.min_width:
            return None
        self.sample_spans((t0, p), (p, t1))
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
            steps = np.max(np.abs(np.diff(self.sample(t), axis=0)), axis=1)
            k = int(np.argmax(steps))
            first = steps[k] if first is None else first
            if steps[k] < 0.5 * first:
                return None  # the step shrinks with the spacing: steep, not a jump
            lo, hi = t[k], t[k + 1]
        p = hi  # the first time that has the value after the jump (to 1e-9 frame)
        if not t0 + 2 * self.min_width <= p <= t1 - self.min_width:
            return None
        self.sample_spans((t0, p - self.min_width), (p - self.min_width, p), (p, t1))
        left, _ = self.free_segment(t0, p - self.min_width)
        right, _ = self.free_segment(p, t1)
        if left is None or right is None:
            return None
        return [left, self.forced_segment(p - self.min_width, p), right]

    def keys(self) -> Keys:
        segments = self.segments
        frames = np.array([s.t0 for s in segments] + [segments[-1].t1])
        values = np.array([s.v0 for s in segments] + [segments[-1].v1])
        out_t = np.array([s.b0 for s in segments] + [segments[-1].a1])
        in_t = np.array([segments[0].b0] + [s.a1 for s in segments])
        return Keys(frames, values, in_t, out_t)


# ----------------------------------------------------------------------------
# The greedy sweep, many functions in lockstep
# ----------------------------------------------------------------------------

# What a function's sweep does next: test the first grid step from its current
# key, or search for the furthest reach from it.
_FIRST, _SEARCH, _DONE = 0, 1, 2
# The sweep predicts how far a segment reaches from the error of one it tried:
# a cubic fitted to a smooth function errs like the 4th power of its length.
ERROR_ORDER = 4.0
# Growth of the reach per try while no try has failed yet, and its first guess
# from the single grid step every key starts with.
GROWTH = (1.05, 3.0)
FIRST_GROWTH = 8.0
# Prediction aims this much short of the predicted reach (a miss costs a try).
AIM = 0.98
# The search ends when the bracket between the furthest fitting and the
# nearest failing reach is within this share of the reach (or one grid step),
# or after this many tries.
SETTLE_SHARE = 1.0 / 16.0
MAX_TRIES = 16
# A failing try that errs by more than this many tolerances past a fitting one
# crossed something no cubic follows (a kink, a jump, a sudden change): the
# bracket is then halved, not predicted, down to one grid step, so the key
# lands right before it as the exhaustive search would place it.
HARD_MISS = 4.0


def _sweep(fitters: list[_Fitter]) -> None:
    """Place every fitter's keys (into ``fitter.segments``), all sweeps in lockstep.

    From key ``i`` each fitter first tests the single grid step to ``i + 1``
    (one that cannot be met is bisected), then searches for the furthest
    candidate whose segment fits: every try predicts the reach from the error
    of the last one (errors grow like the 4th power of the length), growing
    while tries fit and narrowing the bracket once one fails, until the bracket
    is within 1/16 of the reach. Every segment kept was tested against every
    check sample; the prediction only saves tries. Each round proposes one
    segment per unfinished fitter and fits all of them at once.
    """
    mode, error, checks, _ = fitters[0].group()
    n = len(fitters)
    sizes = np.array([len(f.times) for f in fitters])
    offset = np.concatenate([[0], np.cumsum(sizes)[:-1]])  # of each fitter's samples
    times = np.concatenate([f.times for f in fitters])
    values = np.concatenate([f.values for f in fitters])
    tol = np.array([f.tol for f in fitters])
    last = np.array([len(f.cand) - 1 for f in fitters])
    if mode == "derivative":
        cand_offset = np.concatenate([[0], np.cumsum(last + 1)[:-1]])
        d_in = np.concatenate([f.d_in for f in fitters])
        d_out = np.concatenate([f.d_out for f in fitters])
    i = np.zeros(n, dtype=np.int64)         # the current key (candidate index)
    good = np.zeros(n, dtype=np.int64)      # furthest reach known to fit
    bad = np.zeros(n, dtype=np.int64)       # nearest reach known to fail (0: none yet)
    proposal = np.zeros(n, dtype=np.int64)  # the next reach to try
    tries = np.zeros(n, dtype=np.int64)
    previous = np.zeros(n, dtype=np.int64)  # length of the fitter's last segment
    miss = np.zeros(n)                      # error of the nearest failing try, in tolerances
    phase = np.where(last > 0, _FIRST, _DONE)
    good_b0 = np.zeros((n, values.shape[1]))
    good_a1 = np.zeros_like(good_b0)
    def advance(act, first, j, ok, b0, a1, worst) -> None:
        """Book one try per fitter in ``act`` and choose its next one."""
        i_a = i[act]
        good[act[ok]] = j[ok]
        good_b0[act[ok]], good_a1[act[ok]] = b0[ok], a1[ok]
        bad[act[~ok & ~first]] = j[~ok & ~first]
        miss[act[~ok & ~first]] = (worst / tol[act])[~ok & ~first]
        tries[act] += 1
        for r in np.nonzero(first & ~ok)[0]:  # a grid step that cannot be met: bisect it
            fitter, k = fitters[act[r]], i_a[r]
            try:
                fitter.presample(fitter.cand[k], fitter.cand[k + 1])
                fitter.segments += fitter.bisect(fitter.cand[k], fitter.cand[k + 1])
            except NonFiniteError as err:
                err.fitter = fitter
                raise
        i[act[first & ~ok]] += 1
        # The next reach, predicted from this try's error.
        g, b, lst = good[act] - i_a, bad[act] - i_a, last[act] - i_a
        ratio = (tol[act] / worst) ** (1.0 / ERROR_ORDER)
        ratio = np.where(np.isfinite(ratio), ratio, GROWTH[1])
        tried = j - i_a
        grow = np.where(first, np.minimum(ratio, FIRST_GROWTH), np.clip(ratio, *GROWTH))
        if_open = np.where(first & (previous[act] > 0), previous[act],
                           np.ceil(tried * np.maximum(grow, 1.0)).astype(np.int64))
        gap = b - g
        hard = ~(miss[act] <= HARD_MISS)
        margin = np.maximum(1, gap // 8)
        aimed = np.floor(tried * ratio * AIM).astype(np.int64)
        if_bracket = np.where(hard, g + gap // 2, np.clip(aimed, g + margin, b - margin))
        bracketed = ~first & (bad[act] > i_a)
        reach = np.where(bracketed, if_bracket, np.minimum(if_open, lst))
        close = gap <= np.where(hard, 1, np.maximum(1, g * SETTLE_SHARE))
        settled = ok & (g >= lst)
        settled |= ~first & bracketed & close
        settled |= ~first & (tries[act] >= MAX_TRIES)
        tries[act[first & ok & ~settled]] = 1
        proposal[act] = i_a + np.maximum(reach, 1)
        nxt = np.where(first & ~ok, _FIRST, _SEARCH)
        for r in np.nonzero(settled)[0]:
            p = act[r]
            fitter, k0, k1 = fitters[p], i[p], good[p]
            fitter.segments.append(_Segment(
                float(fitter.cand[k0]), float(fitter.cand[k1]),
                fitter.widen(fitter.values[k0 * checks], True),
                fitter.widen(fitter.values[k1 * checks], True),
                fitter.widen(good_b0[p], False), fitter.widen(good_a1[p], False)))
        previous[act[settled]] = good[act[settled]] - i[act[settled]]
        i[act[settled]] = good[act[settled]]
        tries[act[settled]] = 0
        bad[act[settled]] = 0  # a new key: nothing is known to fail from it yet
        nxt = np.where(settled, _FIRST, nxt)
        phase[act] = np.where(i[act] >= last[act], _DONE, nxt)

    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        while True:
            act = np.nonzero(phase != _DONE)[0]
            if len(act) == 0:
                break
            first = phase[act] == _FIRST
            i_a = i[act]
            j = np.where(first, i_a + 1, proposal[act])
            # A key's grid-step test is usually met, and its first search try is
            # then known (the previous key's reach): try that in the same round
            # too, so each key costs one round less. Whatever the grid step gives,
            # the search goes on exactly as if the tries came one round apart.
            spec = np.nonzero(first & (previous[act] > 0) & (i_a + 1 < last[act]))[0]
            spec_j = i_a[spec] + np.maximum(np.minimum(previous[act[spec]],
                                                       last[act[spec]] - i_a[spec]), 1)
            rows = np.concatenate([act, act[spec]])
            to = np.concatenate([j, spec_j])
            d0 = d1 = None
            if mode == "derivative":
                d0 = d_out[cand_offset[rows] + i[rows]]
                d1 = d_in[cand_offset[rows] + to]
            ok, b0, a1, worst = _fit_ranges(times, values, offset[rows] + i[rows] * checks,
                                            offset[rows] + to * checks, tol[rows], mode, error,
                                            d0, d1)
            n_act = len(act)
            advance(act, first, j, ok[:n_act], b0[:n_act], a1[:n_act], worst[:n_act])
            # The speculative tries of fitters now searching from that same key.
            use = (phase[act[spec]] == _SEARCH) & (i[act[spec]] == i_a[spec]) \
                & (proposal[act[spec]] == spec_j)
            if use.any():
                s_rows = n_act + np.nonzero(use)[0]
                advance(act[spec[use]], np.zeros(int(use.sum()), dtype=bool), spec_j[use],
                        ok[s_rows], b0[s_rows], a1[s_rows], worst[s_rows])


def fit_many(problems: Sequence[FitProblem],
             prepare: Callable[[list[tuple[int, np.ndarray]]], None] | None = None) -> list[Keys]:
    """:func:`fit_keys` for many functions at once (the same guarantees, a fraction
    of the time).

    Functions are sampled a batch at a time (about :data:`BATCH_SAMPLES` check
    samples); within a batch, those with the same mode, error metric, checks
    and dimension are swept together. ``prepare``, if given, is called before a
    batch is sampled with ``(index into problems, check times)`` of each of its
    functions, so that a caller can evaluate them all in one pass first.

    Raises
    ------
    NonFiniteError
        when a function gives a value that is not finite; its ``problem``
        attribute is the index of that function in ``problems``.
    LimitError
        when a range needs more samples than the limit.
    """
    results: list[Keys | None] = [None] * len(problems)
    grids: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}  # most problems share theirs
    k = 0
    while k < len(problems):
        window, held = [], 0
        while k < len(problems) and (not window or held < BATCH_SAMPLES):
            problem = problems[k]
            bp = problem.breakpoints
            grid_key = (problem.start, problem.end, problem.grid, problem.checks,
                        None if bp is None else np.asarray(bp, dtype=np.float64).tobytes())
            if grid_key not in grids:
                grids[grid_key] = check_times(problem)
            cand, times = grids[grid_key]
            window.append((k, cand, times))
            held += len(times)
            k += 1
        if prepare is not None:
            prepare([(index, times) for index, _, times in window])
        groups: dict[tuple, list[tuple[int, _Fitter]]] = {}
        for index, cand, times in window:
            try:
                fitter = _Fitter(problems[index], cand, times)
            except NonFiniteError as err:
                err.problem = index
                raise
            groups.setdefault(fitter.group(), []).append((index, fitter))
        del window
        for members in groups.values():
            try:
                _sweep([fitter for _, fitter in members])
            except NonFiniteError as err:  # a bisection sampled anew: say whose
                err.problem = next(i for i, f in members if f is err.fitter)
                raise
            for index, fitter in members:
                results[index] = fitter.keys()
    return results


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

    Raises
    ------
    NonFiniteError
        ``f`` gave a value that is not a finite number.
    LimitError
        the range needs more than :data:`app.limits.MAX_FRAMES_PER_COMMAND` samples.
    """
    problem = FitProblem(f, start, end, tolerance, error, breakpoints, float(grid), int(checks),
                         tangents, float(min_width))
    return fit_many([problem])[0]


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
