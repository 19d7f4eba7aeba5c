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
from itertools import chain
from operator import attrgetter

import numpy as np

from . import easing as _easing
from .handles import HANDLE_TYPES, recalc_handles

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
_SMALL_CURVE = 16  # up to this many keys, update() works key by key (numpy calls cost more)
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
    # Blender's keys are created fully selected, so by default the left handle wins the
    # aligned + aligned tie-break (its right handle is turned to oppose the left one).
    select_left_handle: bool = True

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
            # runtime selection state (not part of the document format), read when a caller
            # passes it so the aligned + aligned tie-break can follow Blender's selection
            select_left_handle=bool(d.get("select_left_handle", True)),
        )


# --------------------------------------------------------------------------
# packed, prepared curves
# --------------------------------------------------------------------------

# Per-curve fields of a CurvePack and their dtypes.
_CURVE_FIELDS = {"key0": np.int64, "nkeys": np.int64, "x0f": _F32, "x1f": _F32, "y0f": _F32,
                 "y1f": _F32, "lslope": _F32, "rslope": _F32, "cyc_before": np.int8,
                 "cyc_after": np.int8, "cyc_dx": _F32, "cyc_dy": _F32}
# Per-key (per segment start) fields.
_KEY_FIELDS = {"kxf": _F32, "kyf": _F32, "kind": np.int8, "direction": np.int8, "back": _F32,
               "amp": _F32, "per": _F32, "solver": np.int8,
               "bx0": _F32, "bx1": _F32, "bx2": _F32, "bx3": _F32,
               "by0": _F32, "by1": _F32, "by2": _F32, "by3": _F32,
               "ca": np.float64, "cb": np.float64, "ck": np.float64, "cp": np.float64,
               "cp3": np.float64, "cb2": np.float64, "ckh": np.float64}


