"""CSS timing functions against the bezier-easing reference, the polynomial, and the spec."""

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spline.timing import (
    KEYWORDS,
    CubicBezier,
    Steps,
    TimingFunctionError,
    cubic_bezier,
    keyword,
    parse_timing_function,
    steps,
)

REFERENCE = json.loads((Path(__file__).parent / "data" / "css_bezier_reference.json").read_text())


def bernstein_xy(p, t):
    """(x(t), y(t)) of the CSS curve in Bernstein form (independent of the solver's Horner)."""
    x1, y1, x2, y2 = p
    t = np.asarray(t, dtype=float)
    # P0 = (0, 0) drops out, P3 = (1, 1) has weight t³
    b, c, d = 3 * t * (1 - t) ** 2, 3 * t**2 * (1 - t), t**3
    return b * x1 + c * x2 + d, b * y1 + c * y2 + d


# ---------------------------------------------------------------------------
# reference implementation
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("curve", REFERENCE["curves"], ids=lambda c: c["name"])
def test_agrees_with_bezier_easing(curve):
    f = cubic_bezier(*curve["points"])
    x = np.array(REFERENCE["x"])
    y = f(x)
    # the requirement is 1e-6; the reference's algebraic solver allows far better
    np.testing.assert_allclose(y, np.array(curve["y"]), rtol=0, atol=1e-9)


def test_reference_data_covers_keywords_and_outside_range():
    names = {c["name"] for c in REFERENCE["curves"]}
    assert set(KEYWORDS) <= names
    x = np.array(REFERENCE["x"])
    assert x.min() < 0 and x.max() > 1
    assert "bezier-easing" in REFERENCE["source"]


# ---------------------------------------------------------------------------
# against the polynomial
# ---------------------------------------------------------------------------


@settings(max_examples=200, deadline=None)
@given(
    x1=st.floats(0, 1),
    y1=st.floats(-3, 3),
    x2=st.floats(0, 1),
    y2=st.floats(-3, 3),
    t=st.floats(0, 1),
)
def test_solver_inverts_the_polynomial(x1, y1, x2, y2, t):
    f = cubic_bezier(x1, y1, x2, y2)
    x, y = bernstein_xy((x1, y1, x2, y2), t)
    x = float(np.clip(x, 0.0, 1.0))
    ts = f.solve_t(np.array([x]))[0]
    xs, ys = bernstein_xy((x1, y1, x2, y2), ts)
    assert abs(xs - x) <= 1e-14
    if x in (0.0, 1.0):
        # the end points are pinned (progress 0 -> 0, 1 -> 1), even where x(t) is so flat
        # near the end that a parameter short of it rounds to the same x
        assert f(x) == x
    else:
        assert f(x) == pytest.approx(float(ys), abs=1e-14)
    # where x(t) is well conditioned, the parameter itself is recovered
    dx = 3 * (1 - t) ** 2 * x1 + 6 * t * (1 - t) * (x2 - x1) + 3 * t**2 * (1 - x2)
    if dx > 1e-2:
        assert ts == pytest.approx(t, abs=1e-11)
        assert f(x) == pytest.approx(float(y), abs=1e-9)


def test_many_points_of_known_curves():
    t = np.linspace(0, 1, 2001)
    for p in [(0.25, 0.1, 0.25, 1.0), (0.68, -0.6, 0.32, 1.6), (0.0, 0.0, 0.58, 1.0)]:
        x, y = bernstein_xy(p, t)
        np.testing.assert_allclose(cubic_bezier(*p)(x), y, rtol=0, atol=1e-9)


def test_symmetric_curve_is_point_symmetric():
    f = keyword("ease-in-out")  # (a, b, 1 − a, 1 − b)
    x = np.linspace(0, 1, 101)
    np.testing.assert_allclose(f(x) + f(1 - x), 1.0, atol=1e-12)


def test_monotone_when_y_stays_in_unit_interval():
    x = np.linspace(0, 1, 5001)
    for name in KEYWORDS:
        assert np.all(np.diff(keyword(name)(x)) >= -1e-15)


def test_slope_matches_finite_differences():
    f = cubic_bezier(0.3, -0.4, 0.7, 1.5)
    x = np.linspace(0.05, 0.95, 19)
    h = 1e-6
    np.testing.assert_allclose(f.slope(x), (f(x + h) - f(x - h)) / (2 * h), rtol=1e-6)


# ---------------------------------------------------------------------------
# edges and errors
# ---------------------------------------------------------------------------


def test_outside_progress_is_clamped_and_nan_kept():
    f = keyword("ease")
    out = f(np.array([-2.0, -1e-12, 0.0, 1.0, 1.0 + 1e-12, 7.0, np.nan]))
    np.testing.assert_array_equal(out[:6], [0, 0, 0, 1, 1, 1])
    assert np.isnan(out[6])


def test_identity_when_control_points_lie_on_the_diagonal():
    x = np.linspace(0, 1, 17)
    for p in [(0, 0, 1, 1), (0.3, 0.3, 0.9, 0.9), (0.8, 0.8, 0.1, 0.1)]:
        f = cubic_bezier(*p)
        assert f.is_identity
        np.testing.assert_array_equal(f(x), x)


