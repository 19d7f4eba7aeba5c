"""Blender's F-curve handle recalculation (``BKE_fcurve_handles_recalc``).

Works on sorted, de-duplicated keys (see :meth:`spline.fcurve.FCurve.update`
for the sort / swap / merge steps) and returns the recalculated handles.  Two
auto-smoothing modes:

``none``
    Blender's legacy rule: auto handles point along the mean of the two secant
    slopes and span ``l / 2.5614`` of their own interval (lengths first capped
    to 5x the other side); auto-clamped handles are flattened at extrema and
    kept from overshooting their neighbour.
``cont_accel``
    Auto handles span exactly 1/3 of each interval and their heights come from
    a global tridiagonal solve for continuous acceleration
    (``bezier_handle_calc_smooth_fcurve`` in Blender's ``curve.cc``), with
    bounds for auto-clamped keys.

The update runs key by key, first to last, in Blender's order: time clamp,
auto / auto-clamped, vector, aligned, end-key flattening; then the cyclic
symmetric flattening and the ``cont_accel`` pass.

Blender does all of this in float32 arithmetic and the results show it
(aligned handles next to a tiny handle, steep keys a hundredth of a frame
apart), so the arithmetic here is float32 too, operation for operation; only
the tridiagonal solve runs in double, as Blender's does.  The per-key rules
run on float32 arrays over all keys at once (the editor recalculates a long
curve on every mouse move); the ``cont_accel`` solve is a scalar pass over
the runs of free auto keys.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

# Blender's HD_* codes.
FREE, AUTO, VECTOR, ALIGNED, AUTO_CLAMPED = 0, 1, 2, 3, 4
HANDLE_TYPES = {"free": FREE, "auto": AUTO, "vector": VECTOR, "aligned": ALIGNED,
                "auto_clamped": AUTO_CLAMPED}
_AUTOS = (AUTO, AUTO_CLAMPED)

_F32 = np.float32
_ZERO = _F32(0.0)
_ONE = _F32(1.0)
_TWO = _F32(2.0)
_THIRD = _F32(1.0 / 3.0)
_LEGACY_LEN = _F32(2.5614)  # Blender's length factor of legacy auto handles
_CONT_LEN = (_F32(6.0) / _LEGACY_LEN) * _LEGACY_LEN  # makes cont_accel handles 1/3 long
_FIVE = _F32(5.0)
_ALIGN_EPS = _F32(1e-5)
_FLT_MAX = _F32(np.finfo(np.float32).max)
# Up to this many keys the key-by-key loop beats ~100 numpy calls on tiny arrays.
_SCALAR_MAX_KEYS = 16


def time_clamp_bounds(x: float) -> tuple[float, float]:
    """Latest allowed left-handle x and earliest right-handle x for a key at ``x``.

    Blender 5.0 keeps each handle at least one float32 step beyond 0.001 frames
    from its key: ``nextafterf(f32(x - 0.001), -inf)`` and
    ``nextafterf(f32(x + 0.001), +inf)``.
    """
    xf = _F32(x)
    lo = np.nextafter(xf - _F32(0.001), _F32(-np.inf))
    hi = np.nextafter(xf + _F32(0.001), _F32(np.inf))
    return float(lo), float(hi)


def _is_autoh(h1: int, h2: int) -> bool:
    return h1 in _AUTOS and h2 in _AUTOS


def _length(kx, ky, px, py):
    """float32 Euclidean distance, as Blender's len_v3v3."""
    dx = kx - px
    dy = ky - py
    return np.sqrt(dx * dx + dy * dy)


