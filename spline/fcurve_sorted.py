"""The sorted-frames kernel: one curve at many non-decreasing frames.

:meth:`spline.fcurve.FCurve.evaluate` takes this path for long sorted frame
arrays of a curve without cycles (plots, bakes).  It gives the values of
:func:`spline.fcurve_kernels.evaluate_pack` to the bit.  Dense samples of cubic
Bézier segments go through :class:`_PieceKernel`, a certified inverse of x(t)
that needs no cube root (see the section below); sparse ones through
:class:`_CardanoKernel`, Blender's closed form with the general path's float32 /
double operations in the same order; everything else, and the samples the
kernels leave, through the general kernel's segment code.
"""

from __future__ import annotations

from functools import partial
from math import comb

import numpy as np

from .curve_pack import K_BEZIER, S_CUBIC, S_LINEAR, CurvePack
from .fcurve_kernels import _EXACT_THRESHOLD, _ROOT_HI, _ROOT_LO, _evaluate_inner, _quiet

_F32 = np.float32

_CHUNK = 1 << 15  # samples per pass of the sorted path: the temporaries stay in cache
_MIN_SAMPLES_PER_PIECE = 4  # below this the inverse table costs more than it saves


@_quiet
def evaluate_sorted(pack: CurvePack, frames: np.ndarray, closed_form: bool = False) -> np.ndarray:
    """Values of a one-curve pack without cycles at sorted frames, same result as evaluate_pack.

    Sortedness turns the searches around: the extrapolated samples are a
    prefix and a suffix, each segment's samples a contiguous run, so the
    per-segment constants are repeated rather than gathered, and the work
    goes in cache-sized chunks through preallocated buffers.

    Parameters
    ----------
    pack : CurvePack
        One curve with keys and no cycle modes.
    frames : ndarray of float, shape (m,)
        Non-decreasing frames.
    closed_form : bool
        Solve every cubic with Blender's closed form, without the inverse table
        (the same values; the reference that benchmarks compare with).

    Returns
    -------
    ndarray of float64, shape (m,)
    """
    t32 = frames.astype(_F32)  # rounding keeps the order
    out = np.empty(t32.shape, dtype=np.float64)
    x0f, x1f = pack.x0f[0], pack.x1f[0]
    i_left = int(np.searchsorted(t32, x0f, side="right"))
    i_right = max(int(np.searchsorted(t32, x1f, side="left")), i_left)
    out[:i_left] = pack.y0f[0] - pack.lslope[0] * (x0f - t32[:i_left])
    out[i_right:] = pack.y1f[0] - pack.rslope[0] * (x1f - t32[i_right:])
    inner = t32[i_left:i_right]
    if inner.size:
        res = out[i_left:i_right]
        starts = np.searchsorted(inner, pack.kxf, side="left")  # first sample of each segment
        starts[0] = 0
        n_seg = pack.kxf.shape[0] - 1
        if not closed_form and _table_pays(pack, inner.size, n_seg):
            _run_pieces(pack, starts, inner, res)
        else:  # too few samples to pay for the table: Blender's closed form
            _run_cardano(pack, starts, inner, res)
        _snap_sorted(pack, inner, res)
    return out


def _table_pays(pack, n_inner, n_seg):
    """Whether to solve through the inverse table: dense samples, and not the first time.

    Building the table costs about a dense evaluation's worth of array work, so
    a curve sampled densely once keeps Blender's closed form; from the second
    dense evaluation of the same (unchanged) pack on, the table is built and kept.
    """
    if n_inner < _MIN_SAMPLES_PER_PIECE * _PIECES * n_seg:
        return False
    if _TABLE_KEY in pack.cache:
        return True
    seen = pack.cache.get(_DENSE_KEY, 0)
    pack.cache[_DENSE_KEY] = seen + 1
    return seen >= 1


