"""The ballistic arc tool against the analytic parabola y(t) = y0 + v·t − g·t²/2."""

import math

import numpy as np
import pytest

import spline
from spline.ballistic import arc_from_apex, arc_from_gravity, arc_keys, ballistic_keys, contacts_of
from spline.bases import de_casteljau
from spline.fcurve import FCurve, Key


def _curve(keys):
    curve = FCurve([Key.from_dict(k) for k in keys])
    curve.update()
    return curve


def _parabola(f0, y0, v, g):
    return lambda f: y0 + v * (f - f0) - 0.5 * g * (f - f0) ** 2


CASES = [  # take-off, landing, gravity (units/s²), fps
    ((5.0, -3.0, 0.0), (21.0, 2.0, 0.0), 9.8, 24.0),
    ((1.0, 0.0, -1.0), (13.5, 4.0, 0.7), 30.0, 24.0),
    ((10.0, 1.0, 2.0), (40.0, -3.0, -1.5), 4.0, 30.0),
]


@pytest.mark.parametrize("start, end, gravity, fps", CASES)
def test_keys_are_the_parabola_exactly_in_double_precision(start, end, gravity, fps):
    """Each y segment's control points, evaluated by de Casteljau with frame linear in the
    parameter (handles at a third), equal the parabola to 1e-9 everywhere."""
    keys = ballistic_keys(start, end, gravity=gravity, fps=fps)["y"]
    g = gravity / fps ** 2
    f0, f1 = start[0], end[0]
    v = (end[2] - start[2] + 0.5 * g * (f1 - f0) ** 2) / (f1 - f0)
    y = _parabola(f0, start[2], v, g)
    # take-off, apex (when the top lies inside the jump), landing
    assert len(keys) == (3 if 0 < v / g < f1 - f0 else 2)
    u = np.linspace(0, 1, 401)
    for a, b in zip(keys, keys[1:], strict=False):
        control = np.array([[a["frame"], a["value"]], a["handle_right"], b["handle_left"],
                            [b["frame"], b["value"]]])
        frames = np.diff(control[:, 0])
        np.testing.assert_allclose(frames, frames[0], rtol=1e-12)  # thirds: frame linear in u
        points = de_casteljau(control[None], u)[0]
        np.testing.assert_allclose(points[:, 1], y(points[:, 0]), atol=1e-9)


@pytest.mark.parametrize("start, end, gravity, fps", CASES)
def test_keys_through_spline_evaluate_are_the_parabola_to_float32(start, end, gravity, fps):
    """spline.evaluate rounds frames and coefficients to float32 as Blender does: against the
    parabola at the same float32 frames the error stays within a few float32 ulps of the
    values (the issue's 1e-9 is below that resolution: see the double-precision test)."""
    out = ballistic_keys(start, end, gravity=gravity, fps=fps)
    g = gravity / fps ** 2
    f0, f1 = start[0], end[0]
    v = (end[2] - start[2] + 0.5 * g * (f1 - f0) ** 2) / (f1 - f0)
    frames = np.linspace(f0, f1, 2001)
    f32 = frames.astype(np.float32).astype(np.float64)
    scale = max(abs(start[2]), abs(end[2]), 1.0) + abs(v) * (f1 - f0)
    y = spline.evaluate(_curve(out["y"]), frames)
    np.testing.assert_allclose(y, _parabola(f0, start[2], v, g)(f32), atol=16 * 6e-8 * scale)
    x = spline.evaluate(_curve(out["x"]), frames)
    expected_x = start[1] + (end[1] - start[1]) * (f32 - f0) / (f1 - f0)
    np.testing.assert_allclose(x, expected_x, atol=16 * 6e-8 * max(abs(start[1]), abs(end[1])))
    # and the gravity is the curve's: second differences of the sampled motion
    h = 0.25
    mid = np.linspace(f0 + 1, f1 - 1, 9)
    curve = _curve(out["y"])
    second = (spline.evaluate(curve, mid + h) - 2 * spline.evaluate(curve, mid)
              + spline.evaluate(curve, mid - h)) / h ** 2
    np.testing.assert_allclose(second, -g, atol=1e-4 * max(g, 1e-3) + 2e-5)


def test_apex_height_sets_the_top_and_its_frame():
    start, end, apex = (1.0, 0.0, 0.0), (25.0, 6.0, 1.0), 3.0
    arc = arc_from_apex(start, end, apex)
    assert arc.y(arc.apex_frame) == pytest.approx(apex, abs=1e-12)
    assert float(arc.slope(arc.apex_frame)) == pytest.approx(0.0, abs=1e-12)
    assert arc.y(end[0]) == pytest.approx(end[2], abs=1e-12)
    # rise and fall take times in the ratio sqrt(3) : sqrt(2)
    up, down = arc.apex_frame - start[0], end[0] - arc.apex_frame
    assert up / down == pytest.approx(math.sqrt(3 / 2))
    keys = arc_keys(arc)["y"]
    assert keys[1]["frame"] == pytest.approx(arc.apex_frame) and keys[1]["value"] == apex
    top = spline.evaluate(_curve(keys), np.linspace(1, 25, 4801)).max()
    assert top == pytest.approx(apex, abs=1e-5)


def test_squash_keys_flatten_each_contact_and_round_in_the_air():
    out = ballistic_keys((1, 0, 0), (17, 4, 0), gravity=9.8, squash=0.3)
    squash = _curve(out["squash"])
    values = spline.evaluate(squash, np.array([1.0, 5.0, 9.0, 13.0, 17.0, 19.0]))
    np.testing.assert_allclose(values, [0.7, 1.0, 1.0, 1.0, 0.7, 1.0], atol=1e-6)


def test_contacts_come_from_picked_keys_and_bad_input_is_refused():
    x = _curve([{"frame": 1, "value": -2.0}, {"frame": 20, "value": 3.0}])
    y = _curve([{"frame": 1, "value": 0.5}, {"frame": 20, "value": 0.5}])
    start, end = contacts_of(x, y, 1, 20)
    assert start == (1, -2.0, 0.5) and end == (20, 3.0, 0.5)
    with pytest.raises(ValueError, match="after the take-off"):
        arc_from_gravity((5, 0, 0), (5, 1, 0), 9.8, 24)
    with pytest.raises(ValueError, match="above both"):
        arc_from_apex((1, 0, 0), (9, 1, 2), 1.0)
    with pytest.raises(ValueError, match="either"):
        ballistic_keys((1, 0, 0), (9, 1, 0))
    with pytest.raises(ValueError, match="finite"):
        arc_from_gravity((1, 0, float("nan")), (9, 1, 0), 9.8, 24)