def recalc_handles(
    x: Sequence[float],
    y: Sequence[float],
    left: Sequence[Sequence[float]],
    right: Sequence[Sequence[float]],
    h1: Sequence[int],
    h2: Sequence[int],
    select_left: Sequence[bool] | None = None,
    *,
    extrapolation: str = "constant",
    cyclic: bool = False,
    smoothing: str = "none",
    method: str = "auto",
) -> tuple[np.ndarray, np.ndarray]:
    """Recalculate the handles of sorted, de-duplicated keys as Blender does.

    Parameters
    ----------
    x, y : array_like of float, shape (n,)
        Key frames (strictly increasing) and values.
    left, right : array_like, shape (n, 2)
        Current handles, absolute ``(frame, value)``, already swapped/clamped
        by the sort step.
    h1, h2 : array_like of int, shape (n,)
        Left / right handle types (``HANDLE_TYPES`` codes).
    select_left : array_like of bool, shape (n,), optional
        Selection of the left handle: Blender's tie-break for aligned+aligned.
    extrapolation : {"constant", "linear"}
        The curve's extrapolation (constant flattens fully-auto end keys).
    cyclic : bool
        True when the curve cycles with repeat / repeat-offset on both sides
        (Blender's ``BKE_fcurve_is_cyclic``); end keys then see wrapped
        neighbours, provided both ends are fully auto.
    smoothing : {"none", "cont_accel"}
        Auto-smoothing mode.
    method : {"auto", "array", "scalar"}
        The per-key rules on float32 arrays over all keys, or key by key on
        float32 scalars (Blender's loop as written; cheaper below
        ``_SCALAR_MAX_KEYS`` keys, where numpy's per-call cost dominates).
        Both give the same bits.

    Returns
    -------
    left, right : numpy.ndarray of float64, shape (n, 2)
        Recalculated handles (float32 values, as Blender stores them).
    """
    n = len(x)
    if method == "auto":
        method = "scalar" if n <= _SCALAR_MAX_KEYS else "array"
    if method not in ("array", "scalar"):
        raise ValueError(f"method: {method!r} is not one of auto, array, scalar")
    smooth = smoothing != "none"
    if method == "array" and n >= 2:
        L = np.array(left, dtype=np.float64).reshape(n, 2).astype(_F32)
        R = np.array(right, dtype=np.float64).reshape(n, 2).astype(_F32)
        X = np.asarray(x, dtype=np.float64).astype(_F32)
        Y = np.asarray(y, dtype=np.float64).astype(_F32)
        H1 = np.asarray(h1, dtype=np.int8)
        H2 = np.asarray(h2, dtype=np.int8)
        sel = (np.asarray(select_left, dtype=bool) if select_left is not None
               else np.zeros(n, dtype=bool))
        with np.errstate(all="ignore"):
            locked, cycle = _recalc(X, Y, L, R, H1, H2, sel, extrapolation, cyclic, smooth)
        if not smooth:
            return L.astype(np.float64), R.astype(np.float64)
        # float32 scalars in lists for the smoothing pass
        Xs, Ys, Ls, Rs = list(X), list(Y), [list(p) for p in L], [list(p) for p in R]
        H1s, H2s, locked = H1.tolist(), H2.tolist(), locked.tolist()
    else:
        Ls = [[_F32(p[0]), _F32(p[1])] for p in left]
        Rs = [[_F32(p[0]), _F32(p[1])] for p in right]
        if n >= 2:
            Xs = [_F32(v) for v in x]
            Ys = [_F32(v) for v in y]
            H1s = [int(v) for v in h1]
            H2s = [int(v) for v in h2]
            sel = [bool(v) for v in select_left] if select_left is not None else [False] * n
            with np.errstate(all="ignore"):
                locked, cycle = _recalc_scalar(Xs, Ys, Ls, Rs, H1s, H2s, sel, extrapolation,
                                               cyclic, smooth)
    if smooth and n >= 2:
        # the smoothing pass is a global solve with a few scalar loops
        with np.errstate(all="ignore"):
            _smooth_fcurve(Xs, Ys, Ls, Rs, H1s, H2s, locked, cycle)
    return (np.array(Ls, dtype=_F32).reshape(n, 2).astype(np.float64),
            np.array(Rs, dtype=_F32).reshape(n, 2).astype(np.float64))


