"""`Path2D` on extreme but finite input: refused with a PathError naming the field,
never an IndexError or a numpy overflow; long paths build in linear time with the
same results as the per-segment definitions."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from spline.path import MAX_COORDINATE, Path2D, PathError, _speed_extrema

SQUARE = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]


@pytest.mark.parametrize("kind, points, extra", [
    ("bezier", [[0, 0], [1e200, 0], [0, 1e200], [1e200, 1e200]], {}),
    ("catmull_rom", [[0, 0], [1, 1], [-1e200, 5]], {}),
    ("hermite", [[0, 0], [1e200, 1]], {"tangents": [[1, 0], [1, 0]]}),
])
@pytest.mark.parametrize("as_array", [False, True])
def test_coordinates_of_1e200_are_a_path_error_naming_the_point(kind, points, extra, as_array):
    bad = next(i for i, p in enumerate(points) if max(map(abs, p)) > 1)
    with pytest.raises(PathError, match=rf"^points\[{bad}\]: must be within ±1e\+150"):
        Path2D(kind, np.array(points, dtype=float) if as_array else points, **extra)


def test_huge_tangents_or_tension_are_a_path_error():
    with pytest.raises(PathError, match=r"^tangents\[1\]: must be within ±1e\+150"):
        Path2D("hermite", [[0, 0], [1, 1]], tangents=[[1, 0], [0, -1e160]])
    with pytest.raises(PathError, match=r"^tension: too large"):
        Path2D("catmull_rom", [[0, 0], [1, 1], [2, 0]], tension=1e300)


def test_moving_a_point_to_1e200_is_refused_and_changes_nothing():
    path = Path2D("bezier", SQUARE)
    with pytest.raises(PathError, match=r"^move_point: position must be within"):
        path.move_point(1, [1e200, 0.0])
    assert path.points.tolist() == SQUARE


@pytest.mark.parametrize("exponent", [400, -400])
def test_a_path_scaled_by_a_power_of_two_scales_exactly(exponent):
    # Multiplying by 2**k is exact in floating point, and so is every step of the
    # construction (the speed-extremum cubic is normalised the same way): the length,
    # points and tangents scale exactly, whether the coordinates are ~1e120 or ~1e-120.
    points = [[0.0, 0.0], [3.0, 4.0], [-1.0, 5.0], [2.0, -2.0], [6.0, 1.0], [7.0, 7.0],
              [4.0, 3.0]]
    k = 2.0 ** exponent
    small = Path2D("bezier", points, joints=["aligned"])
    big = Path2D("bezier", (np.array(points) * k).tolist(), joints=["aligned"])
    assert big.length == small.length * k
    f = np.linspace(0.0, 1.0, 9)
    assert np.array_equal(big.point_at_fraction(f), small.point_at_fraction(f) * k)
    assert np.allclose(big.tangent_at_fraction(f), small.tangent_at_fraction(f), atol=1e-12)


def test_coordinates_near_the_limit_give_finite_results_without_warnings():
    big = MAX_COORDINATE
    with np.errstate(all="raise"):  # an overflow anywhere would raise here
        path = Path2D("bezier", [[-big, -big], [big, -big], [-big, big], [big, big]])
        assert math.isfinite(path.length) and path.length > 2 * big
        assert np.isfinite(path.flatten(big * 1e-3)).all()
        u, point, distance = path.closest_point([0.0, 0.0])
        assert np.isfinite(point).all() and distance < big


def test_a_30001_point_path_of_straight_segments_has_the_exact_length():
    # 10,000 straight bezier segments (handles at a third and two thirds): the arc
    # length is the sum of the chord lengths, the constant-speed point the polyline's.
    rng = np.random.default_rng(7)
    anchors = np.cumsum(rng.normal(size=(10_001, 2)), axis=0)
    points = [anchors[0]]
    for p, q in zip(anchors[:-1], anchors[1:], strict=True):
        points += [p + (q - p) / 3, p + 2 * (q - p) / 3, q]
    path = Path2D("bezier", np.array(points), joints=["corner"] * 9_999)
    chords = np.hypot(*np.diff(anchors, axis=0).T)
    assert path.n_segments == 10_000
    assert path.length == pytest.approx(chords.sum(), rel=1e-12)
    # the point half-way along the length lies on the polyline, at that distance
    half = chords.sum() / 2
    i = int(np.searchsorted(np.cumsum(chords), half))
    before = chords[:i].sum()
    expected = anchors[i] + (anchors[i + 1] - anchors[i]) * (half - before) / chords[i]
    assert path.point_at_fraction(0.5) == pytest.approx(expected, abs=1e-8)


def test_smooth_and_aligned_joints_of_a_long_path_are_all_enforced():
    rng = np.random.default_rng(11)
    n_seg = 3_000
    points = rng.normal(size=(3 * n_seg + 1, 2))
    joints = ["smooth", "aligned", "corner"] * ((n_seg - 1) // 3) + ["smooth"] * ((n_seg - 1) % 3)
    path = Path2D("bezier", points, joints=joints)
    p = path.points
    for j, kind in enumerate(joints):
        h_in, a, h_out = p[3 * j + 2], p[3 * j + 3], p[3 * j + 4]
        if kind == "smooth":
            assert h_in + h_out == pytest.approx(2 * a, abs=1e-12)
        elif kind == "aligned":
            u, v = a - h_in, h_out - a
            assert abs(u[0] * v[1] - u[1] * v[0]) <= 1e-9 * np.hypot(*u) * np.hypot(*v)
            assert u @ v > 0
        else:
            assert np.array_equal(h_in, points[3 * j + 2])


def _reference_extrema(c: np.ndarray) -> tuple[list[float], np.ndarray]:
    """Roots in (0, 1) of p'·p'' for one segment, by np.roots (the per-segment
    definition), and all the polynomial's roots."""
    a, b, cc = c[0], c[1], c[2]
    poly = np.array([18 * a @ a, 18 * a @ b, 4 * b @ b + 6 * a @ cc, 2 * b @ cc])
    if not np.any(poly != 0.0):
        return [], np.array([])
    lead = np.flatnonzero(np.abs(poly) > 1e-14 * np.abs(poly).max())[0]
    every = np.roots(poly[lead:])
    roots = every[np.abs(every.imag) <= 1e-12].real
    return sorted(roots[(roots > 1e-9) & (roots < 1 - 1e-9)].tolist()), every


