"""Penner's easing equations with Blender's exact semantics, vectorized.

Every function takes the classic Penner arguments ``(time, begin, change,
duration)`` as numpy arrays (or scalars) that broadcast together and returns
the eased value, an array of the broadcast shape.  ``time`` runs from 0 to
``duration`` across one segment; the value runs from ``begin`` to
``begin + change``.

Blender departs from the textbook formulas in three places, and we follow it:

* EXPO is normalised so the curve starts and ends exactly on the keys (the
  classic form jumps by ``change * 2**-10`` at each end).
* BACK in/out scales the overshoot by 1.525.
* ELASTIC blends the oscillation near the key when the amplitude is smaller
  than the change (``amplitude < |change|`` or 0), instead of the abrupt
  fall-off of the classic code, and defaults a period of 0 to ``0.3 * d``
  (``0.45 * d`` for in/out).

``resolve_easing`` maps Blender's ``auto`` easing to the concrete direction:
ease-out for back, bounce and elastic, ease-in for everything else.

Precision: float32 inputs are evaluated in float32 with the operation order
of Blender's C code (transcendentals in double, rounded, like the C
library's correctly rounded ``sinf``/``powf``), which reproduces Blender's
values bit for bit almost always; float64 inputs give the same formulas in
double precision.
"""

from __future__ import annotations

import numpy as np

# the names are the vocabulary's (defined once); EASING_MODES is its EASINGS
from .vocabulary import EASING_TYPES as EASING_TYPES
from .vocabulary import EASINGS as EASING_MODES

EASE_IN, EASE_OUT, EASE_IN_OUT = 1, 2, 3
_AUTO_OUT = frozenset(("back", "bounce", "elastic"))

# 2**-10 and the scale that makes Blender's EXPO meet the keys exactly.
_POW_MIN = 0.0009765625
_POW_SCALE = 1.0 / (1.0 - _POW_MIN)


def resolve_easing(interpolation: str, easing: str) -> int:
    """Concrete direction code (EASE_IN, EASE_OUT, EASE_IN_OUT) of a key's easing.

    ``auto`` means ease-out for back, bounce and elastic and ease-in for the
    other easing types, as in Blender.
    """
    if easing == "ease_in":
        return EASE_IN
    if easing == "ease_out":
        return EASE_OUT
    if easing == "ease_in_out":
        return EASE_IN_OUT
    if easing != "auto":
        raise ValueError(f"unknown easing {easing!r} (expected one of {', '.join(EASING_MODES)})")
    return EASE_OUT if interpolation in _AUTO_OUT else EASE_IN


def _arr(*xs):
    """Inputs as arrays of one float dtype: float32 when every array input is float32.

    Blender evaluates easings in float32; the F-curve kernel passes float32
    arrays to follow it, while plain Python numbers and float64 arrays give a
    double-precision evaluation of the same formulas.
    """
    arrays = [x for x in xs if isinstance(x, np.ndarray | np.floating)]
    dtype = np.float32 if arrays and all(a.dtype == np.float32 for a in arrays) else np.float64
    return [np.asarray(x, dtype=dtype) for x in xs]


# --- power families -------------------------------------------------------
# Products are formed left to right, exactly as Blender's C expressions, so that
# the float32 evaluation rounds like Blender's.


def _powers(u, n):
    p = u
    for _ in range(n - 1):
        p = p * u
    return p


def _scaled(c, u, n):
    p = c
    for _ in range(n):
        p = p * u
    return p


def _power_in(n, t, b, c, d):
    return _scaled(c, t / d, n) + b


def _power_out(n, t, b, c, d):
    u = t / d - 1.0
    if n % 2:  # odd powers: c * (u^n + 1)
        return c * (_powers(u, n) + 1.0) + b
    return -c * (_powers(u, n) - 1.0) + b


def _power_in_out(n, t, b, c, d):
    u = t / (d / 2.0)
    first = _scaled(c / 2.0, u, n) + b
    if n == 2:
        v = u - 1.0
        second = -c / 2.0 * (v * (v - 2.0) - 1.0) + b
    elif n % 2:
        v = u - 2.0
        second = c / 2.0 * (_powers(v, n) + 2.0) + b
    else:
        v = u - 2.0
        second = -c / 2.0 * (_powers(v, n) - 2.0) + b
    return np.where(u < 1.0, first, second)


def quad(direction, t, b, c, d):
    """QUAD easing (Penner); arrays broadcast; returns the eased values."""
    t, b, c, d = _arr(t, b, c, d)
    if direction == EASE_IN:
        return _power_in(2, t, b, c, d)
    if direction == EASE_OUT:
        u = t / d
        return -c * u * (u - 2.0) + b
    return _power_in_out(2, t, b, c, d)