def _chunks(starts, n):
    """Per chunk of samples: its runs ``k0 .. k1-1`` of ``starts``, their sizes, its bounds."""
    run_starts = starts[:-1]
    for a in range(0, n, _CHUNK):
        b = min(a + _CHUNK, n)
        k0 = int(np.searchsorted(run_starts, a, side="right")) - 1
        k1 = int(np.searchsorted(run_starts, b - 1, side="right"))
        counts = np.diff(np.concatenate([[a], np.clip(starts[k0 + 1:k1], a, b), [b]]))
        yield k0, k1, counts, a, b


def _run(kernel_run, fast, seg_of_run, starts, inner, res, pack):
    """Chunks through a kernel; samples of runs not ``fast`` and those it leaves: exact path.

    The left samples of all chunks go through the general path in one call.
    """
    left_idx, left_seg = [], []
    for k0, k1, counts, a, b in _chunks(starts, inner.size):
        fast_run = fast[k0:k1]
        if fast_run.all():
            rest = kernel_run(k0, k1, counts, inner[a:b], res[a:b])
        elif counts[fast_run].sum() * 2 > b - a:  # mostly fast: the kernel, then the rest
            rest = kernel_run(k0, k1, counts, inner[a:b], res[a:b],
                              np.repeat(~fast_run, counts))
        else:
            rest = np.ones(b - a, dtype=bool)
        if rest is not None:  # samples of other kinds or branches: the general path
            left_idx.append(a + np.flatnonzero(rest))
            left_seg.append(np.repeat(seg_of_run[k0:k1], counts)[rest])
    if left_idx:
        idx = np.concatenate(left_idx)
        res[idx] = _evaluate_inner(pack, np.concatenate(left_seg), inner[idx], False)


def _run_cardano(pack, starts, inner, res):
    """Segment runs through Blender's closed form (:class:`_CardanoKernel`)."""
    kernel = _CardanoKernel(min(_CHUNK, inner.size))
    n_seg = pack.kxf.shape[0] - 1
    _run(partial(kernel.run, pack), pack.derived("sorted_fast"), np.arange(n_seg), starts,
         inner, res, pack)


def _run_pieces(pack, starts, inner, res):
    """Piece runs through the certified inverse (:class:`_PieceKernel`).

    Per chunk of samples the pieces are a contiguous range of the table (empty
    pieces included: ``np.repeat`` skips them), so a chunk costs two
    ``np.repeat`` calls on slices of the table and its arithmetic; the samples
    per piece and chunk are found for all chunks at once (:class:`_ChunkRuns`).
    The samples the kernel leaves (uncertifiable pieces, rounding ties) go
    through the general path in one call.
    """
    table = _InverseTable.of(pack)
    n = inner.size
    runs = _ChunkRuns(_piece_starts(table, starts, inner), table.ok, n)
    kernel = _PieceKernel(min(_CHUNK, n))
    left = []
    for k, (p0, p1, r0, r1, bad) in enumerate(runs):
        a, b = k * _CHUNK, min((k + 1) * _CHUNK, n)
        if bad * 2 > b - a:  # mostly uncertifiable pieces: all to the general path
            left.append(np.arange(a, b))
            continue
        counts = runs.counts[r0:r1]
        skip = np.repeat(~table.ok[p0:p1], counts) if bad else None
        rest = kernel.run(table, p0, p1, counts, inner[a:b], res[a:b], skip)
        if rest is not None:
            left.append(a + np.flatnonzero(rest))
    if left:
        idx = np.concatenate(left)
        seg = np.searchsorted(starts, idx, side="right") - 1  # starts[0] = 0
        res[idx] = _evaluate_inner(pack, seg, inner[idx], False)


