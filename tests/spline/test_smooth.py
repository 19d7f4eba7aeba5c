"""Smooth (Gaussian, Butterworth, Smooth Keys) against independent computations:
a numpy Gaussian written out term by term, scipy.signal's Butterworth design run
forward and backward (sosfilt), and scipy's own zero-phase sosfiltfilt inside the run."""

import math

import numpy as np
import pytest
import scipy.signal as signal

from spline.fcurve import FCurve, Key
from spline.smooth import (
    butterworth_coefficients,
    gaussian_kernel,
    smooth_butterworth,
    smooth_gaussian,
    smooth_keys,
)


def noisy_curve(n=40, seed=0, start=1.0, step=1.0, handle_type="auto_clamped"):
    rng = np.random.default_rng(seed)
    frames = start + step * np.arange(n)
    values = np.sin(frames * 0.2) * 3 + rng.normal(scale=0.4, size=n)
    keys = [Key(float(f), float(v), handle_left_type=handle_type,
                handle_right_type=handle_type) for f, v in zip(frames, values, strict=True)]
    fc = FCurve(keys)
    fc.update()
    return fc


def expected_gaussian(curve, run, factor, sigma, width):
    """Each key: lerp(v, Σ_j w_j·curve(t_first + m + j), factor), w_j ∝ exp(−(j/W)²/(2σ²)),
    with m the key's place in frames from the run's first key (linear between frames)."""
    j = np.arange(-width, width + 1)
    w = np.exp(-((j / width) ** 2) / (2 * sigma**2))
    w /= w.sum()
    first = curve.keys[run[0]].frame
    out = []
    for i in run:
        key = curve.keys[i]
        m = key.frame - first
        lo = math.floor(m)

        def filt(offset):
            return float(np.sum(w * curve.evaluate(first + offset + j)))

        f = filt(lo) if m == lo else filt(lo) + (filt(lo + 1) - filt(lo)) * (m - lo)
        out.append(key.value + (f - key.value) * factor)
    return np.array(out)


@pytest.mark.parametrize("factor,sigma,width", [(1.0, 0.33, 6), (0.5, 0.2, 3), (1.0, 1.0, 12)])
def test_gaussian_matches_a_numpy_gaussian_of_the_sampled_curve(factor, sigma, width):
    fc = noisy_curve()
    out = smooth_gaussian(fc, factor=factor, sigma=sigma, filter_width=width)
    want = expected_gaussian(fc, range(len(fc.keys)), factor, sigma, width)
    np.testing.assert_allclose([k.value for k in out.keys], want, atol=1e-9)
    # frames, count and key types stay
    assert [k.frame for k in out.keys] == [k.frame for k in fc.keys]


def test_gaussian_kernel_is_normalised_over_both_sides():
    k = gaussian_kernel(0.33, 6)
    assert k.shape == (7,)
    assert k[0] + 2 * k[1:].sum() == pytest.approx(1.0)
    assert np.all(np.diff(k) < 0)


def test_gaussian_reduces_noise_and_keeps_a_straight_line():
    fc = noisy_curve(n=80)
    out = smooth_gaussian(fc)
    rough = np.abs(np.diff([k.value for k in fc.keys], 2)).mean()
    smooth = np.abs(np.diff([k.value for k in out.keys], 2)).mean()
    assert smooth < rough / 3
    line = FCurve([Key(float(f), 2.0 * f + 1.0, interpolation="linear") for f in range(30)],
                  extrapolation="linear")
    line.update()
    out = smooth_gaussian(line)
    np.testing.assert_allclose([k.value for k in out.keys], [k.value for k in line.keys],
                               atol=1e-9)


def test_gaussian_subframe_keys_and_runs_of_selected_keys():
    fc = noisy_curve(n=30, step=1.5)
    selected = [2, 3, 4, 5, 10, 11, 12]
    out = smooth_gaussian(fc, selected, factor=0.8, sigma=0.4, filter_width=4)
    for run in (range(2, 6), range(10, 13)):
        want = expected_gaussian(fc, run, 0.8, 0.4, 4)
        np.testing.assert_allclose([out.keys[i].value for i in run], want, atol=1e-9)
    for i in set(range(30)) - set(selected):
        assert out.keys[i].value == fc.keys[i].value


def test_smoothing_never_changes_the_given_curve():
    fc = noisy_curve()
    before = [(k.frame, k.value, k.handle_left, k.handle_right) for k in fc.keys]
    smooth_gaussian(fc)
    smooth_butterworth(fc, fps=24)
    smooth_keys(fc)
    assert [(k.frame, k.value, k.handle_left, k.handle_right) for k in fc.keys] == before


def scipy_zero_phase(samples, order, cutoff, fs):
    """Blender's pass with scipy's filter: the order-2n Butterworth (as second-order
    sections), forward from rest on the first sample, backward from rest on the last."""
    sos = signal.butter(2 * order, cutoff, fs=fs, output="sos")
    forward = signal.sosfilt(sos, samples - samples[0]) + samples[0]
    end = forward[-1]
    return signal.sosfilt(sos, (forward - end)[::-1])[::-1] + end


@pytest.mark.parametrize("order,cutoff,spf", [(4, 3.0, 1), (2, 1.5, 1), (6, 4.0, 2), (1, 8.0, 3)])
def test_butterworth_matches_scipy_design_run_forward_and_backward(order, cutoff, spf):
    fps = 24.0
    fc = noisy_curve(n=60, seed=3)
    out = smooth_butterworth(fc, fps=fps, cutoff=cutoff, order=order, samples_per_frame=spf,
                             blend_in_out=0)
    first = fc.keys[0].frame
    span = fc.keys[-1].frame - first
    count = (math.ceil(span) + 2 * order) * spf + 1
    frames = first - order + np.arange(count) / spf
    filtered = scipy_zero_phase(fc.evaluate(frames), order, cutoff, fps * spf)
    # the nearest sample, halves rounded up (C round() on these positive positions)
    want = [filtered[math.floor((k.frame - first + order) * spf + 0.5)] for k in fc.keys]
    np.testing.assert_allclose([k.value for k in out.keys], want, atol=1e-8)


