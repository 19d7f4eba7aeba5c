"""Handle recalculation, rule by rule (reference: Blender F-curve semantics, section 1).

Expected values are worked out here from the rules in double precision; the
engine computes in float32 like Blender, hence the 1e-6 relative tolerances.
"""

from __future__ import annotations

import numpy as np
import pytest

from spline import FCurve, Key
from spline.handles import time_clamp_bounds

LEGACY = 2.5614


def curve(points, types=("auto_clamped", "auto_clamped"), extrapolation="constant",
          smoothing="none", cycles=None, **kw):
    keys = [Key(float(x), float(y), handle_left_type=types[0], handle_right_type=types[1], **kw)
            for x, y in points]
    fc = FCurve(keys, extrapolation=extrapolation, cycles=cycles, auto_smoothing=smoothing)
    fc.update()
    return fc


def close(a, b, rel=1e-6, abs_=1e-6):
    np.testing.assert_allclose(np.asarray(a, dtype=float), np.asarray(b, dtype=float), rtol=rel,
                               atol=abs_)


# --- step 1: time clamp ------------------------------------------------------


def test_time_clamp_keeps_handles_beyond_a_thousandth_of_a_frame():
    for x in (0.0, 1.0, 10.25, -3.5, 1234.5):
        lo, hi = time_clamp_bounds(x)
        f = np.float32
        assert lo == float(np.nextafter(f(f(x) - f(0.001)), f(-np.inf)))
        assert hi == float(np.nextafter(f(f(x) + f(0.001)), f(np.inf)))
        assert lo < x - 0.001 < x + 0.001 < hi


def test_time_clamp_applies_to_free_handles_and_keeps_their_height():
    keys = [Key(0, 0), Key(10, 2, handle_left_type="free", handle_right_type="free",
                           handle_left=(10.0, 7.0), handle_right=(10.0, -3.0)), Key(20, 0)]
    fc = FCurve(keys)
    fc.update()
    (lx, ly), (rx, ry) = fc.handles()[1]
    assert (lx, rx) == time_clamp_bounds(10.0)
    assert (ly, ry) == (7.0, -3.0)


# --- step 2: auto handles, legacy rule ----------------------------------------


def test_auto_direction_is_mean_secant_slope_and_length_is_interval_over_2_5614():
    fc = curve([(0, 0), (10, 5), (14, 2)], types=("auto", "auto"))
    (lx, ly), (rx, ry) = fc.handles()[1]
    slope = ((2 - 5) / 4 + (5 - 0) / 10) / 2
    close([lx, ly], [10 - 10 / LEGACY, 5 - slope * 10 / LEGACY])
    close([rx, ry], [10 + 4 / LEGACY, 5 + slope * 4 / LEGACY])
    # not 1/3 of the interval: about 0.39 of each side
    assert (10 - lx) / 10 == pytest.approx(1 / LEGACY, rel=1e-6)


def test_auto_lengths_are_capped_at_five_times_the_other_side():
    fc = curve([(0, 0), (1, 1), (20, 3)], types=("auto", "auto"))
    (lx, _), (rx, _) = fc.handles()[1]
    close(1 - lx, 1 / LEGACY)  # la' = min(1, 5 * 19) = 1
    close(rx - 1, 5 / LEGACY)  # lb' = min(19, 5 * 1) = 5


def test_end_keys_mirror_their_only_neighbour():
    fc = curve([(0, 0), (8, 4), (20, 0)], types=("auto", "auto"), extrapolation="linear")
    (lx, ly), (rx, ry) = fc.handles()[0]
    # the mirrored neighbour makes the handle follow the secant, 8/2.5614 long each side
    close([rx, ry], [8 / LEGACY, 0.5 * 8 / LEGACY])
    close([lx, ly], [-8 / LEGACY, -0.5 * 8 / LEGACY])


# --- step 3: auto-clamped ------------------------------------------------------