def cubic(direction, t, b, c, d):
    """CUBIC easing (Penner)."""
    t, b, c, d = _arr(t, b, c, d)
    return (_power_in, _power_out, _power_in_out)[direction - 1](3, t, b, c, d)


def quart(direction, t, b, c, d):
    """QUART easing (Penner)."""
    t, b, c, d = _arr(t, b, c, d)
    return (_power_in, _power_out, _power_in_out)[direction - 1](4, t, b, c, d)


def quint(direction, t, b, c, d):
    """QUINT easing (Penner)."""
    t, b, c, d = _arr(t, b, c, d)
    return (_power_in, _power_out, _power_in_out)[direction - 1](5, t, b, c, d)


def _libm(fn, x):
    """A transcendental function; float32 inputs are evaluated in double and rounded.

    Blender calls the C library's float functions (sinf, powf, ...), which are
    correctly rounded almost always; numpy's own float32 kernels are a few ulp
    off, so double-then-round follows Blender more closely.
    """
    if x.dtype == np.float32:
        return fn(x.astype(np.float64)).astype(np.float32)
    return fn(x)


# --- trigonometric / circular ----------------------------------------------


def sine(direction, t, b, c, d):
    """SINE easing (Penner)."""
    t, b, c, d = _arr(t, b, c, d)
    if direction == EASE_IN:
        return -c * _libm(np.cos, t / d * (np.pi / 2.0)) + c + b
    if direction == EASE_OUT:
        return c * _libm(np.sin, t / d * (np.pi / 2.0)) + b
    return -c / 2.0 * (_libm(np.cos, np.pi * t / d) - 1.0) + b


def _sqrt0(v):
    # Inside a segment the radicand is >= 0; clip rounding noise instead of making NaN.
    return np.sqrt(np.maximum(v, 0.0))


def circ(direction, t, b, c, d):
    """CIRC easing (Penner)."""
    t, b, c, d = _arr(t, b, c, d)
    if direction == EASE_IN:
        u = t / d
        return -c * (_sqrt0(1.0 - u * u) - 1.0) + b
    if direction == EASE_OUT:
        u = t / d - 1.0
        return c * _sqrt0(1.0 - u * u) + b
    u = t / (d / 2.0)
    v = u - 2.0
    return np.where(
        u < 1.0,
        -c / 2.0 * (_sqrt0(1.0 - u * u) - 1.0) + b,
        c / 2.0 * (_sqrt0(1.0 - v * v) + 1.0) + b,
    )


def expo(direction, t, b, c, d):
    """EXPO easing, normalised as Blender does so both ends meet the keys."""
    t, b, c, d = _arr(t, b, c, d)
    if direction == EASE_IN:
        rise = _libm(np.exp2, 10.0 * (t / d - 1.0)) - _POW_MIN
        return np.where(t == 0.0, b, c * rise * _POW_SCALE + b)
    if direction == EASE_OUT:
        fall = (_libm(np.exp2, -10.0 * t / d) - _POW_MIN) * _POW_SCALE
        return np.where(t == 0.0, b, c * (1.0 - fall) + b)
    dh, ch = d / 2.0, c / 2.0
    return np.where(t <= dh, expo(EASE_IN, t, b, ch, dh), expo(EASE_OUT, t - dh, b + ch, ch, dh))


# --- overshooting families ---------------------------------------------------


def back(direction, t, b, c, d, overshoot):
    """BACK easing; ``overshoot`` is the key's ``back`` (scaled by 1.525 for in/out)."""
    t, b, c, d, s = _arr(t, b, c, d, overshoot)
    if direction == EASE_IN:
        u = t / d
        return c * u * u * ((s + 1.0) * u - s) + b
    if direction == EASE_OUT:
        u = t / d - 1.0
        return c * (u * u * ((s + 1.0) * u + s) + 1.0) + b
    s = s * 1.525
    u = t / (d / 2.0)
    v = u - 2.0
    return np.where(
        u < 1.0,
        c / 2.0 * (u * u * ((s + 1.0) * u - s)) + b,
        c / 2.0 * (v * v * ((s + 1.0) * v + s) + 2.0) + b,
    )


def _bounce_out(t, b, c, d):
    u = t / d
    k1, k2, k3 = 1.0 / 2.75, 2.0 / 2.75, 2.5 / 2.75
    conds = [u < k1, u < k2, u < k3]
    shift = np.select(conds, [0.0, 1.5 / 2.75, 2.25 / 2.75], 2.625 / 2.75).astype(u.dtype)
    top = np.select(conds, [0.0, 0.75, 0.9375], 0.984375).astype(u.dtype)
    v = u - shift
    return c * (7.5625 * v * v + top) + b


