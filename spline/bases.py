"""Cubic bases in matrix form, exact conversions between them, de Casteljau.

Every cubic segment here is written as

    p(t) = [t³ t² t 1] · M · G,      0 ≤ t ≤ 1,

where ``M`` is a 4×4 basis matrix and ``G`` the segment's geometry: four
points (rows) of any dimension. Geometry rows and matrices of each basis:

* Hermite: p0, p1, v0, v1 (end points, end tangents); ``HERMITE``.
* Bézier: q0, q1, q2, q3 (control points); ``BEZIER``.
* Catmull-Rom: p_{-1}, p0, p1, p2 (four knots, the curve runs p0 → p1);
  ``CATMULL_ROM``.
* cardinal: the same knots; ``cardinal_matrix(tension)``.
* Kochanek–Bartels: the same knots; ``kochanek_bartels_matrix(t, c, b)``.
* uniform cubic B-spline: four de Boor points; ``BSPLINE``.

Shapes used throughout (numpy broadcasting rules apply):

* geometry ``G``: ``(n_seg, 4, dim)`` (a single segment ``(4, dim)`` is accepted
  and treated as ``n_seg = 1``);
* basis matrix ``M``: ``(4, 4)`` shared by all segments, or ``(n_seg, 4, 4)``;
* parameters ``t``: ``(n_t,)`` shared by all segments, or ``(n_seg, n_t)``;
* results of evaluation: ``(n_seg, n_t, dim)``.

Conversions between bases are linear maps on the geometry, written out in
closed form (``hermite_to_bezier``...) so that they are exact up to one
rounding per operation; ``change_of_basis`` gives the general matrix
``M_to⁻¹ · M_from``.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "HERMITE",
    "BEZIER",
    "CATMULL_ROM",
    "BSPLINE",
    "cardinal_matrix",
    "kochanek_bartels_matrix",
    "power_matrix",
    "basis_functions",
    "basis_derivatives",
    "power_coefficients",
    "evaluate",
    "derivative",
    "change_of_basis",
    "convert",
    "hermite_to_bezier",
    "bezier_to_hermite",
    "catmull_rom_to_bezier",
    "catmull_rom_to_hermite",
    "cardinal_to_hermite",
    "cardinal_to_bezier",
    "kochanek_bartels_to_hermite",
    "kochanek_bartels_to_bezier",
    "bspline_to_bezier",
    "bezier_to_bspline",
    "de_casteljau",
    "split_bezier",
    "bezier_hodograph",
    "segment_windows",
]

# ---------------------------------------------------------------------------
# Basis matrices (row vector [t³ t² t 1] on the left)
# ---------------------------------------------------------------------------

HERMITE = np.array(
    [[2.0, -2.0, 1.0, 1.0], [-3.0, 3.0, -2.0, -1.0], [0.0, 0.0, 1.0, 0.0], [1.0, 0.0, 0.0, 0.0]]
)
HERMITE.flags.writeable = False

BEZIER = np.array(
    [[-1.0, 3.0, -3.0, 1.0], [3.0, -6.0, 3.0, 0.0], [-3.0, 3.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]]
)
BEZIER.flags.writeable = False

CATMULL_ROM = 0.5 * np.array(
    [[-1.0, 3.0, -3.0, 1.0], [2.0, -5.0, 4.0, -1.0], [-1.0, 0.0, 1.0, 0.0], [0.0, 2.0, 0.0, 0.0]]
)
CATMULL_ROM.flags.writeable = False

BSPLINE = (
    np.array(
        [[-1.0, 3.0, -3.0, 1.0], [3.0, -6.0, 3.0, 0.0], [-3.0, 0.0, 3.0, 0.0], [1.0, 4.0, 1.0, 0.0]]
    )
    / 6.0
)
BSPLINE.flags.writeable = False


def _hermite_from_knots(start_tangent: np.ndarray, end_tangent: np.ndarray) -> np.ndarray:
    """Matrices K with ``G_hermite = K · G_knots`` for G_knots = (p_{-1}, p0, p1, p2).

    ``start_tangent`` and ``end_tangent`` have shape (..., 4): the weights of
    the four knots in the tangents v0 and v1.
    """
    shape = np.broadcast_shapes(start_tangent.shape, end_tangent.shape)
    k = np.zeros(shape[:-1] + (4, 4))
    k[..., 0, 1] = 1.0
    k[..., 1, 2] = 1.0
    k[..., 2, :] = start_tangent
    k[..., 3, :] = end_tangent
    return k


def cardinal_matrix(tension: float | np.ndarray = 0.5) -> np.ndarray:
    """Basis matrix of the cardinal spline.

    The tangent at each knot is ``tension · (next − previous)``, so
    ``tension = 0.5`` is Catmull-Rom and ``tension = 0`` gives zero tangents.

    Parameters
    ----------
    tension : float or array, shape (n_seg,)

    Returns
    -------
    M : ndarray, shape (4, 4) or (n_seg, 4, 4)
    """
    s = np.asarray(tension, dtype=float)[..., None]
    zero = np.zeros_like(s)
    start = np.concatenate([-s, zero, s, zero], axis=-1)
    end = np.concatenate([zero, -s, zero, s], axis=-1)
    return HERMITE @ _hermite_from_knots(start, end)


def _kb_params(value: float | np.ndarray) -> np.ndarray:
    """Broadcast a Kochanek–Bartels parameter to shape (..., 2): (start knot, end knot)."""
    a = np.asarray(value, dtype=float)
    if a.ndim <= 1:  # scalar or one value per segment: both knots share it
        return np.stack([a, a], axis=-1)
    if a.ndim == 2 and a.shape[1] == 2:
        return a
    raise ValueError(
        f"Kochanek-Bartels parameters must have shape (), (n_seg,) or (n_seg, 2), got {a.shape}"
    )


def _kb_tangent_weights(tension, continuity, bias) -> tuple[np.ndarray, np.ndarray]:
    """Knot weights of the Kochanek–Bartels tangents leaving p0 and arriving at p1.

    Kochanek & Bartels (1984), eqs. 8–9: the outgoing (source) tangent at a knot is
    (1−T)(1+B)(1−C)/2·(p − p_prev) + (1−T)(1−B)(1+C)/2·(p_next − p), the incoming
    (destination) one swaps the roles of (1−C) and (1+C).
    """
    t = _kb_params(tension)
    c = _kb_params(continuity)
    b = _kb_params(bias)
    t, c, b = np.broadcast_arrays(t, c, b)
    # start knot p0 uses the parameters at index 0, the end knot p1 those at index 1
    a0 = (1 - t[..., 0]) * (1 + b[..., 0]) * (1 - c[..., 0]) / 2  # weight of p0 − p_{-1}
    b0 = (1 - t[..., 0]) * (1 - b[..., 0]) * (1 + c[..., 0]) / 2  # weight of p1 − p0
    a1 = (1 - t[..., 1]) * (1 + b[..., 1]) * (1 + c[..., 1]) / 2  # weight of p1 − p0
    b1 = (1 - t[..., 1]) * (1 - b[..., 1]) * (1 - c[..., 1]) / 2  # weight of p2 − p1
    zero = np.zeros_like(a0)
    start = np.stack([-a0, a0 - b0, b0, zero], axis=-1)
    end = np.stack([zero, -a1, a1 - b1, b1], axis=-1)
    return start, end


def kochanek_bartels_matrix(
    tension: float | np.ndarray = 0.0,
    continuity: float | np.ndarray = 0.0,
    bias: float | np.ndarray = 0.0,
) -> np.ndarray:
    """Basis matrix of a Kochanek–Bartels (TCB) segment over knots (p_{-1}, p0, p1, p2).

    Parameters
    ----------
    tension, continuity, bias : float or array, shape (n_seg,) or (n_seg, 2)
        Shape (n_seg, 2) gives separate values for the start knot p0 and the
        end knot p1 of each segment; a scalar or (n_seg,) is shared by both
        knots. T = C = B = 0 is Catmull-Rom.

    Returns
    -------
    M : ndarray, shape (4, 4) or (n_seg, 4, 4)
    """
    start, end = _kb_tangent_weights(tension, continuity, bias)
    return HERMITE @ _hermite_from_knots(start, end)


def power_matrix(t: np.ndarray, order: int = 0) -> np.ndarray:
    """Rows [t³ t² t 1] (or their ``order``-th derivative in t).

    Parameters
    ----------
    t : array, shape (...)
    order : 0, 1, 2 or 3

    Returns
    -------
    T : ndarray, shape (..., 4)
    """
    t = np.asarray(t, dtype=float)
    one = np.ones_like(t)
    zero = np.zeros_like(t)
    if order == 0:
        cols = (t * t * t, t * t, t, one)
    elif order == 1:
        cols = (3 * t * t, 2 * t, one, zero)
    elif order == 2:
        cols = (6 * t, 2 * one, zero, zero)
    elif order == 3:
        cols = (6 * one, zero, zero, zero)
    else:
        raise ValueError(f"derivative order must be 0..3, got {order}")
    return np.stack(cols, axis=-1)


def basis_functions(m: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The four basis functions of matrix ``m`` sampled at ``t``.

    Column j is the weight of geometry row j: p(t) = Σ_j B_j(t) · G_j.

    Parameters
    ----------
    m : array, shape (4, 4) or (n_seg, 4, 4)
    t : array, shape (n_t,) or (n_seg, n_t)

    Returns
    -------
    B : ndarray, shape (n_t, 4) for a single matrix and 1-D ``t``,
        otherwise (n_seg, n_t, 4)
    """
    return power_matrix(t) @ np.asarray(m, dtype=float)


