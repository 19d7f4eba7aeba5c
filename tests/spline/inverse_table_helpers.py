"""Helpers for the tests of the sorted kernel's inverse table (:mod:`spline.fcurve_sorted`):
frames drawn inside the pieces of random curves, and the root of x(t) = frame found by
bisection, the reference the table's fit is held to."""

from __future__ import annotations

import numpy as np
from test_vectorized_equivalence import _random_curve

from spline import fcurve_sorted as fs


def pieces_of_random_curves(rng, curves: int, per_curve: int):
    """For each of ``curves`` random 30-key curves (no automatic smoothing): its inverse
    table, ``per_curve`` certifiable pieces drawn (with repeats) and a frame inside each,
    as :func:`frames_in_pieces` gives it: yields ``(table, pieces, c, v)``."""
    for _ in range(curves):
        pack = _random_curve(rng, 30, smoothing="none")._prepared()
        table = fs._InverseTable(pack)
        pieces = rng.choice(np.flatnonzero(table.ok), per_curve)
        yield (table, pieces, *frames_in_pieces(pack, table, pieces, rng))


def frames_in_pieces(pack, table, pieces: np.ndarray, rng) -> tuple[list, np.ndarray]:
    """A float32 frame inside each of ``pieces`` (from t drawn uniformly in the piece).

    Returns ``(c, v)``: the piece's segment's x coefficients c1..c3 (in double) and
    ``v`` = x0 − frame, so that the segment is at the frame where v + x(t) − x0 = 0.
    """
    s = table.seg[pieces]
    lo = fs._BOUNDS[pieces % fs._PIECES]
    hi = fs._BOUNDS[pieces % fs._PIECES + 1]
    c = [getattr(pack, f"bx{j}")[s].astype(np.float64) for j in (1, 2, 3)]
    t_in = lo + rng.random(pieces.shape[0]) * (hi - lo)
    f32 = (pack.kxf[s].astype(np.float64) + fs._poly(c, t_in)).astype(np.float32)
    return c, (pack.bx0[s] - f32).astype(np.float64)


def bisected_root(c: list, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The t with v + c1·t + c2·t² + c3·t³ = 0, by bisection in double on [−0.5, 1.5]
    (x(t) increases on [0, 1]), and the bisection's own resolution there."""
    a, b = np.full(v.shape[0], -0.5), np.full(v.shape[0], 1.5)
    for _ in range(80):
        mid = 0.5 * (a + b)
        above = v + fs._poly(c, mid) > 0
        b = np.where(above, mid, b)
        a = np.where(above, a, mid)
    return 0.5 * (a + b), 1e-15 * (1.0 + np.abs(v))
