"""TrackSet.update_curve / refresh_curve: one edited curve re-packed equals a fresh set.

Also: FCurve.update() on a long curve with near-duplicate keys (the merge of a
dragged key passing over another) gives exactly what the key-by-key path gives.
"""

import copy

import numpy as np
import pytest

import spline.fcurve as fcurve_module
import spline.fcurve_update as fcurve_update_module
from spline.batch import TrackSet
from spline.fcurve import CurvePack, FCurve, Key

HANDLE_TYPES = ("free", "aligned", "vector", "auto", "auto_clamped")
INTERPOLATIONS = ("bezier", "bezier", "linear", "constant", "back", "elastic", "sine")


def random_key(rng, frame):
    hl = None if rng.random() < 0.5 else (frame - rng.uniform(0.1, 2.0), rng.uniform(-3, 3))
    hr = None if rng.random() < 0.5 else (frame + rng.uniform(0.1, 2.0), rng.uniform(-3, 3))
    return Key(frame=frame, value=float(rng.uniform(-5, 5)),
               interpolation=str(rng.choice(INTERPOLATIONS)),
               easing=str(rng.choice(["auto", "ease_in", "ease_out", "ease_in_out"])),
               handle_left_type=str(rng.choice(HANDLE_TYPES)),
               handle_right_type=str(rng.choice(HANDLE_TYPES)),
               handle_left=hl, handle_right=hr)


def random_curve(rng, n):
    frames = np.sort(rng.choice(np.arange(1, 4 * n + 2), size=n, replace=False)).astype(float)
    cycles = None if rng.random() < 0.6 else {"before": "repeat", "after": "repeat_offset"}
    fc = FCurve([random_key(rng, float(f)) for f in frames],
                extrapolation=str(rng.choice(["constant", "linear"])), cycles=cycles)
    fc.update()
    return fc


def random_edit(rng, fc):
    """One edit as the editor makes them: returns a short name for failure messages."""
    what = rng.choice(["move", "value", "onto", "add", "delete", "settings", "type"])
    keys = fc.keys
    k = keys[int(rng.integers(len(keys)))]
    if what == "move":
        d = float(rng.uniform(-3, 3))
        k.frame += d
        k.handle_left = (k.handle_left[0] + d, k.handle_left[1])
        k.handle_right = (k.handle_right[0] + d, k.handle_right[1])
    elif what == "value":
        k.value = float(rng.uniform(-5, 5))
    elif what == "onto":  # onto another key, or within the 0.01 merge distance of it
        other = keys[int(rng.integers(len(keys)))]
        k.frame = other.frame + float(rng.choice([0.0, 0.004, -0.006, 0.3]))
    elif what == "add":
        keys.append(random_key(rng, float(rng.uniform(-2, 4 * len(keys) + 4))))
    elif what == "delete" and len(keys) > 2:
        keys.remove(k)
    elif what == "settings":
        fc.extrapolation = "linear" if fc.extrapolation == "constant" else "constant"
        fc.cycles = None if fc.cycles else {"before": "mirror", "after": "repeat"}
    else:
        k.handle_right_type = str(rng.choice(HANDLE_TYPES))
    return str(what)


def assert_packs_equal(a: CurvePack, b: CurvePack):
    names = list(fcurve_module._CURVE_FIELDS) + CurvePack.key_field_names()
    for name in names:
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and x.shape == y.shape, name
        assert np.array_equal(x, y, equal_nan=True), name
    assert a.kinds_present == b.kinds_present
    assert a.any_cycles == b.any_cycles


@pytest.mark.parametrize("seed", range(6))
def test_refresh_after_edits_equals_fresh_set(seed):
    rng = np.random.default_rng(seed)
    curves = [random_curve(rng, int(n)) for n in rng.choice([1, 2, 5, 12, 30, 80], size=5)]
    ts = TrackSet(curves)
    frames = np.linspace(-20.0, 400.0, 157)
    for step in range(25):
        i = int(rng.integers(len(curves)))
        what = random_edit(rng, curves[i])
        if step % 2:
            ts.update_curve(i)
        else:
            curves[i].update()
            ts.refresh_curve(i)
        fresh = TrackSet(curves)
        assert_packs_equal(ts._pack, fresh._pack)
        for f in (-3.0, 1.0, 7.25, 40.5, 250.0):
            assert np.array_equal(ts.evaluate_at(f), fresh.evaluate_at(f)), (step, what)
            assert np.array_equal(ts.derivative_at(f), fresh.derivative_at(f)), (step, what)
        assert np.array_equal(ts.bake(frames), fresh.bake(frames)), (step, what)