def test_auto_clamped_extremum_is_flat_but_plain_auto_is_not():
    clamped = curve([(0, 0), (10, 5), (20, 1), (30, 6)])
    assert clamped.handles()[1, :, 1].tolist() == [5.0, 5.0]
    assert clamped.handles()[2, :, 1].tolist() == [1.0, 1.0]
    auto = curve([(0, 0), (10, 5), (20, 1), (30, 6)], types=("auto", "auto"))
    slope = ((1 - 5) / 10 + (5 - 0) / 10) / 2
    close(auto.handles()[1, 1, 1], 5 + slope * 10 / LEGACY)


def test_auto_clamped_key_equal_to_a_neighbour_is_flat():
    fc = curve([(0, 0), (10, 5), (20, 5), (30, 0)])
    assert fc.handles()[1, :, 1].tolist() == [5.0, 5.0]
    assert fc.handles()[2, :, 1].tolist() == [5.0, 5.0]


def test_auto_clamped_overshoot_is_clamped_and_other_side_made_collinear():
    fc = curve([(0, 0), (1, 4.9), (20, 5)])
    (lx, ly), (rx, ry) = fc.handles()[1]
    # unclamped right handle would reach 4.9 + slope * 5/2.5614 > 5
    slope = ((5 - 4.9) / 19 + 4.9 / 1) / 2
    assert 4.9 + slope * 5 / LEGACY > 5.0
    close(ry, 5.0)
    close(rx, 1 + 5 / LEGACY)
    close(lx, 1 - 1 / LEGACY)
    # left keeps its x and lies on the line through the right handle and the key
    close(ly, 4.9 + (4.9 - ry) / (1 - rx) * (lx - 1))


def test_auto_clamped_rules_skip_end_keys_without_cycles():
    fc = curve([(0, 0), (10, 10), (12, 0)], extrapolation="linear")
    # the first key has no previous neighbour: it is not flattened although it is a minimum
    (_, ly), (_, ry) = fc.handles()[0]
    assert ly != 0.0 and ry != 0.0


# --- step 4: vector --------------------------------------------------------------


def test_vector_handles_point_a_third_of_the_way_to_the_neighbours():
    fc = curve([(0, 0), (9, 3), (15, -3)], types=("vector", "vector"))
    h = fc.handles()
    close(h[1, 0], [9 - 3, 3 - 1])
    close(h[1, 1], [9 + 2, 3 - 2])
    # ends use the mirrored neighbour
    close(h[0, 0], [-3, -1])
    close(h[2, 1], [17, -5])


# --- step 5: aligned -----------------------------------------------------------------


def _lengths_and_cross(h, key):
    left = h[0] - key
    right = h[1] - key
    cross = left[0] * right[1] - left[1] * right[0]
    return np.hypot(*left), np.hypot(*right), cross, float(np.dot(left, right))


def test_aligned_left_turns_to_oppose_right_when_left_not_selected():
    key = Key(10, 2, handle_left_type="aligned", handle_right_type="aligned",
              handle_left=(8, 5), handle_right=(13, 3), select_left_handle=False)
    fc = FCurve([Key(0, 0), key, Key(20, 0)])
    fc.update()
    h = fc.handles()[1]
    close(h[1], [13, 3])  # the right handle wins
    la, lb, cross, dot = _lengths_and_cross(h, np.array([10.0, 2.0]))
    close(la, np.hypot(2, 3))
    assert abs(cross) < 1e-5 and dot < 0


def test_aligned_right_turns_when_left_is_selected():
    key = Key(10, 2, handle_left_type="aligned", handle_right_type="aligned",
              handle_left=(8, 5), handle_right=(13, 3), select_left_handle=True)
    fc = FCurve([Key(0, 0), key, Key(20, 0)])
    fc.update()
    h = fc.handles()[1]
    close(h[0], [8, 5])  # the selected left handle wins
    la, lb, cross, dot = _lengths_and_cross(h, np.array([10.0, 2.0]))
    close(lb, np.hypot(3, 1))
    assert abs(cross) < 1e-5 and dot < 0