@dataclass
class CurvePack:
    """Prepared arrays of one or many curves, laid end to end.

    Blender keeps keys and handles in float32 and evaluates in float32
    arithmetic (the cubic solve excepted); the pack holds the float32 images
    of the keys and handles so that evaluation can follow Blender step by step.

    Per curve, shape ``(n_curves,)``: ``key0`` (index of its first key),
    ``nkeys``; first / last key ``x0f, x1f, y0f, y1f``; extrapolation slopes
    ``lslope, rslope`` (0 = constant); cycle modes ``cyc_before, cyc_after``;
    period ``cyc_dx`` and change per cycle ``cyc_dy``.

    Per key, shape ``(n_keys,)``: ``kxf, kyf`` and, for the segment starting
    at that key (the last key of each curve starts an unused constant
    segment): ``kind``, easing ``direction``, ``back, amp, per``; for Bézier
    segments the corrected control points ``bez`` (n, 4, 2), the power-basis
    coefficients of x(t) ``bx0..bx3`` (``bx0`` is the start frame) and of
    y(t) ``by0..by3``, computed in float32 as Blender's ``findzero`` and
    ``berekeny``, the solver class ``solver`` and the double constants
    ``ca, cb, ck, cp, cp3`` of Blender's ``solve_cubic`` (see
    :func:`_cardano_constants`), plus ``cb2 = 2 c3`` and ``ckh = k/2`` for the
    sorted-frames kernel (power-of-two scalings: (c0/c3 + k)/2 = c0/cb2 + ckh
    to the bit).

    ``cache`` holds arrays derived once from the others (see :meth:`derived`).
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
    solver: np.ndarray
    bx0: np.ndarray
    bx1: np.ndarray
    bx2: np.ndarray
    bx3: np.ndarray
    by0: np.ndarray
    by1: np.ndarray
    by2: np.ndarray
    by3: np.ndarray
    ca: np.ndarray
    cb: np.ndarray
    ck: np.ndarray
    cp: np.ndarray
    cp3: np.ndarray
    cb2: np.ndarray
    ckh: np.ndarray
    bez: np.ndarray
    kinds_present: frozenset = field(default_factory=frozenset)
    any_cycles: bool = False
    cache: dict = field(default_factory=dict, repr=False, compare=False)

    @property
    def n_curves(self) -> int:
        return int(self.key0.shape[0])

    @classmethod
    def empty(cls, n_curves: int, n_keys: int) -> CurvePack:
        """A zero-filled pack of the given sizes."""
        arrays = {name: np.zeros(n_curves, dtype=dt) for name, dt in _CURVE_FIELDS.items()}
        arrays.update({name: np.zeros(n_keys, dtype=dt) for name, dt in _KEY_FIELDS.items()})
        arrays["bez"] = np.zeros((n_keys, 4, 2), dtype=_F32)
        return cls(**arrays)

    @staticmethod
    def key_field_names() -> list[str]:
        """Names of the per-key arrays (the per-segment data)."""
        return list(_KEY_FIELDS) + ["bez"]

    def derived(self, name: str):
        """Arrays derived from the pack once and reused by every evaluation."""
        if name not in self.cache:
            self.cache[name] = getattr(self, f"_derive_{name}")()
        return self.cache[name]

    def _derive_group_code(self):
        """Segment kind and easing direction in one number: kind * 4 + direction.

        Bézier segments (no direction) put their x(t) solver class there instead,
        so that each group needs one solver branch.
        """
        sub = np.where(self.kind == K_BEZIER, self.solver, self.direction)
        return self.kind.astype(np.int16) * 4 + sub

    def _derive_curve_of_key(self):
        return np.repeat(np.arange(self.n_curves), self.nkeys)

    def _derive_x0d(self):
        return self.x0f.astype(np.float64)

    def _derive_span(self):
        span = self.x1f.astype(np.float64) - self.derived("x0d")
        return np.where(span > 0, span, 1.0)

    def _derive_global_key_pos(self):
        ck = self.derived("curve_of_key")
        rel = self.kxf.astype(np.float64) - self.derived("x0d")[ck]
        return ck + 0.5 * rel / self.derived("span")[ck]

    def _derive_sorted_fast(self):
        """Per segment start: Bézier with a cubic x(t), the case of the sorted-frames kernel."""
        return (self.kind == K_BEZIER) & (self.solver == S_CUBIC)

    def _derive_one_root(self):
        """Per segment start: p^3 > 0, so d = q^2 + p^3 > 0 at every frame (one real root)."""
        return self.cp3 > 0.0

    def _derive_last_segment(self):
        return self.key0 + np.maximum(self.nkeys - 2, 0)

    def _derive_key_table(self):
        """(max keys, curves) table of key frames padded with +inf, or None if too sparse."""
        width = int(self.nkeys.max()) if self.n_curves else 0
        if not self.n_curves or width * self.n_curves > 4 * max(self.kxf.shape[0], 1):
            return None
        table = np.full((width, self.n_curves), np.inf, dtype=_F32)
        ck = self.derived("curve_of_key")
        table[np.arange(self.kxf.shape[0]) - self.key0[ck], ck] = self.kxf
        return table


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
    """Power-basis coefficients (c0, c1, c2, c3) with Blender's float32 operation order."""
    three = _F32(3.0)
    two = _F32(2.0)
    return q0, three * (q1 - q0), three * ((q0 - two * q1) + q2), (q3 - q0) + three * (q1 - q2)