def test_refresh_reuses_the_curves_own_pack_and_changes_key_count():
    rng = np.random.default_rng(11)
    curves = [random_curve(rng, 20), random_curve(rng, 40), random_curve(rng, 3)]
    ts = TrackSet(curves)
    before = ts._pack.key0.copy()
    del curves[1].keys[5:9]
    curves[1].update()
    ts.refresh_curve(1)
    # the later curve moved down by the four deleted keys; the curve kept its pack
    assert ts._pack.key0.tolist() == [before[0], before[1], before[2] - 4]
    assert curves[1]._pack is not None
    assert np.array_equal(ts._pack.kxf[20:56], curves[1]._pack.kxf)
    assert_packs_equal(ts._pack, TrackSet(curves)._pack)


def near_duplicate_curve(rng, n):
    """A long curve whose keys include runs within 0.01 frames of each other."""
    keys = []
    for i in range(n):
        frame = float(i)
        if rng.random() < 0.2:
            frame = float(i - 1) + float(rng.choice([0.0, 0.003, 0.0099, -0.004, 0.5]))
        keys.append(random_key(rng, frame))
    if n > 8:  # a chain of three within the merge distance, with fractional frames
        keys[6].frame, keys[7].frame, keys[8].frame = 5.301, 5.305, 5.309
    rng.shuffle(keys)
    return keys


def states(keys):
    return [(k.frame, k.value, k.handle_left, k.handle_right, k.handle_left_type,
             k.handle_right_type) for k in keys]


@pytest.mark.parametrize("seed", range(8))
def test_long_curve_merge_matches_key_by_key_path(seed, monkeypatch):
    rng = np.random.default_rng(100 + seed)
    keys = near_duplicate_curve(rng, int(rng.choice([17, 25, 60, 300])))
    extrapolation = str(rng.choice(["constant", "linear"]))
    arrays = FCurve(copy.deepcopy(keys), extrapolation=extrapolation)
    arrays_all = list(arrays.keys)
    arrays.update()
    monkeypatch.setattr(fcurve_update_module, "_SMALL_CURVE", 10**9)  # force the key-by-key path
    by_key = FCurve(copy.deepcopy(keys), extrapolation=extrapolation)
    by_key_all = list(by_key.keys)
    by_key.update()
    assert len(arrays.keys) < len(keys)  # some keys merged
    assert states(arrays.keys) == states(by_key.keys)
    # keys merged away were handled the same way too (a drag keeps and restores them)
    assert states(arrays_all) == states(by_key_all)
    frames = np.linspace(-5.0, len(keys) + 5.0, 401)
    assert np.array_equal(arrays.evaluate(frames), by_key.evaluate(frames))
    assert np.array_equal(arrays.handles(), by_key.handles())


def test_long_curve_merging_down_to_one_key(monkeypatch):
    keys = [Key(frame=3.0 + 0.0005 * i, value=float(i), handle_left=(9.0, 1.0)) for i in range(20)]
    arrays = FCurve(copy.deepcopy(keys))
    arrays.update()
    monkeypatch.setattr(fcurve_update_module, "_SMALL_CURVE", 10**9)
    by_key = FCurve(copy.deepcopy(keys))
    by_key.update()
    assert len(arrays.keys) == 1
    assert states(arrays.keys) == states(by_key.keys)
    # the late left handle of the survivor was clamped onto its key, as Blender does
    assert arrays.keys[0].handle_left[0] == arrays.keys[0].frame


def test_handles_array_matches_keys():
    fc = random_curve(np.random.default_rng(3), 30)
    h = fc.handles()
    assert h.shape == (30, 2, 2)
    for k, row in zip(fc.keys, h, strict=True):
        assert tuple(row[0]) == k.handle_left and tuple(row[1]) == k.handle_right
