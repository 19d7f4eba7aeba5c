"""Keyframed F-curves with Blender 5.0's semantics: ``Key``, ``FCurve``.

Keys go through Blender's ``fcurve.update()`` (sort, handle swap/clamp, merge
of keys closer than 0.01 frames, handle recalculation, see
:mod:`spline.handles`).  The result is *prepared* once into flat per-segment
arrays (:class:`CurvePack`); evaluation is then pure array work: the frame is
rounded to float32 as in Blender, the CYCLES time mapping is applied with
per-curve mode arrays, extrapolation and the interior segments are selected
with masks, and the Bézier x(t) = frame equation is solved in closed form.

The same packed arrays and the same kernel serve one curve
(:meth:`FCurve.evaluate`) and many curves at once (:class:`spline.batch.TrackSet`),
so both give identical values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import easing as _easing
from .handles import ALIGNED, FREE, HANDLE_TYPES, recalc_handles

INTERPOLATIONS = ("constant", "linear", "bezier") + _easing.EASING_TYPES
EXTRAPOLATIONS = ("constant", "linear")
CYCLE_MODES = ("none", "repeat", "repeat_offset", "mirror")
SMOOTHING_MODES = ("none", "cont_accel")

# Segment kinds in the packed arrays; easing kinds follow from EASE0 on.
K_CONST, K_LINEAR, K_BEZIER, K_EASE0 = 0, 1, 2, 3
_KIND = {"constant": K_CONST, "linear": K_LINEAR, "bezier": K_BEZIER}
_KIND.update({name: K_EASE0 + i for i, name in enumerate(_easing.EASING_TYPES)})
_CYCLE = {name: i for i, name in enumerate(CYCLE_MODES)}
C_NONE, C_REPEAT, C_OFFSET, C_MIRROR = range(4)

# Bézier x(t) solver classes per segment.
S_CUBIC, S_QUADRATIC, S_LINEAR = 0, 1, 2

_F32 = np.float32
_FLT_EPSILON = float(np.finfo(np.float32).eps)
_EXACT_THRESHOLD = _F32(0.0001)  # a frame this close to a key takes the key's value
_MERGE_THRESHOLD = _F32(0.01)  # BEZT_BINARYSEARCH_THRESH
_ROOT_LO, _ROOT_HI = -1.0e-10, 1.000001  # Blender's accepted root window


@dataclass
class Key:
    """One keyframe; field names are Blender's (and the track JSON's).

    ``interpolation``, ``easing``, ``back``, ``amplitude`` and ``period`` apply
    to the segment that starts at this key.  Handles are absolute
    ``(frame, value)`` points; ``None`` means "not given yet" (a new key gets
    flat handles one frame away, as Blender's key insertion does).
    """

    frame: float
    value: float
    interpolation: str = "bezier"
    easing: str = "auto"
    handle_left_type: str = "auto_clamped"
    handle_right_type: str = "auto_clamped"
    handle_left: tuple[float, float] | None = None
    handle_right: tuple[float, float] | None = None
    back: float = 1.70158
    amplitude: float = 0.8
    period: float = 4.1
    select_left_handle: bool = False

    def to_dict(self) -> dict:
        """The key as a track-JSON dict (runtime selection is not saved)."""
        d = {"frame": self.frame, "value": self.value, "interpolation": self.interpolation,
             "easing": self.easing, "handle_left_type": self.handle_left_type,
             "handle_right_type": self.handle_right_type}
        if self.handle_left is not None:
            d["handle_left"] = [self.handle_left[0], self.handle_left[1]]
        if self.handle_right is not None:
            d["handle_right"] = [self.handle_right[0], self.handle_right[1]]
        d.update(back=self.back, amplitude=self.amplitude, period=self.period)
        return d

    @classmethod
    def from_dict(cls, d: dict, where: str = "key") -> Key:
        """Build a key from a track-JSON dict; missing optional fields take Blender's defaults.

        Raises
        ------
        ValueError
            With ``where`` and the field name, when a field is missing or invalid.
        """
        if not isinstance(d, dict):
            raise ValueError(f"{where}: expected an object, got {type(d).__name__}")

        def num(name, default=None):
            v = d.get(name, default)
            if v is None or isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ValueError(f"{where}.{name}: expected a number, got {v!r}")
            if not math.isfinite(v):
                raise ValueError(f"{where}.{name}: must be finite, got {v!r}")
            return float(v)

        def choice(name, default, allowed):
            v = d.get(name, default)
            if v not in allowed:
                raise ValueError(f"{where}.{name}: {v!r} is not one of {', '.join(allowed)}")
            return v

        def point(name):
            v = d.get(name)
            if v is None:
                return None
            if (not isinstance(v, (list, tuple)) or len(v) != 2
                    or any(isinstance(c, bool) or not isinstance(c, (int, float)) for c in v)
                    or not all(math.isfinite(c) for c in v)):
                raise ValueError(f"{where}.{name}: expected [frame, value], got {v!r}")
            return (float(v[0]), float(v[1]))

        return cls(
            frame=num("frame"), value=num("value"),
            interpolation=choice("interpolation", "bezier", INTERPOLATIONS),
            easing=choice("easing", "auto", _easing.EASING_MODES),
            handle_left_type=choice("handle_left_type", "auto_clamped", tuple(HANDLE_TYPES)),
            handle_right_type=choice("handle_right_type", "auto_clamped", tuple(HANDLE_TYPES)),
            handle_left=point("handle_left"), handle_right=point("handle_right"),
            back=num("back", 1.70158), amplitude=num("amplitude", 0.8), period=num("period", 4.1),
        )


# --------------------------------------------------------------------------
# packed, prepared curves
# --------------------------------------------------------------------------


@dataclass
class CurvePack:
    """Prepared arrays of one or many curves, concatenated.

    Blender keeps keys and handles in float32 and evaluates mostly in float32
    arithmetic; the pack holds the float32 images of the (double) keys and
    handles so that evaluation can follow Blender's arithmetic step by step.

    Per curve, shape ``(n_curves,)``: ``key0`` index of its first key,
    ``nkeys``; first / last key ``x0f, x1f, y0f, y1f`` (float32);
    extrapolation slopes ``lslope, rslope`` (float32, 0 = constant); cycle
    modes ``cyc_before, cyc_after``, period ``cyc_dx`` and value change per
    cycle ``cyc_dy`` (float32).

    Per key, shape ``(n_keys,)``: ``kxf, kyf`` (float32) and, for the segment
    starting at that key (the last key of each curve carries an unused
    constant segment): ``kind``, easing ``direction``, ``back, amp, per``
    (float32); for Bézier segments the corrected control points ``bez``
    (n, 4, 2) float32, the x polynomial ``xc`` (n, 4) float32 as Blender's
    ``findzero`` builds it (``xc[:, 0]`` is the start frame), the y polynomial
    ``yc`` (n, 4) float32 as ``berekeny``, the solver class ``solver`` and the
    double constants ``ca, cb, ck, cp, cp3`` of Cardano's formula.
    """

    key0: np.ndarray
    nkeys: np.ndarray
    x0f: np.ndarray
    x1f: np.ndarray
    y0f: np.ndarray
    y1f: np.ndarray
    lslope: np.ndarray
    rslope: np.ndarray
    cyc_before: np.ndarray
    cyc_after: np.ndarray
    cyc_dx: np.ndarray
    cyc_dy: np.ndarray
    kxf: np.ndarray
    kyf: np.ndarray
    kind: np.ndarray
    direction: np.ndarray
    back: np.ndarray
    amp: np.ndarray
    per: np.ndarray
    bez: np.ndarray
    xc: np.ndarray
    yc: np.ndarray
    solver: np.ndarray
    ca: np.ndarray
    cb: np.ndarray
    ck: np.ndarray
    cp: np.ndarray
    cp3: np.ndarray
    kinds_present: frozenset = field(default_factory=frozenset)
    any_cycles: bool = False
    cache: dict = field(default_factory=dict, repr=False, compare=False)

    def derived(self, name: str):
        """Arrays derived from the pack once and reused by every evaluation."""
        if name not in self.cache:
            if name == "curve_of_key":
                value = np.repeat(np.arange(self.n_curves), self.nkeys)
            elif name == "x0d":
                value = self.x0f.astype(np.float64)
            elif name == "span":
                span = self.x1f.astype(np.float64) - self.derived("x0d")
                value = np.where(span > 0, span, 1.0)
            elif name == "global_key_pos":
                ck = self.derived("curve_of_key")
                rel = self.kxf.astype(np.float64) - self.derived("x0d")[ck]
                value = ck + 0.5 * rel / self.derived("span")[ck]
            elif name == "last_segment":
                value = self.key0 + np.maximum(self.nkeys - 2, 0)
            else:
                raise KeyError(name)
            self.cache[name] = value
        return self.cache[name]

    @property
    def n_curves(self) -> int:
        return int(self.key0.shape[0])

    @classmethod
    def concatenate(cls, packs: list[CurvePack]) -> CurvePack:
        """Pack several prepared curves into one (key indices are re-based)."""
        if not packs:
            return _pack_arrays(0, 0)
        offsets = np.cumsum([0] + [p.kxf.shape[0] for p in packs[:-1]])
        fields = {}
        for name in cls.__dataclass_fields__:
            if name in ("kinds_present", "any_cycles", "cache"):
                continue
            parts = [getattr(p, name) for p in packs]
            if name == "key0":
                parts = [part + off for part, off in zip(parts, offsets, strict=True)]
            fields[name] = np.concatenate(parts)
        return cls(**fields, kinds_present=frozenset().union(*(p.kinds_present for p in packs)),
                   any_cycles=any(p.any_cycles for p in packs))


_CURVE_FIELDS = {"key0": np.int64, "nkeys": np.int64, "x0f": _F32, "x1f": _F32, "y0f": _F32,
                 "y1f": _F32, "lslope": _F32, "rslope": _F32, "cyc_before": np.int8,
                 "cyc_after": np.int8, "cyc_dx": _F32, "cyc_dy": _F32}
_KEY_FIELDS = {"kxf": _F32, "kyf": _F32, "kind": np.int8, "direction": np.int8, "back": _F32,
               "amp": _F32, "per": _F32, "solver": np.int8, "ca": np.float64,
               "cb": np.float64, "ck": np.float64, "cp": np.float64, "cp3": np.float64}


def _pack_arrays(n_curves: int, n_keys: int) -> CurvePack:
    """A zero-filled pack of the given sizes."""
    arrays = {name: np.zeros(n_curves, dtype=dt) for name, dt in _CURVE_FIELDS.items()}
    arrays.update({name: np.zeros(n_keys, dtype=dt) for name, dt in _KEY_FIELDS.items()})
    arrays["bez"] = np.zeros((n_keys, 4, 2), dtype=_F32)
    arrays["xc"] = np.zeros((n_keys, 4), dtype=_F32)
    arrays["yc"] = np.zeros((n_keys, 4), dtype=_F32)
    return CurvePack(**arrays)


def _correct_bezpart(v1, v2, v3, v4):
    """Blender's BKE_fcurve_correct_bezpart in float32, vectorized over segments.

    v1..v4 are (m, 2) float32 arrays; returns corrected copies of v2 and v3:
    a handle reaching past the other key is scaled about its own key, direction
    kept, so that its x lands on the other key.
    """
    v2 = v2.copy()
    v3 = v3.copy()
    h1 = v1 - v2
    h2 = v4 - v3
    length = v4[:, 0] - v1[:, 0]
    len1 = np.abs(h1[:, 0])
    len2 = np.abs(h2[:, 0])
    some = (len1 + len2) != 0
    m1 = some & (len1 > length)
    m2 = some & (len2 > length)
    if m1.any():
        fac = (length[m1] / len1[m1])[:, None]
        v2[m1] = v1[m1] - fac * h1[m1]
    if m2.any():
        fac = (length[m2] / len2[m2])[:, None]
        v3[m2] = v4[m2] - fac * h2[m2]
    return v2, v3


def _bezier_poly(q0, q1, q2, q3):
    """Power-basis coefficients [c0, c1, c2, c3] with Blender's float32 operation order."""
    three = _F32(3.0)
    two = _F32(2.0)
    return np.stack([q0, three * (q1 - q0), three * ((q0 - two * q1) + q2),
                     (q3 - q0) + three * (q1 - q2)], axis=-1).astype(_F32)


def _prepare_single(fc: FCurve) -> CurvePack:
    """Prepare one updated curve into a CurvePack of one curve."""
    keys = fc.keys
    n = len(keys)
    pack = _pack_arrays(1, n)
    if n == 0:
        return pack
    kxf = np.array([k.frame for k in keys], dtype=np.float64).astype(_F32)
    kyf = np.array([k.value for k in keys], dtype=np.float64).astype(_F32)
    hl = np.array([k.handle_left for k in keys], dtype=np.float64).reshape(n, 2).astype(_F32)
    hr = np.array([k.handle_right for k in keys], dtype=np.float64).reshape(n, 2).astype(_F32)
    kind = np.array([_KIND[k.interpolation] for k in keys], dtype=np.int8)
    pack.direction[:] = [_easing.resolve_easing(k.interpolation, k.easing)
                         if k.interpolation in _easing.EASING_TYPES else 0 for k in keys]
    pack.back[:] = [k.back for k in keys]
    pack.amp[:] = [k.amplitude for k in keys]
    pack.per[:] = [k.period for k in keys]
    lslope, rslope = _extrapolation_slopes(fc.extrapolation, keys, kxf, kyf, hl, hr)
    kind[n - 1] = K_CONST  # the last key starts no segment
    if n >= 2:
        bz = np.nonzero(kind[:-1] == K_BEZIER)[0]
        if bz.size:
            v1 = np.stack([kxf[bz], kyf[bz]], axis=1)
            v2 = hr[bz]
            v3 = hl[bz + 1]
            v4 = np.stack([kxf[bz + 1], kyf[bz + 1]], axis=1)
            eps = _F32(_FLT_EPSILON)
            flat = ((np.abs(v1[:, 1] - v4[:, 1]) < eps) & (np.abs(v2[:, 1] - v3[:, 1]) < eps)
                    & (np.abs(v3[:, 1] - v4[:, 1]) < eps))
            kind[bz[flat]] = K_CONST  # all heights equal: the segment is that value
            v2c, v3c = _correct_bezpart(v1, v2, v3, v4)
            pack.bez[bz] = np.stack([v1, v2c, v3c, v4], axis=1)
            xcb = _bezier_poly(v1[:, 0], v2c[:, 0], v3c[:, 0], v4[:, 0])
            pack.xc[bz] = xcb
            pack.yc[bz] = _bezier_poly(v1[:, 1], v2c[:, 1], v3c[:, 1], v4[:, 1])
            (pack.solver[bz], pack.ca[bz], pack.cb[bz], pack.ck[bz], pack.cp[bz],
             pack.cp3[bz]) = _cardano_constants(xcb)
    pack.kxf[:] = kxf
    pack.kyf[:] = kyf
    pack.kind[:] = kind
    pack.nkeys[0] = n
    pack.x0f[0], pack.x1f[0] = kxf[0], kxf[-1]
    pack.y0f[0], pack.y1f[0] = kyf[0], kyf[-1]
    pack.lslope[0], pack.rslope[0] = lslope, rslope
    if fc.cycles:
        pack.cyc_before[0] = _CYCLE[fc.cycles.get("before", "none")]
        pack.cyc_after[0] = _CYCLE[fc.cycles.get("after", "none")]
    pack.cyc_dx[0] = kxf[-1] - kxf[0]
    pack.cyc_dy[0] = kyf[-1] - kyf[0]
    pack.kinds_present = frozenset(int(k) for k in np.unique(kind[:-1])) if n > 1 else frozenset()
    pack.any_cycles = bool(pack.cyc_before[0] or pack.cyc_after[0])
    return pack


def _cardano_constants(xc):
    """Per-segment parts of Blender's ``solve_cubic`` that do not depend on the frame.

    ``xc`` (m, 4) float32 holds [x0, c1, c2, c3].  In double, as Blender:
    a = (c2/c3)/3, b = c1/c3, p = b/3 - a², k = 2a³ - ab, so that per sample
    q = (k + c0/c3)/2 and d = q² + p³.  Segments with c3 == 0 fall back to
    Blender's quadratic (c2 != 0) or linear branch.
    """
    c1 = xc[:, 1].astype(np.float64)
    c2 = xc[:, 2].astype(np.float64)
    c3 = xc[:, 3].astype(np.float64)
    m = xc.shape[0]
    solver = np.full(m, S_CUBIC, dtype=np.int8)
    solver[c3 == 0.0] = S_QUADRATIC
    solver[(c3 == 0.0) & (c2 == 0.0)] = S_LINEAR
    cub = solver == S_CUBIC
    safe3 = np.where(cub, c3, 1.0)
    a = c2 / safe3 / 3.0
    b = c1 / safe3
    p = b / 3.0 - a * a
    k = 2.0 * a * a * a - a * b
    zero = np.zeros(m)
    return (solver, np.where(cub, a, zero), np.where(cub, safe3, zero), np.where(cub, k, zero),
            np.where(cub, p, zero), np.where(cub, p * p * p, zero))


def _extrapolation_slopes(extrapolation, keys, kxf, kyf, hl, hr):
    """float32 slopes continuing the curve before the first / after the last key (0 = flat)."""
    n = len(keys)

    def side(end, neighbour, handle):
        ipo = keys[end].interpolation
        if extrapolation == "constant" or ipo == "constant":
            return _F32(0.0)
        if ipo == "linear":
            if n == 1:
                return _F32(0.0)
            fac = kxf[neighbour] - kxf[end]
            return _F32(0.0) if fac == 0 else (kyf[neighbour] - kyf[end]) / fac
        # bezier and every easing follow the (uncorrected) outer handle
        fac = kxf[end] - handle[0]
        return _F32(0.0) if fac == 0 else (kyf[end] - handle[1]) / fac

    return side(0, 1, hl[0]), side(n - 1, n - 2, hr[n - 1])


# --------------------------------------------------------------------------
# the evaluation kernel (shared by FCurve and TrackSet)
# --------------------------------------------------------------------------


def map_cycles(pack: CurvePack, c: np.ndarray, t32: np.ndarray):
    """Blender's CYCLES time mapping, vectorized per sample.

    Parameters
    ----------
    pack : CurvePack
    c : ndarray of int, shape (m,)
        Curve index of each sample.
    t32 : ndarray of float32, shape (m,)
        Frames.

    Returns
    -------
    t32 : ndarray of float32, shape (m,)
        Frames mapped into the key range where a cycle mode applies.
    offset : ndarray of float32, shape (m,)
        Value offset of REPEAT_OFFSET cycles (0 elsewhere).
    sign : ndarray of float64, shape (m,)
        d(mapped)/d(frame): -1 on mirrored cycles, else 1.
    """
    x0f = pack.x0f[c]
    x1f = pack.x1f[c]
    mb = pack.cyc_before[c]
    ma = pack.cyc_after[c]
    dx = pack.cyc_dx[c]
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


def _first_in_window(roots):
    """Blender's choice among candidate roots: the first whose float32 lies in the window.

    Returns (t32, found) with t32 the chosen float32 root.
    """
    chosen = roots[-1].astype(_F32)
    found = np.zeros(chosen.shape, dtype=bool)
    for r in reversed(roots):
        r32 = r.astype(_F32)
        ok = (r32 >= _F32(_ROOT_LO)) & (r32 <= _F32(_ROOT_HI))
        chosen = np.where(ok, r32, chosen)
        found |= ok
    return chosen, found


def _solve_bezier_t(pack: CurvePack, s: np.ndarray, t32: np.ndarray):
    """Parameter of the Bézier segments ``s`` where x(t) = frame, as Blender's solve_cubic.

    Closed-form roots in double from float32 coefficients (Cardano /
    trigonometric for cubics, the quadratic formula, or a division), the first
    root whose float32 lies in [-1e-10, 1.000001] in Blender's order.

    Returns
    -------
    t : ndarray of float32, shape (m,)
    found : ndarray of bool, shape (m,)
        False where Blender finds no root (it then returns 0.0).
    """
    xc = pack.xc[s]
    c0 = (xc[:, 0] - t32).astype(np.float64)
    solver = pack.solver[s]
    t = np.zeros(t32.shape, dtype=_F32)
    found = np.zeros(t32.shape, dtype=bool)

    cub = solver == S_CUBIC
    if cub.all():
        t, found = _solve_cubic_part(pack, s, c0)
        return t, found
    if cub.any():
        t[cub], found[cub] = _solve_cubic_part(pack, s[cub], c0[cub])
    quad = solver == S_QUADRATIC
    if quad.any():
        a = xc[quad, 2].astype(np.float64)
        b = xc[quad, 1].astype(np.float64)
        c = c0[quad]
        disc = b * b - 4.0 * a * c
        pos = disc > 0
        sq = np.sqrt(np.where(pos, disc, 0.0))
        r0 = (-b - sq) / (2.0 * a)
        r1 = (-b + sq) / (2.0 * a)
        tq, fq = _first_in_window([r0, np.where(pos, r1, np.nan)])
        fq &= disc >= 0
        t[quad], found[quad] = tq, fq
    lin = solver == S_LINEAR
    if lin.any():
        b = xc[lin, 1].astype(np.float64)
        c = c0[lin]
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.where(b != 0.0, -c / np.where(b != 0.0, b, 1.0), np.where(c == 0.0, 0.0, np.nan))
        tl, fl = _first_in_window([r])
        t[lin], found[lin] = tl, fl
    return t, found


def _solve_cubic_part(pack, s, c0):
    a = pack.ca[s]
    q = (pack.ck[s] + c0 / pack.cb[s]) / 2.0
    d = q * q + pack.cp3[s]
    one = d > 0.0
    if one.all():  # the common case: a single real root
        sq = np.sqrt(d)
        r = np.cbrt(sq - q)
        r += np.cbrt(-q - sq)
        r -= a
        return _first_in_window([r])
    t = np.zeros(q.shape, dtype=_F32)
    found = np.zeros(q.shape, dtype=bool)
    if one.any():
        qo = q[one]
        sq = np.sqrt(d[one])
        r = np.cbrt(sq - qo) + np.cbrt(-qo - sq) - a[one]
        t[one], found[one] = _first_in_window([r])
    zero = d == 0.0
    if zero.any():
        u = np.cbrt(-q[zero])
        t[zero], found[zero] = _first_in_window([2.0 * u - a[zero], -u - a[zero]])
    three = d < 0.0
    if three.any():
        q3 = q[three]
        p3 = pack.cp[s[three]]
        a3 = a[three]
        phi = np.arccos(np.clip(-q3 / np.sqrt(-pack.cp3[s[three]]), -1.0, 1.0))
        rt = np.sqrt(-p3)
        cp = np.cos(phi / 3.0)
        sp = np.sqrt(3.0 - 3.0 * cp * cp)
        t[three], found[three] = _first_in_window(
            [2.0 * rt * cp - a3, -rt * (cp + sp) - a3, -rt * (cp - sp) - a3])
    return t, found


def _bezier_value(pack, s, t):
    """Blender's ``berekeny``: y(t) in float32 with its operation order."""
    yc = pack.yc[s]
    tt = t * t
    return ((yc[:, 0] + t * yc[:, 1]) + tt * yc[:, 2]) + (tt * t) * yc[:, 3]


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

    Counts the keys at or before each curve's frame with one comparison over
    all keys and a per-curve sum, cheaper than a search for short curves.
    """
    per_key = t32[pack.derived("curve_of_key")]
    below = np.cumsum(pack.kxf <= per_key, dtype=np.int64)
    end = pack.key0 + pack.nkeys - 1
    counts = np.where(pack.nkeys > 0, below[np.maximum(end, 0)], 0)
    counts = counts - np.where(pack.key0 > 0, below[np.maximum(pack.key0 - 1, 0)], 0)
    return np.clip(pack.key0 + counts - 1, pack.key0, pack.derived("last_segment"))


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
        t32, offset, sign = map_cycles(pack, c, t32)
    else:
        offset = sign = None
    out = np.zeros(t32.shape, dtype=np.float64 if derivative else _F32)
    has = pack.nkeys[c] > 0
    left = has & (t32 <= pack.x0f[c])
    right = has & ~left & (t32 >= pack.x1f[c])
    if left.any():
        cl = c[left]
        slope = pack.lslope[cl]
        out[left] = slope if derivative else pack.y0f[cl] - slope * (pack.x0f[cl] - t32[left])
    if right.any():
        cr = c[right]
        slope = pack.rslope[cr]
        out[right] = slope if derivative else pack.y1f[cr] - slope * (pack.x1f[cr] - t32[right])
    inner = has & ~left & ~right
    if one_per_curve:
        s_all = count_segments(pack, t32)

        def search(cc, _tt):
            return s_all[cc]
    elif search is None:
        def search(cc, tt):
            return find_segments(pack, cc, tt)
    if inner.all() and inner.size:
        out = _evaluate_inner(pack, search(c, t32), t32, derivative)
    elif inner.any():
        ii = np.nonzero(inner)[0]
        ti = t32[ii]
        out[ii] = _evaluate_inner(pack, search(c[ii], ti), ti, derivative)
    if offset is not None:
        if derivative:
            out *= sign
        else:
            out += offset
    return out.astype(np.float64)


def _groups(code):
    """Index arrays of the samples sharing each code (one argsort, no boolean masks)."""
    first = code[0]
    if (code == first).all():
        return [(int(first), slice(None))]
    order = np.argsort(code, kind="stable")
    sorted_code = code[order]
    values, starts = np.unique(sorted_code, return_index=True)
    ends = list(starts[1:]) + [sorted_code.shape[0]]
    return [(int(v), order[a:b]) for v, a, b in zip(values, starts, ends, strict=True)]


def _evaluate_inner(pack, s, t32, derivative):
    """Interior samples: segment ``s`` (global key index), frame strictly inside the range."""
    res = np.empty(t32.shape, dtype=np.float64 if derivative else _F32)
    if s.shape[0] == 0:
        return res
    code = pack.kind[s].astype(np.int16) * 4 + pack.direction[s]
    for group, m in _groups(code):
        k, direction = divmod(group, 4)
        sm = s[m]
        tm = t32[m]
        if k == K_CONST:
            res[m] = 0.0 if derivative else pack.kyf[sm]
        elif k == K_LINEAR:
            x0, y0 = pack.kxf[sm], pack.kyf[sm]
            change = pack.kyf[sm + 1] - y0
            duration = pack.kxf[sm + 1] - x0
            if derivative:
                res[m] = change.astype(np.float64) / duration
            else:  # Blender's BLI_easing_linear_ease in float32
                res[m] = change * (tm - x0) / duration + y0
        elif k == K_BEZIER:
            tb, found = _solve_bezier_t(pack, sm, tm)
            if derivative:
                res[m] = _bezier_slope(pack, sm, tb)
            elif found.all():
                res[m] = _bezier_value(pack, sm, tb)
            else:  # Blender returns 0 when it finds no root
                res[m] = np.where(found, _bezier_value(pack, sm, tb), _F32(0.0))
        else:
            name = _easing.EASING_TYPES[k - K_EASE0]
            time = tm - pack.kxf[sm]
            if derivative:
                res[m] = _ease_derivative(pack, sm, time, name, direction)
            else:
                res[m] = _ease(pack, sm, time, name, direction, _F32)
    if not derivative:
        # within 1e-4 frames of a key: that key's value (Blender's binary search threshold)
        kx = pack.kxf
        near_a = np.abs(t32 - kx[s]) <= _EXACT_THRESHOLD
        near_b = np.abs(t32 - kx[s + 1]) <= _EXACT_THRESHOLD
        if near_a.any() or near_b.any():
            res = np.where(near_a, pack.kyf[s], np.where(near_b, pack.kyf[s + 1], res))
    return res


def _ease(pack, s, time, name, direction, dtype):
    """One easing type and direction on segments ``s`` at ``time`` into the segment."""
    y0 = pack.kyf[s]
    change = pack.kyf[s + 1] - y0
    duration = pack.kxf[s + 1] - pack.kxf[s]
    return _easing.ease(name, direction, time.astype(dtype), y0.astype(dtype),
                        change.astype(dtype), duration.astype(dtype), pack.back[s].astype(dtype),
                        pack.amp[s].astype(dtype), pack.per[s].astype(dtype))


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


# --------------------------------------------------------------------------
# FCurve
# --------------------------------------------------------------------------


class FCurve:
    """A keyframed F-curve with Blender's handle rules and evaluation.

    Parameters
    ----------
    keys : list of Key
    extrapolation : {"constant", "linear"}
    cycles : dict or None
        ``{"before": MODE, "after": MODE}`` with MODE none / repeat /
        repeat_offset / mirror (a CYCLES modifier with infinite counts).
    auto_smoothing : {"none", "cont_accel"}

    Mutate ``keys`` (or the settings) and call :meth:`update`, as after
    editing a curve in Blender; evaluation prepares lazily if needed.
    """

    def __init__(self, keys=None, extrapolation: str = "constant", cycles: dict | None = None,
                 auto_smoothing: str = "none"):
        self.keys: list[Key] = list(keys) if keys is not None else []
        self.extrapolation = extrapolation
        self.cycles = cycles
        self.auto_smoothing = auto_smoothing
        self._pack: CurvePack | None = None
        self._signature = None

    def __repr__(self) -> str:
        return (f"FCurve({len(self.keys)} keys, extrapolation={self.extrapolation!r}, "
                f"cycles={self.cycles!r}, auto_smoothing={self.auto_smoothing!r})")

    # --- settings checks ---------------------------------------------------

    def _check_settings(self):
        if self.extrapolation not in EXTRAPOLATIONS:
            raise ValueError(f"extrapolation: {self.extrapolation!r} is not one of "
                             f"{', '.join(EXTRAPOLATIONS)}")
        if self.auto_smoothing not in SMOOTHING_MODES:
            raise ValueError(f"auto_smoothing: {self.auto_smoothing!r} is not one of "
                             f"{', '.join(SMOOTHING_MODES)}")
        if self.cycles is not None:
            if not isinstance(self.cycles, dict):
                raise ValueError(f"cycles: expected null or an object, got {self.cycles!r}")
            for side in self.cycles:
                if side not in ("before", "after"):
                    raise ValueError(f"cycles.{side}: unknown field (expected before, after)")
            for side in ("before", "after"):
                mode = self.cycles.get(side, "none")
                if mode not in CYCLE_MODES:
                    raise ValueError(f"cycles.{side}: {mode!r} is not one of "
                                     f"{', '.join(CYCLE_MODES)}")

    def _settings_signature(self):
        cyc = None if self.cycles is None else (self.cycles.get("before", "none"),
                                                 self.cycles.get("after", "none"))
        return (self.extrapolation, cyc, self.auto_smoothing, id(self.keys), len(self.keys))

    def is_cyclic(self) -> bool:
        """Blender's BKE_fcurve_is_cyclic: repeat / repeat_offset on both sides."""
        if not self.cycles:
            return False
        ok = ("repeat", "repeat_offset")
        return self.cycles.get("before", "none") in ok and self.cycles.get("after", "none") in ok

    # --- Blender's fcurve.update() -------------------------------------------

    def update(self) -> None:
        """Sort keys, swap/clamp handles, merge near-duplicate keys, recalculate handles.

        Writes the recalculated handles into the keys and rebuilds the
        prepared evaluation arrays.
        """
        self._check_settings()
        for i, k in enumerate(self.keys):
            if k.interpolation not in _KIND:
                raise ValueError(f"keys[{i}].interpolation: {k.interpolation!r} is not one of "
                                 f"{', '.join(INTERPOLATIONS)}")
            if k.easing not in _easing.EASING_MODES:
                raise ValueError(f"keys[{i}].easing: {k.easing!r} is not one of "
                                 f"{', '.join(_easing.EASING_MODES)}")
            for side in ("handle_left_type", "handle_right_type"):
                if getattr(k, side) not in HANDLE_TYPES:
                    raise ValueError(f"keys[{i}].{side}: {getattr(k, side)!r} is not one of "
                                     f"{', '.join(HANDLE_TYPES)}")
        keys = _sort_and_clamp(self.keys)
        keys = _merge_duplicates(keys)
        self.keys[:] = keys
        if len(keys) >= 2:
            stored_l = [k.handle_left for k in keys]
            stored_r = [k.handle_right for k in keys]
            new_l, new_r = recalc_handles(
                [k.frame for k in keys], [k.value for k in keys], stored_l, stored_r,
                [HANDLE_TYPES[k.handle_left_type] for k in keys],
                [HANDLE_TYPES[k.handle_right_type] for k in keys],
                [k.select_left_handle for k in keys],
                extrapolation=self.extrapolation, cyclic=self.is_cyclic(),
                smoothing=self.auto_smoothing)
            for k, ol, orr, nl, nr in zip(keys, stored_l, stored_r, new_l, new_r, strict=True):
                k.handle_left = _keep_if_same(ol, nl)
                k.handle_right = _keep_if_same(orr, nr)
        self._pack = _prepare_single(self)
        self._signature = self._settings_signature()

    def _prepared(self) -> CurvePack:
        if self._pack is None or self._signature != self._settings_signature():
            self.update()
        return self._pack

    # --- evaluation -------------------------------------------------------

    def evaluate(self, frames) -> np.ndarray:
        """Values at ``frames`` (any shape), as Blender's ``fcurve.evaluate``.

        Parameters
        ----------
        frames : array_like
            Frames, any shape; rounded to float32 as in Blender.

        Returns
        -------
        ndarray of float64, same shape as ``frames``
        """
        return self._run(frames, derivative=False)

    def derivative(self, frames) -> np.ndarray:
        """d value / d frame at ``frames`` (same shape), for the speed graph.

        Analytic for constant, linear and Bézier segments and for
        extrapolation; a central difference inside the segment for easings.
        """
        return self._run(frames, derivative=True)

    def _run(self, frames, derivative):
        pack = self._prepared()
        arr = np.asarray(frames, dtype=np.float64)
        flat = arr.reshape(-1)
        c = np.zeros(flat.shape[0], dtype=np.int64)
        kx = pack.kxf
        last_seg = max(kx.shape[0] - 2, 0)

        def search(_cc, t32):
            s = np.searchsorted(kx, t32, side="right") - 1
            return np.clip(s, 0, last_seg)

        out = evaluate_pack(pack, c, flat, derivative=derivative, search=search)
        return out.reshape(arr.shape)

    def handles(self) -> np.ndarray:
        """Handles after recalculation, shape (n_keys, 2, 2): [[lx, ly], [rx, ry]] per key."""
        self._prepared()
        n = len(self.keys)
        out = np.empty((n, 2, 2))
        for i, k in enumerate(self.keys):
            out[i, 0] = k.handle_left
            out[i, 1] = k.handle_right
        return out

    # --- JSON ---------------------------------------------------------------

    def to_dict(self) -> dict:
        """The track JSON dict without ``target`` (keys with their stored handles)."""
        return {"keys": [k.to_dict() for k in self.keys], "extrapolation": self.extrapolation,
                "cycles": None if self.cycles is None else dict(self.cycles),
                "auto_smoothing": self.auto_smoothing}

    @classmethod
    def from_dict(cls, d: dict, where: str = "track") -> FCurve:
        """Build and update a curve from a track JSON dict (``target`` is ignored).

        Raises
        ------
        ValueError
            Naming the offending field (``where`` prefixes the path).
        """
        if not isinstance(d, dict):
            raise ValueError(f"{where}: expected an object, got {type(d).__name__}")
        raw_keys = d.get("keys")
        if not isinstance(raw_keys, list):
            raise ValueError(f"{where}.keys: expected a list of keys")
        keys = [Key.from_dict(k, f"{where}.keys[{i}]") for i, k in enumerate(raw_keys)]
        cycles = d.get("cycles")
        fc = cls(keys, extrapolation=d.get("extrapolation", "constant"),
                 cycles=dict(cycles) if isinstance(cycles, dict) else cycles,
                 auto_smoothing=d.get("auto_smoothing", "none"))
        try:
            fc.update()
        except ValueError as exc:
            raise ValueError(f"{where}.{exc}") from None
        return fc


def _keep_if_same(old, new):
    """Keep the stored handle when recalculation reproduces it to rounding.

    Recalculation is idempotent up to the last bit or so (aligned handles are
    re-rotated by a length ratio); keeping the stored bits makes
    load -> save -> load exactly lossless.
    """
    nx, ny = float(new[0]), float(new[1])
    if old is not None:
        ox, oy = old
        if abs(ox - nx) <= 1e-12 * (1.0 + abs(nx)) and abs(oy - ny) <= 1e-12 * (1.0 + abs(ny)):
            return (ox, oy)
    return (nx, ny)


def _sort_and_clamp(keys: list[Key]) -> list[Key]:
    """Blender's sort_time_fcurve: stable sort by frame, then swap or clamp each key's handles."""
    out = sorted(keys, key=lambda k: k.frame)
    for k in out:
        hl = k.handle_left if k.handle_left is not None else (k.frame - 1.0, k.value)
        hr = k.handle_right if k.handle_right is not None else (k.frame + 1.0, k.value)
        if hl[0] > k.frame and hr[0] < k.frame:
            hl, hr = hr, hl
        else:
            if hl[0] > k.frame:
                hl = (k.frame, hl[1])
            if hr[0] < k.frame:
                hr = (k.frame, hr[1])
        k.handle_left = (float(hl[0]), float(hl[1]))
        k.handle_right = (float(hr[0]), float(hr[1]))
    return out


def _merge_duplicates(keys: list[Key]) -> list[Key]:
    """BKE_fcurve_deduplicate_keys: keys within 0.01 frames merge, the later one wins.

    The surviving key keeps the earlier key's frame (handles shifted with it)
    unless its own frame is a whole number.
    """
    if len(keys) < 2:
        return keys
    out = [keys[0]]
    for k in keys[1:]:
        prev = out[-1]
        if _F32(_F32(k.frame) - _F32(prev.frame)) <= _MERGE_THRESHOLD:
            if math.floor(k.frame) != k.frame:
                delta = prev.frame - k.frame
                k.frame = prev.frame
                k.handle_left = (k.handle_left[0] + delta, k.handle_left[1])
                k.handle_right = (k.handle_right[0] + delta, k.handle_right[1])
            out[-1] = k
        else:
            out.append(k)
    return out


def evaluate(track, frames) -> np.ndarray:
    """Evaluate a track at ``frames``: an FCurve, an object with ``.fcurve``, or a track dict.

    Returns an array of the same shape as ``frames``.
    """
    if isinstance(track, FCurve):
        fc = track
    elif hasattr(track, "fcurve"):
        fc = track.fcurve
    elif isinstance(track, dict):
        fc = FCurve.from_dict(track)
    else:
        raise TypeError(f"cannot evaluate {type(track).__name__}: expected an FCurve, an object "
                        "with .fcurve or a track dict")
    return fc.evaluate(frames)


__all__ = ["Key", "FCurve", "CurvePack", "evaluate", "INTERPOLATIONS", "EXTRAPOLATIONS",
           "CYCLE_MODES", "SMOOTHING_MODES", "ALIGNED", "FREE"]