def prepare_curves(curves) -> CurvePack:
    """Prepare updated curves into one CurvePack, vectorized over all their keys.

    Parameters
    ----------
    curves : sequence of FCurve
        Curves whose keys are sorted, merged and have recalculated handles
        (after ``update()``).

    Returns
    -------
    CurvePack
    """
    nkeys = np.array([len(fc.keys) for fc in curves], dtype=np.int64)
    total = int(nkeys.sum())
    pack = CurvePack.empty(len(curves), total)
    if not curves:
        return pack
    pack.nkeys[:] = nkeys
    pack.key0[:] = np.concatenate([[0], np.cumsum(nkeys)[:-1]])
    if total == 0:
        return pack
    keys = [k for fc in curves for k in fc.keys]

    def column(get) -> np.ndarray:
        return np.fromiter(map(get, keys), dtype=np.float64, count=total)

    kxf = column(_FRAME).astype(_F32)
    kyf = column(_VALUE).astype(_F32)
    hl = _points([k.handle_left for k in keys]).astype(_F32)
    hr = _points([k.handle_right for k in keys]).astype(_F32)
    interpolations = list(map(_INTERPOLATION, keys))
    raw_kind = np.fromiter(map(_KIND.__getitem__, interpolations), dtype=np.int8, count=total)
    pack.kxf[:] = kxf
    pack.kyf[:] = kyf
    pack.back[:] = column(_BACK)
    # Blender's RNA stores amplitude with a minimum of 0: a negative one acts as 0
    pack.amp[:] = np.maximum(column(_AMPLITUDE), 0.0)
    pack.per[:] = column(_PERIOD)
    for i in np.nonzero(raw_kind >= K_EASE0)[0].tolist():  # easing keys only
        pack.direction[i] = _easing.resolve_easing(interpolations[i], keys[i].easing)

    has = nkeys > 0
    first = pack.key0[has]
    last = first + nkeys[has] - 1
    is_last = np.zeros(total, dtype=bool)
    is_last[last] = True
    kind = raw_kind.copy()
    kind[is_last] = K_CONST  # the last key of a curve starts no segment

    bz = np.nonzero((kind == K_BEZIER) & ~is_last)[0]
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
        xs = _bezier_poly(v1[:, 0], v2c[:, 0], v3c[:, 0], v4[:, 0])
        ys = _bezier_poly(v1[:, 1], v2c[:, 1], v3c[:, 1], v4[:, 1])
        for j in range(4):
            getattr(pack, f"bx{j}")[bz] = xs[j]
            getattr(pack, f"by{j}")[bz] = ys[j]
        (pack.solver[bz], pack.ca[bz], pack.cb[bz], pack.ck[bz], pack.cp[bz],
         pack.cp3[bz]) = _cardano_constants(xs[1], xs[2], xs[3])
        pack.cb2[bz] = 2.0 * pack.cb[bz]
        pack.ckh[bz] = 0.5 * pack.ck[bz]
    pack.kind[:] = kind

    pack.x0f[has], pack.x1f[has] = kxf[first], kxf[last]
    pack.y0f[has], pack.y1f[has] = kyf[first], kyf[last]
    constant = np.array([fc.extrapolation == "constant" for fc in curves])[has]
    single = nkeys[has] == 1
    pack.lslope[has] = _extrapolation_slope(raw_kind[first], constant, single, kxf, kyf,
                                            first, np.minimum(first + 1, last), hl[first])
    pack.rslope[has] = _extrapolation_slope(raw_kind[last], constant, single, kxf, kyf,
                                            last, np.maximum(last - 1, first), hr[last])
    cycles = [fc.cycles or {} for fc in curves]
    pack.cyc_before[:] = [_CYCLE[c.get("before", "none")] for c in cycles]
    pack.cyc_after[:] = [_CYCLE[c.get("after", "none")] for c in cycles]
    pack.cyc_dx[has] = pack.x1f[has] - pack.x0f[has]
    pack.cyc_dy[has] = pack.y1f[has] - pack.y0f[has]
    pack.kinds_present = frozenset(int(k) for k in np.unique(kind[~is_last]))
    pack.any_cycles = bool(pack.cyc_before.any() or pack.cyc_after.any())
    return pack


