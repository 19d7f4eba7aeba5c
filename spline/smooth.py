"""Smoothing of keyed curves as Blender 4.x's Graph Editor does it.

* :func:`smooth_gaussian`: Key › Smooth › Gaussian Smooth.  The curve is sampled on
  every frame of each run of selected keys (plus ``filter_width`` frames on both
  sides), convolved with a normalised Gaussian kernel, and each key moves toward
  the filtered value at its frame by ``factor``.
* :func:`smooth_butterworth`: Key › Smooth › Butterworth Smooth.  The same samples
  (``samples_per_frame`` per frame, ``order`` frames of margin) go through ``order``
  cascaded biquad low-pass sections, forward then backward (zero phase), each pass
  started from rest on the first sample's value so the ends do not ring.
* :func:`smooth_keys`: Key › Smooth Keys (Alt+O), the old 5-point weighted average.

Every function returns a new curve (see :mod:`spline.curve_edit`); keys keep their
frames, order and types.  The sampled curve is the one given, before any key moves.
"""

from __future__ import annotations

import math

import numpy as np

from .curve_edit import (
    check_number,
    check_sample_count,
    copy_curve,
    evaluable,
    move_key_values,
    selected_runs,
)
from .fcurve import FCurve


def _check_int(name: str, value, minimum: int, maximum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} must be a whole number, got {value!r}")
    if not minimum <= int(value) <= maximum:
        raise ValueError(f"{name} must be within {minimum}..{maximum}, got {value}")
    return int(value)


def gaussian_kernel(sigma: float = 0.33, filter_width: int = 6) -> np.ndarray:
    """Blender's half kernel k[0..W]: k[i] = exp(−(i/W)² / (2σ²)), scaled so that
    k[0] + 2·Σ k[1..W] = 1 (σ is relative to the width W)."""
    s = check_number("sigma", sigma, minimum=0.0, exclusive_minimum=True)
    w = _check_int("filter_width", filter_width, 1, 64)
    i = np.arange(w + 1, dtype=np.float64)
    k = np.exp(-((i / w) ** 2) / (2.0 * s * s))
    return k / (k[0] + 2.0 * k[1:].sum())


def _at_positions(signal: np.ndarray, positions: np.ndarray) -> np.ndarray:
    """``signal`` (one value per sample) read at fractional sample positions, linearly."""
    lo = np.clip(np.floor(positions).astype(np.intp), 0, signal.shape[0] - 1)
    hi = np.minimum(lo + 1, signal.shape[0] - 1)
    frac = positions - lo
    return signal[lo] + (signal[hi] - signal[lo]) * frac


def _sampled_run(source: FCurve, keys, run: range, margin: int, per_frame: int,
                 what: str) -> tuple[float, float, np.ndarray]:
    """What a filter reads for one run: the run's first key frame, its span in frames,
    and ``source`` sampled ``per_frame`` times a frame from ``margin`` frames before that
    first key to at least ``margin`` after the last (whole frames from the first key)."""
    first = keys[run.start].frame
    span = keys[run.stop - 1].frame - first
    count = (math.ceil(span) + 2 * margin) * per_frame + 1
    check_sample_count(count, what)
    frames = first - margin + np.arange(count, dtype=np.float64) / per_frame
    return first, span, source.evaluate(frames)


def smooth_gaussian(curve: FCurve, selected=None, *, factor: float = 1.0, sigma: float = 0.33,
                    filter_width: int = 6) -> FCurve:
    """Gaussian Smooth: each selected key moves toward the Gaussian-filtered curve.

    Parameters
    ----------
    curve : FCurve
        Not changed.
    selected : iterable of int or None
        Key indices (None: every key); each run of consecutive keys is filtered on its own.
    factor : float, 0..1
        How far the keys move: v' = v + (filtered − v)·factor.
    sigma : float > 0
        The kernel's standard deviation, relative to ``filter_width`` (Blender 0.33).
    filter_width : int, 1..64
        Half width W of the kernel in frames (Blender 6).

    Returns
    -------
    FCurve
        A new, updated curve.  The samples lie on whole frames from the run's first key
        (t_first − W + i); a key between two samples reads the filtered signal linearly.
    """
    f = check_number("factor", factor, minimum=0.0, maximum=1.0)
    half = gaussian_kernel(sigma, filter_width)
    w = half.shape[0] - 1
    kernel = np.concatenate([half[:0:-1], half])
    out = copy_curve(curve)
    keys = out.keys
    source = evaluable(curve)  # the given curve's shape, before any key moves
    for run in selected_runs(len(keys), selected):
        first, _, samples = _sampled_run(source, keys, run, w, 1, "Gaussian smoothing")
        filtered = np.convolve(samples, kernel, mode="valid")  # filtered[m]: frame first + m
        positions = np.array([keys[i].frame for i in run]) - first
        old = np.array([keys[i].value for i in run])
        new = old + (_at_positions(filtered, positions) - old) * f
        move_key_values(keys, run, new.tolist())
    out.update()
    return out


