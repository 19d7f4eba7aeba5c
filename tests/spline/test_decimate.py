"""Decimate: the kept keys by ratio (Blender's count), the error bound measured by
sampling both curves at 10 points per frame, ends and other segment kinds kept."""

import math

import numpy as np
import pytest

from spline.decimate import decimate
from spline.fcurve import FCurve, Key


def dense_curve(n=300, seed=2, step=1.0, handle_type="auto_clamped", smoothing="none"):
    rng = np.random.default_rng(seed)
    frames = 1.0 + step * np.arange(n)
    values = np.sin(frames * 0.07) * 4 + np.cumsum(rng.normal(size=n)) * 0.05
    fc = FCurve([Key(float(f), float(v), handle_left_type=handle_type,
                     handle_right_type=handle_type) for f, v in zip(frames, values, strict=True)],
                auto_smoothing=smoothing)
    fc.update()
    return fc


def deviation(a, b, first, last):
    """Largest |a − b| over frames first..last sampled at 10 points per frame."""
    frames = np.arange(round(first * 10), round(last * 10) + 1) / 10.0
    return float(np.max(np.abs(a.evaluate(frames) - b.evaluate(frames))))


@pytest.mark.parametrize("limit", [0.005, 0.02, 0.1, 0.3])
@pytest.mark.parametrize("handle_type,smoothing", [("auto_clamped", "none"), ("auto", "none"),
                                                    ("auto_clamped", "cont_accel")])
def test_error_mode_stays_within_the_allowed_error(limit, handle_type, smoothing):
    fc = dense_curve(handle_type=handle_type, smoothing=smoothing)
    out = decimate(fc, error=limit)
    assert len(out.keys) < len(fc.keys)
    # float32 storage of the new handles adds a few ulps
    assert deviation(fc, out, fc.keys[0].frame, fc.keys[-1].frame) <= limit + 1e-5
    assert out.keys[0].frame == fc.keys[0].frame and out.keys[-1].frame == fc.keys[-1].frame


def test_a_larger_error_removes_more_keys():
    fc = dense_curve()
    counts = [len(decimate(fc, error=e).keys) for e in (0.001, 0.01, 0.1, 1.0)]
    assert counts == sorted(counts, reverse=True) and counts[0] > counts[-1]


@pytest.mark.parametrize("ratio", [0.0, 0.1, 1 / 3, 0.5, 0.9, 1.0])
def test_ratio_removes_blenders_share_of_the_keys(ratio):
    fc = dense_curve(n=120)
    out = decimate(fc, ratio=ratio)
    n = len(fc.keys)
    want = max(math.ceil(n - n * ratio - 1e-9), 2)  # the ends always stay
    assert len(out.keys) == want
    kept = {k.frame for k in out.keys}
    assert kept <= {k.frame for k in fc.keys}


def test_ratio_on_a_selection_widens_each_run_by_one_key():
    fc = dense_curve(n=60)
    selected = list(range(10, 30))
    out = decimate(fc, selected, ratio=0.5)
    frames = [k.frame for k in fc.keys]
    kept = {k.frame for k in out.keys}
    # keys outside the widened run 9..30 all stay, and so do its ends
    assert all(frames[i] in kept for i in list(range(0, 10)) + list(range(30, 60)))
    removed = [i for i in range(60) if frames[i] not in kept]
    assert len(removed) == 10 and all(10 <= i <= 29 for i in removed)
    # untouched segments keep their shape
    assert deviation(fc, out, frames[0], frames[8]) < 1e-6
    assert deviation(fc, out, frames[31], frames[59]) < 1e-6


def test_a_straight_line_decimates_to_its_ends_exactly():
    keys = [Key(float(f), 3.0 - 0.5 * f, interpolation="linear") for f in range(0, 50)]
    fc = FCurve(keys)
    fc.update()
    out = decimate(fc, error=1e-6)
    assert [k.frame for k in out.keys] == [0.0, 49.0]
    assert deviation(fc, out, 0, 49) < 1e-5


def test_constant_and_eased_segments_keep_their_keys():
    fc = dense_curve(n=40)
    for i in (10, 11, 20):
        fc.keys[i].interpolation = "constant"
    fc.keys[30].interpolation = "sine"
    fc.update()
    out = decimate(fc, ratio=1.0)
    kept = {k.frame for k in out.keys}
    for i in (10, 11, 12, 20, 21, 30, 31):
        assert fc.keys[i].frame in kept
    assert deviation(fc, out, fc.keys[10].frame, fc.keys[12].frame) < 1e-9


def test_key_types_survive_and_the_input_is_untouched():
    fc = dense_curve(n=50)
    for k in fc.keys[::5]:
        k.key_type = "extreme"
    before = [(k.frame, k.value, k.handle_left, k.handle_right, k.handle_left_type)
              for k in fc.keys]
    out = decimate(fc, ratio=0.5)
    assert [(k.frame, k.value, k.handle_left, k.handle_right, k.handle_left_type)
            for k in fc.keys] == before
    types = {k.frame: k.key_type for k in fc.keys}
    assert all(k.key_type == types[k.frame] for k in out.keys)


@pytest.mark.parametrize("kwargs,message", [
    ({"ratio": 1.5}, "ratio must be within 0..1"),
    ({"ratio": -0.1}, "ratio must be within 0..1"),
    ({"error": -1.0}, "error must be 0 or more"),
    ({"ratio": 0.5, "error": 0.1}, "exactly one"),
    ({}, "exactly one"),
    ({"ratio": float("inf")}, "finite"),
])
def test_bad_arguments(kwargs, message):
    with pytest.raises(ValueError, match=message):
        decimate(dense_curve(n=10), **kwargs)


