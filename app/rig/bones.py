"""One armature's bones over a batch of frames: forward kinematics, then IK constraints.

Every step works on all bones (or all chains) at once, level by level of the
hierarchy, so a frame costs a few dozen array operations whatever the number
of bones:

* forward kinematics: every local matrix ``T(head + location) ·
  R(rest_rotation + rotation) · S(scale)`` in one call, then each depth level
  of the hierarchy composed with its parents in one batched product;
* IK: the constraints are grouped into *waves* (a constraint waits for every
  constraint that moves its inputs: see :mod:`app.rig.constraints`); the
  chains of a wave with the same length are solved together, in the space of
  each chain's root's parent (where a non-uniformly scaled parent is just an
  affine map), then the chains and everything below them are re-posed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.rig.constraints import IKPlan, solve_chain
from app.rig.ik import bend_from_pole
from app.rig.transforms import trs_matrices

# A chain with non-uniformly scaled bones of its own is solved again from the pose
# it reached, at most this many times (a local turn there is not the same turn in
# the chain's space), frame by frame until a pass changes nothing.
IK_PASSES = 16


@dataclass
class _Group:
    """Chains of one length solved together: indices stacked chain by chain."""

    plans: list[IKPlan]
    chains: np.ndarray  # (k, m) bone indices, root first
    ends: np.ndarray  # (k,)
    root_parents: np.ndarray  # (k,), -1 for a chain rooted at a root bone

    def __post_init__(self) -> None:
        # what every frame needs, worked out once per structure
        self.bones = self.chains.ravel()
        self.roots = self.chains[:, 0]
        self.targets = [p.target for p in self.plans]
        self.poles = [p.pole for p in self.plans if p.pole is not None]
        self.bends = np.array([p.bend for p in self.plans], dtype=np.float64)
        self.stretches = np.array([p.stretch for p in self.plans], dtype=bool)
        self.rooted = self.root_parents >= 0
        self.update = np.unique(np.concatenate([np.asarray(p.update, dtype=np.intp)
                                                for p in self.plans]))
        # the chains composed row by row: (root bones, other bones, their parents)
        self.rows: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        # set by BonePass: the chain bones' rest data and value-table rows, the mix rows
        self.rest_data = self.value_rows = self.mix_rows = None
        self._samples: tuple[np.ndarray, np.ndarray] | None = None  # per_sample's, by size

    def per_sample(self, frames: int) -> tuple[np.ndarray, np.ndarray]:
        """Bend signs and stretch flags of the chains repeated over ``frames`` samples each
        (fresh bend signs: the caller overwrites them where a pole decides)."""
        if self._samples is None or len(self._samples[1]) != len(self.plans) * frames:
            self._samples = (np.repeat(self.bends, frames), np.repeat(self.stretches, frames))
        bends, stretches = self._samples
        return (bends.copy() if self.poles else bends), stretches

    def plan_rows(self, parents: np.ndarray) -> None:
        for idx in self.chains.T:
            up = parents[idx]
            has = up >= 0
            self.rows.append((idx[~has], idx[has], up[has]))


class BonePass:
    """The bone pose of one armature, from the value table to armature-space matrices.

    Parameters
    ----------
    parents : parent index of each bone (parents first), -1 for roots
    heads, lengths, rest_rotations : the bones' rest data
    rows : property → (n_bones,) rows of the value table
    constraints : the armature's IK plans in solve order
    """

    def __init__(self, parents, heads, lengths, rest_rotations, rows: dict[str, np.ndarray],
                 constraints: list[IKPlan]):
        self.parents = np.asarray(parents, dtype=np.intp)
        self.heads = np.asarray(heads, dtype=np.float64).reshape(-1, 2)
        self.lengths = np.asarray(lengths, dtype=np.float64)
        self.rest = np.asarray(rest_rotations, dtype=np.float64)
        self.rows = rows
        n = len(self.parents)
        depth = np.zeros(n, dtype=np.intp)
        for j in range(n):
            depth[j] = depth[self.parents[j]] + 1 if self.parents[j] >= 0 else 0
        self.depth = depth
        self.levels = [np.flatnonzero(depth == d) for d in range(int(depth.max()) + 1)] \
            if n else []
        self.waves = _waves(constraints, n)
        for wave in self.waves:
            for group in wave:
                group.plan_rows(self.parents)
                # the chain bones' rest data and value rows, for their local matrices
                b = group.bones
                group.rest_data = (self.heads[b, 0, None], self.heads[b, 1, None],
                                   self.rest[b, None])
                group.value_rows = tuple(rows[prop][b] for prop in (
                    "location.x", "location.y", "rotation", "scale.x", "scale.y"))
                group.mix_rows = rows["ik_mix"][group.ends]
        self._all_levels = self._level_plan(np.ones(n, dtype=bool))
        # the bones each wave re-poses after solving: everything below its chains (the
        # chains themselves are composed by the solve, from parents no wave-mate moves)
        self._wave_levels = []
        for wave in self.waves:
            moved = np.zeros(n, dtype=bool)
            for group in wave:
                moved[group.update] = True
            for group in wave:
                moved[group.bones] = False
            self._wave_levels.append(self._level_plan(moved))

    # -- forward kinematics -------------------------------------------------

    def locals(self, values: np.ndarray, turn: np.ndarray, stretch: np.ndarray,
               bones: np.ndarray | None = None) -> np.ndarray:
        """Local matrices of ``bones`` (all when None), (k, F, 3, 3); ``turn`` degrees and
        ``stretch`` (x-scale factor) per bone and frame, (n_bones, F)."""
        b = slice(None) if bones is None else bones
        r = self.rows
        return trs_matrices(
            self.heads[b, 0, None] + values[r["location.x"][b]],
            self.heads[b, 1, None] + values[r["location.y"][b]],
            self.rest[b, None] + values[r["rotation"][b]] + turn[b],
            values[r["scale.x"][b]] * stretch[b],
            values[r["scale.y"][b]],
        )

    def _level_plan(self, only: np.ndarray) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """The bones of mask ``only`` by depth level, as (roots, others, their parents)."""
        plan = []
        for level in self.levels:
            idx = level[only[level]]
            if len(idx):
                parents = self.parents[idx]
                roots = parents < 0
                plan.append((idx[roots], idx[~roots], parents[~roots]))
        return plan

    def chain_locals(self, group: _Group, values: np.ndarray, turn: np.ndarray,
                     stretch: np.ndarray) -> np.ndarray:
        """:meth:`locals` of a group's chain bones, from the index arrays made once."""
        hx, hy, rest = group.rest_data
        lx, ly, rot, sx, sy = group.value_rows
        b = group.bones
        return trs_matrices(hx + values[lx], hy + values[ly], rest + values[rot] + turn[b],
                            values[sx] * stretch[b], values[sy])

    def compose(self, local: np.ndarray, space: np.ndarray, only: np.ndarray | None = None):
        """Armature-space matrices parents first, in place (``only``: a mask of bones)."""
        plan = self._all_levels if only is None else self._level_plan(only)
        _compose_levels(plan, local, space)

    # -- the whole pass -----------------------------------------------------

    def pose(self, values: np.ndarray, points_of) -> np.ndarray:
        """Armature-space bone matrices (n_bones, F, 3, 3): FK, then every IK wave.

        ``points_of(refs, space)``: IK targets or poles ``(kind, name)`` in armature space,
        (k, F, 2), given the bone matrices so far.
        """
        n, frames = len(self.parents), values.shape[1]
        turn = np.zeros((n, frames))
        stretch = np.ones((n, frames))
        local = self.locals(values, turn, stretch)
        space = np.empty_like(local)
        self.compose(local, space)
        for wave, below in zip(self.waves, self._wave_levels, strict=True):
            for group in wave:
                self._solve(group, values, local, space, turn, stretch, points_of)
            _compose_levels(below, local, space)
        return space

    def _solve(self, group: _Group, values, local, space, turn, stretch, points_of) -> None:
        k, m = group.chains.shape
        frames = values.shape[1]
        targets = points_of(group.targets, space)  # (k, F, 2)
        poles = [None] * k
        if group.poles:
            pole_points = iter(points_of(group.poles, space))
            poles = [next(pole_points) if p.pole is not None else None for p in group.plans]
        # solved in the space of each chain root's parent (None: all in armature space)
        to_parent = None
        rooted = group.rooted
        if rooted.any():
            to_parent = np.tile(np.eye(3), (k, frames, 1, 1))
            to_parent[rooted] = np.linalg.inv(space[group.root_parents[rooted]])
            targets = _apply(to_parent, targets)
        chain_bones = group.bones
        base_turn = turn[group.chains]  # (k, m, F), a copy (fancy indexing)
        roots = group.roots
        base_stretch = stretch[roots]  # (k, F), a copy
        total = factor = None  # the first pass sets them
        stacked = group.plans[0]
        active = np.ones((k, frames), dtype=bool)
        end_length = self.lengths[group.ends, None, None]
        joints = np.empty((k, frames, m + 1, 2))
        for _ in range(IK_PASSES):
            chain_space = space[group.chains]  # (k, m, F, 3, 3)
            joints[:, :, :m] = chain_space[..., :2, 2].transpose(0, 2, 1, 3)
            end = chain_space[:, -1]  # the end bone's tail: its head + length along its x
            joints[:, :, m] = end[..., :2, 2] + end[..., :2, 0] * end_length
            solve_in = joints if to_parent is None else _apply(to_parent[:, :, None], joints)
            degrees, more = _solve_stacked(group, stacked, solve_in, targets, poles, to_parent)
            # row by row (chain and frame), so that a frame's pose never depends on the
            # other frames of the batch
            if _:
                degrees = degrees * active[:, None, :]
                total += degrees
                factor *= np.where(active, more, 1.0)
            else:  # every row is active on the first pass
                total, factor = degrees, more
            turn[group.chains] = base_turn + total
            if group.stretches.any():
                stretch[roots] = base_stretch * factor
            chain_local = self.chain_locals(group, values, turn, stretch)
            local[chain_bones] = chain_local
            self._compose_chains(group, local, space)
            if _uniform_scales(values[group.value_rows[3]] * stretch[chain_bones],
                               values[group.value_rows[4]], chain_local):
                break  # no row needs another pass
            active &= ~_uniform_rows(chain_local.reshape(k, m, frames, 3, 3))
            active &= np.abs(degrees).max(axis=1) >= 1e-10
            if not active.any():
                break
        mix = np.minimum(np.maximum(values[group.mix_rows], 0.0), 1.0)
        if (mix == 1.0).all():
            return  # the chains are posed already
        turn[group.chains] = base_turn + total * mix[:, None, :]
        stretch[roots] = base_stretch * ((factor - 1.0) * mix + 1.0)
        local[chain_bones] = self.chain_locals(group, values, turn, stretch)
        self._compose_chains(group, local, space)

    def _compose_chains(self, group: _Group, local, space) -> None:
        _compose_levels(group.rows, local, space)


