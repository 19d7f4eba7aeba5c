"""Cubic bases: invariants, conversions, derivatives, de Casteljau."""

from math import comb

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from spline import bases

RNG = np.random.default_rng(7)
T = np.linspace(0.0, 1.0, 101)
AFFINE_MATRICES = {
    "bezier": bases.BEZIER,
    "bspline": bases.BSPLINE,
    "catmull_rom": bases.CATMULL_ROM,
    "cardinal_0.2": bases.cardinal_matrix(0.2),
    "cardinal_0.9": bases.cardinal_matrix(0.9),
    "kb": bases.kochanek_bartels_matrix(0.3, -0.4, 0.5),
}
ALL_MATRICES = dict(AFFINE_MATRICES, hermite=bases.HERMITE)

finite = st.floats(-100.0, 100.0, allow_nan=False, allow_infinity=False)


def geometry(n_seg=5, dim=3):
    return RNG.uniform(-10.0, 10.0, size=(n_seg, 4, dim))


def bernstein(t):
    """Cubic Bernstein polynomials from their definition, shape (n_t, 4)."""
    t = np.asarray(t)[:, None]
    k = np.arange(4)[None, :]
    binom = np.array([comb(3, i) for i in range(4)])[None, :]
    return binom * t**k * (1.0 - t) ** (3 - k)


def cox_de_boor(i, p, knots, x):
    """B-spline basis N_{i,p}(x) by the Cox–de Boor recursion."""
    if p == 0:
        return np.where((knots[i] <= x) & (x < knots[i + 1]), 1.0, 0.0)
    left = (x - knots[i]) / (knots[i + p] - knots[i]) * cox_de_boor(i, p - 1, knots, x)
    right = (
        (knots[i + p + 1] - x)
        / (knots[i + p + 1] - knots[i + 1])
        * cox_de_boor(i + 1, p - 1, knots, x)
    )
    return left + right


# ---------------------------------------------------------------------------
# basis functions
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(AFFINE_MATRICES))
def test_partition_of_unity(name):
    b = bases.basis_functions(AFFINE_MATRICES[name], T)
    assert b.shape == (len(T), 4)
    np.testing.assert_allclose(b.sum(axis=1), 1.0, rtol=0, atol=1e-14)


def test_hermite_position_weights_sum_to_one():
    b = bases.basis_functions(bases.HERMITE, T)
    np.testing.assert_allclose(b[:, 0] + b[:, 1], 1.0, atol=1e-14)


@pytest.mark.parametrize("m", [bases.BEZIER, bases.BSPLINE], ids=["bezier", "bspline"])
def test_non_negative_on_unit_interval(m):
    b = bases.basis_functions(m, np.linspace(0.0, 1.0, 1001))
    assert b.min() >= -1e-16
    # and really zero only at the ends: interior values are positive
    assert bases.basis_functions(m, np.array([0.5])).min() > 0.0


def test_bezier_basis_is_bernstein():
    np.testing.assert_allclose(bases.basis_functions(bases.BEZIER, T), bernstein(T), atol=1e-15)


def test_bspline_basis_matches_cox_de_boor():
    knots = np.arange(8.0)  # uniform knots; the span [3, 4) sees basis functions 0..3
    x = 3.0 + T[:-1]
    expected = np.stack([cox_de_boor(i, 3, knots, x) for i in range(4)], axis=1)
    np.testing.assert_allclose(bases.basis_functions(bases.BSPLINE, T[:-1]), expected, atol=1e-14)


def test_catmull_rom_basis_is_cardinal_and_kb_at_defaults():
    np.testing.assert_array_equal(bases.cardinal_matrix(0.5), bases.CATMULL_ROM)
    np.testing.assert_allclose(bases.kochanek_bartels_matrix(0, 0, 0), bases.CATMULL_ROM, atol=0)


def test_basis_functions_with_per_segment_parameters():
    t = RNG.uniform(0, 1, size=(3, 7))
    b = bases.basis_functions(bases.BEZIER, t)
    assert b.shape == (3, 7, 4)
    np.testing.assert_allclose(b[1], bernstein(t[1]), atol=1e-15)


def test_basis_derivatives_match_finite_differences():
    h = 1e-6
    t = np.linspace(0.05, 0.95, 19)
    for m in ALL_MATRICES.values():
        fd = (bases.basis_functions(m, t + h) - bases.basis_functions(m, t - h)) / (2 * h)
        np.testing.assert_allclose(bases.basis_derivatives(m, t, 1), fd, atol=1e-8)


# ---------------------------------------------------------------------------
# end-point interpolation
# ---------------------------------------------------------------------------