class _ChunkRuns:
    """The pieces of each chunk of samples and their sample counts, for all chunks at once.

    The chunks' bounds are inserted among the pieces' first samples; the gaps
    of that merged list are the counts, chunk after chunk.  Iterating gives,
    per chunk: its pieces ``p0 .. p1-1``, its slice ``r0 .. r1-1`` of
    ``counts`` and its number of samples in uncertifiable pieces.
    """

    def __init__(self, pstart, ok, n):
        bounds = np.arange(0, n + 1, _CHUNK)
        if bounds[-1] != n:
            bounds = np.append(bounds, n)
        ps = pstart[:-1]  # pstart[0] = 0, each chunk starts inside a piece
        ins = np.searchsorted(ps, bounds, side="right")
        merged = np.insert(ps, ins, bounds)
        self.counts = np.diff(merged)
        first_run = ins + np.arange(bounds.size)  # where each chunk bound landed
        self.p0 = ins[:-1] - 1
        self.p1 = ins[1:]
        self.r0 = first_run[:-1]
        self.r1 = first_run[1:]
        # the piece of every run of chunk k is its index minus k + 1 (the bounds before it),
        # to count the samples of uncertifiable pieces per chunk
        r = np.arange(self.r0[0], self.r1[-1])
        piece = r - np.repeat(np.arange(self.p0.size), self.r1 - self.r0) - 1
        bad_count = np.where(ok[piece], 0, self.counts[r])
        bad = np.concatenate([[0], np.cumsum(bad_count)])
        self.bad = bad[self.r1 - self.r0[0]] - bad[self.r0 - self.r0[0]]

    def __iter__(self):
        return zip(self.p0.tolist(), self.p1.tolist(), self.r0.tolist(), self.r1.tolist(),
                   self.bad.tolist(), strict=True)


def _piece_starts(table, starts, inner):
    """First sample of each piece (and ``inner.size`` at the end), non-decreasing.

    Each piece's first sample is searched inside its segment's run (the
    segment is Blender's choice).  Frames are often evenly spaced (plots,
    bakes), so each start is first guessed by interpolation in the run and
    checked against its two neighbouring samples; only the guesses that miss
    (uneven frames, or a float32 frame rounded past the piece's start) are
    searched.
    """
    n = inner.size
    lo = starts[table.seg]
    hi = starts[table.seg + 1]
    x = table.x32
    first = inner[np.minimum(lo, n - 1)].astype(np.float64)
    last = inner[np.clip(hi - 1, 0, n - 1)].astype(np.float64)
    with np.errstate(all="ignore"):
        frac = (x - first) / (last - first)
    frac = np.where(np.isfinite(frac), frac, 0.0)
    g = np.clip(lo + np.ceil(np.clip(frac, 0.0, 1.0) * (hi - 1 - lo)).astype(np.int64), lo, hi)
    good = (((g == lo) | (inner[np.maximum(g - 1, 0)] < x))
            & ((g == hi) | (inner[np.minimum(g, n - 1)] >= x)))
    miss = np.flatnonzero(~good)
    if miss.size:
        found = np.searchsorted(inner, x[miss], side="left")
        g[miss] = np.clip(found, lo[miss], hi[miss])
    g[::_PIECES] = starts[:-1]
    return np.append(g, n)


