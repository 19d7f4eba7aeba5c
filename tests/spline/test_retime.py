"""Retiming: scale arithmetic on frames and handles, insert / remove time, FPS change."""

import numpy as np
import pytest

from spline.fcurve import FCurve, Key
from spline.retime import change_fps, insert_time, median_frame, remove_time, scale_time


def curve(handle_type="free"):
    frames = [1.0, 5.0, 9.5, 14.0, 20.0]
    values = [0.0, 3.0, -1.0, 2.0, 0.5]
    keys = [Key(f, v, handle_left_type=handle_type, handle_right_type=handle_type,
                handle_left=(f - 1.2, v + 0.4), handle_right=(f + 0.8, v - 0.3))
            for f, v in zip(frames, values, strict=True)]
    keys[2].key_type = "breakdown"
    fc = FCurve(keys)
    fc.update()
    return fc


@pytest.mark.parametrize("factor,pivot", [(2.0, 1.0), (0.5, 10.0), (1.7, 7.25)])
def test_scale_moves_frames_and_scales_handles_about_the_pivot(factor, pivot):
    fc = curve()
    out = scale_time(fc, factor, pivot)
    for old, new in zip(fc.keys, out.keys, strict=True):
        assert new.frame == pytest.approx((old.frame - pivot) * factor + pivot)
        assert new.value == old.value
        assert new.handle_left[0] == pytest.approx((old.handle_left[0] - pivot) * factor + pivot,
                                                   abs=1e-5)
        assert new.handle_right[0] == pytest.approx(
            (old.handle_right[0] - pivot) * factor + pivot, abs=1e-5)
        assert new.handle_left[1] == pytest.approx(old.handle_left[1], abs=1e-5)
        assert new.key_type == old.key_type
    # the whole curve is the old one stretched in time
    t = np.linspace(-5, 40, 301)
    np.testing.assert_allclose(out.evaluate((t - pivot) * factor + pivot), fc.evaluate(t),
                               atol=1e-4)


def test_dope_sheet_scale_translates_handles():
    fc = curve()
    out = scale_time(fc, 3.0, 5.0, handles="translate")
    for old, new in zip(fc.keys, out.keys, strict=True):
        delta = new.frame - old.frame
        assert new.frame == pytest.approx((old.frame - 5.0) * 3.0 + 5.0)
        assert new.handle_left[0] - old.handle_left[0] == pytest.approx(delta, abs=1e-5)
        assert new.handle_right[0] - old.handle_right[0] == pytest.approx(delta, abs=1e-5)


def test_scaling_a_selection_and_landing_on_a_key_replaces_it():
    fc = curve()
    out = scale_time(fc, 2.0, 1.0, selected=[1])  # frame 5 -> 9
    assert [k.frame for k in out.keys] == [1.0, 9.0, 9.5, 14.0, 20.0]
    out = scale_time(fc, 3.375, 1.0, selected=[1])  # 5 -> 14.5, past two keys
    assert [k.frame for k in out.keys] == [1.0, 9.5, 14.0, 14.5, 20.0]
    out = scale_time(fc, 3.25, 1.0, selected=[1])  # 5 -> 14: lands on the key at 14
    assert [k.frame for k in out.keys] == [1.0, 9.5, 14.0, 20.0]
    assert [k.value for k in out.keys][2] == 3.0  # the moved (selected) key won


def test_median_frame():
    assert median_frame(curve(), [0, 1, 3]) == pytest.approx((1 + 5 + 14) / 3)
    with pytest.raises(ValueError, match="no keys selected"):
        median_frame(curve(), [])


@pytest.mark.parametrize("factor", [0, -2, float("nan")])
def test_bad_scale_factor(factor):
    with pytest.raises(ValueError, match="scale factor"):
        scale_time(curve(), factor, 1.0)


def test_insert_and_remove_time():
    fc = curve()
    out = insert_time(fc, 9.5, 4.0)
    assert [k.frame for k in out.keys] == [1.0, 5.0, 13.5, 18.0, 24.0]
    for old, new in zip(fc.keys[2:], out.keys[2:], strict=True):
        assert new.handle_left[0] - old.handle_left[0] == pytest.approx(4.0, abs=1e-5)
    back = remove_time(out, 9.5, 4.0)
    assert [(k.frame, k.value) for k in back.keys] == [(k.frame, k.value) for k in fc.keys]
    np.testing.assert_allclose(back.handles(), fc.handles(), atol=1e-5)
    cut = remove_time(fc, 5.0, 5.0)  # frames 5 .. 9.99 go: keys at 5 and 9.5
    assert [k.frame for k in cut.keys] == [1.0, 9.0, 15.0]
    with pytest.raises(ValueError, match="amount"):
        insert_time(fc, 1.0, 0)


def test_fps_change_keeps_seconds_or_frames():
    fc = curve()
    out = change_fps(fc, 24.0, 30.0, keep="seconds", origin=1.0)
    for old, new in zip(fc.keys, out.keys, strict=True):
        assert (new.frame - 1.0) / 30.0 == pytest.approx((old.frame - 1.0) / 24.0)
        assert new.handle_right[0] - new.frame == pytest.approx(
            (old.handle_right[0] - old.frame) * 30.0 / 24.0, abs=1e-5)
    same = change_fps(fc, 24.0, 30.0, keep="frames")
    assert [k.frame for k in same.keys] == [k.frame for k in fc.keys]
    with pytest.raises(ValueError, match="new fps"):
        change_fps(fc, 24.0, -1.0)
    with pytest.raises(ValueError, match="keep"):
        change_fps(fc, 24.0, 25.0, keep="beats")
