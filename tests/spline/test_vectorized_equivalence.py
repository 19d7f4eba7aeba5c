"""The fast array paths give the bits of the straightforward ones.

Handles: the key-by-key loop of :mod:`spline.handles` (Blender's
``BKE_fcurve_handles_recalc`` as written, float32 scalars, first key to last)
is the oracle for the array version over all keys.  Evaluation: the
sorted-frames path against the general per-sample path, and against x(t) =
frame solved by bisection.
"""

from __future__ import annotations

import numpy as np
import pytest

from spline import FCurve, Key
from spline import fcurve as fcurve_mod
from spline.handles import AUTO, AUTO_CLAMPED, HANDLE_TYPES, recalc_handles

TYPE_NAMES = list(HANDLE_TYPES)


def scalar_recalc(x, y, left, right, h1, h2, sel, extrapolation, cyclic, smoothing):
    """Blender's loop as written, key after key on float32 scalars: the oracle."""
    return recalc_handles(x, y, left, right, h1, h2, sel, extrapolation=extrapolation,
                          cyclic=cyclic, smoothing=smoothing, method="scalar")


# --- random curves that reach every rule ------------------------------------------


def random_keys(rng, n):
    """Sorted keys with every handle type, extrema, plateaus, steep and tiny intervals."""
    gaps = rng.choice([rng.uniform(0.5, 5.0), 0.02, 1e-3 * 17, 40.0], size=n, p=[.8, .08, .04, .08])
    gaps = np.where(rng.random(n) < 0.8, rng.uniform(0.2, 6.0, n), gaps)
    x = np.cumsum(gaps) - 10.0
    y = rng.normal(0, 3, n)
    y[rng.random(n) < 0.15] = 1.5  # plateaus: equal neighbours
    y[rng.random(n) < 0.05] *= 1e4  # steep keys
    h1 = rng.integers(0, 5, n)
    h2 = rng.integers(0, 5, n)
    both_auto = rng.random(n) < 0.5  # many fully-auto keys, so end/cycle rules apply
    h1[both_auto] = h2[both_auto] = rng.choice([AUTO, AUTO_CLAMPED], size=int(both_auto.sum()))
    left = np.stack([x - rng.uniform(-0.5, 4.0, n), y + rng.normal(0, 2, n)], axis=1)
    right = np.stack([x + rng.uniform(-0.5, 4.0, n), y + rng.normal(0, 2, n)], axis=1)
    zero = rng.random(n) < 0.05  # zero-length handles for the aligned rule
    left[zero] = np.stack([x[zero], y[zero]], axis=1)
    sel = rng.random(n) < 0.5
    return x, y, left, right, h1, h2, sel


@pytest.mark.parametrize("smoothing", ["none", "cont_accel"])
def test_array_recalculation_matches_the_key_by_key_loop_bit_for_bit(smoothing):
    rng = np.random.default_rng(7 if smoothing == "none" else 8)
    checked = 0
    for trial in range(300):
        n = int(rng.integers(2, 40))
        x, y, left, right, h1, h2, sel = random_keys(rng, n)
        extrapolation = ("constant", "linear")[trial % 2]
        cyclic = trial % 3 == 0
        got = recalc_handles(x, y, left, right, h1, h2, sel, extrapolation=extrapolation,
                             cyclic=cyclic, smoothing=smoothing, method="array")
        want = scalar_recalc(x, y, left, right, list(h1), list(h2), list(sel), extrapolation,
                             cyclic, smoothing)
        for g, w in zip(got, want, strict=True):
            # bitwise, NaN included (equal_nan): the same float32 operations in the same order
            np.testing.assert_array_equal(g, w)
        checked += n
    assert checked > 2000


def make_keys(x, y, left, right, h1, h2, sel, drop_handles=False):
    """Key objects; with ``drop_handles`` every third key has no handles yet."""
    return [Key(float(x[i]), float(y[i]), handle_left_type=TYPE_NAMES[h1[i]],
                handle_right_type=TYPE_NAMES[h2[i]],
                handle_left=None if drop_handles and i % 3 == 0 else tuple(map(float, left[i])),
                handle_right=None if drop_handles and i % 3 == 0 else tuple(map(float, right[i])),
                select_left_handle=bool(sel[i])) for i in range(len(x))]


