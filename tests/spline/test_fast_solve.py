"""Dense sorted frames: the cube-root-free solve gives the exact path's bits.

:mod:`spline.fcurve_sorted` solves x(t) = frame of cubic Bézier segments with a
per-piece polynomial inverse and certifies each float32 t against Blender's
closed form; what it cannot certify goes to the exact path.  These tests hold
it to the general per-sample path (Blender's ``solve_cubic`` as written) bit
for bit over many random and hostile curves and the recorded Blender cases,
check the certificate's interval against a root found by bisection, and that
the cube roots are really gone.
"""

from __future__ import annotations

import numpy as np
import pytest
from inverse_table_helpers import bisected_root, pieces_of_random_curves
from test_blender_reference import GROUPS, _build, _close, _load, _scale
from test_vectorized_equivalence import _random_curve

from spline import FCurve, Key
from spline import fcurve_sorted as fs
from spline.fcurve_kernels import evaluate_pack


def _exact(fc, frames):
    """The general per-sample path: segment search, Blender's closed-form cubic solve."""
    return evaluate_pack(fc._prepared(), np.zeros(frames.shape[0], dtype=np.intp), frames)


def _dense_frames(fc, rng, per_piece=6):
    """Sorted frames over the curve (and 5 frames past it), enough for the inverse table."""
    x0, x1 = fc.keys[0].frame, fc.keys[-1].frame
    n = per_piece * fs._MIN_SAMPLES_PER_PIECE * fs._PIECES * max(len(fc.keys) - 1, 1)
    n = max(n, 8192)  # FCurve.evaluate takes the sorted path from 4096 frames on
    keys = [k.frame for k in fc.keys]
    return np.sort(np.concatenate([rng.uniform(x0, x1, n), rng.uniform(x0 - 5, x1 + 5, 500),
                                   keys, [f + 5e-5 for f in keys], [f - 2e-4 for f in keys]]))


class _Counter:
    """Counts the samples of certifiable pieces the kernel solves, and those it leaves."""

    def __init__(self, monkeypatch):
        self.seen = self.left = 0
        run = fs._PieceKernel.run

        def counting(kernel, table, p0, p1, counts, t32, out, skip=None):
            rest = run(kernel, table, p0, p1, counts, t32, out, skip)
            certifiable = np.ones(t32.shape, dtype=bool) if skip is None else ~skip
            self.seen += int(certifiable.sum())
            if rest is not None:
                self.left += int(np.count_nonzero(rest & certifiable))
            return rest

        monkeypatch.setattr(fs._PieceKernel, "run", counting)


def _evaluate_with_table(fc, frames):
    """The second dense evaluation of a curve: the one that builds and uses the table."""
    fc.evaluate(frames)
    got = fc.evaluate(frames)
    assert fs._TABLE_KEY in fc._prepared().cache  # the piece kernel ran, not the fallback
    return got


def _assert_same_bits(fc, frames):
    np.testing.assert_array_equal(_evaluate_with_table(fc, frames), _exact(fc, frames))


def test_auto_clamped_curves_give_the_exact_bits_and_leave_few_samples(monkeypatch):
    rng = np.random.default_rng(21)
    counter = _Counter(monkeypatch)
    for _ in range(25):
        fc = _random_curve(rng, int(rng.integers(2, 40)))
        _assert_same_bits(fc, _dense_frames(fc, rng))
    assert counter.seen > 200_000
    # of the certifiable pieces' samples only rounding ties and t next to 0 are left
    assert counter.left / counter.seen < 0.02


def test_mixed_handles_and_interpolations_give_the_exact_bits():
    """Free, aligned and vector handles (crossing, zero-length, overshooting), easings."""
    rng = np.random.default_rng(22)
    kinds = ("bezier",) * 6 + ("linear", "constant", "sine", "back")
    for _ in range(25):
        fc = _random_curve(rng, int(rng.integers(2, 30)), kinds, mixed_handles=True)
        _assert_same_bits(fc, _dense_frames(fc, rng))


