"""The sorted-frames kernel: one curve at many non-decreasing frames.

:meth:`spline.fcurve.FCurve.evaluate` takes this path for long sorted frame
arrays of a curve without cycles (plots, bakes).  It gives the values of
:func:`spline.fcurve_kernels.evaluate_pack` to the bit: the cubic Bézier
samples go through :class:`_CardanoKernel`, the same float32 / double
operations in the same order, and everything else through the general
kernel's segment code.
"""

from __future__ import annotations

import numpy as np

from .curve_pack import CurvePack
from .fcurve_kernels import _EXACT_THRESHOLD, _ROOT_HI, _ROOT_LO, _evaluate_inner, _quiet

_F32 = np.float32

_CHUNK = 1 << 15  # samples per pass of the sorted path: the temporaries stay in cache


@_quiet
def evaluate_sorted(pack: CurvePack, frames: np.ndarray) -> np.ndarray:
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
        starts = np.searchsorted(inner, pack.kxf, side="left")  # first sample of each segment
        starts[0] = 0
        n_seg = pack.kxf.shape[0] - 1
        fast = pack.derived("sorted_fast")
        res = out[i_left:i_right]
        kernel = _CardanoKernel(min(_CHUNK, inner.size))
        seg_starts = starts[:n_seg]
        for a in range(0, inner.size, _CHUNK):
            b = min(a + _CHUNK, inner.size)
            k0 = int(np.searchsorted(seg_starts, a, side="right")) - 1
            k1 = int(np.searchsorted(seg_starts, b - 1, side="right"))
            counts = np.diff(np.concatenate([[a], np.clip(starts[k0 + 1:k1], a, b), [b]]))
            tc = inner[a:b]
            fast_run = fast[k0:k1]
            if fast_run.all():
                rest = kernel.run(pack, k0, k1, counts, tc, res[a:b])
            elif counts[fast_run].sum() * 2 > b - a:  # mostly cubic Bézier: kernel, then the rest
                rest = kernel.run(pack, k0, k1, counts, tc, res[a:b],
                                  np.repeat(~fast_run, counts))
            else:
                rest = slice(None)
            if rest is not None:  # samples of other kinds or branches: the general path
                seg = np.repeat(np.arange(k0, k1), counts)[rest]
                res[a:b][rest] = _evaluate_inner(pack, seg, tc[rest], False)
        _snap_sorted(pack, inner, res)
    return out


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
