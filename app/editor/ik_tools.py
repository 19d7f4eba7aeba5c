"""IK and physics tools of the editor: add or remove an IK constraint, bake rigs to keys.

Every function is one undoable edit (``state.edit``) or raises
:class:`~app.editor.edits.EditRefused` with the one line the status bar shows,
having changed nothing.

* :func:`add_ik`: the selected bone becomes the end of an IK chain; a target
  empty is created at its tail (a child of the armature, so it rides along),
  the chain's bend is the one the pose has now, so nothing jumps.  Dragging the
  empty then poses the chain (the viewport moves objects already).
* :func:`remove_ik`: the constraint goes; its target empty stays.
* :func:`bake_rig`: "Bake IK to FK keys" (and physics): every IK chain and
  physics body becomes plain keys over a frame range, minimal within a
  tolerance (:mod:`app.rig.bake`), with the baked constraints' mixes keyed to 0
  there.
"""

from __future__ import annotations

import math

import numpy as np

from app.editor.add_objects import object_name
from app.editor.edits import EditRefused
from app.editor.state import EditorState

#: The chain a new IK constraint gets: the bone and its parent (an arm or a leg).
DEFAULT_CHAIN = 2


def _bone(state: EditorState, armature: str, bone: str):
    try:
        arm = state.doc.object(armature)
        return arm, arm.bone(bone)
    except KeyError as err:
        raise EditRefused(f"no bone {bone!r} in {armature!r}") from err


def _ancestry_depth(arm, bone) -> int:
    """How many bones a chain ending at ``bone`` can hold (the bone and its ancestors)."""
    parents = {b.name: b.parent for b in arm.bones}
    depth, name = 0, bone.name
    while name is not None:
        depth += 1
        name = parents[name]
    return depth


def add_ik(state: EditorState, armature: str, bone: str, chain: int = DEFAULT_CHAIN) -> str:
    """Constrain ``bone`` (the chain's end) to a new target empty at its tail; returns the
    empty's name, which is left selected."""
    from app.document import IKConstraint, SceneObject, TargetRef

    arm, end = _bone(state, armature, bone)
    if end.ik is not None:
        raise EditRefused(f"{bone} already has an IK constraint")
    chain = max(1, min(int(chain), _ancestry_depth(arm, end)))
    pose = state.scene.evaluate(state.frame)
    world = pose.world[armature]
    tail = np.linalg.solve(world, np.append(pose.bones[(armature, bone)].tail, 1.0))[:2]
    bend = 1
    if chain >= 2 and end.parent is not None:
        parent = pose.bones[(armature, end.parent)].matrix
        mine = pose.bones[(armature, bone)].matrix
        turn = math.atan2(mine[1, 0], mine[0, 0]) - math.atan2(parent[1, 0], parent[0, 0])
        bend = -1 if math.remainder(turn, 2 * math.pi) < 0 else 1
    name = object_name(state, f"{bone}_target")
    target = SceneObject(name=name, kind="empty", parent=armature)
    target.props["location.x"], target.props["location.y"] = float(tail[0]), float(tail[1])
    with state.edit(f"Add IK to {bone}"):
        state.doc.objects.append(target)
        end.ik = IKConstraint(target=TargetRef("object", name), chain=chain, bend=bend)
        state.touch([], geometry=True)
    state.selection.select_object(name)
    return name


def remove_ik(state: EditorState, armature: str, bone: str) -> None:
    """Drop the bone's IK constraint (its target stays, unconstrained)."""
    _, end = _bone(state, armature, bone)
    if end.ik is None:
        raise EditRefused(f"{bone} has no IK constraint")
    with state.edit(f"Remove IK from {bone}"):
        end.ik = None
        state.touch([])


def bake_rig(state: EditorState, start: float, end: float, tolerance: float = 1e-3,
             angle_tolerance: float = 0.05) -> int:
    """Bake every IK chain and physics body to keys over ``start..end``; returns how many
    channels got keys."""
    from app.rig.bake import apply_bake, bake_motion

    for label, value in (("start", start), ("end", end), ("tolerance", tolerance),
                         ("angle tolerance", angle_tolerance)):
        if not math.isfinite(value):
            raise EditRefused(f"bake: {label} must be a finite number")
    if end < start:
        raise EditRefused("bake: the range ends before it starts")
    try:
        result = bake_motion(state.doc, start, end, tolerance=tolerance,
                             angle_tolerance=angle_tolerance)
    except ValueError as err:
        raise EditRefused(f"bake: {err}") from err
    if not result.curves:
        raise EditRefused("bake: nothing to bake (no IK or physics moves anything)")
    with state.edit("Bake IK and physics to keys"):
        apply_bake(state.doc, result)
        state.touch()
    return len(result.curves)