def test_aligned_follows_an_auto_or_vector_side():
    for other in ("auto", "vector"):
        key = Key(10, 3, handle_left_type="aligned", handle_right_type=other,
                  handle_left=(7, 1))
        fc = FCurve([Key(0, 0), key, Key(20, 1)])
        fc.update()
        h = fc.handles()[1]
        la, _, cross, dot = _lengths_and_cross(h, np.array([10.0, 3.0]))
        close(la, np.hypot(3, 2))
        assert abs(cross) < 1e-5 and dot < 0


def test_free_side_disables_alignment():
    key = Key(10, 3, handle_left_type="aligned", handle_right_type="free",
              handle_left=(7, 1), handle_right=(12, 9))
    fc = FCurve([Key(0, 0), key, Key(20, 1)])
    fc.update()
    close(fc.handles()[1], [[7, 1], [12, 9]])


# --- step 6: end keys ------------------------------------------------------------------


def test_end_keys_flat_with_constant_extrapolation_sloped_with_linear():
    pts = [(0, 0), (10, 6), (20, 2)]
    flat = curve(pts, types=("auto", "auto"), extrapolation="constant")
    assert flat.handles()[0, :, 1].tolist() == [0.0, 0.0]
    assert flat.handles()[2, :, 1].tolist() == [2.0, 2.0]
    lin = curve(pts, types=("auto", "auto"), extrapolation="linear")
    (_, _), (rx, ry) = lin.handles()[0]
    close(ry / rx, 0.6)  # secant slope toward the only neighbour


def test_mixed_end_key_types_are_not_flattened():
    keys = [Key(0, 0, handle_left_type="vector", handle_right_type="auto"), Key(10, 6),
            Key(20, 2)]
    fc = FCurve(keys)
    fc.update()
    assert fc.handles()[0, 1, 1] != 0.0


# --- step 7: free handles and short curves -----------------------------------------------


def test_free_handles_are_kept():
    keys = [Key(0, 0, handle_left_type="free", handle_right_type="free",
                handle_left=(-2, 1), handle_right=(4, -5)), Key(10, 1)]
    fc = FCurve(keys)
    fc.update()
    close(fc.handles()[0], [[-2, 1], [4, -5]])


def test_single_key_gets_no_recalculation():
    keys = [Key(5, 1, handle_left_type="auto", handle_right_type="auto",
                handle_left=(5, 3), handle_right=(5, 4))]
    fc = FCurve(keys)
    fc.update()
    close(fc.handles()[0], [[5, 3], [5, 4]])


# --- sort, swap, clamp, merge -----------------------------------------------------------------


def test_update_sorts_keys():
    fc = curve([(20, 1), (0, 0), (10, 4)])
    assert [k.frame for k in fc.keys] == [0, 10, 20]


def test_crossed_handles_are_swapped_else_clamped():
    swapped = Key(10, 4, handle_left_type="free", handle_right_type="free",
                  handle_left=(13, 5), handle_right=(7, 2))
    clamped = Key(20, 1, handle_left_type="free", handle_right_type="free",
                  handle_left=(22, 0), handle_right=(25, 3))
    fc = FCurve([Key(0, 0), swapped, clamped])
    fc.update()
    close(fc.handles()[1], [[7, 2], [13, 5]])
    # left handle only: clamped to the key (then the 0.001 time clamp), height kept
    assert fc.handles()[2, 0, 0] == time_clamp_bounds(20.0)[0]
    assert fc.handles()[2, 0, 1] == 0.0


def test_keys_closer_than_a_hundredth_merge_later_wins():
    fc = curve([(0, 0), (10.25, 4), (10.255, 6), (20, 1)])
    assert [(k.frame, k.value) for k in fc.keys] == [(0, 0), (10.25, 6), (20, 1)]


