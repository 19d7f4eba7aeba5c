"""CYCLES modifier rules (reference section 3): time mapping, boundaries, cycle-aware handles."""

from __future__ import annotations

import numpy as np
import pytest

from spline import FCurve, Key

PTS = [(2.0, 0.0), (5.0, 3.0), (11.0, -1.0), (18.0, 2.0)]  # period 16, change 2 per cycle
X0, X1, P, D = 2.0, 18.0, 16.0, 2.0


def curve(before, after, pts=PTS, types=("auto_clamped", "auto_clamped"), extrapolation="constant",
          smoothing="none"):
    keys = [Key(x, y, handle_left_type=types[0], handle_right_type=types[1]) for x, y in pts]
    fc = FCurve(keys, extrapolation=extrapolation, cycles={"before": before, "after": after},
                auto_smoothing=smoothing)
    fc.update()
    return fc


def plain(fc):
    """The same keys and handles without cycles, to evaluate inside the range."""
    keys = [Key(k.frame, k.value, interpolation=k.interpolation, handle_left_type="free",
                handle_right_type="free", handle_left=k.handle_left, handle_right=k.handle_right)
            for k in fc.keys]
    out = FCurve(keys)
    out.update()
    return out


# frames strictly inside cycles (not on period boundaries)
OUTSIDE = np.array([-40.3, -25.7, -13.1, -3.9, 0.6, 19.2, 23.5, 37.9, 51.3, 70.2])


def test_repeat_maps_time_into_the_range():
    fc = curve("repeat", "repeat")
    inside = X0 + np.mod(OUTSIDE - X0, P)
    np.testing.assert_allclose(fc.evaluate(OUTSIDE), plain(fc).evaluate(inside), atol=2e-5)


def test_repeat_offset_adds_the_change_per_cycle():
    fc = curve("repeat_offset", "repeat_offset")
    k = np.floor((OUTSIDE - X0) / P)  # cycles away from the first one
    inside = X0 + np.mod(OUTSIDE - X0, P)
    np.testing.assert_allclose(fc.evaluate(OUTSIDE), plain(fc).evaluate(inside) + k * D,
                               atol=2e-5)


def test_mirror_runs_odd_cycles_backwards():
    fc = curve("mirror", "mirror")
    k = np.floor((OUTSIDE - X0) / P)
    u = np.mod(OUTSIDE - X0, P)
    inside = np.where(k % 2 == 0, X0 + u, X1 - u)
    np.testing.assert_allclose(fc.evaluate(OUTSIDE), plain(fc).evaluate(inside), atol=2e-5)


def test_repeat_boundaries_take_the_value_from_the_range_side():
    fc = curve("repeat", "repeat")
    after = X1 + P * np.arange(1, 4)
    before = X0 - P * np.arange(1, 4)
    np.testing.assert_array_equal(fc.evaluate(after), PTS[-1][1])  # last key, not the first
    np.testing.assert_array_equal(fc.evaluate(before), PTS[0][1])


def test_repeat_offset_boundaries():
    fc = curve("repeat_offset", "repeat_offset")
    k = np.arange(1, 4)
    np.testing.assert_allclose(fc.evaluate(X1 + P * k), PTS[-1][1] + k * D)
    np.testing.assert_allclose(fc.evaluate(X0 - P * k), PTS[0][1] - k * D)


def test_mirror_boundaries_flip_on_odd_cycles():
    fc = curve("mirror", "mirror")
    first, last = PTS[0][1], PTS[-1][1]
    np.testing.assert_array_equal(fc.evaluate(X1 + P * np.arange(1, 5)), [first, last, first, last])
    np.testing.assert_array_equal(fc.evaluate(X0 - P * np.arange(1, 5)), [last, first, last, first])


def test_none_side_uses_the_curve_extrapolation():
    fc = curve("none", "repeat", extrapolation="linear", types=("vector", "vector"))
    slope = (PTS[0][1] - fc.handles()[0, 0, 1]) / (PTS[0][0] - fc.handles()[0, 0, 0])
    assert fc.evaluate(-8.0) == pytest.approx(PTS[0][1] + slope * (-8.0 - X0), rel=1e-6)
    assert fc.evaluate(X1 + 3.0) == pytest.approx(plain(fc).evaluate(X0 + 3.0), abs=2e-5)


def test_cycle_aware_handles_see_the_wrapped_neighbours():
    cyc = curve("repeat", "repeat", types=("auto", "auto"))
    # the first key's previous neighbour is key[n-2] shifted back one period,
    # the last key's next neighbour is key[1] shifted forward
    h = cyc.handles()
    prev = np.array(PTS[-2]) - (X1 - X0, PTS[-1][1] - PTS[0][1])
    nxt = np.array(PTS[1])
    k = np.array(PTS[0])
    la, lb = k[0] - prev[0], nxt[0] - k[0]
    slope = ((nxt[1] - k[1]) / lb + (k[1] - prev[1]) / la) / 2
    la, lb = min(la, 5 * lb), min(lb, 5 * min(la, 5 * lb))
    np.testing.assert_allclose(h[0, 1], [k[0] + lb / 2.5614, k[1] + slope * lb / 2.5614],
                               rtol=1e-6)
    # no constant-extrapolation flattening of the end keys
    assert h[0, 1, 1] != PTS[0][1]
    # the ends match: the last key's handles are the first key's, one period later
    np.testing.assert_allclose(h[-1] - h[0], [[P, D], [P, D]], rtol=1e-5, atol=1e-5)


def test_cycle_aware_handles_need_repeat_modes_on_both_sides():
    for before, after in (("mirror", "repeat"), ("none", "repeat"), ("repeat", "mirror")):
        fc = curve(before, after, types=("auto", "auto"))
        assert fc.handles()[0, :, 1].tolist() == [PTS[0][1], PTS[0][1]]  # flattened as usual


def test_cycle_aware_handles_need_fully_auto_end_keys():
    pts = PTS
    keys = [Key(x, y, handle_left_type="auto", handle_right_type="auto") for x, y in pts]
    keys[0].handle_left_type = "vector"
    fc = FCurve(keys, cycles={"before": "repeat", "after": "repeat"})
    fc.update()
    h = fc.handles()
    assert h[-1, 1, 1] == PTS[-1][1]  # the last key is flattened: no wrap-around


def test_auto_clamped_flattening_at_one_end_flattens_both():
    pts = [(0.0, 0.0), (4.0, 2.0), (8.0, 5.0), (12.0, 1.0)]
    fc = curve("repeat", "repeat", pts=pts)
    h = fc.handles()
    # the first key is a minimum of the wrapped curve (neighbours 5 - 1 = 4 and 2)
    assert h[0, :, 1].tolist() == [0.0, 0.0]
    assert h[-1, :, 1].tolist() == [1.0, 1.0]


def test_cycles_with_cont_accel_are_smooth_across_the_seam():
    fc = curve("repeat", "repeat", types=("auto", "auto"), smoothing="cont_accel")
    eps = 1e-3
    left = fc.derivative(np.array([X1 - eps]))[0]
    right = fc.derivative(np.array([X1 + eps]))[0]
    assert left == pytest.approx(right, rel=1e-2)


def test_derivative_flips_sign_on_mirrored_cycles():
    fc = curve("mirror", "mirror")
    f = 5.0 + P  # one mirrored cycle after the start: time runs backwards
    np.testing.assert_allclose(fc.derivative([f]), -plain(fc).derivative([X1 - (f - X1)]),
                               rtol=1e-6)
