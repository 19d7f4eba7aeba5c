"""The evaluation kernel of packed curves, shared by FCurve and TrackSet.

:func:`evaluate_pack` evaluates samples of a :class:`spline.curve_pack.CurvePack`
(sample i is curve ``c[i]`` at ``frames[i]``) as Blender's
``evaluate_fcurve`` does: the frame is rounded to float32, the CYCLES time
mapping is applied with per-curve mode arrays (:func:`map_cycles`),
extrapolation and the interior segments are selected with masks, the segment
of each interior sample is found (:func:`find_segments`,
:func:`count_segments`), and each kind of segment is evaluated for all its
samples at once; the Bézier x(t) = frame equation is solved in closed form
as Blender's ``solve_cubic``.  The sorted-frames fast path of one curve is
:mod:`spline.fcurve_sorted`.
"""

from __future__ import annotations

import numpy as np

from . import easing as _easing
from .curve_pack import (
    C_MIRROR,
    C_NONE,
    C_OFFSET,
    K_BEZIER,
    K_CONST,
    K_EASE0,
    K_LINEAR,
    S_CUBIC,
    S_QUADRATIC,
    CurvePack,
)
from .vocabulary import EASING_TYPES

_F32 = np.float32
_EXACT_THRESHOLD = _F32(0.0001)  # a frame this close to a key takes the key's value
_ROOT_LO, _ROOT_HI = -1.0e-10, 1.000001  # Blender's accepted root window


def map_cycles(pack: CurvePack, c: np.ndarray, t32: np.ndarray, identity: bool = False):
    """Blender's CYCLES time mapping, vectorized per sample.

    Parameters
    ----------
    pack : CurvePack
    c : ndarray of int, shape (m,)
        Curve index of each sample.
    t32 : ndarray of float32, shape (m,)
        Frames.
    identity : bool
        ``c`` is ``arange(n_curves)`` (saves the gathers).

    Returns
    -------
    t32 : ndarray of float32, shape (m,)
        Frames mapped into the key range where a cycle mode applies.
    offset : ndarray of float32, shape (m,)
        Value offset of REPEAT_OFFSET cycles (0 elsewhere).
    sign : ndarray of float64, shape (m,)
        d(mapped)/d(frame): -1 on mirrored cycles, else 1.
    """
    def at(a):  # per-curve field per sample; sample i is curve i in the common case
        return a if identity else a[c]

    x0f = at(pack.x0f)
    x1f = at(pack.x1f)
    mb = at(pack.cyc_before)
    ma = at(pack.cyc_after)
    dx = at(pack.cyc_dx)
    before = (t32 < x0f) & (mb != C_NONE)
    after = (t32 > x1f) & (ma != C_NONE) & ~before
    act = (before | after) & (dx != 0)
    offset = np.zeros(t32.shape, dtype=_F32)
    sign = np.ones(t32.shape, dtype=np.float64)
    if not act.any():
        return t32, offset, sign
    idx = np.nonzero(act)[0]
    tb = t32[idx]
    x0 = x0f[idx]
    x1 = x1f[idx]
    d = dx[idx]
    is_before = before[idx]
    mode = np.where(is_before, mb[idx], ma[idx])
    ofs = np.where(is_before, x0, x1)
    rel = tb - ofs
    # Measured on Blender 5.0.1: the cycle number behaves as if computed in double
    # from the unrounded frame difference, while the time inside the cycle and the
    # REPEAT_OFFSET count use float32 arithmetic.  The parity of the cycle number
    # decides MIRROR's direction, so this matters exactly at period boundaries.
    side = np.where(is_before, -1.0, 1.0)
    cycle = side * (tb.astype(np.float64) - ofs.astype(np.float64)) / d.astype(np.float64)
    cyct = np.fmod(rel, d)
    ratio = rel / d
    count = np.where(is_before, np.floor(ratio), np.ceil(ratio)).astype(_F32)
    offset[idx] = np.where(mode == C_OFFSET, count * pack.cyc_dy[c[idx]], _F32(0.0))
    mirror = mode == C_MIRROR
    odd_cycle = np.trunc(cycle).astype(np.int64) % 2 != 0
    odd_next = np.trunc(cycle + 1.0).astype(np.int64) % 2 != 0
    on_boundary = cyct == 0
    # exact period boundaries take the value from the side of the original range
    t_bound = np.where(is_before, x0, x1)
    t_bound = np.where(mirror & odd_cycle, np.where(is_before, x1, x0), t_bound)
    reverse = ~on_boundary & mirror & odd_next
    t_rev = np.where(is_before, x0 - cyct, x1 - cyct)
    tn = np.where(on_boundary, t_bound, np.where(reverse, t_rev, x0 + cyct))
    tn = np.where(tn < x0, tn + d, tn)
    out = t32.copy()
    out[idx] = tn
    sign[idx] = np.where(reverse, -1.0, 1.0)
    return out, offset, sign