class _CardanoKernel:
    """Bézier samples of cubic-class segments, sorted, through reused buffers.

    The arithmetic of :func:`spline.fcurve_kernels._cubic_roots` (one-real-root
    branch) and :func:`spline.fcurve_kernels._bezier_value`, operation for
    operation, so the bits are those of the general path; the per-segment
    constants are repeated over each segment's run of samples instead of
    gathered, and the temporaries live in buffers allocated once per
    evaluation.
    """

    def __init__(self, size):
        self._f64 = [np.empty(size) for _ in range(3)]
        self._f32 = [np.empty(size, dtype=_F32) for _ in range(3)]

    def run(self, pack, k0, k1, counts, t32, out, skip=None):
        """Samples of segments ``k0 .. k1-1`` (``counts`` each) at ``t32`` into ``out``.

        Returns None when every sample is done, else a boolean mask of the
        samples left for the general path: those in ``skip`` and those that
        need another branch of the solve (no single real root, or a root
        outside Blender's window).
        """
        m = t32.shape[0]
        q, d, r = (buf[:m] for buf in self._f64)
        c0, t, tt = (buf[:m] for buf in self._f32)

        def rep(name):
            return np.repeat(getattr(pack, name)[k0:k1], counts)

        np.subtract(rep("bx0"), t32, out=c0)  # float32, as Blender's findzero
        np.copyto(q, c0)
        q /= rep("cb2")
        q += rep("ckh")
        np.multiply(q, q, out=d)
        d += rep("cp3")
        rest = skip
        # p^3 > 0 makes d > 0 for every sample (x(t) increasing everywhere); else a
        # reduction first, the mask only when needed
        if not (pack.derived("one_root")[k0:k1].all() or d.min() > 0.0):
            other = ~(d > 0.0)
            rest = other if rest is None else rest | other
            d[other] = 1.0  # any single-root value; those samples are redone
        np.sqrt(d, out=d)
        np.subtract(d, q, out=r)
        np.cbrt(r, out=r)
        d += q
        np.cbrt(d, out=d)
        r -= d
        r -= rep("ca")
        np.copyto(t, r, casting="same_kind")
        lo, hi = _F32(_ROOT_LO), _F32(_ROOT_HI)
        if not (t.min() >= lo and t.max() <= hi):
            other = ~((t >= lo) & (t <= hi))
            rest = other if rest is None else rest | other
        # berekeny in float32: ((t b1 + b0) + t^2 b2) + t^3 b3
        v = c0
        np.multiply(t, t, out=tt)
        np.multiply(t, rep("by1"), out=v)
        v += rep("by0")
        t *= tt
        tt *= rep("by2")
        v += tt
        t *= rep("by3")
        np.add(v, t, out=out)  # the float32 sum, stored as float64
        return rest


def _snap_sorted(pack, t32, res):
    """Key snapping for sorted samples: each key's samples within 1e-4 frames are one run."""
    kx = pack.kxf
    wide = _F32(2.0) * _EXACT_THRESHOLD  # a generous window, then Blender's exact test
    lo = np.searchsorted(t32, kx - wide, side="left")
    hi = np.searchsorted(t32, kx + wide, side="right")
    n = hi - lo
    total = int(n.sum())
    if total == 0:
        return
    key = np.repeat(np.arange(kx.shape[0]), n)
    idx = np.arange(total) - np.repeat(np.cumsum(n) - n, n) + np.repeat(lo, n)
    near = np.abs(t32[idx] - pack.kxf[key]) <= _EXACT_THRESHOLD  # Blender's float32 test
    res[idx[near]] = pack.kyf[key[near]]


# --- the cubic-free solve: a certified inverse of x(t) per piece --------------------
#
# np.cbrt costs ~40 multiplies on CPUs without AVX-512, and Blender's solve takes two
# per sample.  Instead each cubic Bézier segment is cut into _PIECES pieces in t, and
# t(frame) is interpolated on each by a polynomial of degree _DEGREE (Horner: a few
# multiplies).  That t is not Blender's bits by itself, so it is certified: the piece's
# interpolation error and the segment's error of Blender's closed form, both measured
# when the table is built and taken with a safety factor, make an interval around the
# true root that holds Blender's double root too.  Where both ends of the interval
# round to the same float32, that float32 is Blender's t (rounding is monotonic); the
# few samples where they do not (a rounding tie, or t near 0) take the exact solve.

_UNIFORM = 32  # pieces of equal t; the first is cut again at 2^-15 .. 2^-5: near t = 0 the
# float32 t is finer than the fit's error, and shorter pieces fit to a smaller error
_BOUNDS = np.concatenate([[0.0], 2.0 ** np.array([-15, -12, -9, -7, -5]),
                          np.arange(2, _UNIFORM + 1) / _UNIFORM])
_PIECES = _BOUNDS.shape[0] - 1  # per segment
_DEGREE = 4
_MAX_PIECE_ERROR = 1e-9  # a piece fitting t worse than this (x'(t) near 0) stays exact
_FIT_SAFETY = 2.0  # the fit's error is measured between all its nodes: its maxima lie there
_CARDANO_SAFETY = 4.0  # Blender's rounding error is noisy, sampled at _CARDANO_TESTS frames
_F64_EPS = float(np.finfo(np.float64).eps)