def test_shapes_and_scalars():
    f = keyword("ease-out")
    x = np.random.default_rng(1).uniform(size=(3, 4, 5))
    assert f(x).shape == (3, 4, 5)
    assert isinstance(f(0.5), float)
    np.testing.assert_allclose(f(x)[1, 2], f(x[1, 2]), atol=0)


@pytest.mark.parametrize(
    "args, match",
    [
        ((1.5, 0, 0.5, 1), "x1 must lie in \\[0, 1\\]"),
        ((0.5, 0, -0.1, 1), "x2 must lie in \\[0, 1\\]"),
        ((0.5, float("nan"), 0.5, 1), "y1 must be a finite number"),
        ((0.5, 0, 0.5, float("inf")), "y2 must be a finite number"),
        (("a", 0, 0.5, 1), "x1 must be a finite number"),
    ],
)
def test_invalid_control_points(args, match):
    with pytest.raises(TimingFunctionError, match=match):
        cubic_bezier(*args)
    with pytest.raises(ValueError):  # TimingFunctionError is a ValueError
        CubicBezier(*args)


def test_keywords_carry_the_css_control_points():
    assert keyword("ease").control_points == (0.25, 0.1, 0.25, 1.0)
    assert keyword("ease-in").control_points == (0.42, 0.0, 1.0, 1.0)
    assert keyword("ease-out").control_points == (0.0, 0.0, 0.58, 1.0)
    assert keyword("ease-in-out").control_points == (0.42, 0.0, 0.58, 1.0)
    assert keyword("linear").is_identity
    assert keyword("EASE").to_css() == "ease"
    with pytest.raises(TimingFunctionError, match="unknown timing keyword"):
        keyword("bouncy")


# ---------------------------------------------------------------------------
# steps()
# ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "n, position, xs, expected",
    [
        # CSS Easing Level 1 §3.2.1: output = step / jumps after the jump-start / clamp rules
        (4, "jump-end", [0, 0.24, 0.25, 0.5, 0.99, 1], [0, 0, 0.25, 0.5, 0.75, 1]),
        (4, "end", [0, 0.3, 1], [0, 0.25, 1]),
        (4, "jump-start", [0, 0.24, 0.25, 0.99, 1], [0.25, 0.25, 0.5, 1, 1]),
        (4, "start", [0, 0.5], [0.25, 0.75]),
        (5, "jump-none", [0, 0.19, 0.2, 0.5, 0.99, 1], [0, 0, 0.25, 0.5, 1, 1]),
        (3, "jump-both", [0, 0.3, 0.34, 0.67, 0.99, 1], [0.25, 0.25, 0.5, 0.75, 0.75, 1]),
        (1, "jump-end", [-1, 0.999, 1, 2], [0, 0, 1, 1]),
    ],
)
def test_steps_follow_the_spec(n, position, xs, expected):
    np.testing.assert_allclose(steps(n, position)(np.array(xs, dtype=float)), expected, atol=1e-15)


def test_steps_errors():
    with pytest.raises(TimingFunctionError, match="positive integer"):
        steps(0)
    with pytest.raises(TimingFunctionError, match="positive integer"):
        steps(2.5)
    with pytest.raises(TimingFunctionError, match="jump-none needs at least 2"):
        steps(1, "jump-none")
    with pytest.raises(TimingFunctionError, match="position must be one of"):
        steps(3, "middle")


# ---------------------------------------------------------------------------
# parsing
# ---------------------------------------------------------------------------


def test_parse_cubic_bezier_and_keywords():
    f = parse_timing_function("cubic-bezier(.25,.1,.25,1)")
    assert isinstance(f, CubicBezier)
    assert f.control_points == (0.25, 0.1, 0.25, 1.0)
    assert f == keyword("ease")
    g = parse_timing_function("  Cubic-Bezier( 0.1 , -2 ,0.9,  3e0 ) ")
    assert g.control_points == (0.1, -2.0, 0.9, 3.0)
    assert parse_timing_function("ease-in-out").control_points == KEYWORDS["ease-in-out"]
    assert parse_timing_function(g.to_css()) == g


def test_parse_steps():
    assert parse_timing_function("steps(3)") == Steps(3, "jump-end")
    assert parse_timing_function("steps(3, start)") == Steps(3, "jump-start")
    assert parse_timing_function("steps(2,JUMP-BOTH)") == Steps(2, "jump-both")
    assert parse_timing_function("step-start") == Steps(1, "jump-start")
    assert parse_timing_function("step-end")(np.array([0.5]))[0] == 0.0


@pytest.mark.parametrize(
    "text, match",
    [
        ("cubic-bezier(1, 2, 3)", "takes 4 numbers, got 3"),
        ("cubic-bezier(2, 0, 0, 1)", "x1 must lie in"),
        ("cubic-bezier(0.1, zero, 0.2, 1)", "'zero' is not a number"),
        ("cubic-bezier(0.1, inf, 0.2, 1)", "not a finite number"),
        ("steps(2.5)", "not a positive integer"),
        ("steps()", "not a positive integer"),
        ("steps(1, 2, 3)", "takes 1 or 2 arguments"),
        ("wobble(1)", "unknown timing function wobble"),
        ("swoosh", "unknown timing keyword"),
    ],
)
def test_parse_errors_are_clear(text, match):
    with pytest.raises(TimingFunctionError, match=match):
        parse_timing_function(text)


def test_parse_rejects_non_text():
    with pytest.raises(TimingFunctionError, match="must be text"):
        parse_timing_function(0.5)