def _extrapolation_slope(ipo, constant, single, kxf, kyf, end, neighbour, handle):
    """float32 slope continuing each curve past one end (0 = flat), vectorized over curves.

    Constant extrapolation or a constant end key: flat.  A linear end key:
    the line through the neighbouring key.  Bézier and every easing: the
    end key's outer handle, as stored (not the evaluation-time correction).
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        dx_lin = kxf[neighbour] - kxf[end]
        lin = np.where(dx_lin != 0, (kyf[neighbour] - kyf[end]) / dx_lin, _F32(0.0))
        dx_h = kxf[end] - handle[:, 0]
        hand = np.where(dx_h != 0, (kyf[end] - handle[:, 1]) / dx_h, _F32(0.0))
    slope = np.where(ipo == K_LINEAR, np.where(single, _F32(0.0), lin), hand)
    return np.where(constant | (ipo == K_CONST), _F32(0.0), slope).astype(_F32)


def _cardano_constants(c1, c2, c3):
    """Per-segment parts of Blender's ``solve_cubic`` that do not depend on the frame.

    In double from the float32 coefficients, as Blender: a = (c2/c3)/3,
    b = c1/c3, p = b/3 - a², k = 2a³ - ab; per sample q = (k + c0/c3)/2 and
    d = q² + p³.  ``cb`` holds c3.  Segments with c3 == 0 use Blender's
    quadratic (c2 != 0) or linear branch.
    """
    c1 = c1.astype(np.float64)
    c2 = c2.astype(np.float64)
    c3 = c3.astype(np.float64)
    m = c1.shape[0]
    cub = c3 != 0.0
    safe3 = np.where(cub, c3, 1.0)
    a = c2 / safe3 / 3.0
    b = c1 / safe3
    p = b / 3.0 - a * a
    k = 2.0 * a * a * a - a * b
    solver = np.where(cub, S_CUBIC, np.where(c2 != 0.0, S_QUADRATIC, S_LINEAR)).astype(np.int8)
    zero = np.zeros(m)
    return (solver, np.where(cub, a, zero), np.where(cub, c3, zero), np.where(cub, k, zero),
            np.where(cub, p, zero), np.where(cub, p * p * p, zero))


# --------------------------------------------------------------------------
# the evaluation kernel (shared by FCurve and TrackSet)
# --------------------------------------------------------------------------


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


class _Repeat:
    """Per-sample values for sorted samples: segment ``k0 + i`` repeated ``counts[i]`` times."""

    def __init__(self, pack, k0, k1, counts):
        self.pack = pack
        self.k0 = k0
        self.k1 = k1
        self.counts = counts

    def __call__(self, name):
        return np.repeat(getattr(self.pack, name)[self.k0:self.k1], self.counts)

    def subset(self, m):
        s = np.repeat(np.arange(self.k0, self.k1), self.counts)[m]
        return _Take(self.pack, s)


def _solve_bezier_t(get, solver, t32):
    """Parameter of Bézier segments where x(t) = frame, as Blender's ``solve_cubic``.

    Closed-form roots in double from float32 coefficients: Cardano's formula
    or the trigonometric form for cubics, the quadratic formula, a division;
    the first root whose float32 lies in [-1e-10, 1.000001], in Blender's order.

    Parameters
    ----------
    get : _Take or _Repeat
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


_CHUNK = 1 << 15  # samples per pass of the sorted path: the temporaries stay in cache


@_quiet
def evaluate_sorted(pack: CurvePack, frames: np.ndarray) -> np.ndarray:
    """Values of a one-curve pack without cycles at sorted frames, same result as evaluate_pack.

    Sortedness turns the searches around: the extrapolated samples are a
    prefix and a suffix, each segment's samples a contiguous run, so the
    per-segment constants are repeated rather than gathered, and the work
    goes in cache-sized chunks through preallocated buffers.

    Parameters
    ----------
    pack : CurvePack
        One curve with keys and no cycle modes.
    frames : ndarray of float, shape (m,)
        Non-decreasing frames.

    Returns
    -------
    ndarray of float64, shape (m,)
    """
    t32 = frames.astype(_F32)  # rounding keeps the order
    out = np.empty(t32.shape, dtype=np.float64)
    x0f, x1f = pack.x0f[0], pack.x1f[0]
    i_left = int(np.searchsorted(t32, x0f, side="right"))
    i_right = max(int(np.searchsorted(t32, x1f, side="left")), i_left)
    out[:i_left] = pack.y0f[0] - pack.lslope[0] * (x0f - t32[:i_left])
    out[i_right:] = pack.y1f[0] - pack.rslope[0] * (x1f - t32[i_right:])
    inner = t32[i_left:i_right]
    if inner.size:
        starts = np.searchsorted(inner, pack.kxf, side="left")  # first sample of each segment
        starts[0] = 0
        n_seg = pack.kxf.shape[0] - 1
        fast = pack.derived("sorted_fast")
        res = out[i_left:i_right]
        kernel = _CardanoKernel(min(_CHUNK, inner.size))
        seg_starts = starts[:n_seg]
        for a in range(0, inner.size, _CHUNK):
            b = min(a + _CHUNK, inner.size)
            k0 = int(np.searchsorted(seg_starts, a, side="right")) - 1
            k1 = int(np.searchsorted(seg_starts, b - 1, side="right"))
            counts = np.diff(np.concatenate([[a], np.clip(starts[k0 + 1:k1], a, b), [b]]))
            tc = inner[a:b]
            fast_run = fast[k0:k1]
            if fast_run.all():
                rest = kernel.run(pack, k0, k1, counts, tc, res[a:b])
            elif counts[fast_run].sum() * 2 > b - a:  # mostly cubic Bézier: kernel, then the rest
                rest = kernel.run(pack, k0, k1, counts, tc, res[a:b],
                                  np.repeat(~fast_run, counts))
            else:
                rest = slice(None)
            if rest is not None:  # samples of other kinds or branches: the general path
                seg = np.repeat(np.arange(k0, k1), counts)[rest]
                res[a:b][rest] = _evaluate_inner(pack, seg, tc[rest], False)
        _snap_sorted(pack, inner, res)
    return out