def test_fcurve_update_keeps_the_scalar_sort_clamp_and_merge_results():
    """update() with its array swap/clamp gives what the key-by-key steps give."""
    rng = np.random.default_rng(3)
    for trial in range(60):
        n = int(rng.integers(1, 30))
        x, y, left, right, h1, h2, sel = random_keys(rng, n)
        rng.shuffle(x)  # unsorted input
        if trial % 4 == 0:
            x[1:] = np.where(rng.random(n - 1) < 0.2, x[:-1] + 0.004, x[1:])  # near duplicates


        def keys(data=(x, y, left, right, h1, h2, sel), drop=trial % 5 == 0):
            return make_keys(*data, drop_handles=drop)

        fc = FCurve(keys(), extrapolation=("constant", "linear")[trial % 2],
                    cycles={"before": "repeat", "after": "repeat"} if trial % 3 == 0 else None)
        fc.update()
        # the reference: the key-by-key sort / clamp / merge, then the scalar loop
        ordered = fcurve_mod._sort_by_stored_frame(keys())
        ref = fcurve_mod._merge_duplicates(fcurve_mod._clamp_handles(ordered))
        assert [k.frame for k in fc.keys] == [k.frame for k in ref]
        if len(ref) < 2:
            assert [k.handle_left for k in fc.keys] == [k.handle_left for k in ref]
            continue
        stored_l = np.array([k.handle_left for k in ref])
        stored_r = np.array([k.handle_right for k in ref])
        want_l, want_r = scalar_recalc(
            [k.frame for k in ref], [k.value for k in ref], stored_l, stored_r,
            [HANDLE_TYPES[k.handle_left_type] for k in ref],
            [HANDLE_TYPES[k.handle_right_type] for k in ref],
            [k.select_left_handle for k in ref], fc.extrapolation, fc.is_cyclic(), "none")
        for got, stored, want in ((fc.handles()[:, 0], stored_l, want_l),
                                  (fc.handles()[:, 1], stored_r, want_r)):
            # stored bits are kept where recalculation reproduces them to rounding
            same = (np.abs(stored - want) <= 1e-12 * (1.0 + np.abs(want))).all(axis=1)
            np.testing.assert_array_equal(got, np.where(same[:, None], stored, want))


def test_update_names_the_first_bad_key_field_in_the_given_order():
    fc = FCurve([Key(5.0, 0.0), Key(1.0, 0.0, easing="sideways"), Key(0.0, 0.0,
                                                                   interpolation="cubicle")])
    with pytest.raises(ValueError, match=r"keys\[1\]\.easing: 'sideways'"):
        fc.update()


# --- sorted-frames evaluation against the general per-sample path ------------------


def _random_curve(rng, n, interpolations=("bezier",), mixed_handles=False, smoothing=None):
    x = np.cumsum(rng.uniform(0.05, 4.0, n)) - 30.0
    y = np.cumsum(rng.normal(0, 2, n))
    names = list(HANDLE_TYPES) if mixed_handles else ["auto_clamped"]
    keys = [Key(float(f), float(v), interpolation=str(rng.choice(interpolations)),
                handle_left_type=str(rng.choice(names)), handle_right_type=str(rng.choice(names)),
                handle_left=(float(f - rng.uniform(0, 3)), float(v + rng.normal())),
                handle_right=(float(f + rng.uniform(0, 3)), float(v + rng.normal())))
            for f, v in zip(x, y, strict=True)]
    fc = FCurve(keys, extrapolation=str(rng.choice(["constant", "linear"])),
                auto_smoothing=smoothing or str(rng.choice(["none", "cont_accel"])))
    fc.update()
    return fc


def _general(fc, frames):
    """The per-sample path (segment search, Blender's solve_cubic with its division)."""
    pack = fc._prepared()
    return fcurve_mod.evaluate_pack(pack, np.zeros(frames.shape[0], dtype=np.intp), frames)