def test_bezier_interpolates_end_points_with_end_tangents():
    g = geometry()
    p = bases.evaluate(bases.BEZIER, g, [0.0, 1.0])
    np.testing.assert_allclose(p[:, 0], g[:, 0], atol=1e-13)
    np.testing.assert_allclose(p[:, 1], g[:, 3], atol=1e-13)
    d = bases.derivative(bases.BEZIER, g, [0.0, 1.0])
    np.testing.assert_allclose(d[:, 0], 3 * (g[:, 1] - g[:, 0]), atol=1e-12)
    np.testing.assert_allclose(d[:, 1], 3 * (g[:, 3] - g[:, 2]), atol=1e-12)


def test_hermite_interpolates_points_and_tangents():
    g = geometry()
    p = bases.evaluate(bases.HERMITE, g, [0.0, 1.0])
    d = bases.derivative(bases.HERMITE, g, [0.0, 1.0])
    np.testing.assert_allclose(p[:, 0], g[:, 0], atol=1e-13)
    np.testing.assert_allclose(p[:, 1], g[:, 1], atol=1e-13)
    np.testing.assert_allclose(d[:, 0], g[:, 2], atol=1e-13)
    np.testing.assert_allclose(d[:, 1], g[:, 3], atol=1e-13)


def test_cardinal_passes_through_middle_knots_with_scaled_chords():
    g = geometry()
    for s in (0.0, 0.25, 0.5, 1.3):
        m = bases.cardinal_matrix(s)
        p = bases.evaluate(m, g, [0.0, 1.0])
        d = bases.derivative(m, g, [0.0, 1.0])
        np.testing.assert_allclose(p[:, 0], g[:, 1], atol=1e-12)
        np.testing.assert_allclose(p[:, 1], g[:, 2], atol=1e-12)
        np.testing.assert_allclose(d[:, 0], s * (g[:, 2] - g[:, 0]), atol=1e-12)
        np.testing.assert_allclose(d[:, 1], s * (g[:, 3] - g[:, 1]), atol=1e-12)


def test_kochanek_bartels_tangents_follow_the_paper():
    g = geometry(n_seg=4, dim=2)
    tension = np.array([0.0, 0.5, -0.3, 0.2])
    cont = np.array([[0.1, -0.2], [0.0, 0.0], [0.5, 0.5], [-1.0, 1.0]])
    bias = 0.25
    herm = bases.kochanek_bartels_to_hermite(g, tension, cont, bias)
    pm, p0, p1, p2 = g[:, 0], g[:, 1], g[:, 2], g[:, 3]
    t0 = t1 = tension[:, None]
    c0, c1 = cont[:, :1], cont[:, 1:]
    b = bias
    # Kochanek & Bartels 1984: source tangent at p0, destination tangent at p1
    v0 = (1 - t0) * (1 + b) * (1 - c0) / 2 * (p0 - pm) + (1 - t0) * (1 - b) * (1 + c0) / 2 * (
        p1 - p0
    )
    v1 = (1 - t1) * (1 + b) * (1 + c1) / 2 * (p1 - p0) + (1 - t1) * (1 - b) * (1 - c1) / 2 * (
        p2 - p1
    )
    np.testing.assert_allclose(herm[:, 2], v0, atol=1e-12)
    np.testing.assert_allclose(herm[:, 3], v1, atol=1e-12)
    np.testing.assert_allclose(herm[:, 0], p0, atol=0)
    np.testing.assert_allclose(herm[:, 1], p1, atol=0)
    # the matrix form draws the same curve
    m = bases.kochanek_bartels_matrix(tension, cont, bias)
    assert m.shape == (4, 4, 4)
    np.testing.assert_allclose(
        bases.evaluate(m, g, T), bases.evaluate(bases.HERMITE, herm, T), atol=1e-11
    )


def test_kochanek_bartels_full_tension_gives_zero_tangents():
    g = geometry()
    herm = bases.kochanek_bartels_to_hermite(g, tension=1.0, continuity=0.3, bias=-0.7)
    np.testing.assert_allclose(herm[:, 2:], 0.0, atol=1e-15)


# ---------------------------------------------------------------------------
# derivatives
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(ALL_MATRICES))
def test_derivatives_match_finite_differences(name):
    m = ALL_MATRICES[name]
    g = geometry(n_seg=6, dim=2)
    t = RNG.uniform(0.05, 0.95, size=(6, 9))  # per-segment parameters
    h = 1e-5
    p_plus, p_minus = bases.evaluate(m, g, t + h), bases.evaluate(m, g, t - h)
    p0 = bases.evaluate(m, g, t)
    first = (p_plus - p_minus) / (2 * h)
    second = (p_plus - 2 * p0 + p_minus) / h**2
    np.testing.assert_allclose(bases.derivative(m, g, t, 1), first, rtol=0, atol=1e-7)
    np.testing.assert_allclose(bases.derivative(m, g, t, 2), second, rtol=0, atol=2e-3)
    d2p = bases.derivative(m, g, t + h, 2) - bases.derivative(m, g, t - h, 2)
    np.testing.assert_allclose(bases.derivative(m, g, t, 3), d2p / (2 * h), atol=1e-6)


