"""Easing presets: the table, and applying a preset to an f-curve segment."""

import math

import numpy as np
import pytest

from spline.fcurve import FCurve, Key
from spline.presets import (
    PRESETS,
    Preset,
    apply_preset,
    get_preset,
    list_presets,
    preset_timing,
    segment_timing,
)
from spline.timing import KEYWORDS, cubic_bezier, steps

# ---------------------------------------------------------------------------
# the table
# ---------------------------------------------------------------------------


def normalise(name):
    return "".join(ch for ch in name.lower() if ch not in "-_ ")


def test_names_and_labels_are_unique_and_picker_ready():
    presets = list_presets()
    assert len(presets) == len(PRESETS) == 5 + 8 * 3 + 3
    names = [p.name for p in presets]
    assert len({normalise(n) for n in names}) == len(names)
    assert len({(p.group, p.label) for p in presets}) == len(presets)
    assert all(isinstance(p, Preset) and p.label and p.group for p in presets)
    assert [p.name for p in presets[:5]] == list(KEYWORDS)  # CSS keywords first


def test_css_keywords_are_presets_with_spec_values():
    for name, points in KEYWORDS.items():
        assert get_preset(name).control_points == points
    assert get_preset("EASE_IN_OUT") is get_preset("ease-in-out")
    assert get_preset("ease in out back").name == "easeInOutBack"


def test_every_preset_is_a_valid_css_curve():
    for p in PRESETS:
        f = p.timing()
        assert 0 <= p.x1 <= 1 and 0 <= p.x2 <= 1
        assert f(0.0) == 0.0 and f(1.0) == 1.0
        assert cubic_bezier(*p.control_points)(0.3) == f(0.3)


def penner_in(family, x):
    """Penner's ease-in equations on [0, 1] (the curves easings.net approximates)."""
    c1 = 1.70158
    return {
        "Sine": lambda: 1 - np.cos(x * np.pi / 2),
        "Quad": lambda: x**2,
        "Cubic": lambda: x**3,
        "Quart": lambda: x**4,
        "Quint": lambda: x**5,
        "Expo": lambda: np.where(x == 0, 0.0, 2.0 ** (10 * x - 10)),
        "Circ": lambda: 1 - np.sqrt(1 - x**2),
        "Back": lambda: (c1 + 1) * x**3 - c1 * x**2,
    }[family]()


@pytest.mark.parametrize(
    "family", ["Sine", "Quad", "Cubic", "Quart", "Quint", "Expo", "Circ", "Back"]
)
def test_penner_presets_approximate_the_equations(family):
    x = np.linspace(0, 1, 401)
    ease_in = penner_in(family, x)
    ease_out = 1 - penner_in(family, 1 - x)
    first = penner_in(family, np.clip(2 * x, 0.0, 1.0)) / 2
    second = 1 - penner_in(family, np.clip(2 - 2 * x, 0.0, 1.0)) / 2
    ease_in_out = np.where(x < 0.5, first, second)
    # cubic-bezier approximations: close, not equal; one cubic cannot follow the
    # two halves of an in-out curve as closely
    for mode, expected, bound in (
        ("In", ease_in, 0.015),
        ("Out", ease_out, 0.015),
        ("InOut", ease_in_out, 0.06),
    ):
        got = get_preset(f"ease{mode}{family}").timing()(x)
        assert np.abs(got - expected).max() < bound, (mode, family)


def test_after_effects_easy_ease():
    ease = get_preset("easyEase")
    assert ease.x1 == pytest.approx(0.3333) and ease.x2 == pytest.approx(
        0.6667
    )  # 33.33 % influence
    f = ease.timing()
    assert f.slope(0.0) == pytest.approx(0.0, abs=1e-12)  # speed 0 at both keys
    assert f.slope(1.0) == pytest.approx(0.0, abs=1e-12)
    ease_in, ease_out = get_preset("easyEaseIn").timing(), get_preset("easyEaseOut").timing()
    assert ease_out.slope(0.0) == pytest.approx(0.0, abs=1e-12)
    assert ease_out.slope(1.0) == pytest.approx(1.0)  # linear key: average speed
    assert ease_in.slope(0.0) == pytest.approx(1.0)
    assert ease_in.slope(1.0) == pytest.approx(0.0, abs=1e-12)


def test_preset_timing_accepts_names_text_and_functions():
    assert preset_timing("ease").control_points == KEYWORDS["ease"]
    assert preset_timing("cubic-bezier(.2, .8, .2, 1)").control_points == (0.2, 0.8, 0.2, 1.0)
    f = cubic_bezier(0.1, 0.2, 0.3, 0.4)
    assert preset_timing(f) is f
    assert preset_timing(get_preset("easeOutBack")).control_points == (0.34, 1.56, 0.64, 1.0)
    with pytest.raises(ValueError, match="cannot be expressed with Bézier handles"):
        preset_timing(steps(3))
    with pytest.raises(ValueError, match="cannot be expressed"):
        preset_timing("steps(4)")
    with pytest.raises(ValueError, match="unknown easing preset 'wobble'"):
        preset_timing("wobble")
    with pytest.raises(KeyError, match="unknown easing preset"):
        get_preset("wobble")


# ---------------------------------------------------------------------------
# applying to an f-curve
# ---------------------------------------------------------------------------


def make_curve():
    keys = [Key(1.0, 0.0), Key(13.0, 5.0), Key(21.0, 2.0), Key(45.0, 2.5)]
    curve = FCurve(keys)
    curve.update()
    return curve


