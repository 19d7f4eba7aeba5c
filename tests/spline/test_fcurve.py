"""F-curve evaluation rules (reference section 2), derivative, JSON, public evaluate()."""

from __future__ import annotations

import json

import numpy as np
import pytest

import spline
from spline import FCurve, Key


def free_key(x, y, left, right, **kw):
    return Key(float(x), float(y), handle_left_type="free", handle_right_type="free",
               handle_left=left, handle_right=right, **kw)


def bezier_point(p, t):
    """de Casteljau, independent of the engine's power-basis evaluation."""
    p = np.asarray(p, dtype=float)
    while len(p) > 1:
        p = (1 - t) * p[:-1] + t * p[1:]
    return p[0]


def bezier_value_at_frame(p, frame):
    """y where x(t) = frame, by bisection on a monotone x(t)."""
    lo, hi = 0.0, 1.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if bezier_point(p, mid)[0] < frame:
            lo = mid
        else:
            hi = mid
    return bezier_point(p, 0.5 * (lo + hi))[1]


# --- inside the range -------------------------------------------------------------


def test_bezier_segment_matches_de_casteljau():
    keys = [free_key(0, 0, (-1, 0), (3, 4)), free_key(10, 2, (6, -3), (12, 2))]
    fc = FCurve(keys)
    fc.update()
    ctrl = [(0, 0), (3, 4), (6, -3), (10, 2)]
    frames = np.linspace(0.3, 9.7, 25)
    expected = [bezier_value_at_frame(ctrl, f) for f in np.float32(frames).astype(float)]
    np.testing.assert_allclose(fc.evaluate(frames), expected, rtol=1e-5, atol=1e-5)


def test_linear_and_constant_segments():
    fc = FCurve([Key(0, 1, interpolation="linear"), Key(4, 3, interpolation="constant"),
                 Key(8, -1)])
    v = fc.evaluate([1.0, 2.0, 3.0, 5.0, 7.9])
    np.testing.assert_allclose(v, [1.5, 2.0, 2.5, 3.0, 3.0], rtol=1e-6)


def test_segment_uses_the_starting_keys_interpolation():
    fc = FCurve([Key(0, 0, interpolation="constant"), Key(10, 10, interpolation="linear"),
                 Key(20, 0)])
    assert fc.evaluate(5.0) == 0.0
    assert fc.evaluate(15.0) == pytest.approx(5.0)


def test_easing_segment_uses_penner_with_key_parameters():
    fc = FCurve([Key(2, 1, interpolation="back", easing="ease_in", back=2.0), Key(6, 5)])
    u = np.array([0.25, 0.5, 0.75])
    expected = 1 + 4 * (u * u * (3.0 * u - 2.0))
    np.testing.assert_allclose(fc.evaluate(2 + 4 * u), expected, rtol=1e-6)


def test_frames_within_a_ten_thousandth_of_a_key_take_its_value():
    fc = FCurve([Key(0, 0, interpolation="linear"), Key(10, 10, interpolation="linear"),
                 Key(20, 0)])
    assert fc.evaluate(10.00009) == 10.0
    assert fc.evaluate(9.99991) == 10.0
    assert fc.evaluate(10.0003) == pytest.approx(9.9997, abs=1e-5)


def test_flat_bezier_segment_is_that_value():
    fc = FCurve([Key(0, 3), Key(10, 3), Key(20, 3)])
    np.testing.assert_array_equal(fc.evaluate(np.linspace(-5, 25, 31)), 3.0)


def test_frame_is_rounded_to_float32():
    fc = FCurve([Key(0, 0, interpolation="linear"), Key(1, 1)])
    f = 0.1
    assert fc.evaluate(f) == pytest.approx(float(np.float32(f)), abs=1e-7)
    assert fc.evaluate(f) == fc.evaluate(float(np.float32(f)))


# --- overlap correction ---------------------------------------------------------------