class _CardanoKernel:
    """Bézier samples of cubic-class segments, sorted, through reused buffers.

    The arithmetic of :func:`_cubic_roots` (one-real-root branch) and
    :func:`_bezier_value`, operation for operation, so the bits are those of
    the general path; the per-segment constants are repeated over each
    segment's run of samples instead of gathered, and the temporaries live in
    buffers allocated once per evaluation.
    """

    def __init__(self, size):
        self._f64 = [np.empty(size) for _ in range(3)]
        self._f32 = [np.empty(size, dtype=_F32) for _ in range(3)]

    def run(self, pack, k0, k1, counts, t32, out, skip=None):
        """Samples of segments ``k0 .. k1-1`` (``counts`` each) at ``t32`` into ``out``.

        Returns None when every sample is done, else a boolean mask of the
        samples left for the general path: those in ``skip`` and those that
        need another branch of the solve (no single real root, or a root
        outside Blender's window).
        """
        m = t32.shape[0]
        q, d, r = (buf[:m] for buf in self._f64)
        c0, t, tt = (buf[:m] for buf in self._f32)

        def rep(name):
            return np.repeat(getattr(pack, name)[k0:k1], counts)

        np.subtract(rep("bx0"), t32, out=c0)  # float32, as Blender's findzero
        np.copyto(q, c0)
        q /= rep("cb2")
        q += rep("ckh")
        np.multiply(q, q, out=d)
        d += rep("cp3")
        rest = skip
        # p^3 > 0 makes d > 0 for every sample (x(t) increasing everywhere); else a
        # reduction first, the mask only when needed
        if not (pack.derived("one_root")[k0:k1].all() or d.min() > 0.0):
            other = ~(d > 0.0)
            rest = other if rest is None else rest | other
            d[other] = 1.0  # any single-root value; those samples are redone
        np.sqrt(d, out=d)
        np.subtract(d, q, out=r)
        np.cbrt(r, out=r)
        d += q
        np.cbrt(d, out=d)
        r -= d
        r -= rep("ca")
        np.copyto(t, r, casting="same_kind")
        lo, hi = _F32(_ROOT_LO), _F32(_ROOT_HI)
        if not (t.min() >= lo and t.max() <= hi):
            other = ~((t >= lo) & (t <= hi))
            rest = other if rest is None else rest | other
        # berekeny in float32: ((t b1 + b0) + t^2 b2) + t^3 b3
        v = c0
        np.multiply(t, t, out=tt)
        np.multiply(t, rep("by1"), out=v)
        v += rep("by0")
        t *= tt
        tt *= rep("by2")
        v += tt
        t *= rep("by3")
        np.add(v, t, out=out)  # the float32 sum, stored as float64
        return rest


