"""Error-bounded key reduction: tolerance held everywhere, few keys, kinks and jumps."""

from __future__ import annotations

import numpy as np
import pytest

from app.interchange.resample import evaluate_keys, fit_keys, hermite


def dense(start, end, per_frame=50):
    """Sample times off any grid the fitter uses (an odd count per frame)."""
    return np.linspace(start, end, int((end - start) * per_frame) + 1)


def smooth(t):
    return np.stack([10 * np.sin(t / 7.0), np.cos(t / 3.0) + 0.1 * t], axis=-1)


def bezier_point(p0, p1, p2, p3, u):
    """de Casteljau, the independent reference for the Hermite ↔ Bézier identity."""
    a, b, c = (1 - u) * p0 + u * p1, (1 - u) * p1 + u * p2, (1 - u) * p2 + u * p3
    d, e = (1 - u) * a + u * b, (1 - u) * b + u * c
    return (1 - u) * d + u * e


def test_hermite_segment_is_the_bezier_with_handles_at_a_third():
    t0, t1, v0, v1, b0, a1 = 2.0, 5.0, 1.0, -2.0, 3.0, 0.5
    u = np.linspace(0, 1, 101)
    td = t1 - t0
    x = bezier_point(t0, t0 + td / 3, t1 - td / 3, t1, u)
    y = bezier_point(v0, v0 + b0 * td / 3, v1 - a1 * td / 3, v1, u)
    np.testing.assert_allclose(x, t0 + u * td)  # handles at 1/3: time is linear in u
    m = len(u)
    got = hermite(np.full(m, t0), np.full(m, t1), np.full((m, 1), v0), np.full((m, 1), v1),
                  np.full((m, 1), b0), np.full((m, 1), a1), x)
    np.testing.assert_allclose(got[:, 0], y, atol=1e-12)


@pytest.mark.parametrize("tangents", ["fit", "derivative", "linear"])
def test_tolerance_holds_at_every_sub_frame_sample(tangents):
    tol = 1e-3
    keys = fit_keys(smooth, 1, 48, tol, tangents=tangents)
    t = dense(1, 48)
    err = np.abs(evaluate_keys(keys, t, cubic=tangents != "linear") - smooth(t)).max()
    assert err <= tol * 1.01  # checks are 1/32 frame apart; between them the fit barely moves
    assert keys.frames[0] == 1 and keys.frames[-1] == 48
    assert np.all(np.diff(keys.frames) > 0)


def test_cubic_keys_are_far_fewer_than_linear_ones():
    tol = 1e-4 * 20  # 1e-4 of the value range
    cubic = fit_keys(smooth, 1, 48, tol)
    linear = fit_keys(smooth, 1, 48, tol, tangents="linear")
    assert len(cubic.frames) <= 0.4 * 48
    assert len(linear.frames) > 3 * len(cubic.frames)


def test_fitted_tangents_reach_further_than_derivatives():
    tol = 1e-4 * 20
    fitted = fit_keys(smooth, 1, 48, tol, tangents="fit")
    derived = fit_keys(smooth, 1, 48, tol, tangents="derivative")
    assert len(fitted.frames) < len(derived.frames)


def test_a_cubic_needs_only_its_end_keys():
    def cubic(t):
        return (0.01 * (t - 3) ** 3 - 0.2 * t)[:, None]

    keys = fit_keys(cubic, 0, 40, 1e-9)
    assert len(keys.frames) == 2
    t = dense(0, 40)
    np.testing.assert_allclose(evaluate_keys(keys, t), cubic(t), atol=1e-9)


def test_a_kink_off_the_grid_gets_a_key_on_it():
    def kink(t):
        return np.abs(t - 20.37)[:, None]

    keys = fit_keys(kink, 1, 48, 1e-4)
    t = dense(1, 48, per_frame=200)
    assert np.abs(evaluate_keys(keys, t) - kink(t)).max() <= 1e-4
    assert len(keys.frames) <= 6
    assert np.min(np.abs(keys.frames - 20.37)) < 1e-6  # one key right on the kink


def test_breakpoints_become_keys_and_keep_kinks_exact():
    def piecewise(t):
        return np.where(t < 17.3, 0.5 * t, 0.5 * 17.3 - 2.0 * (t - 17.3))[:, None]

    keys = fit_keys(piecewise, 1, 48, 1e-9, breakpoints=np.array([17.3]))
    np.testing.assert_allclose(keys.frames, [1, 17.3, 48])
    np.testing.assert_allclose(keys.in_tangents[1], [0.5])
    np.testing.assert_allclose(keys.out_tangents[1], [-2.0])


def test_a_jump_becomes_a_ramp_of_min_width_just_before_it():
    def step(t):
        return np.where(t < 10.3, 0.0, 1.0)[:, None] + 0.01 * t[:, None]

    keys = fit_keys(step, 1, 48, 1e-4, min_width=1 / 64)
    assert len(keys.frames) <= 6
    assert np.any(np.abs(keys.frames - 10.3) < 1e-9)
    assert np.any(np.abs(keys.frames - (10.3 - 1 / 64)) < 1e-9)
    t = dense(1, 48, per_frame=320)
    outside = (t <= 10.3 - 1 / 64) | (t >= 10.3)
    assert np.abs(evaluate_keys(keys, t[outside]) - step(t[outside])).max() <= 1e-4


def test_custom_error_metric_is_what_is_bounded():
    def angle(t):
        return np.radians(30.0 * np.sin(t / 5.0))

    def quats(t):
        half = angle(t) / 2
        return np.stack([np.zeros_like(half), np.zeros_like(half), np.sin(half), np.cos(half)],
                        axis=1)

    def degrees_error(true, approx):
        a = np.arctan2(true[:, 2], true[:, 3]) - np.arctan2(approx[:, 2], approx[:, 3])
        return np.abs(np.degrees(2 * a))

    keys = fit_keys(quats, 0, 60, 0.01, error=degrees_error)
    t = dense(0, 60)
    q = evaluate_keys(keys, t)
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    got = np.degrees(2 * np.arctan2(q[:, 2], q[:, 3]))
    assert np.abs(got - np.degrees(angle(t))).max() <= 0.0101


def test_constant_function_gives_two_keys():
    keys = fit_keys(lambda t: np.full((len(t), 3), 2.5), 1, 100, 1e-6)
    assert len(keys.frames) == 2
    np.testing.assert_allclose(keys.out_tangents, 0.0, atol=1e-12)


def test_evaluate_keys_holds_the_end_values_outside():
    keys = fit_keys(smooth, 5, 20, 1e-3)
    out = evaluate_keys(keys, np.array([0.0, 30.0]))
    np.testing.assert_allclose(out, smooth(np.array([5.0, 20.0])), atol=1e-12)


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="start < end"):
        fit_keys(smooth, 5, 5, 1e-3)
    with pytest.raises(ValueError, match="tangents"):
        fit_keys(smooth, 1, 5, 1e-3, tangents="spline")
