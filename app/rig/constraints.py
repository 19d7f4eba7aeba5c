"""An armature's IK constraints: the solve order, and one chain solved over a batch of frames.

The scene (:mod:`app.scene`) computes the FK pose of the bones, then for each
constraint in :func:`plan_constraints`' order asks :func:`solve_chain` for the
change of each chain bone's local rotation (and the chain's stretch), and
re-poses the chain and everything below it before the next constraint.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.rig.ik import bend_from_pole, chain_angles, fabrik, stretch_factor, two_bone, wrap_angle


@dataclass
class IKPlan:
    """One IK constraint, resolved to indices."""

    chain: list[int]  # bone indices from the chain's root to its end bone
    target: tuple[str, str]  # ("object" | "bone", name)
    pole: tuple[str, str] | None
    bend: float
    stretch: bool
    end: int  # the bone carrying the constraint (its ik_mix is the mix)
    update: list[int]  # chain bones and their descendants, parents first
    inputs: list[int]  # bones whose pose it reads: the chain, its ancestry, target's, pole's
    root_parent: int  # parent of the chain's root bone, -1 for none


def plan_constraints(bones) -> list[IKPlan]:
    """The IK constraints of an armature's bones (parents first), in the order to solve them.

    A constraint is solved after every constraint that moves its target or pole bone or a
    bone above its chain.  Raises ``ValueError`` for a chain longer than the bone's
    ancestry, a target bone inside or below the chain, or a cycle (the loader refuses
    these first, with the JSON path).
    """
    position = {b.name: j for j, b in enumerate(bones)}
    parents = [position[b.parent] if b.parent is not None else -1 for b in bones]
    children: list[list[int]] = [[] for _ in bones]
    for j, p in enumerate(parents):
        if p >= 0:
            children[p].append(j)

    def ancestry(j: int) -> set[int]:
        out = set()
        while j >= 0:
            out.add(j)
            j = parents[j]
        return out

    def below(roots) -> set[int]:
        out, stack = set(), list(roots)
        while stack:
            j = stack.pop()
            if j not in out:
                out.add(j)
                stack.extend(children[j])
        return out

    plans = []
    for end, bone in enumerate(bones):
        ik = bone.ik
        if ik is None:
            continue
        chain = [end]
        while len(chain) < ik.chain:
            if parents[chain[-1]] < 0:
                raise ValueError(f"bone {bone.name!r}: IK chain {ik.chain} is longer than "
                                 "its ancestry")
            chain.append(parents[chain[-1]])
        chain.reverse()
        moved = below([chain[0]])
        for ref in (ik.target, ik.pole):
            if ref is not None and ref.kind == "bone" and position.get(ref.name) in moved:
                raise ValueError(f"bone {bone.name!r}: IK target {ref.name!r} is moved by "
                                 "its own chain")
        inputs = ancestry(chain[0]) | set(chain)
        for ref in (ik.target, ik.pole):
            if ref is not None and ref.kind == "bone":
                inputs |= ancestry(position[ref.name])
        plans.append(IKPlan(
            chain=chain, target=(ik.target.kind, ik.target.name),
            pole=(ik.pole.kind, ik.pole.name) if ik.pole is not None else None,
            bend=-1.0 if ik.bend < 0 else 1.0, stretch=bool(ik.stretch), end=end,
            update=sorted(moved), inputs=sorted(inputs), root_parent=parents[chain[0]]))
    return _solve_order(plans)


def _solve_order(plans: list[IKPlan]) -> list[IKPlan]:
    needs = []
    for plan in plans:
        inputs = set(plan.inputs)
        needs.append({i for i, other in enumerate(plans)
                      if other is not plan and inputs & set(other.update)})
    order: list[int] = []
    state = [0] * len(plans)  # 0 new, 1 visiting, 2 done

    def visit(i: int) -> None:
        if state[i] == 2:
            return
        if state[i] == 1:
            raise ValueError("IK constraints depend on each other in a cycle")
        state[i] = 1
        for j in sorted(needs[i]):
            visit(j)
        state[i] = 2
        order.append(i)

    for i in range(len(plans)):
        visit(i)
    return [plans[i] for i in order]


def solve_chain(plan: IKPlan, joints: np.ndarray, target: np.ndarray, pole: np.ndarray | None,
                mix: np.ndarray, bend=None, stretch=None) -> tuple[np.ndarray, np.ndarray]:
    """Local rotation changes of the chain bones and the chain's stretch, over F samples.

    Parameters
    ----------
    joints : (F, m+1, 2) the chain's joints in the FK pose (each bone's head, then the end
        bone's tail), all in one space
    target, pole : (F, 2) in that space (pole None: the bend sign)
    mix : (F,) 0 = FK, 1 = IK (None: 1 everywhere)
    bend, stretch : per-sample bend signs and stretch flags (None: the plan's), so that
        several chains of one length can be solved as one batch

    Returns
    -------
    (m, F) degrees to add to each chain bone's local rotation (already mixed), and (F,)
    the factor on the chain root's x scale (1 without stretch; the bones below inherit
    it).  One bone aims at the target; two are solved exactly (law of cosines); longer
    chains with FABRIK, starting from the FK pose (which keeps its bend).
    """
    m = len(plan.chain)
    old = chain_angles(joints)  # (F, m)
    root = joints[:, 0]
    if m == 1:
        d = target - root
        new = np.arctan2(d[:, 1], d[:, 0])[:, None]
    elif m == 2:
        l1 = _norm(joints[:, 1] - joints[:, 0])
        l2 = _norm(joints[:, 2] - joints[:, 1])
        if pole is not None:
            bend = bend_from_pole(root, target, pole)
        elif bend is None:
            bend = plan.bend
        a1, a2 = two_bone(root, l1, l2, target, bend)
        new = np.stack([a1, a1 + a2], axis=1)
    else:
        new = chain_angles(fabrik(joints, target))
    turn = wrap_angle(new - old)  # absolute change of each bone's direction
    local = turn.copy()  # each bone's turn less its parent's
    local[:, 1:] -= turn[:, :-1]
    degrees = np.degrees(wrap_angle(local)).T
    if mix is not None:
        mix = np.minimum(np.maximum(np.asarray(mix, dtype=np.float64), 0.0), 1.0)
        degrees = degrees * mix[None, :]
    else:
        mix = 1.0
    samples = len(joints)
    stretch = np.full(samples, plan.stretch) if stretch is None else np.asarray(stretch)
    factor = np.ones(samples)
    if stretch.any():
        reach = np.linalg.norm(np.diff(joints, axis=1), axis=2).sum(axis=1)
        far = stretch_factor(reach, np.linalg.norm(target - root, axis=1), mix)
        factor = np.where(stretch, far, 1.0)
    return degrees, factor


def _norm(v: np.ndarray) -> np.ndarray:
    """Lengths of (F, 2) vectors, the same sum of squares as ``np.linalg.norm(v, axis=1)``
    without its per-call overhead."""
    return np.sqrt(v[:, 0] * v[:, 0] + v[:, 1] * v[:, 1])