def _recalc(X, Y, L, R, H1, H2, sel, extrapolation, cyclic, smooth):
    """Steps 1-6 of Blender's key loop for every key at once; updates L, R in place.

    Blender runs the keys first to last, but a key's handles depend only on
    its own handles and the neighbouring *keys* (never on a neighbour's
    handles), so all keys are computed together in float32 arrays with the
    same operation order.  Returns Blender's per-key 'locked' flags and
    whether the curve is treated as cyclic.
    """
    n = X.shape[0]
    auto1 = (H1 == AUTO) | (H1 == AUTO_CLAMPED)
    auto2 = (H2 == AUTO) | (H2 == AUTO_CLAMPED)
    autoh = auto1 & auto2
    cycle = bool(cyclic) and bool(autoh[0]) and bool(autoh[-1])

    # 1. time clamp (every handle type), see time_clamp_bounds
    lows = np.nextafter(X - _F32(0.001), _F32(-np.inf))
    highs = np.nextafter(X + _F32(0.001), _F32(np.inf))
    lx = np.where(L[:, 0] > lows, lows, L[:, 0])
    rx = np.where(R[:, 0] < highs, highs, R[:, 0])
    ly = L[:, 1].copy()
    ry = R[:, 1].copy()

    # neighbouring keys; the end keys of a cyclic curve see wrapped ones (cycle_offset_triple)
    has_prev = np.ones(n, dtype=bool)
    has_next = np.ones(n, dtype=bool)
    px = np.empty(n, dtype=_F32)
    py = np.empty(n, dtype=_F32)
    nx = np.empty(n, dtype=_F32)
    ny = np.empty(n, dtype=_F32)
    px[1:], py[1:] = X[:-1], Y[:-1]
    nx[:-1], ny[:-1] = X[1:], Y[1:]
    if cycle:
        px[0] = X[n - 2] + (X[0] - X[n - 1])
        py[0] = Y[n - 2] + (Y[0] - Y[n - 1])
        nx[-1] = X[1] + (X[n - 1] - X[0])
        ny[-1] = Y[1] + (Y[n - 1] - Y[0])
    else:
        has_prev[0] = has_next[-1] = False
        # a missing neighbour is the mirror image of the other one
        px[0] = _TWO * X[0] - nx[0]
        py[0] = _TWO * Y[0] - ny[0]
        nx[-1] = _TWO * X[-1] - px[-1]
        ny[-1] = _TWO * Y[-1] - py[-1]
    locked = np.zeros(n, dtype=bool)
    # 2.-5. calchandleNurb_intern for every key
    dax, day = X - px, Y - py
    dbx, dby = nx - X, ny - Y
    len_a = np.where(dax != 0, dax, _ONE)
    len_b = np.where(dbx != 0, dbx, _ONE)
    tx = dbx / len_b + dax / len_a
    ty = dby / len_b + day / len_a
    length = np.full(n, _CONT_LEN, dtype=_F32) if smooth else tx * _LEGACY_LEN
    act = (auto1 | auto2) & (length != 0)
    if act.any():
        if not smooth:
            len_a = np.where(len_a > _FIVE * len_b, _FIVE * len_b, len_a)
            len_b = np.where(len_b > _FIVE * len_a, _FIVE * len_a, len_b)
        both = has_prev & has_next
        yd1 = py - Y
        yd2 = ny - Y
        extremum = ((yd1 <= 0) & (yd2 <= 0)) | ((yd1 >= 0) & (yd2 >= 0))
        falling = yd1 <= 0
        # left handle
        m = act & auto1
        f = -(len_a / length)
        lx = np.where(m, X + tx * f, lx)
        ly = np.where(m, Y + ty * f, ly)
        mc = m & (H1 == AUTO_CLAMPED) & both
        flat_l = mc & extremum
        ly = np.where(flat_l, Y, ly)
        mc &= ~extremum
        left_violate = mc & np.where(falling, py > ly, py < ly)
        ly = np.where(left_violate, py, ly)
        # right handle
        m = act & auto2
        f = len_b / length
        rx = np.where(m, X + tx * f, rx)
        ry = np.where(m, Y + ty * f, ry)
        mc = m & (H2 == AUTO_CLAMPED) & both
        flat_r = mc & extremum
        ry = np.where(flat_r, Y, ry)
        mc &= ~extremum
        right_violate = mc & np.where(falling, ny < ry, ny > ry)
        ry = np.where(right_violate, ny, ry)
        locked = flat_l | flat_r
        # make the other handle collinear again, keeping its x
        if left_violate.any() or right_violate.any():
            h1x = lx - X
            h2x = X - rx
            new_ry = Y + ((Y - ly) / h1x) * h2x
            new_ly = Y + ((Y - ry) / h2x) * h1x
            ry = np.where(left_violate, new_ry, ry)
            ly = np.where(~left_violate & right_violate, new_ly, ly)

    vec = H1 == VECTOR
    if vec.any():
        lx = np.where(vec, X + dax * -_THIRD, lx)
        ly = np.where(vec, Y + day * -_THIRD, ly)
    vec = H2 == VECTOR
    if vec.any():
        rx = np.where(vec, X + dbx * _THIRD, rx)
        ry = np.where(vec, Y + dby * _THIRD, ry)

    aligned = (H1 != FREE) & (H2 != FREE) & ((H1 == ALIGNED) | (H2 == ALIGNED))
    if aligned.any():
        lx, ly, rx, ry = _align(X, Y, lx, ly, rx, ry, H1, H2, sel, aligned)

    # 6. end keys of a non-cyclic curve with constant extrapolation are flat
    if not cycle and extrapolation == "constant":
        for i in (0, n - 1):
            if autoh[i]:
                ly[i] = ry[i] = Y[i]
                locked[i] = True
    if cycle and (locked[0] or locked[-1]):
        for i in (0, n - 1):
            ly[i] = ry[i] = Y[i]
            locked[i] = True
    L[:, 0], L[:, 1], R[:, 0], R[:, 1] = lx, ly, rx, ry
    return locked, cycle