def butterworth_coefficients(cutoff: float, sample_rate: float,
                             order: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Blender's ``order`` biquad low-pass sections: arrays ``(A, d1, d2)``.

    With a = tan(π·cutoff/sample_rate), r_i = sin(π(2i+1)/(4·order)),
    s = a² + 2a·r_i + 1: A = a²/s, d1 = 2(1 − a²)/s, d2 = −(a² − 2a·r_i + 1)/s.  Section
    i computes w0 = d1·w1 + d2·w2 + x, y = A(w0 + 2w1 + w2): together a Butterworth
    low-pass of order 2·order with unit gain at rest.
    """
    n = _check_int("order", order, 1, 32)
    fs = check_number("sample rate", sample_rate, minimum=0.0, exclusive_minimum=True)
    fc = check_number("cutoff", cutoff, minimum=0.0, exclusive_minimum=True)
    if fc >= fs / 2.0:
        raise ValueError(f"cutoff must be below half the sample rate ({fs / 2.0:g} Hz), "
                         f"got {fc:g}")
    a = math.tan(math.pi * fc / fs)
    r = np.sin(np.pi * (2.0 * np.arange(n) + 1.0) / (4.0 * n))
    s = a * a + 2.0 * a * r + 1.0
    return a * a / s, 2.0 * (1.0 - a * a) / s, -(a * a - 2.0 * a * r + 1.0) / s


def _impulse_response(coefficients, length: int) -> np.ndarray:
    """The cascade's response to a unit impulse: its first ``length`` samples, or fewer
    once the rest is below 1e-17 of its peak (the rest then adds nothing a double holds).

    Each section's recursion 1/(1 − d1 z⁻¹ − d2 z⁻²) has complex poles ρe^{±iθ}
    (always, for these coefficients), whose response is ρⁿ sin((n+1)θ)/sin θ; the
    numerator A(1 + z⁻¹)² adds two shifted copies.  Computing the response in closed
    form lets the whole filter run as one convolution instead of a per-sample loop.
    """
    size = min(length, 256)
    while True:
        n = np.arange(size, dtype=np.float64)
        h = np.zeros(size)
        h[0] = 1.0
        for a_, d1, d2 in zip(*coefficients, strict=True):
            rho = math.sqrt(-d2)
            theta = math.acos(max(-1.0, min(1.0, d1 / (2.0 * rho))))
            with np.errstate(under="ignore"):
                g = rho ** n * np.sin((n + 1.0) * theta) / math.sin(theta)
            section = g.copy()
            section[1:] += 2.0 * g[:-1]
            section[2:] += g[:-2]
            # direct sums while short: an FFT's rounding would hide how small the tail is
            h = (np.convolve(h, a_ * section)[:size] if size <= 1024
                 else _convolve_prefix(h, a_ * section))
        tail = np.abs(h[-min(size, 64):]).max()
        if size >= length or tail <= 1e-17 * np.abs(h).max():
            return h
        size = min(length, size * 4)


def _convolve_prefix(x: np.ndarray, h: np.ndarray) -> np.ndarray:
    """The first len(x) samples of x * h (a filter started from rest), by FFT."""
    size = 1 << (x.shape[0] + h.shape[0] - 2).bit_length()
    y = np.fft.irfft(np.fft.rfft(x, size) * np.fft.rfft(h, size), size)
    return y[:x.shape[0]]


def butterworth_filter(samples: np.ndarray, coefficients) -> np.ndarray:
    """Blender's zero-phase pass: the cascade forward from rest on ``samples[0]``, then
    backward from rest on the forward result's last value."""
    x = np.asarray(samples, dtype=np.float64)
    h = _impulse_response(coefficients, x.shape[0])
    forward = _convolve_prefix(x - x[0], h) + x[0]
    end = forward[-1]
    return _convolve_prefix((forward - end)[::-1], h)[::-1] + end


def smooth_butterworth(curve: FCurve, selected=None, *, fps: float, cutoff: float = 3.0,
                       order: int = 4, samples_per_frame: int = 1, blend: float = 1.0,
                       blend_in_out: int = 1) -> FCurve:
    """Butterworth Smooth: selected keys move toward the zero-phase low-passed curve.

    Parameters
    ----------
    curve : FCurve
        Not changed.
    selected : iterable of int or None
        Key indices (None: every key); each run of consecutive keys is filtered on its own.
    fps : float > 0
        The document's frame rate: with ``samples_per_frame`` it gives the sample rate.
    cutoff : float, Hz
        Within 0 < cutoff < fps·samples_per_frame/2 (Blender 3).
    order : int, 1..32
        Number of biquad sections (Blender's "Filter Order", 4).
    samples_per_frame : int, 1..64
    blend : float, 0..1
        v' = v + (blend_value − v)·blend.
    blend_in_out : int >= 0
        Keys this many keys (or fewer) from a run's end blend toward their own value
        (factor = distance in keys / blend_in_out, at most 1), as Blender does.

    Returns
    -------
    FCurve
        A new, updated curve; each key reads the filtered sample nearest its frame.
    """
    rate = check_number("fps", fps, minimum=0.0, exclusive_minimum=True)
    spf = _check_int("samples_per_frame", samples_per_frame, 1, 64)
    mix = check_number("blend", blend, minimum=0.0, maximum=1.0)
    fade = _check_int("blend_in_out", blend_in_out, 0, 10**6)
    coefficients = butterworth_coefficients(cutoff, rate * spf, order)
    n = len(coefficients[0])
    out = copy_curve(curve)
    keys = out.keys
    source = evaluable(curve)
    for run in selected_runs(len(keys), selected):
        first, span, samples = _sampled_run(source, keys, run, n, spf, "Butterworth smoothing")
        count = samples.shape[0]
        filtered = butterworth_filter(samples, coefficients)
        start_index, end_index = n * spf, int(span + n) * spf
        fade_keys = min(fade, (end_index - start_index) // 2)
        length = len(run)
        j = np.arange(length)
        if fade_keys == 0:
            fade_factor = np.ones(length)
        else:  # distance in keys from the nearer end of the run (Blender's halves)
            distance = np.where(j < length // 2, j, length - j - 1)
            fade_factor = np.minimum(distance / fade_keys, 1.0)
        at = np.array([keys[i].frame for i in run])
        old = np.array([keys[i].value for i in run])
        # the nearest sample, rounding halves up as C's round() does for these positives
        index = np.minimum(np.floor((at - first + n) * spf + 0.5).astype(np.intp), count - 1)
        blended = old + (filtered[index] - old) * fade_factor
        move_key_values(keys, run, (old + (blended - old) * mix).tolist())
    out.update()
    return out


def smooth_keys(curve: FCurve, selected=None) -> FCurve:
    """Smooth Keys (Alt+O): the selected keys, taken as one list, are averaged with their
    two neighbours in that list on each side; the list's first and last keys stay.

    With p2, p1, c, n1, n2 the values around a key (p2 / n2 fall back to p1 / n1 at the
    list's ends): y1 = (3p2 + 5p1 + 2c + n1 + n2)/12, y3 = (p2 + p1 + 2c + 5n1 + 3n2)/12,
    the key's value becomes (y1 + y3)/2 and its handles' values 0.7·old + 0.3·y1 (left)
    and 0.7·old + 0.3·y3 (right) before the handles are recalculated.  Fewer than three
    selected keys: the curve is returned unchanged (as a copy).
    """
    out = copy_curve(curve)
    keys = out.keys
    chosen = [i for run in selected_runs(len(keys), selected) for i in run]
    if len(chosen) < 3:
        out.update()
        return out
    v = [keys[i].value for i in chosen]
    last = len(chosen) - 1
    changes = []
    for j in range(1, last):
        p1, c, n1 = v[j - 1], v[j], v[j + 1]
        p2 = v[j - 2] if j >= 2 else p1
        n2 = v[j + 2] if j + 2 <= last else n1
        y1 = (3 * p2 + 5 * p1 + 2 * c + n1 + n2) / 12.0
        y3 = (p2 + p1 + 2 * c + 5 * n1 + 3 * n2) / 12.0
        changes.append((chosen[j], y1, y3))
    for i, y1, y3 in changes:
        k = keys[i]
        k.value = (y1 + y3) / 2.0
        k.handle_left = (k.handle_left[0], k.handle_left[1] * 0.7 + y1 * 0.3)
        k.handle_right = (k.handle_right[0], k.handle_right[1] * 0.7 + y3 * 0.3)
    out.update()
    return out


__all__ = ["gaussian_kernel", "smooth_gaussian", "butterworth_coefficients",
           "butterworth_filter", "smooth_butterworth", "smooth_keys"]