def bounce(direction, t, b, c, d):
    """BOUNCE easing (Penner)."""
    t, b, c, d = _arr(t, b, c, d)
    if direction == EASE_OUT:
        return _bounce_out(t, b, c, d)
    if direction == EASE_IN:
        return c - _bounce_out(d - t, 0.0, c, d) + b
    return np.where(
        t < d / 2.0,
        (c - _bounce_out(d - t * 2.0, 0.0, c, d)) * 0.5 + b,
        _bounce_out(t * 2.0 - d, 0.0, c, d) * 0.5 + c * 0.5 + b,
    )


def _oscillation(amp, tau, d, s, per):
    """amplitude * 2^(10 tau) * sin((tau d - s) 2 pi / period), Blender's elastic term."""
    return amp * _libm(np.exp2, 10.0 * tau) * _libm(np.sin, (tau * d - s) * (2.0 * np.pi) / per)


def elastic(direction, t, b, c, d, amplitude, period):
    """ELASTIC easing with Blender's blend for small amplitudes.

    ``amplitude`` and ``period`` are the key's values; a period of 0 becomes
    ``0.3 * d`` (``0.45 * d`` for in/out).  When the amplitude is 0 or below
    ``|change|`` the oscillation uses ``amplitude = change``, ``s = period/4``
    and is scaled by a factor that fades to 1 within ``s`` of the key.
    """
    t, b, c, d, amp, per = _arr(t, b, c, d, amplitude, period)
    t, b, c, d, amp, per = np.broadcast_arrays(t, b, c, d, amp, per)
    if direction == EASE_IN_OUT:
        tau = t / (d / 2.0) - 1.0
        done = tau == 1.0
        per = np.where(per == 0.0, d * 0.45, per)
    else:
        u = t / d
        done = u == 1.0
        tau = u - 1.0 if direction == EASE_IN else -u
        per = np.where(per == 0.0, d * 0.3, per)
    abs_c = np.abs(c)
    small = (amp == 0.0) | (amp < abs_c)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.clip(np.where(small, 0.0, c / np.where(amp == 0.0, 1.0, amp)), -1.0, 1.0)
        s = np.where(small, per / 4.0, per / (2.0 * np.pi) * _libm(np.arcsin, ratio))
        # Blender's elastic_blend: fade from the reduced amplitude to full near the key.
        reduced = np.where(amp != 0.0, amp / np.where(abs_c > 0, abs_c, 1.0), 0.0)
        f = np.where(abs_c > 0.0, reduced, 1.0)
        dist = np.abs(tau * d)
        width = np.abs(s)
        lam = np.where(width > 0.0, dist / np.where(width > 0.0, width, 1.0), 1.0)
        f = np.where(dist < width, f * lam + (1.0 - lam), f)
        f = np.where(small & (c != 0.0), f, 1.0)
        a_eff = np.where(small, c, amp)
        if direction == EASE_IN_OUT:
            neg = tau < 0.0
            tau2 = np.where(neg, tau, -tau)
            f2 = np.where(neg, -0.5 * f, 0.5 * f)
            osc = _oscillation(a_eff, tau2, d, s, per)
            out = np.where(neg, f2 * osc + b, f2 * osc + c + b)
        elif direction == EASE_IN:
            out = -f * _oscillation(a_eff, tau, d, s, per) + b
        else:
            out = f * _oscillation(a_eff, tau, d, s, per) + c + b
    out = np.where(done, b + c, out)
    return np.where(t == 0.0, b, out)


def linear(t, b, c, d):
    """Linear interpolation in Penner's form."""
    t, b, c, d = _arr(t, b, c, d)
    return c * t / d + b


_SIMPLE = {"sine": sine, "quad": quad, "cubic": cubic, "quart": quart, "quint": quint,
           "expo": expo, "circ": circ, "bounce": bounce}


def ease(interpolation, direction, t, b, c, d, back_=1.70158, amplitude=0.8, period=4.1):
    """Evaluate one easing type in one direction.

    Parameters
    ----------
    interpolation : str
        One of :data:`EASING_TYPES`.
    direction : int
        EASE_IN, EASE_OUT or EASE_IN_OUT (see :func:`resolve_easing`).
    t, b, c, d : array_like
        Time into the segment, start value, change, duration (broadcast together).
    back_, amplitude, period : array_like
        Key parameters; ``back_`` is used by BACK only, the others by ELASTIC.

    Returns
    -------
    numpy.ndarray
        Eased values, the broadcast shape of the inputs.
    """
    if interpolation == "back":
        return back(direction, t, b, c, d, back_)
    if interpolation == "elastic":
        return elastic(direction, t, b, c, d, amplitude, period)
    try:
        fn = _SIMPLE[interpolation]
    except KeyError:
        raise ValueError(f"unknown easing type {interpolation!r}") from None
    return fn(direction, t, b, c, d)