def _snap_sorted(pack, t32, res):
    """Key snapping for sorted samples: each key's samples within 1e-4 frames are one run."""
    kx = pack.kxf
    wide = _F32(2.0) * _EXACT_THRESHOLD  # a generous window, then Blender's exact test
    lo = np.searchsorted(t32, kx - wide, side="left")
    hi = np.searchsorted(t32, kx + wide, side="right")
    n = hi - lo
    total = int(n.sum())
    if total == 0:
        return
    key = np.repeat(np.arange(kx.shape[0]), n)
    idx = np.arange(total) - np.repeat(np.cumsum(n) - n, n) + np.repeat(lo, n)
    near = np.abs(t32[idx] - pack.kxf[key]) <= _EXACT_THRESHOLD  # Blender's float32 test
    res[idx[near]] = pack.kyf[key[near]]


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
            get = _Take(pack, sm)
            tb, found = _solve_bezier_t(get, pack.solver[sm], tm)
            if derivative:
                res[m] = _bezier_slope(pack, sm, tb)
            elif found.all():
                res[m] = _bezier_value(get, tb)
            else:  # Blender returns 0 where it finds no root
                res[m] = np.where(found, _bezier_value(get, tb), _F32(0.0))
        else:
            name = _easing.EASING_TYPES[k - K_EASE0]
            time = tm - pack.kxf[sm]
            if derivative:
                res[m] = _ease_derivative(pack, sm, time, name, direction)
            else:
                res[m] = _ease(pack, sm, time, name, direction, _F32)
    if not derivative:
        _snap_to_keys(pack, s, t32, res)
    return res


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

        Writes the recalculated handles into the keys (Blender's float32
        values) and marks the evaluation arrays for rebuilding, which happens
        once, on the next evaluation (or for many curves at once in a
        :class:`spline.batch.TrackSet`).

        Raises
        ------
        ValueError
            For an unknown setting or key field, naming it.
        """
        self._check_settings()
        _check_keys(self.keys)
        keys = _sort_by_stored_frame(self.keys)
        n = len(keys)
        by_arrays = n > _SMALL_CURVE
        if by_arrays:
            frames = np.fromiter(map(_FRAME, keys), dtype=np.float64, count=n)
            hl, hr = _swap_and_clamp(keys, frames)
            f32 = frames.astype(_F32)
            close = (f32[1:] - f32[:-1]) <= _MERGE_THRESHOLD
            if close.any():
                # near-duplicate keys (a dragged key passing over another): only the
                # runs of close keys go through the key-by-key merge
                keys, frames, hl, hr = _merge_close_runs(keys, frames, hl, hr, close)
                n = len(keys)
        else:
            # short curves: cheaper in Python than in numpy calls
            keys = _merge_duplicates(_clamp_handles(keys))
            n = len(keys)
            frames = list(map(_FRAME, keys))
            hl = [k.handle_left for k in keys]
            hr = [k.handle_right for k in keys]
        self.keys[:] = keys
        if n >= 2:
            new_l, new_r = recalc_handles(
                frames, list(map(_VALUE, keys)), hl, hr,
                [HANDLE_TYPES[t] for t in map(_LEFT_TYPE, keys)],
                [HANDLE_TYPES[t] for t in map(_RIGHT_TYPE, keys)],
                list(map(_SELECT_LEFT, keys)),
                extrapolation=self.extrapolation, cyclic=self.is_cyclic(),
                smoothing=self.auto_smoothing)
            if by_arrays:
                kept_l, kept_r = _keep_if_same(hl, new_l), _keep_if_same(hr, new_r)
                lefts = zip(kept_l[:, 0].tolist(), kept_l[:, 1].tolist(), strict=True)
                rights = zip(kept_r[:, 0].tolist(), kept_r[:, 1].tolist(), strict=True)
            else:
                lefts = map(_keep_point_if_same, hl, new_l.tolist())
                rights = map(_keep_point_if_same, hr, new_r.tolist())
            for k, left, right in zip(keys, lefts, rights, strict=True):
                k.handle_left = left
                k.handle_right = right
        elif by_arrays:  # merged down to one key: it keeps its clamped handles
            _write_handles(keys, hl, hr)
        # the evaluation arrays are rebuilt on first use (TrackSet packs many at once)
        self._pack = None
        self._signature = self._settings_signature()

    def is_stale(self) -> bool:
        """True when the settings changed since the last update() (or there was none)."""
        return self._signature != self._settings_signature()

    def _prepared(self) -> CurvePack:
        if self.is_stale():
            self.update()
        if self._pack is None:
            self._pack = prepare_curves([self])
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
        kx = pack.kxf
        last_seg = max(kx.shape[0] - 2, 0)

        def search(_cc, t32):
            s = np.searchsorted(kx, t32, side="right") - 1
            return np.clip(s, 0, last_seg)

        if (not derivative and not pack.any_cycles and flat.shape[0] >= 4096
                and pack.nkeys[0] > 0 and bool(np.all(flat[1:] >= flat[:-1]))):
            return evaluate_sorted(pack, flat).reshape(arr.shape)
        c = np.zeros(flat.shape[0], dtype=np.intp)
        out = evaluate_pack(pack, c, flat, derivative=derivative, search=search)
        return out.reshape(arr.shape)

    def handles(self) -> np.ndarray:
        """Handles after recalculation, shape (n_keys, 2, 2): [[lx, ly], [rx, ry]] per key."""
        if self.is_stale():
            self.update()
        n = len(self.keys)
        out = np.empty((n, 2, 2))
        if n:
            out[:, 0] = _points([k.handle_left for k in self.keys])
            out[:, 1] = _points([k.handle_right for k in self.keys])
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


_FRAME = attrgetter("frame")
_VALUE = attrgetter("value")
_INTERPOLATION = attrgetter("interpolation")
_BACK = attrgetter("back")
_AMPLITUDE = attrgetter("amplitude")
_PERIOD = attrgetter("period")
_LEFT_TYPE = attrgetter("handle_left_type")
_RIGHT_TYPE = attrgetter("handle_right_type")
_SELECT_LEFT = attrgetter("select_left_handle")
_CHOICES = attrgetter("interpolation", "easing", "handle_left_type", "handle_right_type")


def _check_keys(keys: list[Key]) -> None:
    """Raise ValueError naming the first key field with an unknown choice."""
    allowed = (_KIND, _easing.EASING_MODES, HANDLE_TYPES, HANDLE_TYPES)
    try:
        combos = set(map(_CHOICES, keys))  # the distinct choices: few, whatever the length
    except TypeError:  # an unhashable value: the loop below names it
        combos = {None}
    if None not in combos and all(all(v in ok for v, ok in zip(combo, allowed, strict=True))
                                  for combo in combos):
        return
    for i, k in enumerate(keys):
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


def _keep_if_same(old: np.ndarray, new: np.ndarray) -> np.ndarray:
    """Keep the stored handles (n, 2) where recalculation reproduces them to rounding.

    Recalculation is idempotent up to the last bit or so (aligned handles are
    re-rotated by a length ratio); keeping the stored bits makes
    load -> save -> load exactly lossless.
    """
    same = (np.abs(old - new) <= 1e-12 * (1.0 + np.abs(new))).all(axis=1)
    return np.where(same[:, None], old, new)


def _points(points: list) -> np.ndarray:
    """(n, 2) float64 array of (frame, value) pairs."""
    flat = np.fromiter(chain.from_iterable(points), dtype=np.float64)
    if flat.shape[0] != 2 * len(points):  # some point is not a pair: let numpy say which
        return np.array(points, dtype=np.float64).reshape(len(points), 2)
    return flat.reshape(-1, 2)


def _keep_point_if_same(old: tuple, new: list) -> tuple:
    """:func:`_keep_if_same` for one point, in plain Python: cheaper for short curves."""
    nx, ny = new
    ox, oy = old
    if abs(ox - nx) <= 1e-12 * (1.0 + abs(nx)) and abs(oy - ny) <= 1e-12 * (1.0 + abs(ny)):
        return old
    return (nx, ny)


def _swap_and_clamp(keys: list[Key], frames: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The handle part of :func:`_clamp_handles` for sorted keys, as (n, 2) arrays.

    A key without a handle gets a flat one a frame away; handles on the wrong
    side of their key are swapped when both are, else moved onto the key.
    """
    hl = [k.handle_left for k in keys]
    hr = [k.handle_right for k in keys]
    if None in hl or None in hr:
        for i, k in enumerate(keys):
            if hl[i] is None:
                hl[i] = (k.frame - 1.0, k.value)
            if hr[i] is None:
                hr[i] = (k.frame + 1.0, k.value)
    left = _points(hl)
    right = _points(hr)
    # Blender compares the float32 values it stores
    f32 = frames.astype(_F32)
    late_left = left[:, 0].astype(_F32) > f32
    early_right = right[:, 0].astype(_F32) < f32
    swap = late_left & early_right
    if swap.any():
        left[swap], right[swap] = right[swap], left[swap].copy()
    keep = ~swap
    left[:, 0] = np.where(keep & late_left, frames, left[:, 0])
    right[:, 0] = np.where(keep & early_right, frames, right[:, 0])
    return left, right