def _align(X, Y, lx, ly, rx, ry, H1, H2, select_left, m):
    """Turn aligned handles to oppose the other one, each keeping its length (keys ``m``).

    With both sides aligned, the left handle follows the right one unless the
    left handle is selected (Blender's order of calculation).
    """
    la = _length(X, Y, lx, ly)
    lb = _length(X, Y, rx, ry)
    la = np.where(la == 0, _ONE, la)
    lb = np.where(lb == 0, _ONE, lb)
    ratio = la / lb
    inv = _ONE / ratio
    turn_left = m & (H1 == ALIGNED) & (lb > _ALIGN_EPS)
    turn_right = m & (H2 == ALIGNED) & (la > _ALIGN_EPS)
    right_first = select_left

    def left_from(rx, ry):
        return X + ratio * (X - rx), Y + ratio * (Y - ry)

    def right_from(lx, ly):
        return X + inv * (X - lx), Y + inv * (Y - ly)

    # first turn: right for keys with the left handle selected, left for the others
    t = turn_right & right_first
    nrx, nry = right_from(lx, ly)
    rx, ry = np.where(t, nrx, rx), np.where(t, nry, ry)
    t = turn_left & ~right_first
    nlx, nly = left_from(rx, ry)
    lx, ly = np.where(t, nlx, lx), np.where(t, nly, ly)
    # second turn, from the other handle as it is now
    t = turn_left & right_first
    nlx, nly = left_from(rx, ry)
    lx, ly = np.where(t, nlx, lx), np.where(t, nly, ly)
    t = turn_right & ~right_first
    nrx, nry = right_from(lx, ly)
    rx, ry = np.where(t, nrx, rx), np.where(t, nry, ry)
    return lx, ly, rx, ry


def _recalc_scalar(X, Y, L, R, H1, H2, sel, extrapolation, cyclic, smooth):
    """Steps 1-6 key by key on float32 scalars (lists), as Blender's loop; same results as
    :func:`_recalc`, cheaper for short curves where numpy's per-call cost dominates."""
    n = len(X)
    cycle = bool(cyclic) and _is_autoh(H1[0], H2[0]) and _is_autoh(H1[-1], H2[-1])
    locked = [False] * n
    # neighbours of the end keys when the curve wraps (cycle_offset_triple)
    wrap_prev = (X[n - 2] + (X[0] - X[n - 1]), Y[n - 2] + (Y[0] - Y[n - 1]))
    wrap_next = (X[1] + (X[n - 1] - X[0]), Y[1] + (Y[n - 1] - Y[0]))
    xs = np.array(X, dtype=_F32)
    lows = np.nextafter(xs - _F32(0.001), _F32(-np.inf))
    highs = np.nextafter(xs + _F32(0.001), _F32(np.inf))
    for i in range(n):
        # 1. time clamp (every handle type), see time_clamp_bounds
        if L[i][0] > lows[i]:
            L[i][0] = lows[i]
        if R[i][0] < highs[i]:
            R[i][0] = highs[i]
        if i > 0:
            prev = (X[i - 1], Y[i - 1])
        else:
            prev = wrap_prev if cycle else None
        if i < n - 1:
            nxt = (X[i + 1], Y[i + 1])
        else:
            nxt = wrap_next if cycle else None
        locked[i] = _calc_key(i, X, Y, L, R, H1, H2, sel[i], prev, nxt, smooth)
        # 6. end keys of a non-cyclic curve with constant extrapolation are flat
        if (_is_autoh(H1[i], H2[i]) and not cycle and i in (0, n - 1)
                and extrapolation == "constant"):
            L[i][1] = R[i][1] = Y[i]
            locked[i] = True

    if cycle and (locked[0] or locked[-1]):
        for i in (0, n - 1):
            L[i][1] = R[i][1] = Y[i]
            locked[i] = True

    return locked, cycle