def test_merged_key_keeps_its_own_frame_when_whole():
    fc = curve([(0, 0), (9.995, 4), (10.0, 6), (20, 1)])
    assert [(k.frame, k.value) for k in fc.keys] == [(0, 0), (10.0, 6), (20, 1)]


def test_merge_anchors_on_the_first_frame_so_chains_merge():
    fc = curve([(0, 0), (10.2, 4), (10.205, 6), (10.211, 8), (10.2149, 9), (20, 1)])
    # 10.211 is 0.011 after 10.2: kept; 10.2149 is 0.0039 after 10.211: merged into it
    assert [(k.frame, k.value) for k in fc.keys] == [(0, 0), (10.2, 6), (10.211, 9), (20, 1)]


def test_merge_moves_handles_with_the_key():
    keys = [Key(0, 0), Key(10.25, 4),
            Key(10.256, 6, handle_left_type="free", handle_right_type="free",
                handle_left=(9.256, 5), handle_right=(11.256, 7)), Key(20, 1)]
    fc = FCurve(keys)
    fc.update()
    close(fc.handles()[1], [[9.25, 5], [11.25, 7]], abs_=1e-9)


# --- cont_accel -----------------------------------------------------------------------------


def _bezier_second_derivatives(fc):
    """d2y/dx2 at both ends of every segment; x(t) is linear when handles span 1/3."""
    h = fc.handles()
    kx = np.array([k.frame for k in fc.keys])
    ky = np.array([k.value for k in fc.keys])
    out = []
    for i in range(len(kx) - 1):
        p0, p1, p2, p3 = ky[i], h[i, 1, 1], h[i + 1, 0, 1], ky[i + 1]
        dx = kx[i + 1] - kx[i]
        out.append((6 * (p0 - 2 * p1 + p2) / dx**2, 6 * (p1 - 2 * p2 + p3) / dx**2))
    return out


def test_cont_accel_handles_span_a_third_of_each_interval():
    fc = curve([(0, 0), (3, 2), (11, -1), (14, 4), (30, 0)], types=("auto", "auto"),
               smoothing="cont_accel", extrapolation="linear")
    h = fc.handles()
    kx = np.array([k.frame for k in fc.keys])
    close(h[1:, 0, 0], kx[1:] - np.diff(kx) / 3)
    close(h[:-1, 1, 0], kx[:-1] + np.diff(kx) / 3)


def test_cont_accel_gives_continuous_acceleration_and_free_ends():
    fc = curve([(0, 0), (3, 2), (11, -1), (14, 4), (30, 0)], types=("auto", "auto"),
               smoothing="cont_accel", extrapolation="linear")
    acc = _bezier_second_derivatives(fc)
    for (_, end), (start, _) in zip(acc[:-1], acc[1:], strict=True):
        assert end == pytest.approx(start, rel=1e-4, abs=1e-5)
    assert acc[0][0] == pytest.approx(0.0, abs=1e-5)  # zero acceleration at the free ends
    assert acc[-1][1] == pytest.approx(0.0, abs=1e-5)


def test_cont_accel_auto_clamped_does_not_overshoot():
    pts = [(0, 0), (2, 5), (3, 5.2), (10, 6), (12, 20), (20, 21)]
    fc = curve(pts, smoothing="cont_accel")
    h = fc.handles()
    ky = [y for _, y in pts]
    for i in range(len(pts) - 1):
        lo, hi = sorted((ky[i], ky[i + 1]))
        assert lo - 1e-6 <= h[i, 1, 1] <= hi + 1e-6
        assert lo - 1e-6 <= h[i + 1, 0, 1] <= hi + 1e-6


def test_cont_accel_differs_from_legacy():
    pts = [(0, 0), (3, 2), (11, -1), (14, 4)]
    a = curve(pts, smoothing="none").handles()
    b = curve(pts, smoothing="cont_accel").handles()
    assert not np.allclose(a, b)