# Chebyshev points on [0, 1] (in s, the frame across a piece) and the points between them
_NODES = 0.5 - 0.5 * np.cos(np.pi * (np.arange(_DEGREE + 1) + 0.5) / (_DEGREE + 1))
_TESTS = np.concatenate([[0.0], 0.5 * (_NODES[1:] + _NODES[:-1]), [1.0]])
_CARDANO_TESTS = np.linspace(0.0, 1.0, 17)
_TABLE_KEY = "sorted_inverse_table"
_DENSE_KEY = "sorted_dense_evaluations"  # dense evaluations before the table was built


def _poly(c, t):
    """x(t) - x0 in double from the float32 coefficients c = (c1, c2, c3)."""
    return ((c[2] * t + c[1]) * t + c[0]) * t


def _cardano_one_root(q_c0, cb, ck, cp3, ca):
    """Blender's one-real-root solve in double (``_cubic_roots``, d > 0), for the table."""
    q = (q_c0 / cb + ck) * 0.5
    sq = np.sqrt(q * q + cp3)
    u1 = np.cbrt(sq - q)
    u2 = np.cbrt(-q - sq)
    return u1 + u2 - ca, np.abs(u1) + np.abs(u2)


def _newton_root(c, c0, t):
    """The root of c0 + x(t) - x0 polished in double (the reference for the certificate)."""
    for _ in range(3):
        g = c0 + _poly(c, t)
        gp = (3.0 * c[2] * t + 2.0 * c[1]) * t + c[0]
        t = t - g / gp
    return t


def _one_root_pieces(pack, n_seg, dj, h):
    """Per piece: d = q^2 + p^3 > 0 at every frame of the piece, with a margin.

    That is Blender's one-real-root branch (Cardano's formula); q is linear in
    c0 = x0 - frame, so its extremes over a piece are at the piece's ends.  The
    margin keeps sqrt(d) well conditioned; pieces nearer d = 0 stay exact.
    """
    cb2 = pack.cb2[:n_seg, None]
    ckh = pack.ckh[:n_seg, None]
    cp3 = pack.cp3[:n_seg, None]
    qa = -dj * (1.0 - 1e-6) / cb2 + ckh  # c0 = -dj at the piece's start, slightly widened
    qb = -(dj + h) * (1.0 + 1e-6) / cb2 + ckh
    qmin = np.where(qa * qb <= 0.0, 0.0, np.minimum(qa * qa, qb * qb))
    return (cp3 > 0.0) | (0.99 * qmin + cp3 > 0.0)


def _fit_pieces(c):
    """Per segment and piece: coefficients of t(c0), the fit's error, x(t_j) - x0, width.

    The interpolation points are Chebyshev points in s = (x - x_j) / h (h the piece's
    width in frames), their t found by Newton; the error is measured against the
    exact x(t) at the ends and between the nodes, where its maxima lie.
    """
    t0 = _BOUNDS[None, :-1, None]
    width = np.diff(_BOUNDS)[None, :, None]
    x0 = _poly(c, t0)
    h = _poly(c, t0 + width) - x0
    s_nodes = _NODES[None, None, :]
    target = x0 + s_nodes * h
    t_nodes = _newton_root(c, -target, t0 + s_nodes * width)
    vander = np.vander(_NODES, _DEGREE + 1, increasing=True)
    coef_s = np.linalg.solve(vander, (t_nodes - t0).reshape(-1, _DEGREE + 1).T)
    coef_s = coef_s.reshape(_DEGREE + 1, *t_nodes.shape[:2])
    # in v = c0 + dj = -(s h) the k-th coefficient scales by (-1/h)^k, t_j joins the first;
    # then in c0 itself (binomial expansion about the segment's start: t's derivatives are
    # bounded on the segment's scale, so no term is large and nothing cancels)
    inv = -1.0 / h[..., 0]
    in_v = [coef_s[k] * inv ** k for k in range(_DEGREE + 1)]
    in_v[0] = in_v[0] + t0[..., 0]
    dj = x0[..., 0]
    coef = np.stack([sum(in_v[k] * comb(k, m) * dj ** (k - m) for k in range(m, _DEGREE + 1))
                     for m in range(_DEGREE + 1)])
    # the error of the final form, against the exact x(t), at the ends and between the nodes
    tt = t0 + _TESTS[None, None, :] * width
    c0 = -_poly(c, tt)
    fit = coef[_DEGREE][..., None]
    for k in range(_DEGREE - 1, -1, -1):
        fit = fit * c0 + coef[k][..., None]
    fit_err = np.max(np.abs(fit - tt), axis=2)
    return coef, fit_err, x0[..., 0], h[..., 0]


