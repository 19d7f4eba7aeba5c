"""Decimate: remove the keys a curve needs least, by ratio or within an allowed error.

Blender's Key › Decimate (``decimate_fcurve`` → ``BKE_curve_decimate_bezt_array``)
removes knots greedily from a min-heap of knot-removal costs: the cost of a knot
is the error of the one cubic that would replace its two segments, fitted between
its neighbours with their tangent directions kept.  The cheapest knot goes first,
its neighbours' costs are recomputed, and so on until the wanted number of keys
is left (Ratio) or the cheapest removal would exceed the error (Error Margin).
Each run of selected keys is widened by one key on each side, whose ends stay.

Two ways to get that order.  ``exact=True`` (:class:`_KnotHeap`) gives exactly a
one-pop-at-a-time heap's result, in batches: the cheapest local minima of the cost
(knots cheaper than both neighbours) go in order until the heap would take
something else.  That is the reference, but a removal usually makes a neighbour the
next cheapest, so batches are short and a 10,000-key curve takes a few hundred ms.
The default (:func:`_rounds`) removes every local minimum of a round at once (by
Ratio at most half of the keys still to go, the cheapest first), then reprices the
neighbours: a heap would pop each of them before its neighbours, and they are never
next to each other, so their costs do not depend on one another; it differs from
the heap only where a removal makes something else cheaper than a knot taken later
in the same round.  Decimating lightly that changes a key or two in a hundred;
decimating heavily the two may keep different keys (about as many, within the same
error), and only the rounds meet the speed goal.

The replacing cubic keeps both tangent directions and puts each handle a third
of the way along the new segment, so the segment's frame is linear in its
parameter: its value at any frame is a cubic Hermite polynomial, computed exactly
and without solving.  The cost is the largest difference |fit − original| over
the original curve sampled at every tenth of a frame (aligned to whole frames)
and at every key, so ``error`` bounds what anyone sampling both curves that way
measures.  Only bezier and linear segments take part (a key next to a constant
or eased segment stays).  Neighbours of removed keys get the new handles, their
automatic handles becoming aligned and vector ones free, as Blender does (free
where the two handles are not in line, e.g. where a linear segment met a curved
one).  With ``cont_accel`` smoothing every automatic key of a run is made aligned
first, because its handles would otherwise depend on keys far away and the error
could not be bounded.
"""

from __future__ import annotations

import heapq
import math
from itertools import chain
from operator import attrgetter

import numpy as np

from .curve_edit import (
    check_number,
    check_sample_count,
    check_selection,
    copy_curve,
    copy_keys,
    evaluable,
)
from .fcurve import FCurve
from .vocabulary import AUTO_HANDLE_TYPES

#: Samples per frame at which the cost is measured (on whole-frame-aligned tenths).
SAMPLES_PER_FRAME = 10
#: Blender's default share of the selected keys to remove.
DEFAULT_RATIO = 1.0 / 3.0

_FITTED = ("bezier", "linear")
_FRAME, _VALUE = attrgetter("frame"), attrgetter("value")
_LEFT, _RIGHT = attrgetter("handle_left"), attrgetter("handle_right")
_INTERPOLATION = attrgetter("interpolation")
_LEFT_TYPE, _RIGHT_TYPE = attrgetter("handle_left_type"), attrgetter("handle_right_type")


def _field(keys, get, dtype=np.float64) -> np.ndarray:
    """One field of every key, as an array."""
    return np.fromiter(map(get, keys), dtype=dtype, count=len(keys))


def _points(keys, get) -> np.ndarray:
    """One (frame, value) point of every key (a handle), as an (n, 2) array."""
    flat = np.fromiter(chain.from_iterable(map(get, keys)), dtype=np.float64,
                       count=2 * len(keys))
    return flat.reshape(-1, 2)


