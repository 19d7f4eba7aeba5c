"""Path2D: construction, joints, arc length and its inverse, flattening, picking, editing."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from spline import bases
from spline.path import Path2D, PathError

WAVE = {
    "name": "wave",
    "kind": "bezier",
    "points": [[0, 0], [1, 2], [3, 2], [4, 0], [5, -2], [7, -2], [8, 0]],
    "joints": ["smooth"],
    "closed": False,
}


def random_bezier_dict(n_seg, joints, closed=False, rng=None, seed=0):
    """A bezier PATH dict with control points drawn from rng (or a fresh one seeded by seed)."""
    rng = np.random.default_rng(seed) if rng is None else rng
    n_pts = 3 * n_seg if closed else 3 * n_seg + 1
    return {
        "kind": "bezier",
        "points": rng.uniform(-5, 5, size=(n_pts, 2)).tolist(),
        "joints": joints,
        "closed": closed,
    }


def quad_length(path, u0=0.0, u1=None):
    """Arc length by adaptive scipy quadrature on the power coefficients (an independent route)."""
    c = path.coefficients
    u1 = path.n_segments if u1 is None else u1
    total = 0.0
    for i in range(path.n_segments):
        a, b = max(u0 - i, 0.0), min(u1 - i, 1.0)
        if b <= a:
            continue
        ci = c[i]

        def speed(t, ci=ci):
            d = 3 * ci[0] * t * t + 2 * ci[1] * t + ci[2]
            return float(np.hypot(d[0], d[1]))

        total += quad(speed, a, b, epsabs=1e-14, epsrel=1e-13, limit=200)[0]
    return total


def trapezoid_length(path, n=100_000):
    """Arc length by the trapezoid rule on a dense grid: crude but blind to near-cusps."""
    t = np.linspace(0.0, 1.0, n + 1)
    c = path.coefficients[:, :, None, :]
    d = 3 * c[:, 0] * t[:, None] ** 2 + 2 * c[:, 1] * t[:, None] + c[:, 2]
    return float(np.trapezoid(np.hypot(d[..., 0], d[..., 1]), t, axis=1).sum())


def joint_derivatives(path):
    """(end derivative of segment i, start derivative of segment i+1) per joint."""
    c = path.coefficients
    end = 3 * c[:, 0] + 2 * c[:, 1] + c[:, 2]
    start = c[:, 2]
    if path.closed:
        return end, np.roll(start, -1, axis=0)
    return end[:-1], start[1:]


def assert_joint_continuity(path):
    c = path.coefficients
    ends = c.sum(axis=1)  # p_i(1)
    starts = c[:, 3]  # p_i(0)
    nxt = np.roll(starts, -1, axis=0) if path.closed else starts[1:]
    scale = max(1.0, np.abs(path.points).max())
    np.testing.assert_allclose(ends[: len(nxt)], nxt, atol=1e-12 * scale)  # C0
    d_end, d_start = joint_derivatives(path)
    for j, kind in enumerate(path.joints):
        if kind == "smooth":  # C1
            np.testing.assert_allclose(d_end[j], d_start[j], atol=1e-9 * scale)
        elif kind == "aligned":  # G1: same direction, lengths free
            cross = d_end[j][0] * d_start[j][1] - d_end[j][1] * d_start[j][0]
            norm = np.linalg.norm(d_end[j]) * np.linalg.norm(d_start[j])
            if norm > 1e-9:
                assert abs(cross) <= 1e-9 * norm
                assert d_end[j] @ d_start[j] > 0


# ---------------------------------------------------------------------------
# construction and document form
# ---------------------------------------------------------------------------


def test_bezier_from_dict_keeps_control_points():
    p = Path2D.from_dict(WAVE)
    assert p.n_segments == 2
    np.testing.assert_array_equal(p.segments[0], np.array(WAVE["points"][:4], dtype=float))
    np.testing.assert_array_equal(p.segments[1], np.array(WAVE["points"][3:], dtype=float))
    assert p.to_dict() == {**WAVE, "points": [[float(x), float(y)] for x, y in WAVE["points"]]}
    assert Path2D.from_dict(p.to_dict()).to_dict() == p.to_dict()


def test_default_joints_are_smooth_and_closed_false():
    d = {"kind": "bezier", "points": WAVE["points"]}
    p = Path2D.from_dict(d)
    assert p.joints == ["smooth"]
    assert p.closed is False
    assert "name" not in p.to_dict()


def test_closed_bezier_wraps_to_point_zero():
    pts = [[0, 0], [1, -1], [2, -1], [3, 0], [3, 2], [0, 2]]
    p = Path2D.from_dict(
        {"kind": "bezier", "points": pts, "joints": ["corner", "corner"], "closed": True}
    )
    assert p.n_segments == 2
    np.testing.assert_array_equal(p.segments[1], np.array([[3, 0], [3, 2], [0, 2], [0, 0]], float))
    np.testing.assert_allclose(p.point(2.0), p.point(0.0))
    np.testing.assert_allclose(p.point(2.5), p.point(0.5))
    assert_joint_continuity(p)


def test_hermite_segments_are_the_hermite_curve():
    rng = np.random.default_rng(3)
    knots = rng.uniform(-3, 3, size=(4, 2))
    tangents = rng.uniform(-3, 3, size=(4, 2))
    p = Path2D.from_dict(
        {"kind": "hermite", "points": knots.tolist(), "tangents": tangents.tolist()}
    )
    g = np.stack([knots[:-1], knots[1:], tangents[:-1], tangents[1:]], axis=1)
    t = np.linspace(0, 1, 11)
    expected = bases.evaluate(bases.HERMITE, g, t)
    got = p.point(np.arange(3)[:, None] + t[None, :])
    np.testing.assert_allclose(got, expected, atol=1e-12)
    np.testing.assert_allclose(p.derivative(np.arange(3.0)), tangents[:-1], atol=1e-12)
    assert p.to_dict()["tangents"] == tangents.tolist()


def test_catmull_rom_passes_through_knots_and_uses_tension():
    knots = np.array([[0, 0], [1, 2], [3, 3], [4, 0], [6, 1]], float)
    for tension in (0.5, 0.2):
        p = Path2D.from_dict({"kind": "catmull_rom", "points": knots.tolist(), "tension": tension})
        np.testing.assert_allclose(p.point(np.arange(5.0)), knots, atol=1e-12)
        # interior tangent = tension · (next − previous)
        np.testing.assert_allclose(p.derivative(2.0), tension * (knots[3] - knots[1]), atol=1e-12)
        # open ends use the mirrored knot: tangent = 2·tension·(p1 − p0)
        np.testing.assert_allclose(
            p.derivative(0.0), 2 * tension * (knots[1] - knots[0]), atol=1e-12
        )
        assert_joint_continuity(p)
    closed = Path2D.from_dict({"kind": "catmull_rom", "points": knots.tolist(), "closed": True})
    assert closed.n_segments == 5
    np.testing.assert_allclose(closed.derivative(0.0), 0.5 * (knots[1] - knots[4]), atol=1e-12)
    assert_joint_continuity(closed)


@pytest.mark.parametrize(
    "d, match",
    [
        ({"kind": "spiral", "points": [[0, 0], [1, 1]]}, "kind: must be one of"),
        ({"points": [[0, 0], [1, 1]]}, "kind: missing"),
        ({"kind": "bezier"}, "points: missing"),
        ({"kind": "bezier", "points": [[0, 0], [1, 1], [2, 2]]}, "3n\\+1 control points, got 3"),
        ({"kind": "bezier", "points": [[0, 0]] * 5, "closed": True}, "3n control points"),
        ({"kind": "bezier", "points": [[0, 0], [1, "a"], [2, 2], [3, 3]]}, "points\\[1\\]"),
        ({"kind": "bezier", "points": [[0, 0], [1], [2, 2], [3, 3]]}, "points\\[1\\]"),
        ({"kind": "bezier", "points": [[0, 0], [1, float("nan")], [2, 2], [3, 3]]}, "finite"),
        ({"kind": "bezier", "points": "nope"}, "points: must be a list"),
        ({**WAVE, "joints": ["smooth", "corner"]}, "1 joint\\(s\\) between segments, got 2"),
        ({**WAVE, "joints": ["wobbly"]}, "joints\\[0\\]: must be one of"),
        ({**WAVE, "closed": "yes"}, "closed: must be true or false"),
        ({"kind": "hermite", "points": [[0, 0], [1, 1]]}, "tangents: a hermite path needs"),
        (
            {"kind": "hermite", "points": [[0, 0], [1, 1]], "tangents": [[1, 0]]},
            "tangents: need one per knot",
        ),
        ({"kind": "catmull_rom", "points": [[0, 0]]}, "at least 2 knots"),
        ({"kind": "catmull_rom", "points": [[0, 0], [1, 1]], "tension": "x"}, "tension"),
        (
            {"kind": "catmull_rom", "points": [[0, 0], [1, 1], [2, 0]], "joints": ["corner"]},
            "only bezier paths take corner",
        ),
        ({"kind": "bezier", "points": WAVE["points"], "tangents": [[0, 0]]}, "only hermite"),
    ],
)
def test_bad_path_dicts_name_the_field(d, match):
    with pytest.raises(PathError, match=match):
        Path2D.from_dict(d)


def test_from_dict_requires_a_mapping():
    with pytest.raises(PathError, match="path: must be an object"):
        Path2D.from_dict([1, 2])


def test_from_segments_round_trip():
    p = Path2D.from_dict(random_bezier_dict(3, ["corner", "corner"]))
    q = Path2D.from_segments(p.segments)
    np.testing.assert_array_equal(q.segments, p.segments)
    bad = p.segments
    bad[1, 0] += 1.0
    with pytest.raises(PathError, match="start where the previous one ends"):
        Path2D.from_segments(bad)


# ---------------------------------------------------------------------------
# joints
# ---------------------------------------------------------------------------


def test_smooth_joint_is_enforced_c1():
    d = {"kind": "bezier", "points": [[0, 0], [1, 1], [2, 1], [3, 0], [5, 1], [6, 1], [7, 0]]}
    p = Path2D.from_dict(d)  # handles (2,1) and (5,1) are not mirrored about (3,0)
    assert_joint_continuity(p)
    pts = p.points
    np.testing.assert_array_equal(pts[3], [3, 0])  # the anchor stays
    # symmetric fix: both handles moved by the same amount
    np.testing.assert_allclose(pts[2], [3 - 1.5, 0.0])
    np.testing.assert_allclose(pts[4], [3 + 1.5, 0.0])


def test_aligned_joint_is_enforced_g1_and_keeps_lengths():
    pts = [[0, 0], [1, 1], [2, 1], [3, 0], [4, 2], [6, 1], [7, 0]]
    p = Path2D.from_dict({"kind": "bezier", "points": pts, "joints": ["aligned"]})
    assert_joint_continuity(p)
    q = p.points
    np.testing.assert_allclose(np.linalg.norm(q[2] - q[3]), np.hypot(1, 1))
    np.testing.assert_allclose(np.linalg.norm(q[4] - q[3]), np.hypot(1, 2))
    d_end, d_start = joint_derivatives(p)
    assert not np.allclose(d_end, d_start)  # G1 but not C1


def test_corner_joint_is_left_alone_and_consistent_data_kept_exactly():
    pts = [[0, 0], [1, 1], [2, 1], [3, 0], [4, 2], [6, 1], [7, 0]]
    p = Path2D.from_dict({"kind": "bezier", "points": pts, "joints": ["corner"]})
    np.testing.assert_array_equal(p.points, np.array(pts, float))
    smooth = Path2D.from_dict(WAVE)  # already mirrored
    np.testing.assert_array_equal(smooth.points, np.array(WAVE["points"], float))


def test_set_joint_changes_type_and_enforces_it():
    pts = [[0, 0], [1, 1], [2, 1], [3, 0], [4, 2], [6, 1], [7, 0]]
    p = Path2D.from_dict({"kind": "bezier", "points": pts, "joints": ["corner"]})
    p.set_joint(0, "smooth")
    assert p.joints == ["smooth"]
    assert_joint_continuity(p)
    with pytest.raises(PathError, match="joints\\[3\\]"):
        p.set_joint(3, "smooth")
    with pytest.raises(PathError, match="must be one of"):
        p.set_joint(0, "round")


@settings(max_examples=40, deadline=None)
@given(
    n_seg=st.integers(1, 4),
    closed=st.booleans(),
    joint_kinds=st.lists(st.sampled_from(["corner", "aligned", "smooth"]), min_size=4, max_size=4),
    moves=st.lists(st.tuples(st.integers(0, 100), st.floats(-5, 5), st.floats(-5, 5)), max_size=8),
    seed=st.integers(0, 2**31),
)
def test_property_joint_rules_survive_random_drags(n_seg, closed, joint_kinds, moves, seed):
    n_joints = n_seg if closed else n_seg - 1
    d = random_bezier_dict(n_seg, joint_kinds[:n_joints], closed, np.random.default_rng(seed))
    p = Path2D.from_dict(d)
    assert_joint_continuity(p)
    n_pts = len(p.points)
    for index, x, y in moves:
        p.move_point(index % n_pts, (x, y))
        assert_joint_continuity(p)
        np.testing.assert_allclose(p.points[index % n_pts], [x, y], atol=1e-12)


# ---------------------------------------------------------------------------
# editing
# ---------------------------------------------------------------------------


def test_moving_an_anchor_carries_its_handles():
    p = Path2D.from_dict(WAVE)
    before = p.points
    p.move_point(3, (4.5, 1.0))
    after = p.points
    delta = np.array([0.5, 1.0])
    np.testing.assert_allclose(after[2:5], before[2:5] + delta)
    np.testing.assert_array_equal(after[[0, 1, 5, 6]], before[[0, 1, 5, 6]])
    p.move_point(0, (-1.0, 0.0))  # end anchor of an open path: one handle
    np.testing.assert_allclose(p.points[1], before[1] + [-1.0, 0.0])


@pytest.mark.parametrize("kind", ["smooth", "aligned", "corner"])
def test_moving_a_handle_follows_the_joint_type(kind):
    p = Path2D.from_dict({**WAVE, "joints": [kind]})
    before = p.points
    anchor = before[3]
    p.move_point(4, (6.0, -3.0))  # outgoing handle of anchor 3
    after = p.points
    np.testing.assert_array_equal(after[4], [6.0, -3.0])
    if kind == "smooth":
        np.testing.assert_allclose(after[2], 2 * anchor - after[4])
    elif kind == "aligned":
        np.testing.assert_allclose(
            np.linalg.norm(after[2] - anchor), np.linalg.norm(before[2] - anchor)
        )
        u_in = (anchor - after[2]) / np.linalg.norm(anchor - after[2])
        u_out = (after[4] - anchor) / np.linalg.norm(after[4] - anchor)
        np.testing.assert_allclose(u_in, u_out, atol=1e-12)
    else:
        np.testing.assert_array_equal(after[2], before[2])
    # the incoming handle drags the outgoing one the same way
    p.move_point(2, (2.0, 1.0))
    if kind == "smooth":
        np.testing.assert_allclose(p.points[4], 2 * anchor - np.array([2.0, 1.0]))


def test_closed_path_joint_at_point_zero():
    pts = [[0, 0], [1, 1], [2, 1], [3, 0], [2, -1], [-1, -1]]
    p = Path2D.from_dict(
        {"kind": "bezier", "points": pts, "joints": ["corner", "smooth"], "closed": True}
    )
    assert_joint_continuity(p)
    p.move_point(1, (0.5, 2.0))  # outgoing handle of point 0 mirrors the last point
    np.testing.assert_allclose(p.points[5], -np.array([0.5, 2.0]))
    p.move_point(0, (1.0, 1.0))  # anchor 0 carries handles 1 and 5
    np.testing.assert_allclose(p.points[5], [0.5, -1.0])
    assert_joint_continuity(p)


def test_hermite_and_catmull_rom_editing():
    h = Path2D.from_dict(
        {"kind": "hermite", "points": [[0, 0], [4, 0]], "tangents": [[3, 3], [3, -3]]}
    )
    pts = h.editable_points()
    np.testing.assert_allclose(pts[2], [1, 1])  # knot 0 + tangent/3, where the Bézier handle is
    assert h.editable_roles() == ["anchor", "anchor", "handle", "handle"]
    h.move_point(2, (2.0, 0.5))
    np.testing.assert_allclose(h.tangents[0], [6.0, 1.5])
    np.testing.assert_allclose(h.segments[0, 1], [2.0, 0.5])
    h.move_point(1, (5.0, 1.0))
    np.testing.assert_allclose(h.tangents[1], [3, -3])  # the tangent travels with its knot
    np.testing.assert_allclose(h.point(1.0), [5.0, 1.0])
    np.testing.assert_allclose(h.handle_lines()[1], [[5.0, 1.0], [6.0, 0.0]])
    c = Path2D.from_dict({"kind": "catmull_rom", "points": [[0, 0], [1, 1], [2, 0]]})
    c.move_point(1, (1.0, 3.0))
    np.testing.assert_allclose(c.point(1.0), [1.0, 3.0])


@pytest.mark.parametrize("closed", [False, True])
def test_split_segment_keeps_the_shape(closed):
    rng = np.random.default_rng(5)
    d = random_bezier_dict(3, ["aligned", "corner", "aligned"][: 3 if closed else 2], closed, rng)
    p = Path2D.from_dict(d)
    length = p.length
    dense = p.point(np.linspace(0, 3, 301))
    last = p.n_segments - 0.4  # the closing segment, for a closed path
    for u in (0.3, last):
        index = p.split_segment(u)
        np.testing.assert_allclose(p.points[index], p.point(np.floor(u) + 1.0))
    assert p.n_segments == 5
    assert p.length == pytest.approx(length, rel=1e-12)
    _, _, dist = p.closest_point(dense)
    assert dist.max() <= 1e-9
    assert_joint_continuity(p)
    assert p.joints[1] == "aligned"
    assert Path2D.from_dict(p.to_dict()).to_dict() == p.to_dict()
    with pytest.raises(PathError, match="at an anchor"):
        p.split_segment(2.0)
    with pytest.raises(PathError, match="only bezier"):
        Path2D.from_dict({"kind": "catmull_rom", "points": [[0, 0], [1, 1]]}).split_segment(0.5)


def test_split_next_to_a_smooth_joint_keeps_it_c1():
    p = Path2D.from_dict(WAVE)
    p.split_segment(0.5)
    assert p.joints == ["aligned", "smooth"]
    assert_joint_continuity(p)
    np.testing.assert_allclose(p.point(1.0), Path2D.from_dict(WAVE).point(0.5))


def test_numpy_points_and_copy():
    p = Path2D("bezier", np.array(WAVE["points"], dtype=np.int64), joints=("smooth",))
    q = p.copy()
    q.move_point(3, (0.0, 0.0))
    assert p.points[3].tolist() == [4.0, 0.0]
    with pytest.raises(PathError, match="\\(n, 2\\) array"):
        Path2D("bezier", np.zeros((4, 3)))


def test_move_point_errors():
    p = Path2D.from_dict(WAVE)
    with pytest.raises(PathError, match="out of range 0..6"):
        p.move_point(7, (0, 0))
    with pytest.raises(PathError, match="two finite numbers"):
        p.move_point(1, (0, float("nan")))
    with pytest.raises(PathError, match="integer"):
        p.move_point(1.5, (0, 0))


def test_control_polygon_and_handle_lines():
    p = Path2D.from_dict(WAVE)
    np.testing.assert_array_equal(p.control_polygon(), np.array(WAVE["points"], float))
    lines = p.handle_lines()
    assert lines.shape == (4, 2, 2)
    np.testing.assert_array_equal(lines[0], [[0, 0], [1, 2]])
    np.testing.assert_array_equal(lines[1], [[4, 0], [3, 2]])
    assert p.editable_roles() == [
        "anchor",
        "handle",
        "handle",
        "anchor",
        "handle",
        "handle",
        "anchor",
    ]
    closed = Path2D.from_dict(
        {"kind": "catmull_rom", "points": [[0, 0], [1, 0], [0, 1]], "closed": True}
    )
    poly = closed.control_polygon()
    assert poly.shape == (10, 2)
    np.testing.assert_allclose(poly[-1], poly[0])


# ---------------------------------------------------------------------------
# arc length
# ---------------------------------------------------------------------------


def test_length_of_a_straight_segment_with_uneven_handles():
    # speed varies along t, but the length is the chord
    p = Path2D.from_dict({"kind": "bezier", "points": [[0, 0], [0.3, 0.4], [2.7, 3.6], [3, 4]]})
    assert p.length == pytest.approx(5.0, rel=1e-14)
    np.testing.assert_allclose(p.arc_length(np.array([0.0, 1.0])), [0.0, 5.0], atol=1e-13)


def test_length_with_vanishing_speed_backtracking_line():
    # x(t) = 6t − 15t² + 10t³ on a line: it runs forward, back and forward again;
    # the length is the total variation of x(t), from the roots of x'(t)
    p = Path2D.from_dict({"kind": "bezier", "points": [[0, 0], [2, 0], [-1, 0], [1, 0]]})
    c = p.coefficients[0][:, 0]
    roots = np.sort(np.roots([3 * c[0], 2 * c[1], c[2]]).real)
    xs = np.polyval(c, np.concatenate([[0.0], roots, [1.0]]))
    assert p.length == pytest.approx(np.abs(np.diff(xs)).sum(), rel=1e-12)


def test_length_against_adaptive_quadrature():
    for d in [
        WAVE,
        random_bezier_dict(5, ["corner"] * 4, seed=1),
        random_bezier_dict(3, ["smooth"] * 3, True, seed=2),
    ]:
        p = Path2D.from_dict(d)
        assert p.length == pytest.approx(quad_length(p), rel=1e-11)
        u = np.sort(np.random.default_rng(4).uniform(0, p.n_segments, size=6))
        expected = [quad_length(p, 0.0, ui) for ui in u]
        np.testing.assert_allclose(p.arc_length(u), expected, rtol=1e-10, atol=1e-12)


def test_arc_length_is_monotone_and_clamped():
    p = Path2D.from_dict(random_bezier_dict(4, ["aligned", "corner", "smooth"]))
    u = np.linspace(-1, p.n_segments + 1, 2001)
    s = p.arc_length(u)
    assert np.all(np.diff(s) >= -1e-12)
    assert s[0] == 0.0
    assert s[-1] == pytest.approx(p.length, rel=1e-14)


def test_param_at_distance_inverts_arc_length():
    p = Path2D.from_dict(random_bezier_dict(6, ["smooth"] * 5))
    s = np.linspace(0, p.length, 1001)
    u = p.param_at_distance(s)
    np.testing.assert_allclose(p.arc_length(u), s, rtol=0, atol=1e-9 * p.length)
    assert np.all(np.diff(u) >= 0)
    np.testing.assert_allclose(p.param_at_distance([-1.0, p.length + 1.0]), [0.0, p.n_segments])
    # and the other way round, where the curve moves
    u0 = np.linspace(0.01, p.n_segments - 0.01, 97)
    np.testing.assert_allclose(p.param_at_distance(p.arc_length(u0)), u0, atol=1e-8)
    assert p.param_at_distance(np.ones((2, 3))).shape == (2, 3)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31), closed=st.booleans(), f=st.floats(0, 1))
def test_property_distance_inverse(seed, closed, f):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 5))
    joints = list(rng.choice(["corner", "aligned", "smooth"], size=n if closed else n - 1))
    p = Path2D.from_dict(random_bezier_dict(n, joints, closed, rng))
    s = f * p.length
    u = p.param_at_distance(s)
    assert 0.0 <= u <= p.n_segments
    # near u = 0 the arc length's own rounding is about 1e-14 of the whole length
    assert float(p.arc_length(u)) == pytest.approx(s, rel=1e-9, abs=1e-13 * p.length)
    # the cumulative table agrees with an independent rule too (random curves can
    # come close to a cusp, where a generic adaptive quadrature goes wrong)
    assert p.length == pytest.approx(trapezoid_length(p), rel=1e-8)


def test_constant_speed_travel():
    p = Path2D.from_dict(WAVE)  # gentle curvature: chords of short equal arcs are equal
    n = 4000
    pts = p.point_at_fraction(np.linspace(0, 1, n + 1))
    chords = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    # chords of equal arcs: all equal to L/n up to the chord-vs-arc difference (second order)
    np.testing.assert_allclose(chords, p.length / n, rtol=2e-4)
    np.testing.assert_allclose(pts[0], p.point(0.0))
    np.testing.assert_allclose(pts[-1], p.point(p.n_segments))


def test_fraction_wraps_when_closed_and_clamps_when_open():
    open_p = Path2D.from_dict(WAVE)
    np.testing.assert_allclose(open_p.point_at_fraction(-0.5), [0, 0])
    np.testing.assert_allclose(open_p.point_at_fraction(1.5), [8, 0])
    closed = Path2D.from_dict(
        {"kind": "catmull_rom", "points": [[0, 0], [2, 0], [2, 2], [0, 2]], "closed": True}
    )
    np.testing.assert_allclose(
        closed.point_at_fraction(1.25), closed.point_at_fraction(0.25), atol=1e-12
    )
    np.testing.assert_allclose(
        closed.point_at_fraction(-0.25), closed.point_at_fraction(0.75), atol=1e-12
    )
    # by symmetry of the square, a quarter of the length reaches the next knot
    np.testing.assert_allclose(closed.point_at_fraction(0.25), [2, 0], atol=1e-9)


def test_tangent_and_normal():
    p = Path2D.from_dict(WAVE)
    f = np.linspace(0, 1, 51)
    tan = p.tangent_at_fraction(f)
    nor = p.normal_at_fraction(f)
    np.testing.assert_allclose(np.linalg.norm(tan, axis=1), 1.0, atol=1e-14)
    np.testing.assert_allclose((tan * nor).sum(axis=1), 0.0, atol=1e-14)
    np.testing.assert_allclose(
        tan[:, 0] * nor[:, 1] - tan[:, 1] * nor[:, 0], 1.0, atol=1e-14
    )  # left
    d = p.derivative(p.param_at_fraction(f))
    np.testing.assert_allclose(tan, d / np.linalg.norm(d, axis=1)[:, None], atol=1e-14)
    np.testing.assert_allclose(tan[0], np.array([1, 2]) / np.sqrt(5))


def test_tangent_with_a_zero_length_handle():
    # q1 = q0: p'(0) = 0, the curve leaves towards q2
    p = Path2D.from_dict({"kind": "bezier", "points": [[0, 0], [0, 0], [1, 1], [3, 1]]})
    np.testing.assert_allclose(p.tangent(0.0), np.array([1, 1]) / np.sqrt(2), atol=1e-5)
    zero = Path2D.from_dict({"kind": "bezier", "points": [[1, 1]] * 4})
    assert zero.length == 0.0
    np.testing.assert_allclose(zero.tangent_at_fraction(0.5), [1.0, 0.0])
    np.testing.assert_allclose(zero.point_at_fraction(0.5), [1.0, 1.0])


# ---------------------------------------------------------------------------
# flattening
# ---------------------------------------------------------------------------


def distance_to_polyline(q, poly):
    a, b = poly[:-1], poly[1:]
    ab = b - a
    t = np.clip(((q[:, None, :] - a) * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-300), 0, 1)
    closest = a + t[..., None] * ab
    return np.linalg.norm(q[:, None, :] - closest, axis=-1).min(axis=1)


@pytest.mark.parametrize("tol", [0.1, 0.01, 0.001])
def test_flatten_is_within_tolerance(tol):
    p = Path2D.from_dict(random_bezier_dict(3, ["corner", "smooth"]))
    poly = p.flatten(tol)
    dense = p.point(np.linspace(0, p.n_segments, 6001))
    assert distance_to_polyline(dense, poly).max() <= tol
    # vertices lie on the curve, in order, from start to end
    np.testing.assert_allclose(poly[0], p.point(0.0))
    np.testing.assert_allclose(poly[-1], p.point(p.n_segments))
    assert p.closest_point(poly)[2].max() <= 1e-9


def test_flatten_adapts_to_tolerance_and_curvature():
    p = Path2D.from_dict(WAVE)
    n1, n2 = len(p.flatten(0.01)), len(p.flatten(0.0001))
    assert n2 > 5 * n1  # error ~ h², so 100× tighter needs ~10× more points
    line = Path2D.from_dict({"kind": "bezier", "points": [[0, 0], [1, 1], [2, 2], [3, 3]]})
    np.testing.assert_array_equal(line.flatten(1e-6), [[0, 0], [3, 3]])
    closed = Path2D.from_dict(
        {"kind": "catmull_rom", "points": [[0, 0], [2, 0], [1, 2]], "closed": True}
    )
    poly = closed.flatten(0.01)
    np.testing.assert_allclose(poly[-1], poly[0])
    with pytest.raises(ValueError, match="tolerance must be a positive number"):
        p.flatten(0.0)


# ---------------------------------------------------------------------------
# closest point
# ---------------------------------------------------------------------------


def test_closest_point_against_brute_force():
    p = Path2D.from_dict(random_bezier_dict(4, ["corner", "aligned", "smooth"]))
    u_dense = np.linspace(0, p.n_segments, 400001)
    dense = p.point(u_dense)
    queries = np.random.default_rng(6).uniform(-6, 6, size=(40, 2))
    u, pt, dist = p.closest_point(queries)
    assert u.shape == (40,) and pt.shape == (40, 2) and dist.shape == (40,)
    brute = np.sqrt(((queries[:, None, :] - dense[None, ::4]) ** 2).sum(-1)).min(axis=1)
    brute_fine = np.array([np.sqrt(((q - dense) ** 2).sum(-1)).min() for q in queries[:8]])
    assert np.all(dist <= brute + 1e-12)
    assert np.all(dist[:8] >= brute_fine - 1e-6)  # and no better than the true minimum
    np.testing.assert_allclose(pt, p.point(u), atol=1e-12)
    np.testing.assert_allclose(dist, np.linalg.norm(pt - queries, axis=1), atol=1e-12)


def test_closest_point_is_orthogonal_inside_and_exact_on_the_curve():
    p = Path2D.from_dict(WAVE)
    u, pt, dist = p.closest_point(np.array([4.0, 1.0]))
    assert isinstance(u, float) and isinstance(dist, float)
    assert 0 < u < 2
    assert abs((pt - [4.0, 1.0]) @ p.derivative(u)) <= 1e-9
    on = p.point(1.37)
    u2, pt2, d2 = p.closest_point(on)
    assert d2 <= 1e-12
    assert u2 == pytest.approx(1.37, abs=1e-9)


def test_closest_point_on_closed_path_wraps_parameter():
    closed = Path2D.from_dict(
        {"kind": "catmull_rom", "points": [[0, 0], [2, 0], [2, 2], [0, 2]], "closed": True}
    )
    u, pt, dist = closed.closest_point(np.array([-1.0, -1.0]))
    np.testing.assert_allclose(pt, [0, 0], atol=1e-9)
    assert 0 <= u < 4


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31), closed=st.booleans())
def test_property_closest_point_is_global(seed, closed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 4))
    joints = list(rng.choice(["corner", "aligned", "smooth"], size=n if closed else n - 1))
    p = Path2D.from_dict(random_bezier_dict(n, joints, closed, rng))
    dense = p.point(np.linspace(0, n, 20001))
    queries = np.concatenate([rng.uniform(-6, 6, size=(5, 2)), p.flatten(0.01)[::3]])
    _, _, dist = p.closest_point(queries)
    brute = np.sqrt(((queries[:, None, :] - dense[None]) ** 2).sum(-1)).min(axis=1)
    assert np.all(dist <= brute + 1e-12)
    assert dist[5:].max() <= 1e-9  # points of the curve itself


def test_closest_point_of_points_on_the_curve_itself():
    # A point on the curve has distance ~0: the pruning must not drop the piece that
    # holds it because of the rounding of that piece's control-point box.
    p = Path2D.from_dict({"kind": "bezier", "closed": False, "points": [
        [-6, -2], [-4, 3], [-1, 3], [0, 0], [1, -3], [3, -3], [4, 0], [4.5, 1.5], [5.5, 2],
        [6, 1]]})
    u, point, dist = p.closest_point([1.799987792968749, -1.9725952148437502])
    assert dist <= 1e-12
    on_curve = p.point(np.linspace(0.0, 3.0, 997))
    _, nearest, dists = p.closest_point(on_curve)
    assert dists.max() <= 1e-9
    np.testing.assert_allclose(nearest, on_curve, atol=1e-9)
