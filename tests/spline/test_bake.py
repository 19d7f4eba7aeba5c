"""Bake Keys / Bake Channels: sampled values of the original curve on the baking frames."""

import numpy as np
import pytest

from spline.bake import bake_channel, bake_frames, bake_keys
from spline.fcurve import FCurve, Key


def curve():
    keys = [Key(1.0, 0.0), Key(6.5, 4.0), Key(12.0, -2.0), Key(20.0, 1.0)]
    keys[1].key_type = "extreme"
    fc = FCurve(keys)
    fc.update()
    return fc


@pytest.mark.parametrize("start,end,step", [(1, 20, 1), (0, 24, 2), (3.5, 15, 0.5), (5, 5, 1),
                                            (1, 20, 3)])
def test_bake_channel_samples_the_original_on_the_grid(start, end, step):
    fc = curve()
    out = bake_channel(fc, start, end, step)
    grid = [start + i * step for i in range(int((end - start) / step + 1e-9) + 1)]
    inside = [k for k in out.keys if start <= k.frame <= end]
    assert [k.frame for k in inside] == pytest.approx(grid)
    np.testing.assert_allclose([k.value for k in inside], fc.evaluate(np.array(grid)),
                               atol=1e-9)
    assert all(k.key_type == "generated" for k in inside)
    outside = [k for k in out.keys if not start <= k.frame <= end]
    assert [k.frame for k in outside] == [k.frame for k in fc.keys
                                          if not start <= k.frame <= end]
    if step == 1 and (start, end) == (1, 20):  # every frame keyed: same values there
        frames = np.arange(1, 21, dtype=float)
        np.testing.assert_allclose(out.evaluate(frames), fc.evaluate(frames), atol=1e-6)


def test_remove_outside_and_interpolation():
    fc = curve()
    out = bake_channel(fc, 4, 14, 2, interpolation="linear", remove_outside=True,
                       key_type="keyframe")
    assert [k.frame for k in out.keys] == [4, 6, 8, 10, 12, 14]
    assert {k.interpolation for k in out.keys} == {"linear"}
    assert {k.key_type for k in out.keys} == {"keyframe"}


def test_bake_keys_adds_breakdowns_on_whole_frames_inside_each_run():
    fc = curve()
    out = bake_keys(fc, selected=[0, 1, 3])  # runs: keys 0-1 (frames 1..6.5), key 3 alone
    frames = [k.frame for k in out.keys]
    assert frames == [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 6.5, 12.0, 20.0]
    new = [k for k in out.keys if k.frame in (2.0, 3.0, 4.0, 5.0, 6.0)]
    assert {k.key_type for k in new} == {"breakdown"}
    np.testing.assert_allclose([k.value for k in new], fc.evaluate(np.array(
        [2.0, 3.0, 4.0, 5.0, 6.0])), atol=1e-9)
    assert out.keys[6].key_type == "extreme"  # the old key stays as it was


@pytest.mark.parametrize("args,message", [
    ((1, 10, 0), "step"), ((1, 10, -1), "step"), ((10, 1, 1), "before start"),
    ((0, 1e7, 1), "keys"),
])
def test_bad_ranges(args, message):
    with pytest.raises(ValueError, match=message):
        bake_frames(*args)
    with pytest.raises(ValueError, match="interpolation"):
        bake_channel(curve(), 1, 5, 1, interpolation="sine")


def test_bake_keys_refuses_a_billion_frames():
    fc = FCurve([Key(0.0, 0.0), Key(1e9, 1.0)])
    fc.update()
    with pytest.raises(ValueError, match="keys"):
        bake_keys(fc)