def test_overlapping_handle_is_scaled_to_the_next_key_at_evaluation_only():
    keys = [free_key(0, 0, (-1, 0), (25, 10)), free_key(10, 2, (8, 2), (11, 2))]
    fc = FCurve(keys)
    fc.update()
    # stored handle unchanged
    np.testing.assert_array_equal(fc.handles()[0, 1], [25, 10])
    # evaluation uses P1 scaled about P0 by 10/25: (10, 4)
    ctrl = [(0, 0), (10, 4), (8, 2), (10, 2)]
    frames = np.linspace(0.5, 9.5, 10)
    expected = [bezier_value_at_frame(ctrl, f) for f in np.float32(frames).astype(float)]
    np.testing.assert_allclose(fc.evaluate(frames), expected, rtol=1e-4, atol=1e-4)


def test_handles_crossing_each_other_are_not_corrected():
    keys = [free_key(0, 0, (-1, 0), (8, 5)), free_key(10, 2, (2, -4), (11, 2))]
    fc = FCurve(keys)
    fc.update()
    ctrl = [(0, 0), (8, 5), (2, -4), (10, 2)]
    frames = np.linspace(0.5, 9.5, 10)
    expected = [bezier_value_at_frame(ctrl, f) for f in np.float32(frames).astype(float)]
    np.testing.assert_allclose(fc.evaluate(frames), expected, rtol=1e-4, atol=1e-4)


def test_corrected_x_is_monotonic_so_values_are_single_valued():
    rng = np.random.default_rng(5)
    for _ in range(20):
        hx = rng.uniform(0.1, 40)
        keys = [free_key(0, 0, (-1, 0), (hx, rng.normal() * 5)),
                free_key(10, 1, (10 - rng.uniform(0.1, 40), rng.normal() * 5), (11, 1))]
        fc = FCurve(keys)
        fc.update()
        v = fc.evaluate(np.linspace(0.01, 9.99, 200))
        assert np.all(np.isfinite(v))


# --- extrapolation -------------------------------------------------------------------------


def test_constant_extrapolation_holds_end_values():
    fc = FCurve([free_key(0, 1, (-1, 0), (1, 2)), free_key(10, 3, (9, 2), (11, 7))])
    np.testing.assert_array_equal(fc.evaluate([-100.0, 0.0, 10.0, 55.0]), [1, 1, 3, 3])


def test_linear_extrapolation_follows_outer_handles():
    fc = FCurve([free_key(0, 1, (-2, 0), (1, 2)), free_key(10, 3, (9, 2), (11, 7))],
                extrapolation="linear")
    np.testing.assert_allclose(fc.evaluate([-4.0, 12.0]), [1 - 4 * 0.5, 3 + 2 * 4.0], rtol=1e-6)


def test_linear_end_key_extrapolates_through_the_neighbouring_key():
    keys = [Key(0, 1, interpolation="linear", handle_left_type="free", handle_left=(-1, 5)),
            Key(10, 2, interpolation="bezier"), Key(20, 4, interpolation="linear")]
    fc = FCurve(keys, extrapolation="linear")
    np.testing.assert_allclose(fc.evaluate([-10.0, 30.0]), [0.0, 6.0], rtol=1e-6)


def test_constant_end_key_gives_constant_extrapolation():
    keys = [Key(0, 1, interpolation="constant"), Key(10, 2, interpolation="constant")]
    fc = FCurve(keys, extrapolation="linear")
    np.testing.assert_array_equal(fc.evaluate([-10.0, 30.0]), [1.0, 2.0])


def test_easing_end_key_extrapolates_along_its_handle():
    keys = [Key(0, 0, interpolation="elastic"), Key(10, 5, interpolation="bounce",
                                                    handle_right_type="free",
                                                    handle_right=(12, 6))]
    fc = FCurve(keys, extrapolation="linear")
    assert fc.evaluate(14.0) == pytest.approx(5 + 0.5 * 4, rel=1e-6)


def test_linear_extrapolation_uses_the_uncorrected_handle():
    keys = [free_key(0, 0, (-1, 0), (1, 0)), free_key(10, 2, (9, 2), (40, 8))]
    fc = FCurve(keys, extrapolation="linear")
    assert fc.evaluate(20.0) == pytest.approx(2 + 10 * 6 / 30, rel=1e-6)


