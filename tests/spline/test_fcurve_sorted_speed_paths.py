"""The bookkeeping of the sorted kernel's fast path, held to plain references.

:mod:`spline.fcurve_sorted` finds each piece's first sample from a guess
checked on its neighbours (:func:`_piece_starts`), splits the pieces at the
chunk bounds for all chunks at once (:class:`_ChunkRuns`) and evaluates the
upper end of the certified interval with the tolerance folded into the
coefficients (``_InverseTable.hi64``).  Each is compared here with the
straightforward computation it replaces: a binary search per piece, a search
per sample, and the interval ``fit +- tol`` of the table itself; and the
values, with chunks small enough to cut pieces anywhere, with the general path
bit for bit.
"""

from __future__ import annotations

import numpy as np
import pytest
from inverse_table_helpers import bisected_root, pieces_of_random_curves
from test_vectorized_equivalence import _random_curve

from spline import FCurve, Key
from spline import fcurve_sorted as fs
from spline.fcurve_kernels import evaluate_pack


def _inner(pack, frames):
    """The interior float32 frames and each segment's first sample, as evaluate_sorted has them."""
    t32 = np.sort(frames).astype(np.float32)
    lo = int(np.searchsorted(t32, pack.x0f[0], side="right"))
    hi = max(int(np.searchsorted(t32, pack.x1f[0], side="left")), lo)
    inner = t32[lo:hi]
    starts = np.searchsorted(inner, pack.kxf, side="left")
    starts[0] = 0
    return inner, starts


def _searched_piece_starts(table, starts, inner):
    """The reference: one binary search per piece, kept inside its segment's run."""
    found = np.searchsorted(inner, table.x32, side="left")
    found = np.clip(found, starts[table.seg], starts[table.seg + 1])
    found[::fs._PIECES] = starts[:-1]
    return np.append(found, inner.size)


def _frame_sets(fc, rng):
    x0, x1 = fc.keys[0].frame, fc.keys[-1].frame
    keys = np.array([k.frame for k in fc.keys])
    clustered = np.concatenate([k + rng.normal(0.0, 0.01, 300) for k in keys[::3]])
    return {
        "even": np.linspace(x0 - 2.0, x1 + 2.0, 20_000),
        "random": rng.uniform(x0, x1, 20_000),
        "repeated": np.repeat(rng.uniform(x0, x1, 2_000), rng.integers(1, 12, 2_000)),
        "clustered": clustered,  # most segments empty or a few samples: the guesses miss
        "keys": np.concatenate([keys, keys + 5e-5, keys - 2e-4]),
    }


@pytest.mark.parametrize("seed", range(4))
def test_guessed_piece_starts_are_the_searched_ones(seed):
    rng = np.random.default_rng(40 + seed)
    fc = _random_curve(rng, int(rng.integers(2, 30)))
    pack = fc._prepared()
    table = fs._InverseTable(pack)
    for name, frames in _frame_sets(fc, rng).items():
        inner, starts = _inner(pack, frames)
        if inner.size == 0:
            continue
        got = fs._piece_starts(table, starts, inner)
        np.testing.assert_array_equal(got, _searched_piece_starts(table, starts, inner),
                                      err_msg=name)


@pytest.mark.parametrize("chunk", [1, 7, 64, 1000])
def test_chunk_runs_give_each_sample_its_piece(monkeypatch, chunk):
    """Expanding the runs chunk by chunk gives, per sample, the piece a search finds."""
    monkeypatch.setattr(fs, "_CHUNK", chunk)
    rng = np.random.default_rng(50 + chunk)
    n = 5_000
    # piece starts with empty pieces (repeats), pieces at the very start and end
    pstart = np.sort(np.concatenate([[0, 0, 0], rng.integers(0, n + 1, 400), [n, n]]))
    pstart = np.append(pstart, n)
    ok = rng.random(pstart.size - 1) > 0.2
    runs = fs._ChunkRuns(pstart, ok, n)
    piece_of_sample = np.searchsorted(pstart[:-1], np.arange(n), side="right") - 1
    chunks = list(runs)
    assert len(chunks) == -(-n // chunk)
    for k, (p0, p1, r0, r1, bad) in enumerate(chunks):
        a, b = k * chunk, min((k + 1) * chunk, n)
        counts = runs.counts[r0:r1]
        assert counts.shape[0] == p1 - p0 and counts.sum() == b - a
        expanded = np.repeat(np.arange(p0, p1), counts)
        np.testing.assert_array_equal(expanded, piece_of_sample[a:b])
        assert bad == int((~ok[expanded]).sum())


def test_the_folded_interval_holds_the_tables_interval_and_the_root():
    """hi64 gives [t + tol', t + tol' - 2 tol'], which contains fit +- tol and the true root."""
    rng = np.random.default_rng(60)
    for table, p, c, v in pieces_of_random_curves(rng, 6, 5000):
        fit = table.coef[fs._DEGREE][p]
        upper = table.hi64[fs._DEGREE][p]
        for k in range(fs._DEGREE - 1, -1, -1):  # the kernel's Horner, both ways
            fit = fit * v + table.coef[k][p]
            upper = upper * v + table.hi64[k][p]
        lower = upper - table.hi64[fs._DEGREE + 1][p]
        assert (upper >= fit + table.tol[p]).all()
        assert (lower <= fit - table.tol[p]).all()
        root, slack = bisected_root(c, v)
        assert ((lower - slack <= root) & (root <= upper + slack)).all()


def test_uncertifiable_pieces_are_marked_to_fail_the_test():
    """A piece that may not be certified has a NaN width: none of its samples passes."""
    keys = [Key(0.0, 0.0), Key(10.0, 5.0, interpolation="linear"), Key(20.0, 1.0),
            Key(30.0, 4.0, interpolation="elastic"), Key(40.0, 0.0)]
    fc = FCurve(keys)
    fc.update()
    table = fs._InverseTable(fc._prepared())
    assert (~table.ok).any() and table.ok.any()
    assert np.isnan(table.hi64[fs._DEGREE + 1][~table.ok]).all()
    assert np.isfinite(table.hi64[:, table.ok]).all()


def _exact(fc, frames):
    return evaluate_pack(fc._prepared(), np.zeros(frames.shape[0], dtype=np.intp), frames)


@pytest.mark.parametrize("chunk", [333, 4096])
def test_small_chunks_cut_pieces_anywhere_and_keep_the_bits(monkeypatch, chunk):
    monkeypatch.setattr(fs, "_CHUNK", chunk)
    rng = np.random.default_rng(70 + chunk)
    interps = ["bezier", "bezier", "bezier", "linear", "sine", "constant"]
    for mixed in (False, True):
        for _ in range(4):
            fc = _random_curve(rng, int(rng.integers(3, 25)))
            if mixed:  # runs of other kinds: chunks mostly, partly or not at all certifiable
                for i, key in enumerate(fc.keys):
                    key.interpolation = interps[(i // 2) % len(interps)]
                fc.update()
            for name, frames in _frame_sets(fc, rng).items():
                frames = np.sort(frames)
                fc.evaluate(frames)  # the first dense evaluation: no table yet
                got = fc.evaluate(frames)
                np.testing.assert_array_equal(got, _exact(fc, frames), err_msg=name)
