"""The Graph Editor slider operators: Blender's formulas recomputed here, per run of
selected keys, with L / R the keys just outside each run."""

import math

import numpy as np
import pytest

from spline.fcurve import FCurve, Key
from spline.sliders import (
    SLIDERS,
    apply_slider,
    blend_offset,
    blend_to_default,
    blend_to_neighbor,
    breakdown,
    ease,
    push_pull,
    scale_average,
    scale_from_neighbor,
    shear,
    tween,
)

SELECTED = [0, 1, 4, 5, 6, 9]  # runs 0-1 (no key before), 4-6, 9 (the last key)
RUNS = [[0, 1], [4, 5, 6], [9]]


def curve(handle_type="free"):
    rng = np.random.default_rng(11)
    frames = np.cumsum(rng.uniform(1.0, 4.0, size=10))
    values = rng.normal(scale=5.0, size=10)
    keys = []
    for f, v in zip(frames, values, strict=True):
        keys.append(Key(float(f), float(v), handle_left_type=handle_type,
                        handle_right_type=handle_type,
                        handle_left=(float(f) - 0.4, float(v) - 0.7),
                        handle_right=(float(f) + 0.4, float(v) + 0.7)))
    fc = FCurve(keys)
    fc.update()
    return fc


def neighbours(run, n):
    return (run[0] - 1 if run[0] > 0 else run[0], run[-1] + 1 if run[-1] < n - 1 else run[-1])


def expected(fc, formula):
    t = [k.frame for k in fc.keys]
    v = [k.value for k in fc.keys]
    out = list(v)
    for run in RUNS:
        L, R = neighbours(run, len(v))
        for i, new in zip(run, formula(t, v, run, L, R), strict=True):
            out[i] = new
    return out


FORMULAS = {
    "blend_to_neighbor": lambda f: lambda t, v, run, L, R: [
        v[i] + ((v[L] - v[i]) * abs(f) if f < 0 else (v[R] - v[i]) * f) for i in run],
    "breakdown": lambda f: lambda t, v, run, L, R: [
        v[L] + (v[R] - v[L]) * (f + 1) / 2 for _ in run],
    "blend_offset": lambda f: lambda t, v, run, L, R: [
        v[i] + ((v[R] - v[run[-1]]) * f if f > 0 else (v[L] - v[run[0]]) * -f) for i in run],
    "push_pull": lambda f: lambda t, v, run, L, R: [
        v[i] if t[R] == t[L] else
        (v[L] + (v[R] - v[L]) * (t[i] - t[L]) / (t[R] - t[L])) * (1 - f) + v[i] * f
        for i in run],
    "scale_average": lambda f: lambda t, v, run, L, R: [
        np.mean([v[j] for j in run]) * (1 - f) + v[i] * f for i in run],
}
FUNCTIONS = {"blend_to_neighbor": blend_to_neighbor, "breakdown": breakdown,
             "blend_offset": blend_offset, "push_pull": push_pull,
             "scale_average": scale_average}


@pytest.mark.parametrize("name", sorted(FORMULAS))
@pytest.mark.parametrize("factor", [-0.7, -0.25, 0.0, 0.4, 1.0, 1.6])
def test_slider_formulas(name, factor):
    fc = curve()
    out = FUNCTIONS[name](fc, SELECTED, factor)
    want = expected(fc, FORMULAS[name](factor))
    np.testing.assert_allclose([k.value for k in out.keys], want, atol=1e-9)
    assert [k.frame for k in out.keys] == [k.frame for k in fc.keys]


def test_handles_move_with_their_keys_and_the_input_is_untouched():
    fc = curve("free")
    before = [(k.value, k.handle_left, k.handle_right) for k in fc.keys]
    out = breakdown(fc, SELECTED, 0.3)
    assert [(k.value, k.handle_left, k.handle_right) for k in fc.keys] == before
    for old, new in zip(fc.keys, out.keys, strict=True):
        dv = new.value - old.value
        assert new.handle_left[1] - old.handle_left[1] == pytest.approx(dv, abs=1e-5)
        assert new.handle_right[1] - old.handle_right[1] == pytest.approx(dv, abs=1e-5)
        assert new.handle_left[0] == pytest.approx(old.handle_left[0], abs=1e-5)