# --- derivative ------------------------------------------------------------------------------


@pytest.mark.parametrize("interp", ["bezier", "linear", "sine", "back", "elastic", "expo"])
def test_derivative_matches_finite_differences(interp):
    keys = [Key(0, 0, interpolation=interp), Key(7, 3, interpolation=interp),
            Key(15, -2, interpolation=interp), Key(21, 1)]
    fc = FCurve(keys, extrapolation="linear")
    f = np.array([-3.0, 1.3, 3.1, 6.2, 9.7, 13.3, 17.9, 25.0])
    h = 1e-3
    fd = (fc.evaluate(f + h) - fc.evaluate(f - h)) / (2 * h)
    np.testing.assert_allclose(fc.derivative(f), fd, rtol=2e-3, atol=2e-3)


def test_derivative_is_zero_on_constant_parts():
    fc = FCurve([Key(0, 1, interpolation="constant"), Key(5, 2)])
    np.testing.assert_array_equal(fc.derivative([-1.0, 2.0, 9.0]), 0.0)


# --- shapes and API ------------------------------------------------------------------------


def test_evaluate_keeps_the_shape_of_frames():
    fc = FCurve([Key(0, 0), Key(10, 1)])
    frames = np.linspace(0, 10, 12).reshape(3, 4)
    assert fc.evaluate(frames).shape == (3, 4)
    assert fc.derivative(frames).shape == (3, 4)
    assert np.ndim(fc.evaluate(5.0)) == 0


def test_sorted_and_unsorted_frames_give_identical_values():
    rng = np.random.default_rng(7)
    keys = [Key(float(x), float(y), interpolation=rng.choice(["bezier", "linear", "sine"]))
            for x, y in zip(np.cumsum(rng.uniform(0.5, 5, 40)), rng.normal(size=40), strict=True)]
    fc = FCurve(keys, extrapolation="linear")
    frames = np.sort(rng.uniform(-10, 130, 20000))
    sorted_values = fc.evaluate(frames)
    perm = rng.permutation(frames.size)
    np.testing.assert_array_equal(fc.evaluate(frames[perm]), sorted_values[perm])


def test_evaluate_prepares_lazily_and_after_setting_changes():
    fc = FCurve([Key(0, 0), Key(10, 4)])
    assert fc.evaluate(20.0) == 4.0
    fc.extrapolation = "linear"
    assert fc.evaluate(20.0) != 4.0  # settings change is picked up without update()


def test_empty_curve_evaluates_to_zero():
    np.testing.assert_array_equal(FCurve([]).evaluate([0.0, 5.0]), 0.0)


def test_handles_shape():
    fc = FCurve([Key(0, 0), Key(10, 4), Key(20, 1)])
    assert fc.handles().shape == (3, 2, 2)


# --- JSON --------------------------------------------------------------------------------


TRACK = {
    "target": "ball/location.x",
    "keys": [
        {"frame": 1, "value": 0.0},
        {"frame": 12, "value": 2.5, "interpolation": "elastic", "easing": "ease_out",
         "amplitude": 1.5, "period": 2.0},
        {"frame": 20, "value": 1.0, "handle_left_type": "free", "handle_right_type": "aligned",
         "handle_left": [17.0, 3.0], "handle_right": [24.0, -1.0]},
        {"frame": 30, "value": 4.0, "handle_left_type": "vector", "interpolation": "linear"},
    ],
    "extrapolation": "linear",
    "cycles": {"before": "mirror", "after": "repeat_offset"},
    "auto_smoothing": "cont_accel",
}


def test_from_dict_applies_defaults():
    fc = FCurve.from_dict({"keys": [{"frame": 0, "value": 1}]})
    k = fc.keys[0]
    assert (k.interpolation, k.easing, k.handle_left_type, k.handle_right_type) == (
        "bezier", "auto", "auto_clamped", "auto_clamped")
    assert (k.back, k.amplitude, k.period) == (1.70158, 0.8, 4.1)
    assert (fc.extrapolation, fc.cycles, fc.auto_smoothing) == ("constant", None, "none")


