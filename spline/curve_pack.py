"""Curves prepared for evaluation: :class:`CurvePack` and :func:`prepare_curves`.

Updated keys (see :mod:`spline.fcurve_update`) are turned once into flat
per-curve and per-segment arrays, the float32 images of Blender's stored keys
and handles plus every per-segment constant the kernels need: segment kind,
easing direction, corrected Bézier control points and their power-basis
coefficients, the frame-independent parts of Blender's cubic solve,
extrapolation slopes and cycle modes.  One pack holds one curve
(:meth:`spline.fcurve.FCurve.evaluate`) or many laid end to end
(:class:`spline.batch.TrackSet`); :mod:`spline.fcurve_kernels` evaluates it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import chain
from operator import attrgetter

import numpy as np

from . import easing as _easing
from .vocabulary import CYCLE_MODES, EASING_TYPES, cycle_modes

# Segment kinds in the packed arrays; easing kinds follow from EASE0 on.
K_CONST, K_LINEAR, K_BEZIER, K_EASE0 = 0, 1, 2, 3
_KIND = {"constant": K_CONST, "linear": K_LINEAR, "bezier": K_BEZIER}
_KIND.update({name: K_EASE0 + i for i, name in enumerate(EASING_TYPES)})
# Cycle mode codes, in the order of CYCLE_MODES.
_CYCLE = {name: i for i, name in enumerate(CYCLE_MODES)}
C_NONE, C_REPEAT, C_OFFSET, C_MIRROR = range(len(CYCLE_MODES))

# Bézier x(t) solver classes per segment.
S_CUBIC, S_QUADRATIC, S_LINEAR = 0, 1, 2

_F32 = np.float32
_FLT_EPSILON = float(np.finfo(np.float32).eps)

_FRAME = attrgetter("frame")
_VALUE = attrgetter("value")
_INTERPOLATION = attrgetter("interpolation")
_BACK = attrgetter("back")
_AMPLITUDE = attrgetter("amplitude")
_PERIOD = attrgetter("period")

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

    @staticmethod
    def curve_field_names() -> list[str]:
        """Names of the per-curve arrays."""
        return list(_CURVE_FIELDS)

    def refresh_summary(self) -> None:
        """Recompute ``kinds_present`` and ``any_cycles`` from the arrays.

        ``kinds_present`` holds the kinds of the segments in use: each
        curve's last key starts none.  Call after writing into the arrays
        (``cache`` is the caller's to clear).
        """
        starts = np.ones(self.kind.shape[0], dtype=bool)
        ends = self.key0 + self.nkeys - 1
        starts[ends[self.nkeys > 0]] = False
        self.kinds_present = frozenset(np.unique(self.kind[starts]).tolist())
        self.any_cycles = bool(self.cyc_before.any() or self.cyc_after.any())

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
    # a cycles dict's missing side takes the vocabulary's default, as in the document
    modes = [cycle_modes(fc.cycles) for fc in curves]
    pack.cyc_before[:] = [_CYCLE[before] for before, _ in modes]
    pack.cyc_after[:] = [_CYCLE[after] for _, after in modes]
    pack.cyc_dx[has] = pack.x1f[has] - pack.x0f[has]
    pack.cyc_dy[has] = pack.y1f[has] - pack.y0f[has]
    pack.refresh_summary()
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


def _points(points: list) -> np.ndarray:
    """(n, 2) float64 array of (frame, value) pairs."""
    flat = np.fromiter(chain.from_iterable(points), dtype=np.float64)
    if flat.shape[0] != 2 * len(points):  # some point is not a pair: let numpy say which
        return np.array(points, dtype=np.float64).reshape(len(points), 2)
    return flat.reshape(-1, 2)