@pytest.mark.parametrize("seed", range(30))
def test_error_bound_on_mixed_curves_and_selections(seed):
    # uneven frames, every handle type, linear and constant segments, both smoothing
    # modes, a selection or not: the bound holds, and past the ends too
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 60))
    frames = np.cumsum(rng.uniform(0.3, 4.0, n))
    values = np.cumsum(rng.normal(size=n))
    types = ["free", "aligned", "vector", "auto", "auto_clamped"]
    keys = []
    for f, v in zip(frames.tolist(), values.tolist(), strict=True):
        left = str(rng.choice(types))
        right = left if rng.random() < 0.7 else str(rng.choice(types))
        keys.append(Key(f, v, interpolation=str(rng.choice(["bezier", "bezier", "linear",
                                                             "constant"])),
                        handle_left_type=left, handle_right_type=right,
                        handle_left=(f - rng.uniform(0.1, 1.0), v + rng.normal()),
                        handle_right=(f + rng.uniform(0.1, 1.0), v + rng.normal())))
    fc = FCurve(keys, auto_smoothing=str(rng.choice(["none", "cont_accel"])))
    fc.update()
    limit = float(rng.choice([0.01, 0.1, 0.5]))
    selected = None if seed % 2 else sorted(rng.choice(n, size=max(1, n // 2),
                                                       replace=False).tolist())
    out = decimate(fc, selected, error=limit)
    assert deviation(fc, out, fc.keys[0].frame - 2, fc.keys[-1].frame + 2) <= limit + 1e-5


def test_keys_far_apart_are_refused_before_sampling():
    fc = FCurve([Key(0.0, 0.0), Key(5.0, 1.0), Key(1e9, 1.0)])
    fc.update()
    with pytest.raises(ValueError, match="span too many frames"):
        decimate(fc, ratio=0.5)


def one_pop_heap(fc, remove=None, limit=None):
    """An independent Blender-style decimation, one pop at a time from a heap: the cost
    of a knot is the largest |fit − curve| over every tenth of a frame and every key
    between its neighbours, the fit a cubic Hermite with the neighbours' handle slopes.
    Returns the indices of the kept keys."""
    import heapq

    keys = fc.keys
    n = len(keys)
    fx = np.array([k.frame for k in keys])
    fy = np.array([k.value for k in keys])
    right = np.array([(k.handle_right[1] - k.value) / (k.handle_right[0] - k.frame)
                      for k in keys])
    left = np.array([(k.value - k.handle_left[1]) / (k.frame - k.handle_left[0]) for k in keys])
    grid = np.arange(math.ceil(fx[0] * 10), math.floor(fx[-1] * 10) + 1) / 10
    xs = np.unique(np.concatenate([grid, fx]))
    ys = fc.evaluate(xs)

    def cost(a, b):
        inside = (xs >= fx[a]) & (xs <= fx[b])
        span = fx[b] - fx[a]
        u = (xs[inside] - fx[a]) / span
        fit = ((2 * u**3 - 3 * u**2 + 1) * fy[a] + (u**3 - 2 * u**2 + u) * span * right[a]
               + (-2 * u**3 + 3 * u**2) * fy[b] + (u**3 - u**2) * span * left[b])
        return float(np.max(np.abs(fit - ys[inside])))

    prev, nxt = list(range(-1, n - 1)), list(range(1, n + 1))
    alive, version = [True] * n, [0] * n
    heap = [(cost(i - 1, i + 1), i, 0) for i in range(1, n - 1)]
    heapq.heapify(heap)
    removed = 0
    while heap and (remove is None or removed < remove):
        c, k, v = heapq.heappop(heap)
        if not alive[k] or v != version[k]:
            continue
        if limit is not None and c > limit:
            break
        alive[k] = False
        removed += 1
        p, q = prev[k], nxt[k]
        nxt[p], prev[q] = q, p
        for j in (p, q):
            if 0 < j < n - 1:
                version[j] += 1
                heapq.heappush(heap, (cost(prev[j], nxt[j]), j, version[j]))
    return [i for i in range(n) if alive[i]]


@pytest.mark.parametrize("seed", range(5))
def test_exact_order_is_a_one_pop_heaps_and_the_rounds_are_close(seed):
    fc = dense_curve(n=150, seed=seed)
    frames = [k.frame for k in fc.keys]
    for kwargs, heap_kwargs in [({"ratio": 1 / 3}, {"remove": 50}),
                                ({"ratio": 0.6}, {"remove": 90}),
                                ({"error": 0.01}, {"limit": 0.01}),
                                ({"error": 0.05}, {"limit": 0.05}),
                                ({"error": 0.2}, {"limit": 0.2})]:
        want = [frames[i] for i in one_pop_heap(fc, **heap_kwargs)]
        exact = decimate(fc, exact=True, **kwargs)
        assert [k.frame for k in exact.keys] == want
        fast = {k.frame for k in decimate(fc, **kwargs).keys}
        # the fast rounds: as many keys (by ratio) or about as many (by error) ...
        if "ratio" in kwargs:
            assert len(fast) == len(want)
        else:
            assert abs(len(fast) - len(want)) <= 0.15 * len(want) + 2
        # ... and, decimating lightly, nearly the same ones
        if kwargs in ({"ratio": 1 / 3}, {"error": 0.01}):
            assert len(fast ^ set(want)) <= 0.05 * len(want) + 2


def test_exact_order_keeps_the_error_bound_on_mixed_curves():
    fc = dense_curve(n=200, seed=9, handle_type="auto")
    for limit in (0.02, 0.1):
        out = decimate(fc, error=limit, exact=True)
        assert deviation(fc, out, fc.keys[0].frame, fc.keys[-1].frame) <= limit + 1e-5