def _in_window(r):
    r32 = r.astype(_F32)
    return r32, (r32 >= _F32(_ROOT_LO)) & (r32 <= _F32(_ROOT_HI))


def _first_in_window(roots):
    """Blender's choice among candidate roots: the first whose float32 lies in the window."""
    chosen, found = _in_window(roots[-1])
    for r in reversed(roots[:-1]):
        r32, ok = _in_window(r)
        chosen = np.where(ok, r32, chosen)
        found |= ok
    return chosen, found


class _Take:
    """Per-sample values of per-segment pack fields: ``get(name)`` is ``pack.name[s]``."""

    def __init__(self, pack, s):
        self.pack = pack
        self.s = s

    def __call__(self, name):
        return getattr(self.pack, name)[self.s]

    def subset(self, m):
        return _Take(self.pack, self.s[m])


def _solve_bezier_t(get, solver, t32):
    """Parameter of Bézier segments where x(t) = frame, as Blender's ``solve_cubic``.

    Closed-form roots in double from float32 coefficients: Cardano's formula
    or the trigonometric form for cubics, the quadratic formula, a division;
    the first root whose float32 lies in [-1e-10, 1.000001], in Blender's order.

    Parameters
    ----------
    get : _Take
        ``get(field)`` -> per-sample array of a per-segment pack field.
    solver : ndarray of int8, shape (m,)
        Solver class per sample.
    t32 : ndarray of float32, shape (m,)
        Frames.

    Returns
    -------
    t : ndarray of float32, shape (m,)
    found : ndarray of bool, shape (m,)
        False where Blender finds no root (it then returns 0.0).
    """
    c0 = get("bx0") - t32  # float32, as Blender's findzero
    if solver[0] == S_CUBIC and (solver == S_CUBIC).all():
        return _cubic_roots(get, c0)
    t = np.zeros(t32.shape, dtype=_F32)
    found = np.zeros(t32.shape, dtype=bool)
    for cls, m in _groups(solver):
        sub = get.subset(m)
        c = c0[m].astype(np.float64)
        if cls == S_CUBIC:
            t[m], found[m] = _cubic_roots(sub, c0[m])
        elif cls == S_QUADRATIC:
            a = sub("bx2").astype(np.float64)
            b = sub("bx1").astype(np.float64)
            disc = b * b - 4.0 * a * c
            pos = disc > 0
            sq = np.sqrt(np.where(pos, disc, 0.0))
            r0 = (-b - sq) / (2.0 * a)
            r1 = np.where(pos, (-b + sq) / (2.0 * a), np.nan)
            tq, fq = _first_in_window([r0, r1])
            t[m], found[m] = tq, fq & (disc >= 0)
        else:
            b = sub("bx1").astype(np.float64)
            with np.errstate(divide="ignore", invalid="ignore"):
                r = np.where(b != 0.0, -c / np.where(b != 0.0, b, 1.0),
                             np.where(c == 0.0, 0.0, np.nan))
            t[m], found[m] = _in_window(r)
    return t, found