def clamped_x(f0, f1, x1, x2):
    """Handle x after the f-curve's time clamp: at least 0.001 frame from its key (float32)."""
    df = f1 - f0
    right = max(f0 + x1 * df, float(np.nextafter(np.float32(f0 + 0.001), np.float32(np.inf))))
    left = min(f0 + x2 * df, float(np.nextafter(np.float32(f1 - 0.001), np.float32(-np.inf))))
    return (right - f0) / df, (left - f0) / df


@pytest.mark.parametrize("name", [p.name for p in PRESETS])
@pytest.mark.parametrize("key_index", [0, 1, 2])
def test_applied_preset_evaluates_as_the_css_curve(name, key_index):
    curve = make_curve()
    apply_preset(curve, key_index, name)
    a, b = curve.keys[key_index], curve.keys[key_index + 1]
    f0, v0, df, dv = a.frame, a.value, b.frame - a.frame, b.value - a.value
    assert a.interpolation == "bezier"
    assert a.handle_right_type == "free" and b.handle_left_type == "free"
    preset = get_preset(name)
    x1, y1, x2, y2 = preset.control_points
    if preset.timing().is_identity:  # placed at thirds: the same straight line
        x1, y1, x2, y2 = 1 / 3, 1 / 3, 2 / 3, 2 / 3
    np.testing.assert_allclose(a.handle_right[1], v0 + y1 * dv, rtol=1e-6)
    np.testing.assert_allclose(b.handle_left[1], v0 + y2 * dv, rtol=1e-6)
    cx1, cx2 = clamped_x(f0, b.frame, x1, x2)
    np.testing.assert_allclose(a.handle_right[0], f0 + cx1 * df, rtol=1e-6)
    np.testing.assert_allclose(b.handle_left[0], f0 + cx2 * df, rtol=1e-6)
    # frames on a 1/64 grid are exact in float32, which the f-curve evaluates in
    frames = f0 + np.arange(1, int(df * 64)) / 64.0
    progress = (frames - f0) / df
    timing = cubic_bezier(cx1, y1, cx2, y2)
    expected = v0 + dv * timing(progress)
    # 1e-6 of the segment's height, widened by what float32 arithmetic costs (as in
    # Blender): a few units in the last place of the values, and of the frames
    # times the local slope (steep near the ends of the Circ and Back presets)
    value_ulp = float(np.spacing(np.float32(max(abs(v0), abs(v0 + dv)))))
    slope = np.abs(timing.slope(progress)) * abs(dv) / df
    tol = 1e-6 * abs(dv) + 8 * value_ulp + 8 * slope * np.spacing(np.float32(frames))
    err = np.abs(curve.evaluate(frames) - expected)
    assert np.all(err <= tol), float((err / tol).max())
    assert err.max() <= 2e-6 * abs(dv)


def test_preset_leaves_other_segments_alone():
    curve = make_curve()
    frames = np.linspace(21.0, 45.0, 50)
    before = curve.evaluate(frames)
    apply_preset(curve, 0, "easeInOutCubic")
    assert curve.keys[2].handle_right_type == "auto_clamped"
    np.testing.assert_allclose(curve.evaluate(frames), before, atol=0)


def test_linear_preset_is_a_straight_line():
    curve = make_curve()
    apply_preset(curve, 1, "linear")
    frames = np.linspace(13.0, 21.0, 33)
    np.testing.assert_allclose(curve.evaluate(frames), 5.0 - 3.0 * (frames - 13.0) / 8.0, atol=1e-6)


def test_segment_timing_reads_the_preset_back():
    curve = make_curve()
    apply_preset(curve, 1, "easeInOutBack")
    f = segment_timing(curve, 1)
    np.testing.assert_allclose(f.control_points, (0.68, -0.6, 0.32, 1.6), atol=1e-6)
    apply_preset(curve, 2, "cubic-bezier(0.3, 0.1, 0.7, 0.9)")
    np.testing.assert_allclose(
        segment_timing(curve, 2).control_points, (0.3, 0.1, 0.7, 0.9), atol=1e-6
    )
    flat = FCurve([Key(0.0, 1.0), Key(10.0, 1.0)])
    flat.update()
    assert segment_timing(flat, 0) is None  # Δv = 0: no unit-square form


def test_preset_on_a_flat_segment_stays_flat():
    curve = FCurve([Key(0.0, 3.0), Key(8.0, 3.0), Key(16.0, 1.0)])
    curve.update()
    apply_preset(curve, 0, "easeInOutBack")  # overshoot scales with Δv = 0
    np.testing.assert_allclose(curve.evaluate(np.linspace(0.0, 8.0, 65)), 3.0, atol=1e-6)


def test_apply_preset_errors():
    curve = make_curve()
    with pytest.raises(ValueError, match="key 3 starts no segment.*keys 0..2"):
        apply_preset(curve, 3, "ease")
    with pytest.raises(ValueError, match="key -1 starts no segment"):
        apply_preset(curve, -1, "ease")
    with pytest.raises(ValueError, match="unknown easing preset"):
        apply_preset(curve, 0, "nope")
    with pytest.raises(ValueError, match="integer"):
        apply_preset(curve, 0.5, "ease")
    assert math.isclose(curve.keys[0].value, 0.0)  # nothing changed on failure
    assert curve.keys[0].handle_right_type == "auto_clamped"
