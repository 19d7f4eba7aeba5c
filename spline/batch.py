"""``TrackSet``: many F-curves packed into flat arrays and evaluated together.

All curves' prepared segment arrays (:class:`spline.fcurve.CurvePack`) are
concatenated once; evaluating every curve at one frame, or baking every
curve over many frames, is then a single pass of array work with no Python
loop per track, key or sample.  It runs the same kernel as
:meth:`FCurve.evaluate`, so the values are identical, extrapolation and
cycles included.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from .fcurve import CurvePack, FCurve, evaluate_pack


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
        FCurve objects (or objects with ``.fcurve``, or track dicts).
    """

    def __init__(self, curves: Iterable):
        self.curves: list[FCurve] = [_as_fcurve(c) for c in curves]
        self._packs: list[CurvePack] = [c._prepared() for c in self.curves]
        self._build()

    def _build(self) -> None:
        self._pack = CurvePack.concatenate(self._packs)
        self._all = np.arange(len(self.curves), dtype=np.int64)

    def __len__(self) -> int:
        return len(self.curves)

    def update_curve(self, i: int) -> None:
        """Re-prepare curve ``i`` after an edit (calls its ``update()``) and repack."""
        self.curves[i].update()
        self._packs[i] = self.curves[i]._prepared()
        self._build()

    def rebuild(self) -> None:
        """Re-prepare every curve (after edits to several of them) and repack."""
        self._packs = [c._prepared() for c in self.curves]
        self._build()

    def evaluate_at(self, frame: float) -> np.ndarray:
        """Every curve at one frame.

        Returns
        -------
        ndarray of float64, shape (n_curves,)
        """
        frames = np.full(self._all.shape[0], float(frame))
        return evaluate_pack(self._pack, self._all, frames, one_per_curve=True)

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

    def derivative_at(self, frame: float) -> np.ndarray:
        """d value / d frame of every curve at one frame, shape (n_curves,)."""
        frames = np.full(self._all.shape[0], float(frame))
        return evaluate_pack(self._pack, self._all, frames, derivative=True, one_per_curve=True)