def _cubic_roots(get, c0):
    """Blender's cubic branch: q = (k + c0/c3)/2, d = q² + p³, then one, two or three roots.

    The common case d > 0 (one real root) is Cardano's
    r = cbrt(-q + sqrt(d)) + cbrt(-q - sqrt(d)) - a, done in place.
    """
    q = c0.astype(np.float64)
    q /= get("cb")
    q += get("ck")
    q *= 0.5
    d = q * q
    d += get("cp3")
    a = get("ca")
    if (d > 0.0).all():
        np.sqrt(d, out=d)
        r = d - q
        np.cbrt(r, out=r)
        d += q
        np.cbrt(d, out=d)
        r -= d
        r -= a
        return _in_window(r)
    t = np.zeros(q.shape, dtype=_F32)
    found = np.zeros(q.shape, dtype=bool)
    one = np.nonzero(d > 0.0)[0]
    if one.size:
        qo = q[one]
        sq = np.sqrt(d[one])
        t[one], found[one] = _in_window(np.cbrt(sq - qo) + np.cbrt(-qo - sq) - a[one])
    zero = np.nonzero(d == 0.0)[0]
    if zero.size:
        u = np.cbrt(-q[zero])
        t[zero], found[zero] = _first_in_window([2.0 * u - a[zero], -u - a[zero]])
    three = np.nonzero(d < 0.0)[0]
    if three.size:
        sub = get.subset(three)
        q3, a3 = q[three], a[three]
        phi = np.arccos(np.clip(-q3 / np.sqrt(-sub("cp3")), -1.0, 1.0))
        rt = np.sqrt(-sub("cp"))
        cp = np.cos(phi / 3.0)
        sp = np.sqrt(3.0 - 3.0 * cp * cp)
        t[three], found[three] = _first_in_window(
            [2.0 * rt * cp - a3, -rt * (cp + sp) - a3, -rt * (cp - sp) - a3])
    return t, found


def _bezier_value(get, t):
    """Blender's ``berekeny``: y(t) in float32 with its operation order."""
    tt = t * t
    v = t * get("by1")
    v += get("by0")
    v += tt * get("by2")
    tt *= t
    tt *= get("by3")
    v += tt
    return v


def _bezier_slope(pack, s, t):
    """dy/dx of the corrected Bézier at parameter t (double)."""
    b = pack.bez[s].astype(np.float64)
    t = t.astype(np.float64)
    u = 1.0 - t
    w0, w1, w2 = 3.0 * u * u, 6.0 * u * t, 3.0 * t * t
    d = (w0[:, None] * (b[:, 1] - b[:, 0]) + w1[:, None] * (b[:, 2] - b[:, 1])
         + w2[:, None] * (b[:, 3] - b[:, 2]))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(d[:, 0] > 0.0, d[:, 1] / np.where(d[:, 0] > 0.0, d[:, 0], 1.0), 0.0)


def find_segments(pack: CurvePack, c: np.ndarray, t32: np.ndarray) -> np.ndarray:
    """Global key index of the segment start for interior samples of several curves.

    Each curve's keys are mapped into [curve, curve + 0.5] so that one
    searchsorted serves all curves; a one-step correction against the float32
    key frames makes the choice exact.
    """
    k0 = pack.key0[c]
    last = pack.derived("last_segment")[c]
    x0 = pack.derived("x0d")
    u = c + 0.5 * (t32.astype(np.float64) - x0[c]) / pack.derived("span")[c]
    s = np.searchsorted(pack.derived("global_key_pos"), u, side="right") - 1
    s = np.clip(s, k0, last)
    kx = pack.kxf
    s = s - ((t32 < kx[s]) & (s > k0))
    return s + ((s < last) & (t32 >= kx[s + 1]))