def _compose_levels(plan, local: np.ndarray, space: np.ndarray) -> None:
    """Compose (roots, others, their parents) steps in order, in place."""
    for roots, idx, parents in plan:
        if len(roots):
            space[roots] = local[roots]
        if len(idx):
            space[idx] = space[parents] @ local[idx]


def _apply(matrices: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Affine matrices (..., 3, 3) applied to points (..., 2), broadcasting."""
    return np.einsum("...ij,...j->...i", matrices[..., :2, :2], points) + matrices[..., :2, 2]


def _solve_stacked(group: _Group, plan: IKPlan, joints, targets, poles, to_parent):
    """Every chain of a group at once: (k, m, F) degrees and (k, F) stretch factors."""
    k, frames = targets.shape[:2]
    m = group.chains.shape[1]
    flat_joints = joints.reshape(k * frames, m + 1, 2)
    flat_targets = targets.reshape(k * frames, 2)
    bends, stretches = group.per_sample(frames)
    for i, pole in enumerate(poles):
        if pole is not None:  # the pole decides the bend of its chain, frame by frame
            s = slice(i * frames, (i + 1) * frames)
            if to_parent is not None:
                pole = _apply(to_parent[i], pole)
            bends[s] = bend_from_pole(flat_joints[s, 0], flat_targets[s], pole)
    degrees, factor = solve_chain(plan, flat_joints, flat_targets, None, None, bend=bends,
                                  stretch=stretches)
    return degrees.reshape(m, k, frames).transpose(1, 0, 2), factor.reshape(k, frames)


def _waves(constraints: list[IKPlan], n_bones: int) -> list[list[_Group]]:
    """Constraints in waves of mutually independent ones, each wave grouped by chain length.

    A constraint goes in the wave after the last one holding a constraint it depends on
    (``constraints`` is already in a valid solve order, so earlier ones come first).
    """
    wave_of: list[int] = []
    waves: list[list[IKPlan]] = []
    for i, plan in enumerate(constraints):
        inputs, update = set(plan.inputs), set(plan.update)
        level = 0
        for j in range(i):
            other = constraints[j]
            # either reads what the other moves: the later one waits for a later wave
            if inputs & set(other.update) or update & set(other.inputs):
                level = max(level, wave_of[j] + 1)
        wave_of.append(level)
        while len(waves) <= level:
            waves.append([])
        waves[level].append(plan)
    out = []
    for wave in waves:
        by_length: dict[int, list[IKPlan]] = {}
        for plan in wave:
            by_length.setdefault(len(plan.chain), []).append(plan)
        groups = []
        for plans in by_length.values():
            chains = np.array([p.chain for p in plans], dtype=np.intp)
            groups.append(_Group(plans, chains, np.array([p.end for p in plans]),
                                 np.array([p.root_parent for p in plans], dtype=np.intp)))
        out.append(groups)
    return out


def _uniform_scales(sx: np.ndarray, sy: np.ndarray, matrices: np.ndarray) -> bool:
    """Whether every matrix is a rotation times a uniform scale because its x and y scales
    are equal (finite and below 1e150, so that no square overflows): then
    :func:`_uniform_rows` is true everywhere, exactly (its two column lengths are the same
    two squares summed in either order, its dot product ``-P + P``), found with fewer
    operations."""
    return bool((sx == sy).all() and (np.abs(sx) < 1e150).all()
                and np.isfinite(matrices).all())


def _uniform_rows(matrices: np.ndarray) -> np.ndarray:
    """(k, m, F, 3, 3) → (k, F): every one of the m matrices is a rotation times a uniform
    scale (then a local turn is the same turn in the chain's space)."""
    a = matrices[..., :2, :2]
    # a similarity has columns of equal length at right angles
    c0 = a[..., 0, 0] ** 2 + a[..., 1, 0] ** 2
    c1 = a[..., 0, 1] ** 2 + a[..., 1, 1] ** 2
    dot = a[..., 0, 0] * a[..., 0, 1] + a[..., 1, 0] * a[..., 1, 1]
    size = 1e-12 * (c0 + c1)
    return ((np.abs(c0 - c1) <= size) & (np.abs(dot) <= size)).all(axis=1)
