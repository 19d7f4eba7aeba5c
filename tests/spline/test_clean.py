"""Clean Keyframes / Clean Channels: Blender's rule on key points, and the curve
staying within the threshold of the original (sampled at 10 points per frame)."""

import numpy as np
import pytest

from spline.clean import clean_channel, clean_keys
from spline.fcurve import FCurve, Key


def make(points, handle_type="auto_clamped"):
    fc = FCurve([Key(float(f), float(v), handle_left_type=handle_type,
                     handle_right_type=handle_type) for f, v in points])
    fc.update()
    return fc


def deviation(a, b):
    first, last = a.keys[0].frame, a.keys[-1].frame
    frames = np.arange(round(first * 10), round(last * 10) + 1) / 10.0
    return float(np.max(np.abs(a.evaluate(frames) - b.evaluate(frames))))


def reference_rule(points, threshold):
    """Blender's walk, written out again: a key is kept when its value differs from the
    last kept key's or from the next key's (the last key: the last kept key's only)."""
    kept = [points[0]]
    for i in range(1, len(points)):
        f, v = points[i]
        differs_prev = abs(v - kept[-1][1]) > threshold
        if i + 1 < len(points):
            if differs_prev or abs(v - points[i + 1][1]) > threshold:
                kept.append(points[i])
        elif differs_prev:
            kept.append(points[i])
    return kept


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("threshold", [0.001, 0.05])
def test_plateaus_with_small_noise_lose_their_inner_keys(seed, threshold):
    rng = np.random.default_rng(seed)
    levels = np.repeat(rng.integers(-3, 4, size=8).astype(float), 6)
    values = levels + rng.uniform(-threshold / 2, threshold / 2, size=levels.size)
    points = [(float(i + 1), float(v)) for i, v in enumerate(values)]
    fc = make(points)
    out = clean_keys(fc, threshold=threshold)
    want = reference_rule(points, threshold)
    assert [(k.frame, k.value) for k in out.keys] == want
    assert len(out.keys) < len(fc.keys)
    assert deviation(fc, out) <= threshold + 1e-6


def test_handles_are_never_compared():
    # equal values with wildly different free handles: the same key points, so only
    # the first key stays (the last one does not differ from it)
    keys = [Key(float(f), 1.0, handle_left_type="free", handle_right_type="free",
                handle_left=(f - 0.3, 1.0 + 5 * f), handle_right=(f + 0.3, 1.0 - 5 * f))
            for f in range(5)]
    fc = FCurve(keys)
    fc.update()
    assert [k.frame for k in clean_keys(fc).keys] == [0.0]


def test_clean_keyframes_looks_at_the_selected_keys_only():
    points = [(1, 0), (2, 0), (3, 0), (4, 0), (5, 0), (6, 1)]
    fc = make(points)
    out = clean_keys(fc, selected=[3])
    assert [k.frame for k in out.keys] == [1, 2, 3, 5, 6]
    assert [k.frame for k in clean_keys(fc).keys] == [1, 5, 6]


def test_clean_channel_removes_a_lone_key_at_the_default():
    fc = make([(1, 1.0), (5, 1.0), (9, 1.0)])
    assert clean_channel(fc, default=1.0) is None
    kept = clean_channel(fc, default=0.0)
    assert [k.frame for k in kept.keys] == [1.0]
    assert [k.frame for k in clean_channel(make([(1, 0), (2, 3)]), default=0.0).keys] == [1, 2]


def test_key_types_and_the_input_survive():
    fc = make([(1, 0), (2, 0), (3, 2), (4, 2)])
    fc.keys[2].key_type = "breakdown"
    before = [(k.frame, k.value) for k in fc.keys]
    out = clean_keys(fc)
    assert [(k.frame, k.value) for k in fc.keys] == before
    assert {k.frame: k.key_type for k in out.keys}[3.0] == "breakdown"


@pytest.mark.parametrize("threshold", [-0.001, float("nan"), "x"])
def test_bad_threshold(threshold):
    with pytest.raises(ValueError, match="threshold"):
        clean_keys(make([(1, 0), (2, 0)]), threshold=threshold)