def _cardano_bound(pack, c, n_seg):
    """Per segment: a bound on the distance of Blender's double root from the true one.

    Measured at float32 frames across the segment against the Newton-polished root,
    times a safety factor, plus a floor from the sizes of the terms Blender adds
    (rounding of a, of the cube roots and of q, whose effect grows where x' is small).
    """
    tt = _CARDANO_TESTS[None, None, :]
    kx = pack.kxf[:n_seg].astype(np.float64)[:, None, None]
    f32 = (kx + _poly(c, tt)).astype(_F32)
    c0 = (pack.bx0[:n_seg, None, None] - f32).astype(np.float64)
    blender, size = _cardano_one_root(
        c0, *(a[:n_seg, None, None] for a in (pack.cb, pack.ck, pack.cp3, pack.ca)))
    exact = _newton_root(c, c0, np.broadcast_to(tt, c0.shape))
    err = np.abs(blender - exact)  # NaN where d < 0: those frames are not certified
    measured = np.max(np.where(np.isfinite(err), err, 0.0).reshape(n_seg, -1), axis=1)
    size = np.where(np.isfinite(size), size, 0.0)
    terms = 1.0 + np.abs(pack.ca[:n_seg]) + np.max(size.reshape(n_seg, -1), axis=1)
    slope = np.min(np.abs((3.0 * c[2] * tt + 2.0 * c[1]) * tt + c[0]).reshape(n_seg, -1), axis=1)
    q_term = (np.abs(pack.kxf[1:n_seg + 1] - pack.kxf[:n_seg]).astype(np.float64)
              + np.abs(pack.ck[:n_seg] * pack.cb[:n_seg])) / slope
    return _CARDANO_SAFETY * measured + 64.0 * _F64_EPS * (terms + q_term)


class _InverseTable:
    """Per piece (``_PIECES`` per segment, segment-major): what the certified solve reads.

    ``x32``: start frame of the piece (float32, for the search); ``dj``: x(t_j) - x0;
    ``coef``: (degree + 1, pieces) coefficients of t as a polynomial in c0 = x0 - frame,
    Blender's float32 constant; ``tol``: half-width of the certified interval;
    ``ok``: the piece may be certified (Bézier, x(t) linear or cubic with one real root,
    a good fit);
    ``seg``: segment of the piece; ``bx0, by0..by3``: the segment's coefficients;
    what :class:`_PieceKernel` repeats per sample, stacked: ``hi64`` (degree + 2,
    pieces), the coefficients of the interval's upper end (``coef`` with a widened
    ``tol`` added to the constant) and the interval's width (NaN where not ``ok``),
    and ``f32`` (5, pieces), ``bx0, by0..by3``.
    """

    def __init__(self, pack):
        n_seg = pack.kxf.shape[0] - 1
        segs = np.arange(n_seg)
        c = [getattr(pack, f"bx{j}")[:n_seg].astype(np.float64)[:, None, None]
             for j in (1, 2, 3)]
        with np.errstate(all="ignore"):
            coef, fit_err, dj, h = _fit_pieces(c)
            cardano = _cardano_bound(pack, c, n_seg)
            one_root = _one_root_pieces(pack, n_seg, dj, h)
        tol = _FIT_SAFETY * fit_err + cardano[:, None] + 4.0 * _F64_EPS
        # cubic x(t) where Blender takes Cardano's branch, and x(t) linear in t (Blender
        # divides: the bound above holds it too)
        solver = pack.solver[:n_seg, None]
        kind_ok = (pack.kind[:n_seg, None] == K_BEZIER) & (
            ((solver == S_CUBIC) & one_root) | (solver == S_LINEAR))
        ok = (kind_ok
              & (fit_err < _MAX_PIECE_ERROR) & np.isfinite(tol)
              & np.all(np.isfinite(coef), axis=0))
        self.ok = ok.reshape(-1)
        self.coef = np.where(self.ok, coef.reshape(_DEGREE + 1, -1), 0.0)
        self.tol = np.where(self.ok, tol.reshape(-1), 0.0)
        self.dj = dj.reshape(-1)
        self.seg = np.repeat(segs, _PIECES)
        self.x32 = (pack.kxf[self.seg].astype(np.float64) + self.dj).astype(_F32)
        self.bx0 = pack.bx0[self.seg]
        self.by = [getattr(pack, f"by{k}")[self.seg] for k in range(4)]
        # what the kernel reads, per piece: the coefficients of t + tol' (tol' = tol widened
        # by the rounding of that sum and of the subtraction that gives t - tol') and 2 tol',
        # NaN where a piece may not be certified (NaN != NaN fails the test)
        wide = self.tol + 8.0 * _F64_EPS * (2.0 + np.abs(self.coef[0]))
        self.hi64 = np.vstack([self.coef[0] + wide, self.coef[1:],
                               np.where(self.ok, 2.0 * wide, np.nan)])
        self.f32 = np.vstack([self.bx0, *self.by])

    @classmethod
    def of(cls, pack):
        """The pack's table, built once (the pack's cache is cleared when it changes)."""
        table = pack.cache.get(_TABLE_KEY)
        if table is None:
            table = pack.cache[_TABLE_KEY] = cls(pack)
        return table