def _calc_key(i, X, Y, L, R, H1, H2, select_left, prev, nxt, smooth) -> bool:
    """One key of ``calchandleNurb_intern`` for F-curves; returns Blender's 'locked' flag."""
    h1, h2 = H1[i], H2[i]
    if h1 == FREE and h2 == FREE:
        return False
    kx, ky = X[i], Y[i]
    locked = False
    p1 = prev if prev is not None else (_TWO * kx - nxt[0], _TWO * ky - nxt[1])
    p3 = nxt if nxt is not None else (_TWO * kx - p1[0], _TWO * ky - p1[1])
    dax, day = kx - p1[0], ky - p1[1]
    dbx, dby = p3[0] - kx, p3[1] - ky
    len_a = dax if dax != 0 else _ONE
    len_b = dbx if dbx != 0 else _ONE

    if h1 in _AUTOS or h2 in _AUTOS:
        tx = dbx / len_b + dax / len_a
        ty = dby / len_b + day / len_a
        length = _CONT_LEN if smooth else tx * _LEGACY_LEN
        if length != 0:
            left_violate = right_violate = False
            if not smooth:
                if len_a > _FIVE * len_b:
                    len_a = _FIVE * len_b
                if len_b > _FIVE * len_a:
                    len_b = _FIVE * len_a
            both = prev is not None and nxt is not None
            yd1 = p1[1] - ky
            yd2 = p3[1] - ky
            extremum = (yd1 <= 0 and yd2 <= 0) or (yd1 >= 0 and yd2 >= 0)
            if h1 in _AUTOS:
                f = -(len_a / length)
                L[i][0] = kx + tx * f
                L[i][1] = ky + ty * f
                if h1 == AUTO_CLAMPED and both:
                    if extremum:
                        L[i][1] = ky
                        locked = True
                    elif yd1 <= 0:
                        if p1[1] > L[i][1]:
                            L[i][1] = p1[1]
                            left_violate = True
                    elif p1[1] < L[i][1]:
                        L[i][1] = p1[1]
                        left_violate = True
            if h2 in _AUTOS:
                f = len_b / length
                R[i][0] = kx + tx * f
                R[i][1] = ky + ty * f
                if h2 == AUTO_CLAMPED and both:
                    if extremum:
                        R[i][1] = ky
                        locked = True
                    elif yd1 <= 0:
                        if p3[1] < R[i][1]:
                            R[i][1] = p3[1]
                            right_violate = True
                    elif p3[1] > R[i][1]:
                        R[i][1] = p3[1]
                        right_violate = True
            if left_violate or right_violate:
                # make the other handle collinear again, keeping its x
                h1x = L[i][0] - kx
                h2x = kx - R[i][0]
                if left_violate:
                    R[i][1] = ky + ((ky - L[i][1]) / h1x) * h2x
                else:
                    L[i][1] = ky + ((ky - R[i][1]) / h2x) * h1x

    if h1 == VECTOR:
        L[i][0] = kx + dax * -_THIRD
        L[i][1] = ky + day * -_THIRD
    if h2 == VECTOR:
        R[i][0] = kx + dbx * _THIRD
        R[i][1] = ky + dby * _THIRD

    if FREE not in (h1, h2) and ALIGNED in (h1, h2):
        _align_scalar(kx, ky, L[i], R[i], h1, h2, select_left)
    return locked