def test_butterworth_inside_a_long_run_equals_scipy_sosfiltfilt():
    # far from the ends the start-up of the passes has died away: any zero-phase
    # filtering with the same design gives the same values
    fps, cutoff, order = 24.0, 3.0, 4
    fc = noisy_curve(n=400, seed=5)
    out = smooth_butterworth(fc, fps=fps, cutoff=cutoff, order=order)
    samples = fc.evaluate(np.arange(1.0, 401.0))
    sos = signal.butter(2 * order, cutoff, fs=fps, output="sos")
    reference = signal.sosfiltfilt(sos, samples)
    middle = slice(100, 300)
    np.testing.assert_allclose([k.value for k in out.keys[middle]], reference[middle],
                               atol=1e-6)


def test_butterworth_coefficients_have_unit_gain_at_rest():
    a, d1, d2 = butterworth_coefficients(3.0, 24.0, 4)
    # each section: A(1 + z⁻¹)² / (1 − d1 z⁻¹ − d2 z⁻²) at z = 1
    np.testing.assert_allclose(4 * a / (1 - d1 - d2), 1.0)
    zeros, poles, gain = signal.butter(8, 3.0, fs=24.0, output="zpk")
    ours = np.concatenate([np.roots([1.0, -p, -q]) for p, q in zip(d1, d2, strict=True)])
    np.testing.assert_allclose(np.sort_complex(ours), np.sort_complex(poles), atol=1e-12)


def test_butterworth_blend_and_blend_in_out():
    fps = 24.0
    fc = noisy_curve(n=30, seed=7)
    full = smooth_butterworth(fc, fps=fps, blend_in_out=0)
    half = smooth_butterworth(fc, fps=fps, blend=0.5, blend_in_out=0)
    for o, f, h in zip(fc.keys, full.keys, half.keys, strict=True):
        assert h.value == pytest.approx(o.value + (f.value - o.value) * 0.5, abs=1e-12)
    faded = smooth_butterworth(fc, fps=fps, blend_in_out=3)
    n = len(fc.keys)
    for j, (o, f, g) in enumerate(zip(fc.keys, full.keys, faded.keys, strict=True)):
        dist = j if j < n // 2 else n - j - 1
        fade = min(dist / 3, 1.0)
        assert g.value == pytest.approx(o.value + (f.value - o.value) * fade, abs=1e-12)
    assert faded.keys[0].value == fc.keys[0].value and faded.keys[-1].value == fc.keys[-1].value


def test_smooth_keys_five_point_average():
    fc = noisy_curve(n=12, handle_type="free")
    selected = [1, 2, 3, 4, 5, 6, 7]
    out = smooth_keys(fc, selected)
    v = [fc.keys[i].value for i in selected]
    for j in range(1, len(v) - 1):
        p1, c, n1 = v[j - 1], v[j], v[j + 1]
        p2 = v[j - 2] if j >= 2 else p1
        n2 = v[j + 2] if j + 2 < len(v) else n1
        y1 = (3 * p2 + 5 * p1 + 2 * c + n1 + n2) / 12
        y3 = (p2 + p1 + 2 * c + 5 * n1 + 3 * n2) / 12
        key, old = out.keys[selected[j]], fc.keys[selected[j]]
        assert key.value == pytest.approx((y1 + y3) / 2, abs=1e-6)
        assert key.handle_left[1] == pytest.approx(old.handle_left[1] * 0.7 + y1 * 0.3, abs=1e-5)
        assert key.handle_right[1] == pytest.approx(old.handle_right[1] * 0.7 + y3 * 0.3,
                                                    abs=1e-5)
    for i in (0, 1, 7, 8, 9, 10, 11):  # outside the list, and its two ends
        assert out.keys[i].value == fc.keys[i].value


@pytest.mark.parametrize("call,message", [
    (lambda fc: smooth_gaussian(fc, factor=1.5), "factor"),
    (lambda fc: smooth_gaussian(fc, sigma=0), "sigma"),
    (lambda fc: smooth_gaussian(fc, filter_width=0), "filter_width"),
    (lambda fc: smooth_gaussian(fc, filter_width=65), "filter_width"),
    (lambda fc: smooth_butterworth(fc, fps=24, cutoff=12.0), "cutoff"),
    (lambda fc: smooth_butterworth(fc, fps=24, cutoff=-1), "cutoff"),
    (lambda fc: smooth_butterworth(fc, fps=0), "fps"),
    (lambda fc: smooth_butterworth(fc, fps=24, order=0), "order"),
    (lambda fc: smooth_butterworth(fc, fps=24, blend=2), "blend"),
    (lambda fc: smooth_gaussian(fc, [99]), "out of range"),
])
def test_bad_arguments_are_refused_with_a_message(call, message):
    with pytest.raises(ValueError, match=message):
        call(noisy_curve(n=5))


def test_keys_far_apart_are_refused_before_sampling_a_billion_frames():
    fc = FCurve([Key(0.0, 0.0), Key(5.0, 1.0), Key(1e9, 1.0)])
    fc.update()
    with pytest.raises(ValueError, match="span too many frames"):
        smooth_gaussian(fc)
    with pytest.raises(ValueError, match="span too many frames"):
        smooth_butterworth(fc, fps=24)
    # a selection that does not span the gap is fine
    assert len(smooth_gaussian(fc, [0, 1]).keys) == 3