def test_json_round_trip_is_lossless():
    first = FCurve.from_dict(TRACK).to_dict()
    text = json.dumps(first)
    second = FCurve.from_dict(json.loads(text)).to_dict()
    assert second == first
    third = FCurve.from_dict(json.loads(json.dumps(second))).to_dict()
    assert third == second
    assert all("handle_left" in k and "handle_right" in k for k in first["keys"])
    assert "target" not in first


def test_round_trip_preserves_values():
    a = FCurve.from_dict(TRACK)
    b = FCurve.from_dict(json.loads(json.dumps(a.to_dict())))
    frames = np.linspace(-30, 70, 301)
    np.testing.assert_array_equal(a.evaluate(frames), b.evaluate(frames))


@pytest.mark.parametrize("bad, message", [
    ({"keys": "nope"}, "track.keys: expected a list"),
    ({"keys": [{"frame": 1}]}, r"track.keys\[0\].value: expected a number"),
    ({"keys": [{"frame": 1, "value": 2, "interpolation": "wiggle"}]},
     r"track.keys\[0\].interpolation: 'wiggle' is not one of"),
    ({"keys": [{"frame": 1, "value": 2, "handle_left": [1]}]},
     r"track.keys\[0\].handle_left: expected \[frame, value\]"),
    ({"keys": [{"frame": 1, "value": 2}], "extrapolation": "cubic"},
     "track.extrapolation: 'cubic' is not one of"),
    ({"keys": [{"frame": 1, "value": 2}], "cycles": {"after": "bounce"}},
     "track.cycles.after: 'bounce' is not one of"),
    ({"keys": [{"frame": 1, "value": 2}], "auto_smoothing": "extra"},
     "track.auto_smoothing: 'extra' is not one of"),
])
def test_bad_track_dicts_are_refused_with_the_path(bad, message):
    with pytest.raises(ValueError, match=message):
        FCurve.from_dict(bad)


def test_spline_evaluate_accepts_curves_objects_and_dicts():
    fc = FCurve.from_dict(TRACK)
    frames = np.array([0.0, 5.0, 15.5, 40.0])

    class Holder:
        fcurve = fc

    expected = fc.evaluate(frames)
    np.testing.assert_array_equal(spline.evaluate(fc, frames), expected)
    np.testing.assert_array_equal(spline.evaluate(Holder(), frames), expected)
    np.testing.assert_array_equal(spline.evaluate(TRACK, frames), expected)
    with pytest.raises(TypeError, match="cannot evaluate"):
        spline.evaluate(42, frames)


def test_back_and_elastic_parameters_only_affect_their_own_easing():
    def values(**params):
        keys = [Key(0, 0, interpolation="back", easing="ease_in", **params),
                Key(5, 3, interpolation="elastic", easing="ease_out", **params), Key(9, 1)]
        return FCurve(keys).evaluate(np.linspace(0.5, 8.5, 17))

    base = values(back=1.70158, amplitude=0.8, period=4.1)
    changed_elastic_params = values(back=1.70158, amplitude=3.0, period=1.0)
    changed_back = values(back=3.0, amplitude=0.8, period=4.1)
    np.testing.assert_array_equal(base[:9], changed_elastic_params[:9])  # back segment
    np.testing.assert_array_equal(base[10:], changed_back[10:])  # elastic segment
    assert not np.array_equal(base[:9], changed_back[:9])
    assert not np.array_equal(base[10:], changed_elastic_params[10:])


def test_zero_length_outer_handle_extrapolates_flat():
    # a single key is not recalculated, so its handles may sit on the key
    key = Key(3, 2, handle_left_type="free", handle_right_type="free", handle_left=(3, 9),
              handle_right=(5, 3))
    fc = FCurve([key], extrapolation="linear")
    assert fc.evaluate(-10.0) == 2.0  # zero x-length left handle: constant
    assert fc.evaluate(7.0) == pytest.approx(2 + 0.5 * 4)  # right handle slope