def _write_handles(keys: list[Key], hl: np.ndarray, hr: np.ndarray) -> None:
    """Store (n, 2) handle rows into the keys as float tuples."""
    lefts = zip(hl[:, 0].tolist(), hl[:, 1].tolist(), strict=True)
    rights = zip(hr[:, 0].tolist(), hr[:, 1].tolist(), strict=True)
    for k, left, right in zip(keys, lefts, rights, strict=True):
        k.handle_left = left
        k.handle_right = right


def _merge_close_runs(keys: list[Key], frames: np.ndarray, hl: np.ndarray, hr: np.ndarray,
                      close: np.ndarray):
    """:func:`_merge_duplicates` on sorted keys with clamped handles, run by run.

    ``close`` (n - 1,) marks keys within the merge threshold of the key before.
    A merge only moves the surviving key back onto the earlier frame, so a key
    farther than the threshold from its predecessor always starts a new run:
    the runs merge independently, and keys outside them are left as they are.
    The keys of the runs get their clamped handles, as the key-by-key path does.

    Returns
    -------
    keys, frames (m,), hl (m, 2), hr (m, 2) : the surviving keys and their rows.
    """
    n = len(keys)
    in_run = np.zeros(n, dtype=bool)
    in_run[1:] |= close
    in_run[:-1] |= close
    members = np.nonzero(in_run)[0]
    _write_handles([keys[i] for i in members.tolist()], hl[members], hr[members])
    keep = np.ones(n, dtype=bool)
    frames, hl, hr = frames.copy(), hl.copy(), hr.copy()
    run: list[int] = []
    for i in members.tolist() + [n]:
        if run and (i == n or not close[i - 1]):
            survivors = {id(k) for k in _merge_duplicates([keys[j] for j in run])}
            for j in run:
                k = keys[j]
                if id(k) in survivors:
                    frames[j] = k.frame
                    hl[j] = k.handle_left
                    hr[j] = k.handle_right
                else:
                    keep[j] = False
            run = []
        run.append(i)
    index = np.nonzero(keep)[0]
    return [keys[i] for i in index.tolist()], frames[index], hl[index], hr[index]