def _align_scalar(kx, ky, lh, rh, h1, h2, select_left):
    """Turn aligned handles to oppose the other one, each keeping its length.

    With both sides aligned, the left handle follows the right one unless the
    left handle is selected (Blender's order of calculation).
    """
    la = _length(kx, ky, lh[0], lh[1])
    lb = _length(kx, ky, rh[0], rh[1])
    if la == 0:
        la = _ONE
    if lb == 0:
        lb = _ONE
    ratio = la / lb

    def turn_left():
        if h1 == ALIGNED and lb > _ALIGN_EPS:
            lh[0] = kx + ratio * (kx - rh[0])
            lh[1] = ky + ratio * (ky - rh[1])

    def turn_right():
        if h2 == ALIGNED and la > _ALIGN_EPS:
            inv = _ONE / ratio
            rh[0] = kx + inv * (kx - lh[0])
            rh[1] = ky + inv * (ky - lh[1])

    if select_left:
        turn_right()
        turn_left()
    else:
        turn_left()
        turn_right()


# --- cont_accel: continuous-acceleration smoothing --------------------------


def _tridiagonal(a, b, c, d):
    """Thomas algorithm in double on float32 inputs, float32 results (BLI_tridiagonal_solve)."""
    n = len(b)
    c1 = [0.0] * n
    d1 = [0.0] * n
    try:
        c_prev = c1[0] = float(c[0]) / float(b[0])
        d_prev = d1[0] = float(d[0]) / float(b[0])
        for i in range(1, n):
            den = float(b[i]) - float(a[i]) * c_prev
            c_prev = c1[i] = float(c[i]) / den
            d_prev = d1[i] = (float(d[i]) - float(a[i]) * d_prev) / den
    except ZeroDivisionError:
        # C divides by zero to inf / NaN, and the caller gives up on a result
        # that is not finite (Blender then leaves the handles unsmoothed); the
        # same, without Python's exception (keys at extreme, float32-rounded
        # frames can make a pivot exactly zero).
        return [_F32(np.nan)] * n
    x = [_ZERO] * n
    x_prev = d_prev
    x[n - 1] = _F32(x_prev)
    for i in range(n - 2, -1, -1):
        x_prev = d1[i] - c1[i] * x_prev
        x[i] = _F32(x_prev)
    return x


def _tridiagonal_cyclic(a, b, c, d):
    """Cyclic tridiagonal solve (Sherman-Morrison), as BLI_tridiagonal_solve_cyclic."""
    n = len(b)
    if n == 1:
        return [d[0] / (a[0] + b[0] + c[0])]
    if n == 2:
        return _tridiagonal([_ZERO, a[1] + c[1]], b, [a[0] + c[0], _ZERO], d)
    a0, cn = a[0], c[n - 1]
    if a0 == 0 and cn == 0:
        return _tridiagonal(a, b, c, d)
    b2 = list(b)
    b2[0] = b2[0] - a0
    b2[n - 1] = b2[n - 1] - cn
    tmp = [_ZERO] * n
    tmp[0] = a0
    tmp[n - 1] = cn
    tmp = _tridiagonal(a, b2, c, tmp)
    x = _tridiagonal(a, b2, c, d)
    coeff = (x[0] + x[n - 1]) / (_ONE + tmp[0] + tmp[n - 1])
    return [xi - coeff * ti for xi, ti in zip(x, tmp, strict=True)]