def test_ease_places_keys_on_the_rescaled_sigmoid():
    fc = curve()
    for f, w in [(0.0, 2.0), (0.6, 2.0), (-0.4, 5.0), (1.0, 0.5)]:
        out = ease(fc, SELECTED, f, sharpness=w)
        t = [k.frame for k in fc.keys]
        v = [k.value for k in fc.keys]

        def sig(x, f=f, w=w):
            s = (x + f) * w
            return s / math.sqrt(1 + s * s)

        for run in RUNS:
            L, R = neighbours(run, len(v))
            for i in run:
                if t[R] == t[L]:
                    want = v[i]
                else:
                    x = 2 * (t[i] - t[L]) / (t[R] - t[L]) - 1
                    want = v[L] + (v[R] - v[L]) * (sig(x) - sig(-1)) / (sig(1) - sig(-1))
                assert out.keys[i].value == pytest.approx(want, abs=1e-9)


def test_blend_to_default_scale_from_neighbor_and_shear():
    fc = curve()
    t = [k.frame for k in fc.keys]
    v = [k.value for k in fc.keys]
    out_d = blend_to_default(fc, SELECTED, 0.3, default=2.0)
    out_l = scale_from_neighbor(fc, SELECTED, 1.5, side="left")
    out_r = scale_from_neighbor(fc, SELECTED, 0.5, side="right")
    out_s = shear(fc, SELECTED, 0.8, side="right")
    for run in RUNS:
        L, R = neighbours(run, len(v))
        for i in run:
            assert out_d.keys[i].value == pytest.approx(v[i] + (2.0 - v[i]) * 0.3)
            assert out_l.keys[i].value == pytest.approx(v[L] + (v[i] - v[L]) * 1.5)
            assert out_r.keys[i].value == pytest.approx(v[R] + (v[i] - v[R]) * 0.5)
            n = 0.0 if t[R] == t[L] else (t[R] - t[i]) / (t[R] - t[L])
            assert out_s.keys[i].value == pytest.approx(v[i] + (v[R] - v[L]) * n * 0.8)


def test_unselected_keys_keep_their_values_and_automatic_handles_follow():
    fc = curve("auto_clamped")
    out = push_pull(fc, [4, 5, 6], 1.8)
    for i in (0, 1, 2, 3, 7, 8, 9):
        assert out.keys[i].value == fc.keys[i].value
    # the recalculated handles are the ones a fresh update() gives
    fresh = FCurve([Key(k.frame, k.value) for k in out.keys])
    fresh.update()
    np.testing.assert_allclose(out.handles(), fresh.handles(), atol=1e-5)


def test_tween_inserts_a_breakdown_key_between_neighbours():
    keys = [Key(1.0, 0.0), Key(11.0, 10.0)]
    fc = FCurve(keys)
    fc.update()
    out = tween(fc, 4.0, 0.5)
    assert [k.frame for k in out.keys] == [1.0, 4.0, 11.0]
    assert out.keys[1].value == pytest.approx(0.0 + 10.0 * 0.75)
    assert out.keys[1].key_type == "breakdown"
    again = tween(out, 4.0, -1.0)
    assert again.keys[1].value == pytest.approx(0.0)
    assert len(tween(fc, 20.0, 0.0).keys) == 2  # no key after: nothing to tween


def test_key_types_survive():
    fc = curve()
    fc.keys[5].key_type = "extreme"
    out = blend_to_neighbor(fc, SELECTED, 0.5)
    assert out.keys[5].key_type == "extreme"


def test_slider_table_and_dispatch():
    assert SLIDERS["blend_to_neighbor"].label == "Blend to Neighbor"
    assert SLIDERS["push_pull"].start == 1.0 and SLIDERS["push_pull"].maximum == 2.0
    assert not SLIDERS["ease"].overshoot
    fc = curve()
    for name, spec in SLIDERS.items():
        extra = {"default": 0.0} if name == "blend_to_default" else {}
        a = apply_slider(name, fc, SELECTED, 0.3, **extra)
        b = spec.function(fc, SELECTED, 0.3, **extra)
        assert [k.value for k in a.keys] == [k.value for k in b.keys]
    with pytest.raises(ValueError, match="unknown slider"):
        apply_slider("wobble", fc, None, 0.1)


@pytest.mark.parametrize("call,message", [
    (lambda fc: breakdown(fc, None, float("nan")), "factor"),
    (lambda fc: ease(fc, None, 0.1, sharpness=0), "sharpness"),
    (lambda fc: shear(fc, None, 0.1, side="up"), "side"),
    (lambda fc: breakdown(fc, [-1], 0.1), "out of range"),
    (lambda fc: breakdown(fc, [1.5], 0.1), "integer"),
])
def test_bad_arguments(call, message):
    with pytest.raises(ValueError, match=message):
        call(curve())