def basis_derivatives(m: np.ndarray, t: np.ndarray, order: int = 1) -> np.ndarray:
    """``order``-th derivatives of the basis functions; shapes as in `basis_functions`."""
    return power_matrix(t, order) @ np.asarray(m, dtype=float)


# ---------------------------------------------------------------------------
# Evaluation in the power basis
# ---------------------------------------------------------------------------


def _as_geometry(g: np.ndarray) -> np.ndarray:
    g = np.asarray(g, dtype=float)
    if g.ndim == 2:
        g = g[None]
    if g.ndim != 3 or g.shape[1] != 4:
        raise ValueError(f"geometry must have shape (n_seg, 4, dim), got {g.shape}")
    return g


def _as_params(t: np.ndarray, n_seg: int) -> np.ndarray:
    """Parameters as (n_seg, n_t): a shared 1-D vector is broadcast to every segment."""
    t = np.asarray(t, dtype=float)
    if t.ndim == 0:
        t = t[None]
    if t.ndim == 1:
        t = np.broadcast_to(t, (n_seg, t.shape[0]))
    if t.ndim != 2 or t.shape[0] != n_seg:
        raise ValueError(f"parameters must have shape (n_t,) or ({n_seg}, n_t), got {t.shape}")
    return t


def power_coefficients(m: np.ndarray, g: np.ndarray) -> np.ndarray:
    """Polynomial coefficients C = M · G, rows for t³, t², t, 1.

    Parameters
    ----------
    m : array, shape (4, 4) or (n_seg, 4, 4)
    g : array, shape (n_seg, 4, dim)

    Returns
    -------
    C : ndarray, shape (n_seg, 4, dim)
    """
    return np.asarray(m, dtype=float) @ _as_geometry(g)