def _solve_with_limits(a, b, c, d, hmin, hmax):
    """Solve, lock handles that overshoot their bounds, release them when that helps."""
    n = len(b)
    a0, b0, c0, d0 = list(a), list(b), list(c), list(d)
    is_locked = [False] * n
    unlocks = [0] * n
    while True:
        h = _tridiagonal_cyclic(a, b, c, d)
        if not np.isfinite(float(h[0])):
            return None
        all_ = locked = False
        overshoot = unlocked = False
        while True:
            for i in range(n):
                if hmin[i] <= h[i] <= hmax[i]:
                    continue
                overshoot = True
                target = hmax[i] if h[i] > hmax[i] else hmin[i]
                # lock only handles that move the right way, if there are any
                if target != 0 or all_:
                    is_locked[i] = True
                    a[i] = c[i] = _ZERO
                    b[i] = _ONE
                    d[i] = target
                    locked = True
            all_ = True
            if not (overshoot and not locked):
                break
        if not locked:
            for i in range(n):
                if not is_locked[i] or unlocks[i] >= 2:
                    continue
                state = (a0[i] * h[(i + n - 1) % n] + b0[i] * h[i] + c0[i] * h[(i + 1) % n]
                         - d0[i])
                relax = -state * b0[i]
                if (relax > 0 and h[i] < hmax[i]) or (relax < 0 and h[i] > hmin[i]):
                    a[i], b[i], c[i], d[i] = a0[i], b0[i], c0[i], d0[i]
                    is_locked[i] = False
                    unlocks[i] += 1
                    unlocked = True
        if not (overshoot or unlocked):
            return h


def _clamp_range(hmax, hmin, i, dy, active):
    """bezier_clamp: keep an auto-clamped handle from reversing or overshooting."""
    if not active:
        return
    if dy > 0:
        hmax[i] = min(hmax[i], dy)
        hmin[i] = _ZERO
    elif dy < 0:
        hmax[i] = _ZERO
        hmin[i] = max(hmin[i], dy)
    else:
        hmax[i] = hmin[i] = _ZERO


def _output_handle(i, right, dy, endpoint, X, Y, L, R, H1, H2):
    """Write a solved handle height (auto / vector sides only) and fix the opposite side."""
    own, other = (R[i], L[i]) if right else (L[i], R[i])
    hr = H2[i] if right else H1[i]
    hm = H1[i] if right else H2[i]
    if hr not in (AUTO, AUTO_CLAMPED, VECTOR):
        return
    kx, ky = X[i], Y[i]
    own[1] = ky + dy
    if hm == ALIGNED:
        s = _length(kx, ky, other[0], other[1]) / _length(kx, ky, own[0], own[1])
        other[0] = kx + (kx - own[0]) * s
        other[1] = ky + (ky - own[1]) * s
    elif endpoint and hm in (AUTO, AUTO_CLAMPED, VECTOR):
        other[0] = kx + (kx - own[0])
        other[1] = ky + (ky - own[1])


def _handle_adj(hx, hy, dx):
    """Scale a fixed handle that overlaps in x; return its height and length correction."""
    fac = dx / (hx + dx / _F32(3.0))
    if fac < 1:
        hx = hx * fac
        hy = hy * fac
    return hy, _ONE - _F32(3.0) * hx / dx


