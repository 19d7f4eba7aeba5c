"""Inverse kinematics in the plane (pure numpy, vectorized over a batch of frames).

Two solvers, both working on joint positions in one space (the scene uses the
armature's local space):

* :func:`two_bone`: the exact law-of-cosines solution for a chain of two bones
  (Spine 4.2's ``IkConstraint`` for uniformly scaled bones): the elbow angle
  from ``cos θ2 = (d² − l1² − l2²) / (2 l1 l2)``, folded when the target is too
  near, straight toward the target when it is out of reach.
* :func:`fabrik`: FABRIK (Aristidou & Lasenby 2011) for longer chains: forward
  and backward passes until the end is within ``tolerance × chain length`` of
  the target, straight toward the target when it is out of reach.  Near the
  target the last two bones are placed exactly by the two-bone solution from
  the joint before them, so the tolerance is met in a few passes.

Angles are radians, counter-clockwise; ``bend = +1`` bends the elbow
counter-clockwise (the second bone turns CCW from the first, Spine's
``bendPositive``), ``-1`` clockwise.  :func:`bend_from_pole` turns a pole point
into that sign (the elbow goes to the pole's side of the root→target line).
"""

from __future__ import annotations

import math

import numpy as np

#: FABRIK stops when the end is this close to the target, as a fraction of the
#: chain's length (the issue's "1e-9 of the chain length").
FABRIK_TOLERANCE = 1e-9
#: ... or after this many forward/backward passes (FABRIK converges linearly;
#: near a fully stretched pose it is slow, and a frame must stay bounded).
FABRIK_MAX_PASSES = 2000
#: Once FABRIK has the end this near the target (a fraction of the chain's length) the
#: last two bones are solved exactly, which ends the linear crawl of the last digits.
#: Small, so that the pose stays within ~20x this (of the chain) of plain FABRIK's and
#: never jumps between frames: from 1e-2 the finished poses of nearby targets differed
#: by a third of the chain.
FINISH_FRACTION = 1e-6

# the ufunc reductions themselves, without ndarray.any/sum's Python-level wrappers: a
# FABRIK pass is a few dozen calls on arrays of a few elements, where those wrappers show
_any = np.logical_or.reduce
_sum = np.add.reduce


def wrap_angle(a):
    """Angles wrapped into (-π, π]."""
    a = np.asarray(a, dtype=np.float64)
    return np.pi - np.mod(np.pi - a, 2.0 * np.pi)


def bend_from_pole(root, target, pole) -> np.ndarray:
    """The bend sign that puts the elbow on the pole's side of root→target.

    A pole left of the line root→target (counter-clockwise side) needs the
    second bone to turn clockwise (bend −1); on the line, +1.
    """
    root, target, pole = (np.asarray(v, dtype=np.float64) for v in (root, target, pole))
    t = target - root
    p = pole - root
    cross = t[..., 0] * p[..., 1] - t[..., 1] * p[..., 0]
    return np.where(cross > 0, -1.0, 1.0)