def _horner(c: np.ndarray, t: np.ndarray, order: int) -> np.ndarray:
    """Evaluate power coefficients c (n_seg, 4, dim) at t (n_seg, n_t)."""
    a, b, cc, d = (c[:, i, None, :] for i in range(4))
    s = t[..., None]
    if order == 0:
        return ((a * s + b) * s + cc) * s + d
    if order == 1:
        return (3 * a * s + 2 * b) * s + cc
    if order == 2:
        return 6 * a * s + 2 * b
    if order == 3:
        return np.broadcast_to(6 * a, s.shape[:-1] + (c.shape[-1],)).copy()
    raise ValueError(f"derivative order must be 0..3, got {order}")


def evaluate(m: np.ndarray, g: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Points p(t) = [t³ t² t 1]·M·G of every segment at every parameter.

    Parameters
    ----------
    m : array, shape (4, 4) or (n_seg, 4, 4)
    g : array, shape (n_seg, 4, dim) or (4, dim)
    t : array, shape (n_t,) or (n_seg, n_t)

    Returns
    -------
    p : ndarray, shape (n_seg, n_t, dim)
    """
    c = power_coefficients(m, g)
    return _horner(c, _as_params(t, c.shape[0]), 0)


def derivative(m: np.ndarray, g: np.ndarray, t: np.ndarray, order: int = 1) -> np.ndarray:
    """``order``-th derivative dᵏp/dtᵏ (order 1..3); shapes as in `evaluate`."""
    c = power_coefficients(m, g)
    return _horner(c, _as_params(t, c.shape[0]), order)


# ---------------------------------------------------------------------------
# Conversions between bases
# ---------------------------------------------------------------------------


def change_of_basis(m_from: np.ndarray, m_to: np.ndarray) -> np.ndarray:
    """Matrix A = M_to⁻¹ · M_from with G_to = A · G_from (same curve).

    Parameters
    ----------
    m_from, m_to : array, shape (4, 4) or (n_seg, 4, 4)

    Returns
    -------
    A : ndarray, shape (4, 4) or (n_seg, 4, 4)
    """
    return np.linalg.solve(np.asarray(m_to, dtype=float), np.asarray(m_from, dtype=float))


def convert(g: np.ndarray, m_from: np.ndarray, m_to: np.ndarray) -> np.ndarray:
    """Geometry of the same curves in another basis; shape (n_seg, 4, dim)."""
    return change_of_basis(m_from, m_to) @ _as_geometry(g)


def hermite_to_bezier(g: np.ndarray) -> np.ndarray:
    """Hermite (p0, p1, v0, v1) → Bézier (p0, p0 + v0/3, p1 − v1/3, p1).

    Parameters
    ----------
    g : array, shape (n_seg, 4, dim)

    Returns
    -------
    ndarray, shape (n_seg, 4, dim)
    """
    g = _as_geometry(g)
    p0, p1, v0, v1 = g[:, 0], g[:, 1], g[:, 2], g[:, 3]
    return np.stack([p0, p0 + v0 / 3.0, p1 - v1 / 3.0, p1], axis=1)


def bezier_to_hermite(g: np.ndarray) -> np.ndarray:
    """Bézier (q0..q3) → Hermite (q0, q3, 3(q1 − q0), 3(q3 − q2)); shapes (n_seg, 4, dim)."""
    g = _as_geometry(g)
    q0, q1, q2, q3 = g[:, 0], g[:, 1], g[:, 2], g[:, 3]
    return np.stack([q0, q3, 3.0 * (q1 - q0), 3.0 * (q3 - q2)], axis=1)


def cardinal_to_hermite(g: np.ndarray, tension: float | np.ndarray = 0.5) -> np.ndarray:
    """Cardinal knots (p_{-1}, p0, p1, p2) → Hermite (p0, p1, s(p1 − p_{-1}), s(p2 − p0)).

    Parameters
    ----------
    g : array, shape (n_seg, 4, dim)
    tension : float or array, shape (n_seg,)

    Returns
    -------
    ndarray, shape (n_seg, 4, dim)
    """
    g = _as_geometry(g)
    s = np.asarray(tension, dtype=float)[..., None]
    pm, p0, p1, p2 = g[:, 0], g[:, 1], g[:, 2], g[:, 3]
    return np.stack([p0, p1, s * (p1 - pm), s * (p2 - p0)], axis=1)


def cardinal_to_bezier(g: np.ndarray, tension: float | np.ndarray = 0.5) -> np.ndarray:
    """Cardinal knots → Bézier (p0, p0 + s(p1 − p_{-1})/3, p1 − s(p2 − p0)/3, p1)."""
    return hermite_to_bezier(cardinal_to_hermite(g, tension))


def catmull_rom_to_hermite(g: np.ndarray) -> np.ndarray:
    """Catmull-Rom knots → Hermite; the cardinal spline with tension 0.5."""
    return cardinal_to_hermite(g, 0.5)


def catmull_rom_to_bezier(g: np.ndarray) -> np.ndarray:
    """Catmull-Rom knots (p_{-1}, p0, p1, p2) → Bézier.

    The result is (p0, p0 + (p1 − p_{-1})/6, p1 − (p2 − p0)/6, p1), shape (n_seg, 4, dim).
    """
    g = _as_geometry(g)
    pm, p0, p1, p2 = g[:, 0], g[:, 1], g[:, 2], g[:, 3]
    return np.stack([p0, p0 + (p1 - pm) / 6.0, p1 - (p2 - p0) / 6.0, p1], axis=1)


def kochanek_bartels_to_hermite(
    g: np.ndarray,
    tension: float | np.ndarray = 0.0,
    continuity: float | np.ndarray = 0.0,
    bias: float | np.ndarray = 0.0,
) -> np.ndarray:
    """Kochanek–Bartels knots (p_{-1}, p0, p1, p2) → Hermite (p0, p1, v0, v1).

    Parameters are shaped as in `kochanek_bartels_matrix`; ``g`` is (n_seg, 4, dim).
    """
    g = _as_geometry(g)
    start, end = _kb_tangent_weights(tension, continuity, bias)
    v0 = np.einsum("...k,...kd->...d", start, g)
    v1 = np.einsum("...k,...kd->...d", end, g)
    return np.stack([g[:, 1], g[:, 2], v0, v1], axis=1)


def kochanek_bartels_to_bezier(
    g: np.ndarray,
    tension: float | np.ndarray = 0.0,
    continuity: float | np.ndarray = 0.0,
    bias: float | np.ndarray = 0.0,
) -> np.ndarray:
    """Kochanek–Bartels knots → Bézier control points; shapes (n_seg, 4, dim)."""
    return hermite_to_bezier(kochanek_bartels_to_hermite(g, tension, continuity, bias))


def bspline_to_bezier(g: np.ndarray) -> np.ndarray:
    """Uniform cubic B-spline (d0..d3) → Bézier.

    q0 = (d0 + 4d1 + d2)/6, q1 = (2d1 + d2)/3, q2 = (d1 + 2d2)/3, q3 = (d1 + 4d2 + d3)/6.
    """
    g = _as_geometry(g)
    d0, d1, d2, d3 = g[:, 0], g[:, 1], g[:, 2], g[:, 3]
    return np.stack(
        [
            (d0 + 4.0 * d1 + d2) / 6.0,
            (2.0 * d1 + d2) / 3.0,
            (d1 + 2.0 * d2) / 3.0,
            (d1 + 4.0 * d2 + d3) / 6.0,
        ],
        axis=1,
    )


def bezier_to_bspline(g: np.ndarray) -> np.ndarray:
    """Bézier (q0..q3) → uniform cubic B-spline de Boor points (inverse of `bspline_to_bezier`).

    d1 = 2q1 − q2, d2 = 2q2 − q1, d0 = 6q0 − 4d1 − d2, d3 = 6q3 − 4d2 − d1.
    """
    g = _as_geometry(g)
    q0, q1, q2, q3 = g[:, 0], g[:, 1], g[:, 2], g[:, 3]
    d1 = 2.0 * q1 - q2
    d2 = 2.0 * q2 - q1
    return np.stack([6.0 * q0 - 4.0 * d1 - d2, d1, d2, 6.0 * q3 - 4.0 * d2 - d1], axis=1)


# ---------------------------------------------------------------------------
# De Casteljau
# ---------------------------------------------------------------------------


def _lerp(a: np.ndarray, b: np.ndarray, t: np.ndarray) -> np.ndarray:
    return a + (b - a) * t


def de_casteljau(g: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Bézier points by repeated linear interpolation (numerically stable, no matrix).

    Parameters
    ----------
    g : array, shape (n_seg, 4, dim) Bézier control points
    t : array, shape (n_t,) or (n_seg, n_t)

    Returns
    -------
    p : ndarray, shape (n_seg, n_t, dim)
    """
    g = _as_geometry(g)
    s = _as_params(t, g.shape[0])[..., None]
    q = [g[:, i, None, :] for i in range(4)]
    for level in range(3, 0, -1):
        q = [_lerp(q[i], q[i + 1], s) for i in range(level)]
    return np.broadcast_to(q[0], s.shape[:-1] + (g.shape[-1],)).copy()


def split_bezier(g: np.ndarray, t: float | np.ndarray = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """Split Bézier segments at ``t`` into their left and right parts (de Casteljau).

    Parameters
    ----------
    g : array, shape (n_seg, 4, dim)
    t : float or array, shape (n_seg,)

    Returns
    -------
    left, right : ndarray, shape (n_seg, 4, dim)
        ``left`` covers [0, t] and ``right`` covers [t, 1], each reparametrised to [0, 1].
    """
    g = _as_geometry(g)
    s = np.broadcast_to(np.asarray(t, dtype=float), (g.shape[0],))[:, None]
    q0, q1, q2, q3 = g[:, 0], g[:, 1], g[:, 2], g[:, 3]
    a, b, c = _lerp(q0, q1, s), _lerp(q1, q2, s), _lerp(q2, q3, s)
    ab, bc = _lerp(a, b, s), _lerp(b, c, s)
    mid = _lerp(ab, bc, s)
    return np.stack([q0, a, ab, mid], axis=1), np.stack([mid, bc, c, q3], axis=1)


def bezier_hodograph(g: np.ndarray) -> np.ndarray:
    """Control points of the derivative curve p'(t), a quadratic Bézier: 3(q_{i+1} − q_i).

    Parameters
    ----------
    g : array, shape (n_seg, 4, dim)

    Returns
    -------
    ndarray, shape (n_seg, 3, dim)
    """
    g = _as_geometry(g)
    return 3.0 * np.diff(g, axis=1)


# ---------------------------------------------------------------------------
# Knot sequences → per-segment geometry
# ---------------------------------------------------------------------------


def segment_windows(points: np.ndarray, closed: bool = False) -> np.ndarray:
    """Four-knot windows (p_{i-1}, p_i, p_{i+1}, p_{i+2}) for every segment of a knot sequence.

    Open sequences get a phantom knot mirrored through each end point
    (p_{-1} = 2p_0 − p_1), so the end tangent follows the first/last chord.
    Closed sequences wrap around and have as many segments as knots.

    Parameters
    ----------
    points : array, shape (n_knots, dim), n_knots ≥ 2
    closed : bool

    Returns
    -------
    windows : ndarray, shape (n_seg, 4, dim), n_seg = n_knots − 1 (open) or n_knots (closed)
    """
    p = np.asarray(points, dtype=float)
    n = p.shape[0]
    if n < 2:
        raise ValueError(f"a knot sequence needs at least 2 knots, got {n}")
    if closed:
        idx = (np.arange(n)[:, None] + np.arange(-1, 3)[None, :]) % n
        return p[idx]
    ext = np.concatenate([2.0 * p[:1] - p[1:2], p, 2.0 * p[-1:] - p[-2:-1]], axis=0)
    idx = np.arange(n - 1)[:, None] + np.arange(4)[None, :]
    return ext[idx]
