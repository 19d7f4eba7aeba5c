"""Easing functions: Penner's equations, and the places where Blender departs from them."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spline import easing
from spline.easing import EASE_IN, EASE_IN_OUT, EASE_OUT

T = np.linspace(0.0, 1.0, 101)


# Textbook forms on the unit interval (Penner, 2001), written independently of the module.
def _penner_in(name, u, s=1.70158):
    return {
        "quad": u**2, "cubic": u**3, "quart": u**4, "quint": u**5,
        "sine": 1.0 - np.cos(u * math.pi / 2.0),
        "circ": 1.0 - np.sqrt(1.0 - u * u),
        "back": u * u * ((s + 1.0) * u - s),
    }[name]


def _penner_out(name, u, s=1.70158):
    return 1.0 - _penner_in(name, 1.0 - u, s)


def _penner_in_out(name, u, s=1.70158):
    first = 0.5 * _penner_in(name, np.minimum(2.0 * u, 1.0), s)
    second = 0.5 + 0.5 * _penner_out(name, np.maximum(2.0 * u - 1.0, 0.0), s)
    return np.where(u < 0.5, first, second)


@pytest.mark.parametrize("name", ["quad", "cubic", "quart", "quint", "sine", "circ", "back"])
@pytest.mark.parametrize("direction", [EASE_IN, EASE_OUT, EASE_IN_OUT])
def test_penner_shapes_on_unit_interval(name, direction):
    ours = easing.ease(name, direction, T, 0.0, 1.0, 1.0)
    if direction == EASE_IN:
        expected = _penner_in(name, T)
    elif direction == EASE_OUT:
        expected = _penner_out(name, T)
    else:  # Blender scales the overshoot by 1.525 for BACK in/out
        expected = _penner_in_out(name, T, 1.70158 * (1.525 if name == "back" else 1.0))
    np.testing.assert_allclose(ours, expected, atol=1e-12)


@pytest.mark.parametrize("name", ["quad", "cubic", "sine", "circ", "back", "bounce", "expo"])
def test_begin_change_duration_scale_the_unit_shape(name):
    """ease(t, b, c, d) = b + c * ease(t/d) for every easing (Penner's parametrisation)."""
    t = np.linspace(0.0, 7.0, 29)
    for direction in (EASE_IN, EASE_OUT, EASE_IN_OUT):
        unit = easing.ease(name, direction, t / 7.0, 0.0, 1.0, 1.0)
        scaled = easing.ease(name, direction, t, 2.5, -4.0, 7.0)
        np.testing.assert_allclose(scaled, 2.5 - 4.0 * unit, atol=1e-12)


def test_bounce_is_penners_piecewise_parabola():
    u = T
    expected = np.where(
        u < 1 / 2.75, 7.5625 * u * u,
        np.where(u < 2 / 2.75, 7.5625 * (u - 1.5 / 2.75) ** 2 + 0.75,
                 np.where(u < 2.5 / 2.75, 7.5625 * (u - 2.25 / 2.75) ** 2 + 0.9375,
                          7.5625 * (u - 2.625 / 2.75) ** 2 + 0.984375)))
    np.testing.assert_allclose(easing.ease("bounce", EASE_OUT, u, 0.0, 1.0, 1.0), expected,
                               atol=1e-12)
    np.testing.assert_allclose(easing.ease("bounce", EASE_IN, u, 0.0, 1.0, 1.0),
                               1.0 - expected[::-1], atol=1e-12)


def test_expo_is_normalised_to_meet_both_keys():
    """Blender's EXPO removes the classic 2^-10 jump: exactly 0 and 1 at the ends."""
    for direction in (EASE_IN, EASE_OUT, EASE_IN_OUT):
        v = easing.ease("expo", direction, np.array([0.0, 1e-9, 1.0]), 0.0, 1.0, 1.0)
        assert v[0] == 0.0
        assert v[1] == pytest.approx(0.0, abs=1e-6)
        assert v[2] == pytest.approx(1.0, abs=1e-15)
    k = 2.0**-10
    u = np.linspace(0.01, 0.99, 50)
    np.testing.assert_allclose(easing.ease("expo", EASE_IN, u, 0.0, 1.0, 1.0),
                               (2.0 ** (10 * (u - 1)) - k) / (1 - k), atol=1e-13)
    np.testing.assert_allclose(easing.ease("expo", EASE_OUT, u, 0.0, 1.0, 1.0),
                               1 - (2.0 ** (-10 * u) - k) / (1 - k), atol=1e-13)
    # in/out is in(c/2, d/2) followed by out(c/2, d/2), continuous in the middle
    mid = easing.ease("expo", EASE_IN_OUT, np.array([0.5 - 1e-9, 0.5, 0.5 + 1e-9]), 0.0, 1.0, 1.0)
    np.testing.assert_allclose(mid, 0.5, atol=1e-6)


def test_auto_easing_directions():
    for name in ("back", "bounce", "elastic"):
        assert easing.resolve_easing(name, "auto") == EASE_OUT
    for name in ("sine", "quad", "cubic", "quart", "quint", "expo", "circ"):
        assert easing.resolve_easing(name, "auto") == EASE_IN
    assert easing.resolve_easing("sine", "ease_in_out") == EASE_IN_OUT
    with pytest.raises(ValueError, match="unknown easing"):
        easing.resolve_easing("sine", "sideways")


def _elastic_reference(direction, t, b, c, d, a, p):
    """Blender's elastic written from the reference text, scalar and in double."""
    if t == 0:
        return b
    if direction == EASE_IN_OUT:
        tau = 2 * t / d - 1
        if tau == 1:
            return b + c
        p = p or 0.45 * d
    else:
        if t / d == 1:
            return b + c
        tau = t / d - 1 if direction == EASE_IN else -t / d
        p = p or 0.3 * d
    f = 1.0
    if a == 0 or a < abs(c):
        s = p / 4
        if c:
            f = a / abs(c) if a else 0.0
            if abs(tau * d) < s:
                lam = abs(tau * d) / s
                f = f * lam + (1 - lam)
        a = c
    else:
        s = p / (2 * math.pi) * math.asin(c / a)

    def osc(x):
        return a * 2 ** (10 * x) * math.sin((x * d - s) * 2 * math.pi / p)

    if direction == EASE_IN:
        return -f * osc(tau) + b
    if direction == EASE_OUT:
        return f * osc(tau) + c + b
    if tau < 0:
        return -0.5 * f * osc(tau) + b
    return 0.5 * f * osc(-tau) + c + b


@pytest.mark.parametrize("amplitude, period", [(0.8, 4.1), (0.0, 0.0), (6.0, 1.3), (2.0, 0.7)])
@pytest.mark.parametrize("direction", [EASE_IN, EASE_OUT, EASE_IN_OUT])
def test_elastic_follows_blender_rules(amplitude, period, direction):
    t = np.linspace(0.0, 5.0, 41)
    ours = easing.ease("elastic", direction, t, 1.0, 3.0, 5.0, amplitude=amplitude, period=period)
    expected = [_elastic_reference(direction, ti, 1.0, 3.0, 5.0, amplitude, period) for ti in t]
    np.testing.assert_allclose(ours, expected, atol=1e-12)


@pytest.mark.parametrize("name", easing.EASING_TYPES)
@pytest.mark.parametrize("direction", [EASE_IN, EASE_OUT, EASE_IN_OUT])
def test_every_easing_meets_both_keys(name, direction):
    v = easing.ease(name, direction, np.array([0.0, 4.0]), -2.0, 5.0, 4.0)
    np.testing.assert_allclose(v, [-2.0, 3.0], atol=1e-12)


def test_float32_inputs_are_evaluated_in_float32():
    t = np.linspace(0.0, 1.0, 9, dtype=np.float32)
    one = np.float32(1.0)
    for name in easing.EASING_TYPES:
        v = easing.ease(name, EASE_IN, t, np.float32(0.0), one, one, np.float32(1.7),
                        np.float32(0.8), np.float32(0.3))
        assert v.dtype == np.float32, name
        ref = easing.ease(name, EASE_IN, t.astype(np.float64), 0.0, 1.0, 1.0, 1.7, 0.8, 0.3)
        np.testing.assert_allclose(v, ref, atol=2e-6)


def test_unknown_easing_type_is_refused():
    with pytest.raises(ValueError, match="unknown easing type"):
        easing.ease("wobble", EASE_IN, 0.5, 0.0, 1.0, 1.0)
