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

    Per curve (shape ``(n_curves,)``): ``key0`` index of its first key,
    ``nkeys``, first/last key ``x0, x1`` (float64) and ``x0f, x1f`` (float32),
    ``y0, y1``, extrapolation slopes ``lslope, rslope`` (0 = constant),
    cycle modes ``cyc_before, cyc_after``, period ``cyc_dx`` (float32) and
    value change per cycle ``cyc_dy``.

    Per key (shape ``(n_keys,)``): ``kx, ky`` and the float32 ``kxf`` used for
    comparisons; and per segment starting at that key (the last key of each
    curve carries an unused constant segment): ``kind``, easing ``direction``,
    ``back, amp, per``; for Bézier segments the x polynomial ``xc`` (n, 4) in
    t (``xc[:, 0]`` is the segment's start frame), the y polynomial ``yc``
    (n, 4), the solver class ``solver`` and the Cardano constants
    ``ca, cp, cp3, cq, ch`` (see :func:`_solve_bezier_t`).
    """

    key0: np.ndarray
    nkeys: np.ndarray
    x0: np.ndarray
    x1: np.ndarray
    x0f: np.ndarray
    x1f: np.ndarray
    y0: np.ndarray
    y1: np.ndarray
    lslope: np.ndarray
    rslope: np.ndarray
    cyc_before: np.ndarray
    cyc_after: np.ndarray
    cyc_dx: np.ndarray
    cyc_dy: np.ndarray
    kx: np.ndarray
    ky: np.ndarray
    kxf: np.ndarray
    kind: np.ndarray
    direction: np.ndarray
    back: np.ndarray
    amp: np.ndarray
    per: np.ndarray
    xc: np.ndarray
    yc: np.ndarray
    solver: np.ndarray
    ca: np.ndarray
    cp: np.ndarray
    cp3: np.ndarray
    cq: np.ndarray
    ch: np.ndarray
    kinds_present: frozenset = field(default_factory=frozenset)
    any_cycles: bool = False

    @property
    def n_curves(self) -> int:
        return int(self.key0.shape[0])

    @classmethod
    def concatenate(cls, packs: list[CurvePack]) -> CurvePack:
        """Pack several prepared curves into one (key indices are re-based)."""
        if not packs:
            return _empty_pack()
        offsets = np.cumsum([0] + [p.kx.shape[0] for p in packs[:-1]])
        fields = {}
        for name in cls.__dataclass_fields__:
            if name in ("kinds_present", "any_cycles"):
                continue
            parts = [getattr(p, name) for p in packs]
            if name == "key0":
                parts = [part + off for part, off in zip(parts, offsets, strict=True)]
            fields[name] = np.concatenate(parts)
        return cls(**fields, kinds_present=frozenset().union(*(p.kinds_present for p in packs)),
                   any_cycles=any(p.any_cycles for p in packs))


def _empty_pack() -> CurvePack:
    z = np.zeros(0)
    zi = np.zeros(0, dtype=np.int64)
    z32 = np.zeros(0, dtype=np.float32)
    return CurvePack(zi, zi, z, z, z32, z32, z, z, z, z, zi.astype(np.int8), zi.astype(np.int8),
                     z32, z, z, z, z32, zi.astype(np.int8), zi.astype(np.int8), z, z, z,
                     np.zeros((0, 4)), np.zeros((0, 4)), zi.astype(np.int8), z, z, z, z, z)


def _correct_bezpart(v1, v2, v3, v4):
    """Blender's BKE_fcurve_correct_bezpart, vectorized: pull handles that pass the other key.

    v1..v4 are (m, 2) arrays; returns corrected copies of v2 and v3.
    """
    v2 = v2.copy()
    v3 = v3.copy()
    h1 = v1 - v2
    h2 = v4 - v3
    length = v4[:, 0] - v1[:, 0]
    len1 = np.abs(h1[:, 0])
    len2 = np.abs(h2[:, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        m1 = (len1 + len2 != 0.0) & (len1 > length)
        fac1 = np.where(m1, length / np.where(m1, len1, 1.0), 1.0)
        m2 = (len1 + len2 != 0.0) & (len2 > length)
        fac2 = np.where(m2, length / np.where(m2, len2, 1.0), 1.0)
    v2[m1] = v1[m1] - fac1[m1, None] * h1[m1]
    v3[m2] = v4[m2] - fac2[m2, None] * h2[m2]
    return v2, v3


def _bezier_poly(q0, q1, q2, q3):
    """Power-basis coefficients [c0, c1, c2, c3] of a cubic Bézier, as Blender's findzero."""
    return np.stack([q0, 3.0 * (q1 - q0), 3.0 * (q0 - 2.0 * q1 + q2), q3 - q0 + 3.0 * (q1 - q2)],
                    axis=-1)


def _prepare_single(fc: FCurve) -> CurvePack:
    """Prepare one updated curve into a CurvePack of one curve."""
    keys = fc.keys
    n = len(keys)
    if n == 0:
        pack = _empty_pack()
        # one curve, no keys: evaluates to 0 everywhere
        pack.key0 = np.zeros(1, dtype=np.int64)
        pack.nkeys = np.zeros(1, dtype=np.int64)
        for name in ("x0", "x1", "y0", "y1", "lslope", "rslope", "cyc_dy"):
            setattr(pack, name, np.zeros(1))
        pack.x0f = np.zeros(1, dtype=np.float32)
        pack.x1f = np.zeros(1, dtype=np.float32)
        pack.cyc_dx = np.zeros(1, dtype=np.float32)
        pack.cyc_before = np.zeros(1, dtype=np.int8)
        pack.cyc_after = np.zeros(1, dtype=np.int8)
        return pack
    kx = np.array([k.frame for k in keys], dtype=np.float64)
    ky = np.array([k.value for k in keys], dtype=np.float64)
    hl = np.array([k.handle_left for k in keys], dtype=np.float64).reshape(n, 2)
    hr = np.array([k.handle_right for k in keys], dtype=np.float64).reshape(n, 2)
    kind = np.array([_KIND[k.interpolation] for k in keys], dtype=np.int8)
    direction = np.array([_easing.resolve_easing(k.interpolation, k.easing)
                          if k.interpolation in _easing.EASING_TYPES else 0 for k in keys],
                         dtype=np.int8)
    back = np.array([k.back for k in keys], dtype=np.float64)
    amp = np.array([k.amplitude for k in keys], dtype=np.float64)
    per = np.array([k.period for k in keys], dtype=np.float64)

    xc = np.zeros((n, 4))
    yc = np.zeros((n, 4))
    solver = np.full(n, S_LINEAR, dtype=np.int8)
    ca = np.zeros(n)
    cp = np.zeros(n)
    cp3 = np.zeros(n)
    cq = np.zeros(n)
    ch = np.zeros(n)
    kind[n - 1] = K_CONST  # the last key starts no segment
    if n >= 2:
        seg = np.arange(n - 1)
        bz = seg[kind[:-1] == K_BEZIER]
        if bz.size:
            v1 = np.stack([kx[bz], ky[bz]], axis=1)
            v2 = hr[bz]
            v3 = hl[bz + 1]
            v4 = np.stack([kx[bz + 1], ky[bz + 1]], axis=1)
            flat = ((np.abs(v1[:, 1] - v4[:, 1]) < _FLT_EPSILON)
                    & (np.abs(v2[:, 1] - v3[:, 1]) < _FLT_EPSILON)
                    & (np.abs(v3[:, 1] - v4[:, 1]) < _FLT_EPSILON))
            kind[bz[flat]] = K_CONST  # all four heights equal: the segment is that value
            v2c, v3c = _correct_bezpart(v1, v2, v3, v4)
            xcb = _bezier_poly(v1[:, 0], v2c[:, 0], v3c[:, 0], v4[:, 0])
            ycb = _bezier_poly(v1[:, 1], v2c[:, 1], v3c[:, 1], v4[:, 1])
            xc[bz] = xcb
            yc[bz] = ycb
            solver[bz], ca[bz], cp[bz], cp3[bz], cq[bz], ch[bz] = _cardano_constants(xcb)
    xf = kx.astype(np.float32)
    lslope, rslope = _extrapolation_slopes(fc, kx, ky, hl, hr, kind_raw=[k.interpolation for k in keys])
    cyc = fc.cycles or {}
    before = _CYCLE[cyc.get("before", "none")] if fc.cycles else C_NONE
    after = _CYCLE[cyc.get("after", "none")] if fc.cycles else C_NONE
    return CurvePack(
        key0=np.zeros(1, dtype=np.int64), nkeys=np.array([n], dtype=np.int64),
        x0=kx[:1].copy(), x1=kx[-1:].copy(), x0f=xf[:1].copy(), x1f=xf[-1:].copy(),
        y0=ky[:1].copy(), y1=ky[-1:].copy(),
        lslope=np.array([lslope]), rslope=np.array([rslope]),
        cyc_before=np.array([before], dtype=np.int8), cyc_after=np.array([after], dtype=np.int8),
        cyc_dx=np.array([xf[-1] - xf[0]], dtype=np.float32),
        cyc_dy=np.array([float(_F32(ky[-1]) - _F32(ky[0]))]),
        kx=kx, ky=ky, kxf=xf, kind=kind, direction=direction, back=back, amp=amp, per=per,
        xc=xc, yc=yc, solver=solver, ca=ca, cp=cp, cp3=cp3, cq=cq, ch=ch,
        kinds_present=frozenset(int(k) for k in np.unique(kind[:-1])) if n > 1 else frozenset(),
        any_cycles=bool(before or after),
    )


def _cardano_constants(xc):
    """Per-segment constants of the depressed cubic for x(t) = frame.

    With a = c2/(3 c3), b = c1/c3: p = b/3 - a², and q = cq + (x0 - frame)·ch,
    so the per-sample work is one multiply-add for q.  Segments whose cubic
    (or quadratic) term is negligible are solved as lower-degree equations,
    which is exact to double precision and avoids Cardano's ill-conditioning
    when c3 is only rounding noise.
    """
    c1, c2, c3 = xc[:, 1], xc[:, 2], xc[:, 3]
    scale = np.abs(c1) + np.abs(c2) + np.abs(c3)
    m = xc.shape[0]
    solver = np.full(m, S_CUBIC, dtype=np.int8)
    tiny3 = np.abs(c3) <= 1e-9 * scale
    tiny2 = np.abs(c2) <= 1e-9 * scale
    solver[tiny3] = S_QUADRATIC
    solver[tiny3 & tiny2] = S_LINEAR
    with np.errstate(divide="ignore", invalid="ignore"):
        safe3 = np.where(solver == S_CUBIC, c3, 1.0)
        a = c2 / safe3 / 3.0
        b = c1 / safe3
        p = b / 3.0 - a * a
        cq = (2.0 * a * a * a - a * b) / 2.0
        ch = 0.5 / safe3
    cub = solver == S_CUBIC
    zero = np.zeros(m)
    return (solver, np.where(cub, a, zero), np.where(cub, p, zero), np.where(cub, p * p * p, zero),
            np.where(cub, cq, zero), np.where(cub, ch, zero))


def _extrapolation_slopes(fc, kx, ky, hl, hr, kind_raw):
    """Slopes continuing the curve before the first and after the last key (0 = constant)."""
    n = len(kx)

    def side(end, neighbour, handle):
        ipo = kind_raw[end]
        if fc.extrapolation == "constant" or ipo == "constant":
            return 0.0
        if ipo == "linear":
            if n == 1:
                return 0.0
            fac = kx[neighbour] - kx[end]
            return 0.0 if fac == 0.0 else (ky[neighbour] - ky[end]) / fac
        # bezier and every easing follow the outer handle (uncorrected)
        fac = kx[end] - handle[0]
        return 0.0 if fac == 0.0 else (ky[end] - handle[1]) / fac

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
    offset : ndarray of float64, shape (m,)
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
    offset = np.zeros(t32.shape, dtype=np.float64)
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
    side = np.where(is_before, _F32(-1.0), _F32(1.0))
    ofs = np.where(is_before, x0, x1)
    rel = (tb - ofs).astype(np.float32)
    cycle = (side * rel / d).astype(np.float32)
    cyct = np.fmod(rel, d).astype(np.float32)
    ratio = (rel / d).astype(np.float32)
    off = np.where(is_before, np.floor(ratio), np.ceil(ratio)) * pack.cyc_dy[c[idx]]
    offset[idx] = np.where(mode == C_OFFSET, off, 0.0)
    mirror = mode == C_MIRROR
    odd_cycle = np.trunc(cycle).astype(np.int64) % 2 != 0
    odd_next = np.trunc(cycle + _F32(1.0)).astype(np.int64) % 2 != 0
    on_boundary = cyct == 0
    # exact period boundaries take the value from the side of the original range
    t_bound = np.where(is_before, x0, x1)
    t_bound = np.where(mirror & odd_cycle, np.where(is_before, x1, x0), t_bound)
    reverse = ~on_boundary & mirror & odd_next
    t_rev = np.where(is_before, x0 - cyct, x1 - cyct).astype(np.float32)
    t_fwd = (x0 + cyct).astype(np.float32)
    tn = np.where(on_boundary, t_bound, np.where(reverse, t_rev, t_fwd)).astype(np.float32)
    tn = np.where(tn < x0, (tn + d).astype(np.float32), tn)
    out = t32.copy()
    out[idx] = tn
    sign[idx] = np.where(reverse, -1.0, 1.0)
    return out, offset, sign


def _solve_bezier_t(pack: CurvePack, s: np.ndarray, frame: np.ndarray) -> np.ndarray:
    """Parameter t in [0, 1] with x(t) = frame on Bézier segments ``s``, in closed form.

    Cardano's formula in double, as Blender's ``solve_cubic``; the single real
    root uses the cancellation-free pairing u·v = -p, and the three-root case
    takes the first root inside Blender's window [-1e-10, 1.000001] in
    Blender's order.  One Newton step on the exact polynomial then removes
    the rounding that Cardano's formula accumulates for nearly-quadratic x(t).
    """
    xc = pack.xc[s]
    c0 = xc[:, 0] - frame
    c1 = xc[:, 1]
    c2 = xc[:, 2]
    c3 = xc[:, 3]
    solver = pack.solver[s]
    t = np.empty(frame.shape, dtype=np.float64)

    lin = solver == S_LINEAR
    if lin.any():
        t[lin] = -c0[lin] / c1[lin]
    quad = solver == S_QUADRATIC
    if quad.any():
        a, b, c = c2[quad], c1[quad], c0[quad]
        disc = np.maximum(b * b - 4.0 * a * c, 0.0)
        sq = np.sqrt(disc)
        qq = -0.5 * (b + np.copysign(sq, b))
        with np.errstate(divide="ignore", invalid="ignore"):
            r_small = np.where(qq != 0.0, c / np.where(qq != 0.0, qq, 1.0), 0.0)
            r_big = np.where(a != 0.0, qq / np.where(a != 0.0, a, 1.0), r_small)
        ok_small = (r_small >= _ROOT_LO) & (r_small <= _ROOT_HI)
        t[quad] = np.where(ok_small, r_small, r_big)
    cub = solver == S_CUBIC
    if cub.any():
        sc = s[cub]
        q = pack.cq[sc] + c0[cub] * pack.ch[sc]
        p = pack.cp[sc]
        a = pack.ca[sc]
        d = q * q + pack.cp3[sc]
        tc = np.empty(q.shape)
        one = d >= 0.0
        if one.any():
            qo, po = q[one], p[one]
            u = np.cbrt(-qo - np.copysign(np.sqrt(d[one]), qo))
            with np.errstate(divide="ignore", invalid="ignore"):
                v = np.where(u != 0.0, -po / np.where(u != 0.0, u, 1.0), 0.0)
            tc[one] = u + v - a[one]
        three = ~one
        if three.any():
            q3, p3, a3 = q[three], p[three], a[three]
            ratio = np.clip(-q3 / np.sqrt(-(p3 * p3 * p3)), -1.0, 1.0)
            phi = np.arccos(ratio)
            rt = np.sqrt(-p3)
            cp = np.cos(phi / 3.0)
            sp = np.sqrt(np.maximum(3.0 - 3.0 * cp * cp, 0.0))
            r0 = 2.0 * rt * cp - a3
            r1 = -rt * (cp + sp) - a3
            r2 = -rt * (cp - sp) - a3
            ok0 = (r0 >= _ROOT_LO) & (r0 <= _ROOT_HI)
            ok1 = (r1 >= _ROOT_LO) & (r1 <= _ROOT_HI)
            tc[three] = np.where(ok0, r0, np.where(ok1, r1, r2))
        t[cub] = tc
    np.clip(t, 0.0, 1.0, out=t)
    # one Newton step on x(t) - frame (monotone on [0, 1]); keep it inside [0, 1]
    fx = ((c3 * t + c2) * t + c1) * t + c0
    dfx = (3.0 * c3 * t + 2.0 * c2) * t + c1
    with np.errstate(divide="ignore", invalid="ignore"):
        step = np.where(dfx > 0.0, fx / np.where(dfx > 0.0, dfx, 1.0), 0.0)
    tn = t - step
    good = (tn >= 0.0) & (tn <= 1.0) & (np.abs(step) < 1e-3)
    return np.where(good, tn, t)


def _bezier_value(pack, s, t):
    yc = pack.yc[s]
    return ((yc[:, 3] * t + yc[:, 2]) * t + yc[:, 1]) * t + yc[:, 0]


def _bezier_slope(pack, s, t):
    xc = pack.xc[s]
    yc = pack.yc[s]
    dx = (3.0 * xc[:, 3] * t + 2.0 * xc[:, 2]) * t + xc[:, 1]
    dy = (3.0 * yc[:, 3] * t + 2.0 * yc[:, 2]) * t + yc[:, 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(dx > 0.0, dy / np.where(dx > 0.0, dx, 1.0), 0.0)


def _ease_segments(pack, s, time, kinds):
    """Evaluate easing segments ``s`` at ``time`` into their segment (value per sample)."""
    out = np.empty(time.shape)
    k0 = pack.key0  # noqa: F841  (kept for symmetry; segments index keys directly)
    begin = pack.ky[s]
    change = pack.ky[s + 1] - begin
    duration = pack.kx[s + 1] - pack.kx[s]
    combo = kinds.astype(np.int64) * 4 + pack.direction[s]
    for code in np.unique(combo):
        m = combo == code
        kind, direction = divmod(int(code), 4)
        name = _easing.EASING_TYPES[kind - K_EASE0]
        ss = s[m]
        out[m] = _easing.ease(name, direction, time[m], begin[m], change[m], duration[m],
                              pack.back[ss], pack.amp[ss], pack.per[ss])
    return out


def find_segments(pack: CurvePack, c: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Global key index of the segment start for interior samples of several curves.

    Each curve's keys are mapped into [curve, curve + 0.5] so one searchsorted
    serves all curves; a one-step correction against the float32 key frames
    makes the choice exact.
    """
    k0 = pack.key0[c]
    last = k0 + pack.nkeys[c] - 1
    span = (pack.x1 - pack.x0)
    span = np.where(span > 0, span, 1.0)
    curve_of_key = np.repeat(np.arange(pack.n_curves), pack.nkeys)
    g = curve_of_key + 0.5 * (pack.kxf.astype(np.float64) - pack.x0[curve_of_key]) / span[curve_of_key]
    u = c + 0.5 * (t - pack.x0[c]) / span[c]
    s = np.searchsorted(g, u, side="right") - 1
    s = np.clip(s, k0, np.maximum(last - 1, k0))
    kxd = pack.kxf.astype(np.float64)
    down = (t < kxd[s]) & (s > k0)
    s = s - down
    up = (s + 1 < last) & (t >= kxd[np.minimum(s + 1, kxd.shape[0] - 1)])
    return s + up


def evaluate_pack(pack: CurvePack, c: np.ndarray, frames: np.ndarray, seg=None,
                  derivative: bool = False, search=None) -> np.ndarray:
    """Evaluate packed curves: sample i is curve ``c[i]`` at ``frames[i]``.

    Parameters
    ----------
    pack : CurvePack
    c : ndarray of int, shape (m,)
    frames : ndarray, shape (m,)
        Frames (rounded to float32 as Blender does).
    derivative : bool
        Return d value / d frame instead of the value.
    search : callable, optional
        ``search(c, t) -> segment start index`` for interior samples;
        default :func:`find_segments`.

    Returns
    -------
    ndarray of float64, shape (m,)
    """
    t32 = np.asarray(frames, dtype=np.float64).astype(np.float32)
    if pack.any_cycles:
        t32, offset, sign = map_cycles(pack, c, t32)
    else:
        offset = sign = None
    t = t32.astype(np.float64)
    out = np.zeros(t.shape, dtype=np.float64)
    nk = pack.nkeys[c]
    has = nk > 0
    left = has & (t32 <= pack.x0f[c])
    right = has & ~left & (t32 >= pack.x1f[c])
    if left.any():
        cl = c[left]
        out[left] = pack.lslope[cl] if derivative else pack.y0[cl] + pack.lslope[cl] * (t[left] - pack.x0[cl])
    if right.any():
        cr = c[right]
        out[right] = pack.rslope[cr] if derivative else pack.y1[cr] + pack.rslope[cr] * (t[right] - pack.x1[cr])
    inner = has & ~left & ~right
    if inner.any():
        ii = np.nonzero(inner)[0]
        ti = t[ii]
        ci = c[ii]
        s = (search or (lambda cc, tt: find_segments(pack, cc, tt)))(ci, ti)
        out[ii] = _evaluate_inner(pack, s, ti, t32[ii], derivative)
    if offset is not None:
        if derivative:
            out *= sign
        else:
            out += offset
    return out


def _evaluate_inner(pack, s, t, t32, derivative):
    """Interior samples: segment ``s`` (global key index), frame ``t`` strictly inside the range."""
    kind = pack.kind[s]
    res = np.empty(t.shape, dtype=np.float64)
    present = pack.kinds_present
    if K_CONST in present or not derivative:
        m = kind == K_CONST
        if m.any():
            res[m] = 0.0 if derivative else pack.ky[s[m]]
    if K_LINEAR in present:
        m = kind == K_LINEAR
        if m.any():
            sm = s[m]
            slope = (pack.ky[sm + 1] - pack.ky[sm]) / (pack.kx[sm + 1] - pack.kx[sm])
            res[m] = slope if derivative else pack.ky[sm] + slope * (t[m] - pack.kx[sm])
    if K_BEZIER in present:
        m = kind == K_BEZIER
        if m.any():
            sm = s[m]
            tb = _solve_bezier_t(pack, sm, t[m])
            res[m] = _bezier_slope(pack, sm, tb) if derivative else _bezier_value(pack, sm, tb)
    if any(k >= K_EASE0 for k in present):
        m = kind >= K_EASE0
        if m.any():
            sm = s[m]
            time = t[m] - pack.kx[sm]
            if derivative:
                res[m] = _ease_derivative(pack, sm, time, kind[m])
            else:
                res[m] = _ease_segments(pack, sm, time, kind[m])
    if not derivative:
        # within 1e-4 frames of a key: that key's value (Blender's binary search threshold)
        near_a = np.abs(t32 - pack.kxf[s]) <= _EXACT_THRESHOLD
        near_b = np.abs(t32 - pack.kxf[s + 1]) <= _EXACT_THRESHOLD
        res = np.where(near_a, pack.ky[s], np.where(near_b, pack.ky[s + 1], res))
    return res


def _ease_derivative(pack, s, time, kinds):
    """Central difference of the easing inside its segment (one-sided at the ends)."""
    duration = pack.kx[s + 1] - pack.kx[s]
    h = duration * 1e-6
    lo = np.maximum(time - h, 0.0)
    hi = np.minimum(time + h, duration)
    v_hi = _ease_segments(pack, s, hi, kinds)
    v_lo = _ease_segments(pack, s, lo, kinds)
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
                    raise ValueError(f"cycles.{side}: {mode!r} is not one of {', '.join(CYCLE_MODES)}")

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
        kxd = pack.kxf.astype(np.float64)
        n = kxd.shape[0]

        def search(_cc, tt):
            s = np.searchsorted(kxd, tt, side="right") - 1
            return np.clip(s, 0, max(n - 2, 0))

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