class _PieceKernel:
    """Bézier samples through the certified inverse table, sorted, in reused buffers."""

    def __init__(self, size):
        self._f64 = [np.empty(size) for _ in range(2)]
        self._f32 = [np.empty(size, dtype=_F32) for _ in range(3)]
        self._bad = np.empty(size, dtype=bool)

    def run(self, table, p0, p1, counts, t32, out, skip=None):
        """Samples of pieces ``p0 .. p1-1`` (``counts`` each) at ``t32`` into ``out``.

        Returns None when every sample is done, else the mask of the samples left
        for the exact path: those in ``skip`` and those the certificate does not cover.
        """
        m = t32.shape[0]
        v, t = (buf[:m] for buf in self._f64)
        c0, lo, tt = (buf[:m] for buf in self._f32)
        bad = self._bad[:m]
        r64 = np.repeat(table.hi64[:, p0:p1], counts, axis=1)
        bx0, by0, by1, by2, by3 = np.repeat(table.f32[:, p0:p1], counts, axis=1)
        np.subtract(bx0, t32, out=c0)  # float32, as Blender's findzero
        np.copyto(v, c0)
        # Horner in c0 gives the upper end of the certified interval, t + tol
        np.multiply(r64[_DEGREE], v, out=t)
        for k in range(_DEGREE - 1, 0, -1):
            t += r64[k]
            t *= v
        t += r64[0]
        hi = bx0  # the float32 t, in the buffer bx0 is done with
        np.copyto(hi, t, casting="same_kind")
        t -= r64[_DEGREE + 1]  # the lower end, t - tol
        np.copyto(lo, t, casting="same_kind")
        # the certificate: both ends of the interval round to the same float32
        np.not_equal(lo, hi, out=bad)
        rest = skip
        if bad.any():
            rest = bad.copy() if rest is None else rest | bad
        # no window test: the true root of an interior frame is in [0, 1] (x(t) increases),
        # so a certified interval, one float32 wide, rounds into [0, 1], Blender's window
        # berekeny in float32: ((t b1 + b0) + t^2 b2) + t^3 b3
        res = c0
        np.multiply(hi, hi, out=tt)
        np.multiply(hi, by1, out=res)
        res += by0
        hi *= tt
        tt *= by2
        res += tt
        hi *= by3
        np.add(res, hi, out=out)  # the float32 sum, stored as float64
        return rest