def test_derivative_order_is_checked():
    with pytest.raises(ValueError, match="order"):
        bases.derivative(bases.BEZIER, geometry(), T, order=4)


# ---------------------------------------------------------------------------
# conversions
# ---------------------------------------------------------------------------


def test_hermite_bezier_round_trip_and_known_form():
    g = geometry()
    bz = bases.hermite_to_bezier(g)
    np.testing.assert_allclose(bz[:, 1], g[:, 0] + g[:, 2] / 3, atol=0)
    np.testing.assert_allclose(bz[:, 2], g[:, 1] - g[:, 3] / 3, atol=0)
    np.testing.assert_allclose(bases.bezier_to_hermite(bz), g, rtol=0, atol=1e-12)
    back = bases.hermite_to_bezier(bases.bezier_to_hermite(bz))
    np.testing.assert_allclose(back, bz, rtol=0, atol=1e-12)
    # v = 3 (q1 − q0)
    np.testing.assert_allclose(bases.bezier_to_hermite(bz)[:, 2], 3 * (bz[:, 1] - bz[:, 0]))


def test_bspline_bezier_round_trip():
    g = geometry()
    bz = bases.bspline_to_bezier(g)
    np.testing.assert_allclose(bases.bezier_to_bspline(bz), g, rtol=0, atol=1e-12)
    np.testing.assert_allclose(
        bases.bspline_to_bezier(bases.bezier_to_bspline(bz)), bz, rtol=0, atol=1e-12
    )


@pytest.mark.parametrize(
    "convert, m",
    [
        (bases.hermite_to_bezier, bases.HERMITE),
        (bases.catmull_rom_to_bezier, bases.CATMULL_ROM),
        (bases.bspline_to_bezier, bases.BSPLINE),
        (lambda g: bases.cardinal_to_bezier(g, 0.8), bases.cardinal_matrix(0.8)),
        (
            lambda g: bases.kochanek_bartels_to_bezier(g, 0.2, -0.5, 0.7),
            bases.kochanek_bartels_matrix(0.2, -0.5, 0.7),
        ),
    ],
    ids=["hermite", "catmull_rom", "bspline", "cardinal", "kochanek_bartels"],
)
def test_conversion_draws_the_same_curve(convert, m):
    g = geometry(n_seg=8, dim=3)
    bz = convert(g)
    np.testing.assert_allclose(
        bases.evaluate(bases.BEZIER, bz, T), bases.evaluate(m, g, T), rtol=0, atol=1e-12
    )
    # the closed form equals the general change of basis
    np.testing.assert_allclose(bz, bases.convert(g, m, bases.BEZIER), rtol=0, atol=1e-12)


def test_catmull_rom_to_hermite_uses_half_chords():
    g = geometry()
    h = bases.catmull_rom_to_hermite(g)
    np.testing.assert_allclose(h[:, 2], (g[:, 2] - g[:, 0]) / 2, atol=0)
    np.testing.assert_allclose(h[:, 3], (g[:, 3] - g[:, 1]) / 2, atol=0)


def test_change_of_basis_identity_and_inverse():
    for m in ALL_MATRICES.values():
        np.testing.assert_allclose(bases.change_of_basis(m, m), np.eye(4), atol=1e-12)
    a = bases.change_of_basis(bases.HERMITE, bases.BEZIER)
    b = bases.change_of_basis(bases.BEZIER, bases.HERMITE)
    np.testing.assert_allclose(a @ b, np.eye(4), atol=1e-12)


# ---------------------------------------------------------------------------
# de Casteljau
# ---------------------------------------------------------------------------


def test_de_casteljau_matches_matrix_evaluation():
    g = geometry(n_seg=7, dim=4)
    np.testing.assert_allclose(
        bases.de_casteljau(g, T), bases.evaluate(bases.BEZIER, g, T), rtol=0, atol=1e-12
    )
    # per-segment parameters
    t = RNG.uniform(0, 1, size=(7, 5))
    np.testing.assert_allclose(
        bases.de_casteljau(g, t), bases.evaluate(bases.BEZIER, g, t), rtol=0, atol=1e-12
    )