@pytest.mark.parametrize("offset, gaps, scale", [
    (1e5, (0.5, 3.0), 1.0),  # far from frame 0: large float32 frames
    (-40.0, (0.5, 30.0), 1.0),  # negative frames and a segment across 0
    (0.0, (0.02, 0.05), 1.0),  # tiny segments
    (0.0, (200.0, 1000.0), 1.0),  # long segments
    (0.0, (0.5, 3.0), 1e4),  # steep values
])
def test_hostile_geometry_gives_the_exact_bits(offset, gaps, scale):
    rng = np.random.default_rng(23)
    for _ in range(6):
        n = int(rng.integers(3, 25))
        frames = offset + np.cumsum(rng.uniform(*gaps, n))
        values = scale * rng.normal(0.0, 1.0, n)
        types = rng.choice(["auto_clamped", "auto", "vector", "aligned", "free"], n)
        fc = FCurve([Key(float(f), float(v), handle_left_type=str(t), handle_right_type=str(t),
                         handle_left=(float(f - rng.uniform(0, 2 * gaps[1])),
                                      float(v + scale * rng.normal())),
                         handle_right=(float(f + rng.uniform(0, 2 * gaps[1])),
                                       float(v + scale * rng.normal())))
                     for f, v, t in zip(frames, values, types, strict=True)])
        fc.update()
        _assert_same_bits(fc, _dense_frames(fc, rng, per_piece=2))


@pytest.mark.parametrize("group", GROUPS)
def test_recorded_blender_cases_sampled_densely(group):
    """Every recorded case: the exact path's bits, and Blender's values at its frames."""
    rng = np.random.default_rng(24)
    for case in _load(group):
        fc = _build(case["track"])
        if fc.cycles or len(fc.keys) < 2:
            continue  # the sorted path is for curves without cycles
        recorded = np.array(case["frames"])
        frames = np.concatenate([_dense_frames(fc, rng, per_piece=1), recorded])
        order = np.argsort(frames, kind="stable")
        got = np.empty(frames.shape[0])
        got[order] = _evaluate_with_table(fc, frames[order])
        np.testing.assert_array_equal(got, _exact(fc, frames), err_msg=case["name"])
        at_recorded = got[-recorded.shape[0]:]
        assert _close(at_recorded, case["values"], _scale(case)).all(), case["name"]


def test_the_certified_interval_holds_the_root_found_by_bisection():
    """Independent of Blender's formula: the fit is within its tolerance of the true root."""
    rng = np.random.default_rng(25)
    for table, p, c, c0 in pieces_of_random_curves(rng, 10, 4000):
        fit = sum(table.coef[k][p] * c0 ** k for k in range(fs._DEGREE + 1))
        root, slack = bisected_root(c, c0)
        assert (np.abs(fit - root) <= table.tol[p] + slack).all()


def test_dense_evaluation_takes_almost_no_cube_roots(monkeypatch):
    """The point of the table: np.cbrt runs on a few samples only (ties, t near 0)."""
    rng = np.random.default_rng(26)
    frames = np.cumsum(rng.uniform(0.5, 3.0, 200))
    fc = FCurve([Key(float(f), float(v)) for f, v in
                 zip(frames, np.cumsum(rng.normal(0, 1, 200)), strict=True)])
    fc.update()
    samples = np.linspace(frames[0] - 5, frames[-1] + 5, 200_000)
    want = _evaluate_with_table(fc, samples)
    rooted = []
    cbrt = np.cbrt

    def counting(x, *args, **kwargs):
        rooted.append(np.size(x))
        return cbrt(x, *args, **kwargs)

    monkeypatch.setattr(np, "cbrt", counting)
    np.testing.assert_array_equal(fc.evaluate(samples), want)
    assert sum(rooted) < 0.02 * samples.size


def test_sparse_frames_keep_blenders_closed_form():
    """Too few samples for the table: no table is built, the bits are the same."""
    rng = np.random.default_rng(27)
    fc = _random_curve(rng, 400, smoothing="none")
    frames = np.sort(rng.uniform(fc.keys[0].frame, fc.keys[-1].frame, 5000))
    got = fc.evaluate(frames)
    assert fs._TABLE_KEY not in fc._prepared().cache
    np.testing.assert_array_equal(got, _exact(fc, frames))


def test_the_table_is_built_on_the_second_dense_evaluation_of_an_unchanged_curve():
    """One dense evaluation does not pay for the table; the next ones use it."""
    rng = np.random.default_rng(28)
    fc = _random_curve(rng, 30, smoothing="none")
    frames = _dense_frames(fc, rng)
    first = fc.evaluate(frames)
    assert fs._TABLE_KEY not in fc._prepared().cache
    np.testing.assert_array_equal(fc.evaluate(frames), first)
    assert fs._TABLE_KEY in fc._prepared().cache
    fc.keys[3].value += 1.0  # an edit: a new pack, the count starts again
    fc.update()
    fc.evaluate(frames)
    assert fs._TABLE_KEY not in fc._prepared().cache
