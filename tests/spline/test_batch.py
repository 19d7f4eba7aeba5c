"""TrackSet: many curves at once give exactly what each FCurve gives on its own."""

from __future__ import annotations

import numpy as np
import pytest

from spline import FCurve, Key, TrackSet
from spline.fcurve import INTERPOLATIONS

MODES = ["none", "repeat", "repeat_offset", "mirror"]
TYPES = ["free", "aligned", "vector", "auto", "auto_clamped"]


def random_curves(n, seed=0):
    rng = np.random.default_rng(seed)
    curves = []
    for i in range(n):
        nk = int(rng.integers(1, 9))
        frames = np.cumsum(rng.uniform(0.3, 9.0, nk)) - 20
        keys = []
        for f in frames:
            v = float(rng.normal(0, 4))
            keys.append(Key(float(f), v, interpolation=str(rng.choice(INTERPOLATIONS)),
                            easing=str(rng.choice(["auto", "ease_in", "ease_out", "ease_in_out"])),
                            handle_left_type=str(rng.choice(TYPES)),
                            handle_right_type=str(rng.choice(TYPES)),
                            handle_left=(float(f - rng.uniform(0.1, 5)), v + float(rng.normal())),
                            handle_right=(float(f + rng.uniform(0.1, 5)), v + float(rng.normal()))))
        cycles = None
        if i % 3 == 0:
            cycles = {"before": str(rng.choice(MODES)), "after": str(rng.choice(MODES))}
        curves.append(FCurve(keys, extrapolation=str(rng.choice(["constant", "linear"])),
                             cycles=cycles, auto_smoothing=str(rng.choice(["none", "cont_accel"]))))
    return curves


FRAMES = np.concatenate([np.linspace(-80, 120, 173), [-20.0, 0.0, 3.5, 17.25]])


def test_evaluate_at_equals_each_curve():
    curves = random_curves(120)
    ts = TrackSet(curves)
    for f in FRAMES[::7]:
        expected = np.array([c.evaluate(f) for c in curves])
        np.testing.assert_array_equal(ts.evaluate_at(f), expected)


def test_bake_equals_each_curve():
    curves = random_curves(60, seed=1)
    baked = TrackSet(curves).bake(FRAMES)
    assert baked.shape == (60, FRAMES.size)
    for i, c in enumerate(curves):
        np.testing.assert_array_equal(baked[i], c.evaluate(FRAMES))


def test_derivative_at_equals_each_curve():
    curves = random_curves(40, seed=2)
    ts = TrackSet(curves)
    for f in (-30.0, 1.7, 44.4):
        expected = np.array([c.derivative(f) for c in curves])
        np.testing.assert_allclose(ts.derivative_at(f), expected, rtol=1e-9, atol=1e-12)


def test_long_and_short_curves_mixed():
    """Very different key counts use the searched path instead of the key table."""
    curves = random_curves(5, seed=3)
    long_keys = [Key(float(x), float(np.sin(x))) for x in np.arange(0, 400, 0.7)]
    curves.append(FCurve(long_keys))
    ts = TrackSet(curves)
    for f in (3.3, 150.05, 399.0):
        np.testing.assert_array_equal(ts.evaluate_at(f), [c.evaluate(f) for c in curves])


def test_update_curve_after_editing_one_track():
    curves = random_curves(30, seed=4)
    ts = TrackSet(curves)
    # same number of keys: slices are rewritten in place
    curves[7].keys[0].value += 3.0
    ts.update_curve(7)
    np.testing.assert_array_equal(ts.bake(FRAMES)[7], curves[7].evaluate(FRAMES))
    # a new key: the set is re-packed
    curves[11].keys.append(Key(200.0, -5.0))
    ts.update_curve(11)
    baked = ts.bake(FRAMES)
    for i in (7, 11, 12):
        np.testing.assert_array_equal(baked[i], curves[i].evaluate(FRAMES))


def test_accepts_track_dicts_and_objects_with_fcurve():
    fc = FCurve([Key(0, 0), Key(10, 5)])

    class Track:
        fcurve = fc

    ts = TrackSet([{"keys": [{"frame": 0, "value": 1}, {"frame": 4, "value": 3}]}, Track()])
    np.testing.assert_allclose(ts.evaluate_at(4.0), [3.0, fc.evaluate(4.0)])
    with pytest.raises(TypeError, match="cannot use int"):
        TrackSet([3])


def test_empty_curves_and_empty_set():
    ts = TrackSet([FCurve([]), FCurve([Key(1, 2)])])
    np.testing.assert_array_equal(ts.evaluate_at(5.0), [0.0, 2.0])
    assert TrackSet([]).evaluate_at(1.0).shape == (0,)
    assert TrackSet([]).bake([1.0, 2.0]).shape == (0, 2)