def count_segments(pack: CurvePack, t32: np.ndarray) -> np.ndarray:
    """Segment start of every curve when sample i belongs to curve i (one frame per curve).

    Counts the keys at or before each curve's frame in a (keys x curves)
    table padded with +inf, cheaper than a search for short curves; curves of
    very different lengths use :func:`find_segments` instead.
    """
    table = pack.derived("key_table")
    if table is None:
        return find_segments(pack, np.arange(pack.n_curves), t32)
    counts = (table <= t32).sum(axis=0)
    return np.clip(pack.key0 + counts - 1, pack.key0, pack.derived("last_segment"))


def _quiet(fn):
    """Run a kernel with floating-point warnings off: non-finite frames just give NaN."""
    def wrapper(*args, **kwargs):
        with np.errstate(all="ignore"):
            return fn(*args, **kwargs)
    wrapper.__doc__ = fn.__doc__
    wrapper.__name__ = fn.__name__
    return wrapper


@_quiet
def evaluate_pack(pack: CurvePack, c: np.ndarray, frames: np.ndarray,
                  derivative: bool = False, search=None, one_per_curve: bool = False) -> np.ndarray:
    """Evaluate packed curves: sample i is curve ``c[i]`` at ``frames[i]``.

    Parameters
    ----------
    pack : CurvePack
    c : ndarray of int, shape (m,)
    frames : ndarray, shape (m,)
        Frames; rounded to float32 as Blender does.
    derivative : bool
        Return d value / d frame instead of the value.
    search : callable, optional
        ``search(c, t32) -> segment start index`` for interior samples;
        default :func:`find_segments`.
    one_per_curve : bool
        Sample i is curve i (``c == arange(n_curves)``): segments are found by
        :func:`count_segments`.

    Returns
    -------
    ndarray of float64, shape (m,)
    """
    t32 = np.asarray(frames).astype(_F32)
    if pack.any_cycles:
        t32, offset, sign = map_cycles(pack, c, t32, identity=one_per_curve)
    else:
        offset = sign = None

    def at(a):  # per-curve field per sample (no gather when sample i is curve i)
        return a if one_per_curve else a[c]

    x0f = at(pack.x0f)
    x1f = at(pack.x1f)
    has = at(pack.nkeys) > 0
    left = t32 <= x0f
    right = ~left & (t32 >= x1f)
    # extrapolation for every sample (cheap), interior samples overwritten below
    if derivative:
        out = np.where(left, at(pack.lslope), np.where(right, at(pack.rslope), _F32(0.0)))
        out = out.astype(np.float64)
    else:
        ext_left = at(pack.y0f) - at(pack.lslope) * (x0f - t32)
        ext_right = at(pack.y1f) - at(pack.rslope) * (x1f - t32)
        out = np.where(left, ext_left, ext_right)
    out[~has] = 0.0
    inner = has & ~left & ~right
    ii = np.nonzero(inner)[0]
    if ii.size:
        if one_per_curve:
            s = count_segments(pack, t32)[ii]
        else:
            ci = c[ii]
            s = (search or (lambda cc, tt: find_segments(pack, cc, tt)))(ci, t32[ii])
        out[ii] = _evaluate_inner(pack, s, t32[ii], derivative)
    if offset is not None:
        if derivative:
            out *= sign
        else:
            out += offset
    return out.astype(np.float64)


def _groups(code):
    """(value, index) pairs for the samples sharing each code: one argsort, no masks."""
    first = code[0]
    if (code == first).all():
        return [(int(first), slice(None))]
    order = np.argsort(code, kind="stable")
    sorted_code = code[order]
    bounds = [0, *(np.flatnonzero(sorted_code[1:] != sorted_code[:-1]) + 1).tolist(),
              sorted_code.shape[0]]
    return [(int(sorted_code[a]), order[a:b]) for a, b in zip(bounds[:-1], bounds[1:],
                                                                strict=True)]