def _sort_by_stored_frame(keys: list[Key]) -> list[Key]:
    """Blender's sort_time_fcurve order: stable by the float32 frame Blender stores.

    Keys whose frames differ only below float32 precision keep their input order.
    """
    stored = np.fromiter(map(_FRAME, keys), dtype=np.float64, count=len(keys)).astype(_F32)
    return [keys[i] for i in np.argsort(stored, kind="stable").tolist()]


def _clamp_handles(keys: list[Key]) -> list[Key]:
    """The rest of sort_time_fcurve on sorted keys: swap or clamp each key's handles.

    The comparisons use float32 values, as Blender's stored numbers are.
    """
    for k in keys:
        x = _F32(k.frame)
        hl = k.handle_left if k.handle_left is not None else (k.frame - 1.0, k.value)
        hr = k.handle_right if k.handle_right is not None else (k.frame + 1.0, k.value)
        late_left, early_right = _F32(hl[0]) > x, _F32(hr[0]) < x
        if late_left and early_right:
            hl, hr = hr, hl
        else:
            if late_left:
                hl = (k.frame, hl[1])
            if early_right:
                hr = (k.frame, hr[1])
        k.handle_left = (float(hl[0]), float(hl[1]))
        k.handle_right = (float(hr[0]), float(hr[1]))
    return keys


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
            x = float(_F32(k.frame))
            if math.floor(x) != x:
                # BKE_fcurve_keyframe_move_time_with_handles, in Blender's float32
                delta = _F32(_F32(prev.frame) - _F32(k.frame))
                k.frame = prev.frame
                k.handle_left = (float(_F32(k.handle_left[0]) + delta), k.handle_left[1])
                k.handle_right = (float(_F32(k.handle_right[0]) + delta), k.handle_right[1])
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


__all__ = ["Key", "FCurve", "CurvePack", "evaluate", "evaluate_pack", "prepare_curves",
           "INTERPOLATIONS", "EXTRAPOLATIONS", "CYCLE_MODES", "SMOOTHING_MODES"]