def _smooth_segment(X, Y, L, R, H1, H2, locked, total, start, count, cycle):
    """``bezier_handle_calc_smooth_fcurve`` for keys start .. start+count-1 (wrapping if cyclic)."""
    if count < 2:
        return
    full_cycle = start == 0 and count == total and cycle
    first = start
    last = start + count - total if start + count > total else start + count - 1

    def solve_end(i, htype, end):
        return htype == VECTOR or (end and htype in _AUTOS and not locked[i])

    solve_first = solve_end(first, H2[first], start == 0)
    solve_last = solve_end(last, H1[last], start + count == total)
    if count == 2 and not full_cycle and solve_first == solve_last:
        return

    nan = _F32(np.nan)
    dx = [nan] * count
    dy = [nan] * count
    j = start + 1
    for i in range(1, count):
        dx[i] = X[j] - X[j - 1]
        dy[i] = Y[j] - Y[j - 1]
        if cycle and j == total - 1:  # the last key is the first one again
            j = 0
        j += 1

    lr = [_ONE] * count
    if full_cycle:
        dx[0] = dx[count - 1]
        dy[0] = dy[count - 1]
        lr[0] = lr[count - 1] = dx[1] / dx[0]
    for i in range(1, count - 1):
        lr[i] = dx[i + 1] / dx[i]

    hmax = [_FLT_MAX] * count
    hmin = [-_FLT_MAX] * count
    clamped_cur = AUTO_CLAMPED in (H1[first], H2[first])
    j = start + 1
    for i in range(1, count):
        clamped_prev = clamped_cur
        clamped_cur = AUTO_CLAMPED in (H1[j], H2[j])
        if cycle and j == total - 1:
            j = 0
            clamped_cur = clamped_cur or AUTO_CLAMPED in (H1[j], H2[j])
        _clamp_range(hmax, hmin, i - 1, dy[i], clamped_prev)
        _clamp_range(hmax, hmin, i, dy[i] * lr[i], clamped_cur)
        j += 1

    a = [_ZERO] * count
    b = [_ZERO] * count
    c = [_ZERO] * count
    d = [_ZERO] * count

    def eq_continuous(i):
        a[i] = lr[i] * lr[i]
        b[i] = _TWO * (lr[i] + _ONE)
        c[i] = _ONE / lr[i + 1]
        d[i] = dy[i] * lr[i] * lr[i] + dy[i + 1]

    def lock(i, value):
        a[i] = c[i] = _ZERO
        b[i] = _ONE
        d[i] = value

    first_adj = last_adj = _ZERO
    solve_count = count
    if full_cycle:
        solve_count = count - 1
        hmin[0] = max(hmin[0], hmin[solve_count])
        hmax[0] = min(hmax[0], hmax[solve_count])
        solve_first = solve_last = True
        eq_continuous(0)
    else:
        if not solve_first:  # fixed handle: its height is known
            hy, first_adj = _handle_adj(R[first][0] - X[first], R[first][1] - Y[first], dx[1])
            lock(0, hy)
        else:  # zero acceleration at the free end
            a[0] = _ZERO
            b[0] = _TWO
            c[0] = _ONE / lr[1]
            d[0] = dy[1]
        k = count - 1
        if not solve_last:
            hy, last_adj = _handle_adj(X[last] - L[last][0], Y[last] - L[last][1], dx[k])
            lock(k, hy)
        else:
            a[k] = lr[k] * lr[k]
            b[k] = _TWO * lr[k]
            c[k] = _ZERO
            d[k] = dy[k] * lr[k] * lr[k]

    for i in range(1, count - 1):
        eq_continuous(i)

    # user-defined neighbouring handles with x sizes other than 1/3
    if not full_cycle:
        if count > 2 or solve_last:
            b[1] = b[1] + lr[1] * first_adj
        if count > 2 or solve_first:
            b[count - 2] = b[count - 2] + last_adj

    n = solve_count
    h = _solve_with_limits(a[:n], b[:n], c[:n], d[:n], hmin[:n], hmax[:n])
    if h is None:
        return
    if full_cycle:
        h.append(h[0])

    j = start + 1
    for i in range(1, count - 1):
        end = j == total - 1
        _output_handle(j, False, -h[i] / lr[i], end, X, Y, L, R, H1, H2)
        if end:
            j = 0
        _output_handle(j, True, h[i], end, X, Y, L, R, H1, H2)
        j += 1
    if solve_first:
        _output_handle(first, True, h[0], start == 0, X, Y, L, R, H1, H2)
    if solve_last:
        _output_handle(last, False, -h[count - 1] / lr[count - 1], start + count == total,
                       X, Y, L, R, H1, H2)


def _smooth_fcurve(X, Y, L, R, H1, H2, locked, cycle):
    """``BKE_nurb_handle_smooth_fcurve``: smooth every run of free auto keys."""
    total = len(X)

    def free_auto(i):
        return _is_autoh(H1[i], H2[i]) and not locked[i]

    cycle = cycle and free_auto(0) and free_auto(total - 1)
    search_base = 0
    if cycle:
        for i in range(1, total - 1):
            if not free_auto(i):
                search_base = i
                break
        if search_base == 0:
            _smooth_segment(X, Y, L, R, H1, H2, locked, total, 0, total, cycle)
            return
    start, count = search_base, 1
    j = start + 1
    for _ in range(1, total):
        if j == total - 1 and cycle:
            j = 0
        if not free_auto(j):
            _smooth_segment(X, Y, L, R, H1, H2, locked, total, start, count + 1, cycle)
            start = j
            count = 1
        else:
            count += 1
        j += 1
    if count > 1:
        _smooth_segment(X, Y, L, R, H1, H2, locked, total, start, count, cycle)