def _evaluate_inner(pack, s, t32, derivative):
    """Interior samples: segment ``s`` (global key index), frame strictly inside the range."""
    res = np.empty(t32.shape, dtype=np.float64 if derivative else _F32)
    if s.shape[0] == 0:
        return res
    if len(pack.kinds_present) == 1 and K_BEZIER in pack.kinds_present:
        groups = [(K_BEZIER * 4, slice(None))]
    else:
        groups = _groups(pack.derived("group_code")[s])
    for group, m in groups:
        kind, direction = divmod(group, 4)
        res[m] = _segments(pack, kind, direction, s[m], t32[m], derivative)
    if not derivative:
        _snap_to_keys(pack, s, t32, res)
    return res


def _segments(pack, kind, direction, s, t32, derivative):
    """Samples of segments ``s`` of one kind (and easing direction): values or slopes."""
    if kind == K_CONST:
        return 0.0 if derivative else pack.kyf[s]
    if kind == K_LINEAR:
        return _linear(pack, s, t32, derivative)
    if kind == K_BEZIER:
        return _bezier(pack, s, t32, derivative)
    name = EASING_TYPES[kind - K_EASE0]
    time = t32 - pack.kxf[s]
    if derivative:
        return _ease_derivative(pack, s, time, name, direction)
    return _ease(pack, s, time, name, direction, _F32)


def _linear(pack, s, t32, derivative):
    """Linear segments: Blender's BLI_easing_linear_ease in float32, or the slope."""
    x0, y0 = pack.kxf[s], pack.kyf[s]
    change = pack.kyf[s + 1] - y0
    duration = pack.kxf[s + 1] - x0
    if derivative:
        return change.astype(np.float64) / duration
    return change * (t32 - x0) / duration + y0


def _bezier(pack, s, t32, derivative):
    """Bézier segments: Blender's ``findzero`` then ``berekeny``, or the slope dy/dx."""
    get = _Take(pack, s)
    t, found = _solve_bezier_t(get, pack.solver[s], t32)
    if derivative:
        return _bezier_slope(pack, s, t)
    if found.all():
        return _bezier_value(get, t)
    return np.where(found, _bezier_value(get, t), _F32(0.0))  # Blender's 0 where no root


def _snap_to_keys(pack, s, t32, res):
    """Within 1e-4 frames of a key, the key's value (Blender's binary-search threshold)."""
    kx = pack.kxf
    near_a = np.abs(t32 - kx[s]) <= _EXACT_THRESHOLD
    near_b = np.abs(t32 - kx[s + 1]) <= _EXACT_THRESHOLD
    if near_a.any():
        res[near_a] = pack.kyf[s[near_a]]
    if near_b.any():
        res[near_b] = pack.kyf[s[near_b] + 1]


def _ease(pack, s, time, name, direction, dtype):
    """One easing type and direction on segments ``s`` at ``time`` into the segment."""
    y0 = pack.kyf[s]
    change = pack.kyf[s + 1] - y0
    duration = pack.kxf[s + 1] - pack.kxf[s]

    def cast(a):
        return a.astype(dtype, copy=False)

    # the key parameters only for the easings that read them (BACK, ELASTIC)
    params = {}
    if name == "back":
        params["back_"] = cast(pack.back[s])
    elif name == "elastic":
        params.update(amplitude=cast(pack.amp[s]), period=cast(pack.per[s]))
    return _easing.ease(name, direction, cast(time), cast(y0), cast(change), cast(duration),
                        **params)


def _ease_derivative(pack, s, time, name, direction):
    """Central difference of the easing in double inside its segment (one-sided at the ends)."""
    duration = (pack.kxf[s + 1] - pack.kxf[s]).astype(np.float64)
    time = time.astype(np.float64)
    h = duration * 1e-6
    lo = np.maximum(time - h, 0.0)
    hi = np.minimum(time + h, duration)
    v_hi = _ease(pack, s, hi, name, direction, np.float64)
    v_lo = _ease(pack, s, lo, name, direction, np.float64)
    return (v_hi - v_lo) / (hi - lo)