class _Samples:
    """The original curve sampled over a run (every tenth of a frame and every key), with
    each key's sample index."""

    def __init__(self, source: FCurve, frames: np.ndarray):
        first, last = float(frames[0]), float(frames[-1])
        check_sample_count(math.floor(last * SAMPLES_PER_FRAME)
                           - math.ceil(first * SAMPLES_PER_FRAME) + 1 + frames.shape[0],
                           "decimation")
        grid = np.arange(math.ceil(first * SAMPLES_PER_FRAME),
                         math.floor(last * SAMPLES_PER_FRAME) + 1) / SAMPLES_PER_FRAME
        x = np.sort(np.concatenate([frames, grid]), kind="stable")  # two sorted runs
        x = x[np.concatenate([[True], x[1:] != x[:-1]])]
        self.x = x
        self.y = source.evaluate(x)
        self.index = np.searchsorted(x, frames)  # every key frame is one of the samples


def _slopes(keys, fx: np.ndarray, fy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Left and right tangent slopes (d value / d frame) of ``keys`` (frames ``fx``, values
    ``fy``): the handle's direction, or the chord's where the adjacent segment is linear
    (inf: a vertical handle, which no Hermite fit can keep)."""
    hl, hr = _points(keys, _LEFT), _points(keys, _RIGHT)
    linear = _field(keys, _INTERPOLATION, object) == "linear"
    chord = np.diff(fy) / np.diff(fx)
    with np.errstate(divide="ignore", invalid="ignore"):
        dx_r, dx_l = hr[:, 0] - fx, fx - hl[:, 0]
        handle_r = np.where(dx_r > 0, (hr[:, 1] - fy) / dx_r, np.inf)
        handle_l = np.where(dx_l > 0, (fy - hl[:, 1]) / dx_l, np.inf)
    right, left = np.full(fx.shape[0], np.inf), np.full(fx.shape[0], np.inf)
    right[:-1] = np.where(linear[:-1], chord, handle_r[:-1])
    left[1:] = np.where(linear[:-1], chord, handle_l[1:])
    return left, right


def _costs(samples: _Samples, fx, fy, left, right, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Max |Hermite fit − original| over the samples between keys a and b, per pair.

    The fit in the segment's parameter u = (frame − fa)/(fb − fa) is the cubic
    ya + u(c1 + u(c2 + u·c3)) with end slopes ``right[a]`` and ``left[b]``.
    """
    ia, ib = samples.index[a], samples.index[b]
    lengths = ib - ia + 1
    starts = np.cumsum(lengths) - lengths
    span = fx[b] - fx[a]
    ya, yb = fy[a], fy[b]
    per_pair = np.empty((6, a.shape[0]))
    with np.errstate(invalid="ignore", over="ignore"):
        ma, mb = right[a] * span, left[b] * span
        per_pair[0] = ya
        per_pair[1] = ma
        per_pair[2] = 3.0 * (yb - ya) - 2.0 * ma - mb
        per_pair[3] = 2.0 * (ya - yb) + ma + mb
        per_pair[4] = fx[a]
        per_pair[5] = 1.0 / span
        # one repeat gives every sample its pair's numbers
        c0, c1, c2, c3, x0, scale = np.repeat(per_pair, lengths, axis=1)
        idx = np.arange(starts[-1] + lengths[-1]) + np.repeat(ia - starts, lengths)
        u = samples.x[idx]
        u -= x0
        u *= scale
        fit = c3 * u
        fit += c2
        fit *= u
        fit += c1
        fit *= u
        fit += c0
        fit -= samples.y[idx]
        np.abs(fit, out=fit)
    cost = np.maximum.reduceat(fit, starts)
    cost[~(np.isfinite(ma) & np.isfinite(mb) & np.isfinite(cost))] = np.inf
    return cost


def _decimate_run(keys, lo: int, hi: int, remove: int | None, limit: float | None,
                  source: FCurve, exact: bool
                  ) -> tuple[list[int], list[tuple[int, int, tuple, tuple]]]:
    """Knot removal on keys lo..hi (ends kept; ``keys`` are only read).

    Returns the indices of the removed keys and the new segments as
    ``(a, b, right handle of a, left handle of b)``, indices into ``keys``.
    """
    count = hi - lo + 1
    if count < 3 or remove == 0:
        return [], []
    run = keys[lo:hi + 1]
    fx, fy = _field(run, _FRAME), _field(run, _VALUE)
    samples = _Samples(source, fx)
    left, right = _slopes(run, fx, fy)
    fitted = np.isin(_field(run, _INTERPOLATION, object), _FITTED)
    removable = np.zeros(count, dtype=bool)
    removable[1:-1] = fitted[:-2] & fitted[1:-1]

    def price(a, b):  # the cost of fitting one cubic from key a to key b
        c = _costs(samples, fx, fy, left, right, np.asarray(a), np.asarray(b))
        if limit is not None:
            c[c > limit] = np.inf  # a removal the error does not allow
        return c

    cost = np.full(count, np.inf)
    inner = np.nonzero(removable)[0]
    if inner.size:
        cost[inner] = price(inner - 1, inner + 1)
    if exact:
        heap = _KnotHeap(cost, removable, price)
        heap.run(remove)
        alive = np.array(heap.alive)
    else:
        alive = _rounds(cost, removable, price, remove)
    kept = np.nonzero(alive)[0]
    joined = np.nonzero(np.diff(kept) > 1)[0]  # kept neighbours with keys removed between
    a, b = kept[joined], kept[joined + 1]
    third = (fx[b] - fx[a]) / 3.0  # the new handles: a third along, directions kept
    right_handles = zip((fx[a] + third).tolist(), (fy[a] + right[a] * third).tolist(),
                        strict=True)
    left_handles = zip((fx[b] - third).tolist(), (fy[b] - left[b] * third).tolist(),
                       strict=True)
    segments = list(zip((lo + a).tolist(), (lo + b).tolist(), right_handles, left_handles,
                        strict=True))
    return (lo + np.nonzero(~alive)[0]).tolist(), segments


def _rounds(cost: np.ndarray, removable: np.ndarray, price, remove: int | None) -> np.ndarray:
    """The fast order: every local minimum of the cost (a knot cheaper than both living
    neighbours, which a heap would pop before either) goes in one vectorised round, by
    ratio at most half of the keys still to go, the cheapest first; then the neighbours
    are repriced.  Returns which knots are left."""
    count = cost.shape[0]
    prev, nxt = np.arange(-1, count - 1), np.arange(1, count + 1)
    alive = np.ones(count, dtype=bool)
    padded = np.append(cost, np.inf)  # nxt of the last key reads the pad
    removed = 0
    while remove is None or removed < remove:
        knots = np.nonzero(np.isfinite(padded[:-1]))[0]
        if knots.size == 0:
            break
        c = padded[knots]
        knots = knots[(c < padded[prev[knots]]) & (c <= padded[nxt[knots]])]
        if remove is not None:
            take = max(1, (remove - removed + 1) // 2)
            knots = knots[np.argsort(padded[knots], kind="stable")[:take]]
        alive[knots] = False
        padded[knots] = np.inf
        removed += knots.size
        p, q = prev[knots], nxt[knots]
        nxt[p], prev[q] = q, p
        dirty = np.unique(np.concatenate([p, q]))
        dirty = dirty[removable[dirty]]
        if dirty.size:
            padded[dirty] = price(prev[dirty], nxt[dirty])
    return alive


class _KnotHeap:
    """Blender's greedy knot removal: the cheapest knot first, one at a time, its
    neighbours repriced; the order a heap gives, worked in batches.

    The cheapest knot is always cheaper than both of its neighbours (a local minimum),
    and removing one local minimum leaves the cost of every other one as it was (its
    neighbours stay).  So a batch of the cheapest local minima goes in the heap's order
    until the heap would take something else: a repriced neighbour, or the knot beyond
    it, which may now be cheaper than both of its neighbours.  The neighbours' new
    prices, for each way their sides can go (the left minimum removed, the right, or
    both), are computed for the whole batch in three vectorised calls, and the batch is
    replayed up to that point.  Costs are plain lists: the loop reads them one by one.
    """

    def __init__(self, cost: np.ndarray, removable: np.ndarray, price):
        n = cost.shape[0]
        self.cost = cost.tolist()
        self.removable = removable.tolist()
        self.price = price
        self.prev = list(range(-1, n - 1))
        self.next = list(range(1, n + 1))
        self.alive = [True] * n
        self.heap = [(c, k) for k, c in enumerate(self.cost) if self._is_minimum(k)]
        heapq.heapify(self.heap)

    def _is_minimum(self, k: int) -> bool:
        """A living knot cheaper than both neighbours (ties: the earlier one wins)."""
        c = self.cost[k]
        return (self.alive[k] and c != math.inf and c < self.cost[self.prev[k]]
                and c <= self.cost[self.next[k]])

    def run(self, remove: int | None) -> None:
        removed, size = 0, 32
        while remove is None or removed < remove:
            batch = self._cheapest(size if remove is None else min(size, remove - removed))
            if not batch:
                return
            done = self._replay(batch)
            for k in batch[done:]:
                heapq.heappush(self.heap, (self.cost[k], k))
            removed += done
            size = min(4096, max(16, 2 * done))

    def _cheapest(self, size: int) -> list[int]:
        batch = []
        heap = self.heap
        while heap and len(batch) < size:
            c, k = heapq.heappop(heap)
            if c == self.cost[k] and self._is_minimum(k):
                batch.append(k)
        return batch

    def _replay(self, batch: list[int]) -> int:
        """Remove the leading knots of ``batch`` (local minima, cheapest first) the heap
        would take before anything else; returns how many went."""
        cost, prev, nxt, removable = self.cost, self.prev, self.next, self.removable
        chosen = set(batch)
        near = sorted({j for k in batch for j in (prev[k], nxt[k])
                       if removable[j] and j not in chosen})
        gone_left = [prev[j] in chosen for j in near]
        gone_right = [nxt[j] in chosen for j in near]
        outer_left = [prev[prev[j]] if g else prev[j] for j, g in zip(near, gone_left,
                                                                       strict=True)]
        outer_right = [nxt[nxt[j]] if g else nxt[j] for j, g in zip(near, gone_right,
                                                                     strict=True)]
        prices = [None]  # by the sides that went: 1 left, 2 right, 3 both
        for mask, a, b in ((gone_left, outer_left, [nxt[j] for j in near]),
                           (gone_right, [prev[j] for j in near], outer_right),
                           ([x and y for x, y in zip(gone_left, gone_right, strict=True)],
                            outer_left, outer_right)):
            out = [math.inf] * len(near)
            pick = [n for n, m in enumerate(mask) if m]
            if pick:
                for n, c in zip(pick, self.price([a[n] for n in pick],
                                                 [b[n] for n in pick]).tolist(), strict=True):
                    out[n] = c
            prices.append(out)
        slot = {j: n for n, j in enumerate(near)}
        side = [0] * len(near)
        bound: list[tuple[float, int]] = []  # what the heap could take instead: (price, slot)
        done = 0
        for k in batch:
            while bound and bound[0][1] >= 0 and bound[0][0] != cost[near[bound[0][1]]]:
                heapq.heappop(bound)  # a neighbour repriced again since
            if done and bound and cost[k] > bound[0][0]:
                break
            done += 1
            self.alive[k] = False
            cost[k] = math.inf
            p, q = prev[k], nxt[k]
            nxt[p], prev[q] = q, p
            for j, bit, beyond in ((p, 2, prev), (q, 1, nxt)):
                n = slot.get(j)
                if n is None:
                    continue
                side[n] |= bit
                cost[j] = prices[side[n]][n]
                heapq.heappush(bound, (cost[j], n))
                x = beyond[j]  # past the neighbour: it may now be a local minimum
                if cost[x] != math.inf and x not in chosen:
                    heapq.heappush(bound, (cost[x], -1))
        for k in batch[:done]:  # new local minima around the removed knots
            for j in (prev[k], nxt[k]):
                for m in (prev[j], j, nxt[j]):
                    if 0 <= m < len(cost) and self._is_minimum(m):
                        heapq.heappush(self.heap, (cost[m], m))
        return done


def _freeze(keys) -> None:
    """Keep the handles refitted neighbours now have (update() would recompute automatic
    ones): automatic → aligned when a key's two handles are in line, else free (a linear
    segment's chord need not match the other side); vector → free; aligned → free where
    the handles are not in line (an aligned side would turn the other one)."""
    if not keys:
        return
    p = np.stack([_field(keys, _FRAME), _field(keys, _VALUE)], axis=1)
    dl = p - _points(keys, _LEFT)
    dr = _points(keys, _RIGHT) - p
    cross = dl[:, 0] * dr[:, 1] - dl[:, 1] * dr[:, 0]
    in_line = np.abs(cross) <= 1e-9 * np.hypot(*dl.T) * np.hypot(*dr.T)
    sides = _field(keys, _LEFT_TYPE, object), _field(keys, _RIGHT_TYPE, object)
    bent_aligned = ~in_line & ((sides[0] == "aligned") | (sides[1] == "aligned"))
    frozen = []
    for types in sides:
        out = types.copy()
        automatic = np.isin(types, AUTO_HANDLE_TYPES)
        out[automatic & in_line] = "aligned"
        out[(automatic & ~in_line) | (types == "vector")
            | (bent_aligned & (types == "aligned"))] = "free"
        frozen.append(out.tolist())
    for key, left, right in zip(keys, *frozen, strict=True):
        key.handle_left_type = left
        key.handle_right_type = right


def decimate(curve: FCurve, selected=None, *, ratio: float | None = None,
             error: float | None = None, exact: bool = False) -> FCurve:
    """Remove keys by ``ratio`` (share of the selected keys, 0..1) or within ``error``.

    Parameters
    ----------
    curve : FCurve
        Not changed.
    selected : iterable of int or None
        Key indices (None: every key, the curve's ends kept).
    ratio : float, 0..1
        Remove this share of the selected keys (Blender's target: ceil(n − selected·ratio)
        keys left in each widened run), the cheapest first.
    error : float >= 0
        Remove keys while the curve stays within ``error`` (value units) of the original.

    exact : bool
        Remove in exactly the order of a heap popping one knot at a time (Blender's),
        which is several times slower on long curves; by default whole rounds of local
        minima go at once (see the module's notes), which differs from it by a few keys.

    Exactly one of ``ratio`` and ``error`` is given.

    Returns
    -------
    FCurve
        A new, updated curve; kept keys keep their types.
    """
    if (ratio is None) == (error is None):
        raise ValueError("decimate needs exactly one of ratio and error")
    share = limit = None
    if ratio is not None:
        share = check_number("ratio", ratio)
        if not 0.0 <= share <= 1.0:
            raise ValueError(f"ratio must be within 0..1, got {share:g}")
    else:
        limit = check_number("error", error)
        if limit < 0.0:
            raise ValueError(f"error must be 0 or more, got {limit:g}")
    source = evaluable(curve)  # read only: the result is made of copies of its keys
    keys = source.keys
    n = len(keys)
    if selected is None:
        runs = [(0, n - 1, n)] if n else []
    else:
        runs = _widened_runs(check_selection(n, selected), n)
    dead = np.zeros(n, dtype=bool)
    segments = []
    for lo, hi, picked in runs:
        remove = None
        if share is not None:
            length = hi - lo + 1
            remove = length - math.ceil(length - picked * share - 1e-9)
        removed, new = _decimate_run(keys, lo, hi, remove, limit, source, exact)
        dead[removed] = True
        segments += new
    kept = np.nonzero(~dead)[0]
    out_keys = copy_keys([keys[i] for i in kept.tolist()])
    position = np.cumsum(~dead) - 1  # a kept key's index in out_keys
    if source.auto_smoothing == "cont_accel":
        for lo, hi, _ in runs:
            _freeze(out_keys[position[lo]:position[hi] + 1])
    ends = []
    for a, b, right_handle, left_handle in segments:
        ka, kb = out_keys[position[a]], out_keys[position[b]]
        ka.handle_right, kb.handle_left = right_handle, left_handle
        if ka.interpolation == "linear":
            ka.interpolation = "bezier"
        ends += [position[a], position[b]]
    _freeze([out_keys[i] for i in sorted(set(ends))])
    out = copy_curve(curve, keys=out_keys)
    out.update()
    return out


def _widened_runs(chosen: list[int], n: int) -> list[tuple[int, int, int]]:
    """Runs of selected keys widened by one key on each side: (first, last, selected)."""
    runs = []
    start = prev = None
    for i in chosen + [None]:
        if i is not None and prev is not None and i == prev + 1:
            prev = i
            continue
        if start is not None:
            runs.append((max(start - 1, 0), min(prev + 1, n - 1), prev - start + 1))
        start = prev = i
    return runs


__all__ = ["SAMPLES_PER_FRAME", "DEFAULT_RATIO", "decimate"]