@pytest.mark.parametrize("kind", ["auto_clamped", "mixed"])
def test_sorted_frames_agree_with_the_general_path(kind):
    rng = np.random.default_rng(11 if kind == "mixed" else 12)
    for _ in range(12):
        fc = (_random_curve(rng, int(rng.integers(2, 200))) if kind == "auto_clamped" else
              _random_curve(rng, int(rng.integers(2, 200)),
                            ("bezier",) * 6 + ("linear", "constant", "sine", "back"), True))
        x0, x1 = fc.keys[0].frame, fc.keys[-1].frame
        frames = np.sort(np.concatenate([rng.uniform(x0 - 5, x1 + 5, 20000),
                                         [k.frame for k in fc.keys],
                                         [k.frame + 5e-5 for k in fc.keys]]))
        got = fc.evaluate(frames)  # sorted and long: the sorted-frames path
        # the same float operations as the general path: the same bits
        np.testing.assert_array_equal(got, _general(fc, frames))


def test_the_sorted_kernel_itself_reproduces_the_cubic_solve():
    """The kernel (not a fallback) handles a typical chunk, with the general path's values."""
    rng = np.random.default_rng(4)
    fc = _random_curve(rng, 60, smoothing="none")
    pack = fc._prepared()
    n_seg = len(fc.keys) - 1
    assert pack.derived("sorted_fast")[:n_seg].all()
    t32 = np.sort(rng.uniform(fc.keys[0].frame + 1e-3, fc.keys[-1].frame - 1e-3,
                              5000)).astype(np.float32)
    seg = np.searchsorted(pack.kxf, t32, side="right") - 1
    counts = np.bincount(seg, minlength=n_seg)[:n_seg]
    k0 = int(np.flatnonzero(counts)[0])
    k1 = int(np.flatnonzero(counts)[-1]) + 1
    out = np.empty(t32.shape[0])
    kernel = fcurve_mod._CardanoKernel(t32.shape[0])
    rest = kernel.run(pack, k0, k1, counts[k0:k1], t32, out)
    get = fcurve_mod._Take(pack, seg)
    t, found = fcurve_mod._solve_bezier_t(get, pack.solver[seg], t32)
    want = np.where(found, fcurve_mod._bezier_value(get, t), 0.0).astype(np.float64)
    # the samples the kernel leaves (three real roots) are the rare ones, and only those
    left = np.zeros(t32.shape, dtype=bool) if rest is None else rest
    assert left.mean() < 0.2
    np.testing.assert_array_equal(out[~left], want[~left])


def test_sorted_frames_solve_x_of_t_to_the_float32_root():
    """Independent of Blender's formula: x(t) = frame solved by bisection in double."""
    rng = np.random.default_rng(9)
    fc = _random_curve(rng, 40, smoothing="none")
    pack = fc._prepared()
    frames = np.sort(rng.uniform(fc.keys[0].frame + 1e-3, fc.keys[-1].frame - 1e-3, 8192))
    got = fc.evaluate(frames)
    t32 = frames.astype(np.float32)
    s = np.searchsorted(pack.kxf, t32, side="right") - 1
    c = [getattr(pack, f"bx{j}")[s].astype(np.float64) for j in range(4)]
    c[0] = (pack.bx0[s] - t32).astype(np.float64)  # float32, as Blender's findzero
    lo, hi = np.zeros(t32.shape), np.ones(t32.shape)
    for _ in range(60):  # x(t) is increasing on [0, 1] for auto-clamped keys
        mid = 0.5 * (lo + hi)
        pos = ((c[3] * mid + c[2]) * mid + c[1]) * mid + c[0] > 0
        hi = np.where(pos, mid, hi)
        lo = np.where(pos, lo, mid)
    t = (0.5 * (lo + hi)).astype(np.float32)
    by = [getattr(pack, f"by{j}")[s] for j in range(4)]
    want = (t * by[1] + by[0] + (t * t) * by[2] + (t * t * t) * by[3]).astype(np.float64)
    near_key = np.abs(t32[:, None] - pack.kxf[None, :]).min(axis=1) <= np.float32(1e-4)
    # the float32 root may differ by one ulp where the double root is a rounding tie
    np.testing.assert_allclose(got[~near_key], want[~near_key], rtol=2e-6,
                               atol=2e-6 * float(np.abs(want).max()))