def two_bone(root, l1, l2, target, bend):
    """Exact two-bone IK.

    Parameters
    ----------
    root : (..., 2) the first bone's head
    l1, l2 : lengths of the two bones (> 0), scalars or (...,)
    target : (..., 2) where the second bone's tail should go
    bend : +1 or -1 (scalar or (...,))

    Returns
    -------
    (angle1, angle2): the first bone's absolute direction and the second
    bone's angle relative to the first, radians, each (...,).  Out of reach
    the chain is straight toward the target (angle2 = 0); nearer than
    ``|l1 − l2|`` it is folded (angle2 = ±π) with the end toward the target.
    """
    root = np.asarray(root, dtype=np.float64)
    target = np.asarray(target, dtype=np.float64)
    l1 = np.asarray(l1, dtype=np.float64)
    l2 = np.asarray(l2, dtype=np.float64)
    bend = np.where(np.asarray(bend) < 0, -1.0, 1.0)
    t = target - root
    tx, ty = t[..., 0], t[..., 1]
    d2 = tx * tx + ty * ty
    cos2 = (d2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    angle2 = np.arccos(np.minimum(np.maximum(cos2, -1.0), 1.0)) * bend
    a = l1 + l2 * np.cos(angle2)
    b = l2 * np.sin(angle2)
    angle1 = np.arctan2(ty * a - tx * b, tx * a + ty * b)
    # A target on the root itself has no direction: keep +x (any is a solution).
    return np.where(d2 > 0, angle1, 0.0), angle2


def fabrik(joints, target, tolerance: float = FABRIK_TOLERANCE,
           max_passes: int = FABRIK_MAX_PASSES) -> np.ndarray:
    """FABRIK on a batch of chains.

    Parameters
    ----------
    joints : (B, n+1, 2) joint positions (heads of the n bones, then the end
        tail) of the starting pose; the bone lengths are taken from it and
        the root (joint 0) stays where it is.
    target : (B, 2)
    tolerance : stop when ``|end − target| <= tolerance × chain length``.

    Returns
    -------
    (B, n+1, 2) solved joint positions; every bone keeps its length.  A chain
    whose target is out of reach points straight at it.  The bend of the
    starting pose is kept (FABRIK moves each joint as little as it can).
    """
    p = np.array(joints, dtype=np.float64, copy=True)
    target = np.asarray(target, dtype=np.float64)
    lengths = np.linalg.norm(np.diff(p, axis=1), axis=2)  # (B, n)
    reach = lengths.sum(axis=1)
    root = p[:, 0].copy()
    to_target = target - root
    distance = np.linalg.norm(to_target, axis=1)

    out_of_reach = distance >= reach
    if out_of_reach.any():
        safe = np.where(distance > 0, distance, 1.0)[:, None]
        direction = np.where(distance[:, None] > 0, to_target / safe, [1.0, 0.0])
        offsets = np.concatenate([np.zeros((len(p), 1)), np.cumsum(lengths, axis=1)], axis=1)
        straight = root[:, None, :] + offsets[..., None] * direction[:, None, :]
        p[out_of_reach] = straight[out_of_reach]

    limit = tolerance * reach
    n = lengths.shape[1]
    # The chains still being solved, compacted (finished ones are written back and
    # dropped), laid out joint-major as (n+1, 2, B) and lengths as (n, B): each step of a
    # pass is then a handful of ufuncs on contiguous rows, the per-call overhead that
    # dominates small batches.
    rows = np.flatnonzero(~out_of_reach)
    q = np.ascontiguousarray(p[rows].transpose(1, 2, 0))
    goal = np.ascontiguousarray(target[rows].T)
    lens = np.ascontiguousarray(lengths[rows].T)
    base, row_reach, row_limit = q[0].copy(), reach[rows], limit[rows]
    row_near = FINISH_FRACTION * row_reach
    # one comparison a pass tells whether any chain is near or done (mostly none is)
    row_gate = np.maximum(row_near if n >= 2 else row_limit, row_limit)
    steps = _Steps(q, goal, base, lens)
    with np.errstate(divide="ignore", invalid="ignore"):
        for _ in range(max_passes + 1):
            error = steps.error()
            if _ < max_passes and len(rows) and not _any(np.less_equal(error, row_gate)):
                steps.run()
                continue
            if n >= 2:
                # FABRIK converges linearly; once near, the last two bones are placed
                # exactly (law of cosines, keeping their bend) from the joint before them.
                near = (error > row_limit) & (error <= row_near)
                if near.any():
                    q = steps.q
                    finished = _finish_two(q[:, :, near].transpose(2, 0, 1), goal[:, near].T,
                                           lens[:, near].T)
                    q[:, :, near] = finished.transpose(1, 2, 0)
                    error = steps.error()
            done = error <= row_limit
            if done.any():
                q = steps.q
                p[rows[done]] = q[:, :, done].transpose(2, 0, 1)
                keep = ~done
                rows, q, goal, lens = rows[keep], q[:, :, keep], goal[:, keep], lens[:, keep]
                base, row_limit, row_near = base[:, keep], row_limit[keep], row_near[keep]
                row_gate = row_gate[keep]
                steps = _Steps(q, goal, base, lens)
            if not len(rows) or _ == max_passes:
                break
            steps.run()
    p[rows] = steps.q.transpose(2, 0, 1)  # any left at the pass limit: as far as they got
    return p


class _Steps:
    """FABRIK passes on joint-major rows (n+1, 2, B), with every row view and scratch buffer
    made once: a step is then five ufunc calls and nothing else.

    Two buffers take turns: a pass reads the pose from ``q`` and writes the next into the
    spare one, so the pose before the pass survives (for the careful fallback) without a
    copy.  ``q`` is the current pose; the caller may change it in place between passes."""

    def __init__(self, q, goal, base, lens):
        self.q, self.spare = q, np.empty_like(q)
        self.goal, self.base, self.lens = goal, base, lens
        self.v = np.empty_like(goal)
        self.v0, self.v1 = self.v
        self.d = np.empty(goal.shape[1])
        self._plans = {}  # id of the buffer read → its pass's row views, made when first run
        self._error = None  # the error of ``q`` as the last pass left it, until read

    def _plan(self, old, new):
        """Row views for a pass from ``old`` into ``new``: (joint read, anchor, bone length,
        joint written) forward from the end, then backward.  The forward pass stops short of
        the root: the backward pass puts it back in place before anything reads it."""
        n = len(self.lens)
        o, w, lrows = list(old), list(new), list(self.lens)
        forward = [(o[i], w[i + 1], lrows[i], w[i]) for i in range(n - 1, 0, -1)]
        backward = [(w[i + 1], w[i], lrows[i], w[i + 1]) for i in range(n)]
        return forward, backward, w[-1], w[0]

    def error(self) -> np.ndarray:
        """The distance of each chain's end from its target (a new array)."""
        error, self._error = self._error, None
        if error is not None:
            return error
        np.subtract(self.q[-1], self.goal, self.v)
        return np.hypot(self.v0, self.v1)

    def run(self) -> None:
        """One forward and one backward pass."""
        old, new = self.q, self.spare
        plan = self._plans.get(id(old))
        if plan is None:
            plan = self._plans[id(old)] = self._plan(old, new)
        self._fast(*plan)
        self.q, self.spare = new, old
        error = self.error()
        # A non-finite joint anywhere (a bone of zero length meeting its anchor, or a
        # non-finite input) spreads along the backward pass to the end, so the end's error
        # tells.  Then the same pass again, step by step, with the +x fallback where a
        # joint meets its anchor, from the pose before it (still in ``old``).
        # (a sum: one call; one that overflows only sends a finite pass the careful way,
        # which gives the same result wherever no joint meets its anchor)
        if math.isfinite(_sum(error)):
            self._error = error
            return
        new[...] = old
        _pass_with(new, self.goal, self.base, self.lens, len(self.lens), _place_safe)

    def _fast(self, forward, backward, end, root) -> None:
        v, v0, v1, d = self.v, self.v0, self.v1, self.d
        # forward: end onto the target, each joint back along the chain at bone length;
        # backward: root back in place, each joint forward at bone length.  The point at
        # ``length`` from the anchor toward the joint: anchor + v · (length / |v|).
        end[...] = self.goal
        for joint, anchor, length, out in forward:
            np.subtract(joint, anchor, v)
            np.divide(length, np.hypot(v0, v1, d), d)
            np.add(anchor, np.multiply(v, d, v), out)
        root[...] = self.base
        for joint, anchor, length, out in backward:
            np.subtract(joint, anchor, v)
            np.divide(length, np.hypot(v0, v1, d), d)
            np.add(anchor, np.multiply(v, d, v), out)


def _pass_with(q, goal, base, lens, n, place) -> None:
    """One pass step by step with ``place`` (the careful fallback of :class:`_Steps`)."""
    q[-1] = goal
    for i in range(n - 1, -1, -1):
        q[i] = place(q[i + 1], q[i], lens[i])
    q[0] = base
    for i in range(n):
        q[i + 1] = place(q[i], q[i + 1], lens[i])


def _place_safe(anchor: np.ndarray, toward: np.ndarray, length: np.ndarray) -> np.ndarray:
    """The point at ``length`` from ``anchor`` toward ``toward``, rows (2, B); +x where
    they coincide."""
    v = toward - anchor
    d = np.hypot(v[0], v[1])
    if (d > 0).all():
        return anchor + v * (length / d)
    safe = np.where(d > 0, d, 1.0)
    unit = np.where(d > 0, v / safe, np.array([[1.0], [0.0]]))
    return anchor + unit * length


def _finish_two(p: np.ndarray, target: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """The last two bones of each chain re-placed exactly onto the target, where they can
    reach it from the joint before them (other chains are returned unchanged)."""
    out = p.copy()
    base, elbow, end = p[:, -3], p[:, -2], p[:, -1]
    l1, l2 = lengths[:, -2], lengths[:, -1]
    d = np.linalg.norm(target - base, axis=1)
    ok = (d <= l1 + l2) & (d >= np.abs(l1 - l2))
    u, v = elbow - base, end - elbow
    bend = np.where(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0] < 0, -1.0, 1.0)
    a1, a2 = two_bone(base, l1, l2, target, bend)
    new_elbow = base + l1[:, None] * np.stack([np.cos(a1), np.sin(a1)], axis=1)
    new_end = new_elbow + l2[:, None] * np.stack([np.cos(a1 + a2), np.sin(a1 + a2)], axis=1)
    out[ok, -2] = new_elbow[ok]
    out[ok, -1] = new_end[ok]
    return out


def chain_angles(joints: np.ndarray) -> np.ndarray:
    """Absolute direction of each bone of a chain of joints, (B, n+1, 2) → (B, n) radians."""
    joints = np.asarray(joints, dtype=np.float64)
    v = joints[:, 1:] - joints[:, :-1]
    return np.arctan2(v[..., 1], v[..., 0])


def stretch_factor(reach, distance, mix=1.0) -> np.ndarray:
    """Scale along the chain that reaches a target beyond ``reach`` (1 within it), mixed."""
    reach = np.asarray(reach, dtype=np.float64)
    distance = np.asarray(distance, dtype=np.float64)
    s = np.where(distance > reach, distance / np.where(reach > 0, reach, 1.0), 1.0)
    return (s - 1.0) * np.asarray(mix, dtype=np.float64) + 1.0