def test_split_bezier_reproduces_both_halves():
    g = geometry(n_seg=5, dim=2)
    tau = np.array([0.1, 0.3, 0.5, 0.77, 0.9])
    left, right = bases.split_bezier(g, tau)
    s = np.linspace(0, 1, 31)
    whole_left = bases.de_casteljau(g, tau[:, None] * s[None, :])
    whole_right = bases.de_casteljau(g, tau[:, None] + (1 - tau[:, None]) * s[None, :])
    np.testing.assert_allclose(bases.de_casteljau(left, s), whole_left, atol=1e-12)
    np.testing.assert_allclose(bases.de_casteljau(right, s), whole_right, atol=1e-12)
    np.testing.assert_array_equal(left[:, 3], right[:, 0])


def test_hodograph_is_the_derivative():
    g = geometry(n_seg=4, dim=2)
    h = bases.bezier_hodograph(g)
    assert h.shape == (4, 3, 2)
    t = T[:, None]
    quad = np.concatenate([(1 - t) ** 2, 2 * t * (1 - t), t**2], axis=1)  # Bernstein degree 2
    expected = np.einsum("tk,nkd->ntd", quad, h)
    np.testing.assert_allclose(bases.derivative(bases.BEZIER, g, T), expected, atol=1e-12)


def test_single_segment_geometry_and_shape_errors():
    g = RNG.uniform(size=(4, 2))
    assert bases.evaluate(bases.BEZIER, g, T).shape == (1, len(T), 2)
    with pytest.raises(ValueError, match="geometry"):
        bases.evaluate(bases.BEZIER, RNG.uniform(size=(3, 5, 2)), T)
    with pytest.raises(ValueError, match="parameters"):
        bases.evaluate(bases.BEZIER, geometry(n_seg=3), RNG.uniform(size=(2, 4)))


# ---------------------------------------------------------------------------
# knot sequences
# ---------------------------------------------------------------------------


def test_segment_windows_open_and_closed():
    p = RNG.uniform(size=(5, 2))
    w = bases.segment_windows(p)
    assert w.shape == (4, 4, 2)
    np.testing.assert_allclose(w[0, 0], 2 * p[0] - p[1])
    np.testing.assert_allclose(w[-1, 3], 2 * p[-1] - p[-2])
    np.testing.assert_array_equal(w[2], p[1:5])
    wc = bases.segment_windows(p, closed=True)
    assert wc.shape == (5, 4, 2)
    np.testing.assert_array_equal(wc[4], p[[3, 4, 0, 1]])
    with pytest.raises(ValueError, match="at least 2"):
        bases.segment_windows(p[:1])


def test_catmull_rom_spline_is_c1_from_coefficients():
    p = RNG.uniform(-5, 5, size=(9, 3))
    c = bases.power_coefficients(bases.CATMULL_ROM, bases.segment_windows(p))
    a, b, cc, d = c[:, 0], c[:, 1], c[:, 2], c[:, 3]
    np.testing.assert_allclose(a + b + cc + d, p[1:], atol=1e-12)  # p_i(1)
    np.testing.assert_allclose(d, p[:-1], atol=1e-12)  # p_i(0)
    np.testing.assert_allclose((3 * a + 2 * b + cc)[:-1], cc[1:], atol=1e-12)  # C1


# ---------------------------------------------------------------------------
# property-based
# ---------------------------------------------------------------------------


@settings(max_examples=60, deadline=None)
@given(
    g=st.integers(1, 4).flatmap(lambda dim: arrays(float, (3, 4, dim), elements=finite)),
    t=arrays(float, (6,), elements=st.floats(0.0, 1.0)),
)
def test_property_round_trips_and_same_curves(g, t):
    scale = max(1.0, np.abs(g).max())
    np.testing.assert_allclose(
        bases.bezier_to_hermite(bases.hermite_to_bezier(g)), g, rtol=0, atol=1e-12 * scale
    )
    np.testing.assert_allclose(
        bases.bezier_to_bspline(bases.bspline_to_bezier(g)), g, rtol=0, atol=1e-12 * scale
    )
    np.testing.assert_allclose(
        bases.evaluate(bases.BEZIER, bases.catmull_rom_to_bezier(g), t),
        bases.evaluate(bases.CATMULL_ROM, g, t),
        rtol=0,
        atol=1e-11 * scale,
    )
    np.testing.assert_allclose(
        bases.de_casteljau(g, t), bases.evaluate(bases.BEZIER, g, t), rtol=0, atol=1e-11 * scale
    )


@settings(max_examples=60, deadline=None)
@given(
    g=arrays(float, (2, 4, 2), elements=finite),
    t=arrays(float, (5,), elements=st.floats(0.0, 1.0)),
)
def test_property_bezier_stays_in_control_box(g, t):
    # convex-hull property, checked on the bounding box of the control points
    p = bases.de_casteljau(g, t)
    lo, hi = g.min(axis=1)[:, None, :], g.max(axis=1)[:, None, :]
    tol = 1e-12 * max(1.0, np.abs(g).max())
    assert np.all(p >= lo - tol) and np.all(p <= hi + tol)