# (tiny coordinates would underflow the reference's unscaled products, not ours)
_coordinate = st.integers(-4, 4).map(float) | st.floats(-10, 10).filter(
    lambda v: v == 0 or abs(v) > 1e-6)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(_coordinate, _coordinate), min_size=4, max_size=4))
def test_vectorized_speed_extrema_equal_the_per_segment_roots(control):
    path = Path2D("bezier", [list(p) for p in control], joints=[])
    want, every = _reference_extrema(path.coefficients[0])
    # A multiple root (a cusp's, a straight line's) or one at an end of (0, 1) is
    # ill-conditioned: rounding decides whether it counts. Compare the others.
    gaps = np.abs(every[:, None] - every[None, :]) + np.eye(len(every))
    assume(not (gaps < 1e-3).any())
    assume(not any(abs(r.real) < 1e-6 or abs(r.real - 1) < 1e-6 for r in every))
    got = _speed_extrema(path.coefficients)[0]
    assert sorted(got[~np.isnan(got)].tolist()) == pytest.approx(want, abs=1e-9)


def test_speed_extrema_of_a_cusp_and_of_a_line_that_turns_back():
    cusp = Path2D("bezier", [[0, 0], [1, 1], [0, 1], [1, 0]], joints=[])
    roots = _speed_extrema(cusp.coefficients)[0]
    assert roots[~np.isnan(roots)].tolist() == pytest.approx([0.5])  # the cusp
    t = np.linspace(0.0, 1.0, 2_000_001)
    xy = cusp.point(t)
    assert cusp.length == pytest.approx(np.hypot(*np.diff(xy, axis=0).T).sum(), rel=1e-9)
    back = Path2D("bezier", [[0, 0], [2, 0], [-1, 0], [1, 0]], joints=[])
    roots = _speed_extrema(back.coefficients)[0]
    assert np.sort(roots[~np.isnan(roots)]).tolist() == pytest.approx(
        _reference_extrema(back.coefficients[0])[0])
    xy = back.point(t)
    assert back.length == pytest.approx(np.hypot(*np.diff(xy, axis=0).T).sum(), rel=1e-9)
