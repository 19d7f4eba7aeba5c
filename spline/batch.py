"""``TrackSet``: many F-curves packed into flat arrays and evaluated together.

All curves are prepared into one :class:`spline.fcurve.CurvePack` (the
per-segment arrays of every curve, concatenated), so evaluating every curve
at one frame, or baking every curve over many frames, is one pass of array
work with no Python loop per track, key or sample.  It runs the same kernel
as :meth:`FCurve.evaluate`, so the values are identical, extrapolation and
cycles included.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from .fcurve import CurvePack, FCurve, evaluate_pack, prepare_curves

_PER_CURVE = ("key0", "nkeys", "x0f", "x1f", "y0f", "y1f", "lslope", "rslope", "cyc_before",
              "cyc_after", "cyc_dx", "cyc_dy")


def _segment_kinds(pack: CurvePack) -> frozenset:
    """Kinds of the segments in use (each curve's last key starts none), as prepare_curves."""
    starts = np.ones(pack.kind.shape[0], dtype=bool)
    ends = pack.key0 + pack.nkeys - 1
    starts[ends[pack.nkeys > 0]] = False
    counts = np.bincount(pack.kind[starts].astype(np.intp))
    return frozenset(np.nonzero(counts)[0].tolist())


def _as_fcurve(item) -> FCurve:
    if isinstance(item, FCurve):
        return item
    if hasattr(item, "fcurve"):
        return item.fcurve
    if isinstance(item, dict):
        return FCurve.from_dict(item)
    raise TypeError(f"TrackSet: cannot use {type(item).__name__} as a curve "
                    "(expected FCurve, an object with .fcurve, or a track dict)")


class TrackSet:
    """Several curves evaluated as one.

    Parameters
    ----------
    curves : iterable
        FCurve objects (or objects with ``.fcurve``, or track dicts).  Curves
        whose settings changed since their last ``update()`` are updated.
    """

    def __init__(self, curves: Iterable):
        self.curves: list[FCurve] = [_as_fcurve(c) for c in curves]
        self.rebuild()

    def __len__(self) -> int:
        return len(self.curves)

    def rebuild(self) -> None:
        """Re-pack every curve (after edits to several of them; stale curves are updated)."""
        for c in self.curves:
            if c.is_stale():
                c.update()
        self._pack = prepare_curves(self.curves)
        self._all = np.arange(len(self.curves), dtype=np.int64)

    def update_curve(self, i: int) -> None:
        """Update curve ``i`` after an edit (its ``update()``) and refresh its packed arrays.

        See :meth:`refresh_curve`.
        """
        self.curves[i].update()
        self.refresh_curve(i)

    def refresh_curve(self, i: int) -> None:
        """Refresh curve ``i``'s packed arrays from the curve, already updated.

        The curve's own prepared pack (the one :meth:`FCurve.evaluate` uses) is
        written into the set: when its key count is unchanged, over that
        curve's slices in place; otherwise the set's arrays are spliced around
        it.  Either way the other curves are not prepared again, and the
        result equals a freshly built set.
        """
        fc = self.curves[i]
        one = fc._prepared()
        pack = self._pack
        k0 = int(pack.key0[i])
        n = int(pack.nkeys[i])
        m = int(one.nkeys[0])
        if m == n:
            for name in CurvePack.key_field_names():
                getattr(pack, name)[k0:k0 + n] = getattr(one, name)
        else:
            for name in CurvePack.key_field_names():
                old = getattr(pack, name)
                setattr(pack, name, np.concatenate([old[:k0], getattr(one, name),
                                                    old[k0 + n:]]))
            pack.key0[i + 1:] += m - n
        for name in _PER_CURVE:
            if name != "key0":
                getattr(pack, name)[i] = getattr(one, name)[0]
        pack.kinds_present = _segment_kinds(pack)
        pack.any_cycles = bool(pack.cyc_before.any() or pack.cyc_after.any())
        pack.cache.clear()

    def evaluate_at(self, frame: float) -> np.ndarray:
        """Every curve at one frame.

        Returns
        -------
        ndarray of float64, shape (n_curves,)
        """
        frames = np.full(self._all.shape[0], float(frame))
        return evaluate_pack(self._pack, self._all, frames, one_per_curve=True)

    def derivative_at(self, frame: float) -> np.ndarray:
        """d value / d frame of every curve at one frame, shape (n_curves,)."""
        frames = np.full(self._all.shape[0], float(frame))
        return evaluate_pack(self._pack, self._all, frames, derivative=True, one_per_curve=True)

    def bake(self, frames) -> np.ndarray:
        """Every curve at every frame.

        Parameters
        ----------
        frames : array_like, shape (n_frames,)

        Returns
        -------
        ndarray of float64, shape (n_curves, n_frames)
        """
        f = np.asarray(frames, dtype=np.float64).reshape(-1)
        n = self._all.shape[0]
        c = np.repeat(self._all, f.shape[0])
        t = np.tile(f, n)
        return evaluate_pack(self._pack, c, t).reshape(n, f.shape[0])
