"""Angle Filter against numpy.unwrap: keys and their handles shift by whole turns."""

import math

import numpy as np
import pytest

from spline.angle_filter import filter_angles
from spline.fcurve import FCurve, Key


def wrapped_rotation(period=360.0, n=40, seed=4, handle_type="free"):
    rng = np.random.default_rng(seed)
    smooth = np.cumsum(rng.uniform(-0.2, 0.4, size=n) * period)  # turns several times
    values = np.mod(smooth + period / 2, period) - period / 2  # wrapped into one turn
    keys = [Key(float(i), float(v), handle_left_type=handle_type,
                handle_right_type=handle_type, handle_left=(i - 0.3, float(v) - 1.0),
                handle_right=(i + 0.3, float(v) + 2.0)) for i, v in enumerate(values)]
    fc = FCurve(keys)
    fc.update()
    return fc


@pytest.mark.parametrize("period", [360.0, 2 * math.pi])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_values_equal_numpy_unwrap(period, seed):
    fc = wrapped_rotation(period, seed=seed)
    values = np.array([k.value for k in fc.keys])
    assert np.max(np.abs(np.diff(values))) > period / 2  # there is something to unwrap
    out = filter_angles(fc, period)
    want = np.unwrap(values, period=period)
    np.testing.assert_allclose([k.value for k in out.keys], want, atol=1e-9)
    assert np.max(np.abs(np.diff([k.value for k in out.keys]))) <= period / 2 + 1e-9


def test_handles_shift_with_their_keys():
    fc = wrapped_rotation()
    out = filter_angles(fc)
    for old, new in zip(fc.keys, out.keys, strict=True):
        shift = new.value - old.value
        assert shift % 360.0 == pytest.approx(0.0, abs=1e-6) or \
            shift % 360.0 == pytest.approx(360.0, abs=1e-6)
        assert new.handle_left[1] - old.handle_left[1] == pytest.approx(shift, abs=1e-3)
        assert new.handle_right[1] - old.handle_right[1] == pytest.approx(shift, abs=1e-3)


def test_smooth_curves_and_exact_half_turns_are_left_alone():
    keys = [Key(0.0, 0.0), Key(1.0, 170.0), Key(2.0, 350.0), Key(3.0, 170.0)]
    fc = FCurve(keys)
    fc.update()
    out = filter_angles(fc)
    # 170 -> 350 jumps by 180 exactly: numpy leaves it, and so do we
    assert [k.value for k in out.keys] == list(np.unwrap([0, 170, 350, 170], period=360))
    with pytest.raises(ValueError, match="period"):
        filter_angles(fc, 0)
