"""The editor's IK tools: add a constraint without a jump, drag its target, bake to keys."""

from __future__ import annotations

import numpy as np
import pytest

from app.document import Document, dumps
from app.editor.edits import EditRefused, set_value
from app.editor.ik_tools import add_ik, bake_rig, remove_ik
from app.editor.state import EditorState


def _state() -> EditorState:
    doc = Document.from_dict({
        "format": "inbetween", "version": 2, "frame_start": 1, "frame_end": 24,
        "objects": [{"name": "rig", "kind": "armature", "location.x": 1.0, "rotation": 15,
                     "bones": [{"name": "upper", "head": [0, 0], "length": 1.0,
                                "rotation": 40},
                               {"name": "lower", "parent": "upper", "head": [1.0, 0],
                                "length": 0.8, "rotation": -70}]}],
        "tracks": [{"target": "rig/upper/rotation",
                    "keys": [{"frame": 1, "value": 40.0}, {"frame": 24, "value": 10.0}]}]})
    return EditorState(doc, None)


def test_add_ik_keeps_the_pose_and_drags_with_its_target():
    state = _state()
    before = state.scene.evaluate(state.frame)
    text = dumps(state.doc)
    name = add_ik(state, "rig", "lower")
    assert state.selection.active_object == name
    bone = state.doc.object("rig").bone("lower")
    assert bone.ik.chain == 2 and bone.ik.bend == -1  # the elbow's present (clockwise) bend
    after = state.scene.evaluate(state.frame)
    for b in ("upper", "lower"):
        np.testing.assert_allclose(after.bones[("rig", b)].tail, before.bones[("rig", b)].tail,
                                   atol=1e-9)
    # dragging the target poses the chain
    set_value(state, f"{name}/location.x", 1.2)
    set_value(state, f"{name}/location.y", -0.6)
    pose = state.scene.evaluate(state.frame)
    np.testing.assert_allclose(pose.bones[("rig", "lower")].tail,
                               (pose.world[name] @ [0, 0, 1])[:2], atol=1e-9)
    # one undo step each
    state.undo()
    state.undo()
    state.undo()
    assert dumps(state.doc) == text


def test_bake_turns_the_ik_into_keys_that_pose_the_same():
    state = _state()
    name = add_ik(state, "rig", "lower")
    set_value(state, f"{name}/location.y", 0.9)
    frames = np.arange(1, 25, 1.0)
    rigged = state.scene.evaluate_poses(frames)
    count = bake_rig(state, 1, 24)
    assert count >= 2
    assert state.doc.object("rig").bone("lower").props["ik_mix"] == 0.0
    baked = state.scene.evaluate_poses(frames)
    for a, b in zip(rigged, baked, strict=True):
        np.testing.assert_allclose(b.bones[("rig", "lower")].tail,
                                   a.bones[("rig", "lower")].tail, atol=2e-3)
    assert state.history.undo_label == "Bake IK and physics to keys"
    state.undo()
    assert state.doc.object("rig").bone("lower").props["ik_mix"] == 1.0


def test_refusals_change_nothing():
    state = _state()
    text = dumps(state.doc)
    with pytest.raises(EditRefused, match="no bone"):
        add_ik(state, "rig", "elbow")
    with pytest.raises(EditRefused, match="no IK"):
        remove_ik(state, "rig", "lower")
    with pytest.raises(EditRefused, match="nothing to bake"):
        bake_rig(state, 1, 24)
    with pytest.raises(EditRefused, match="ends before"):
        bake_rig(state, 10, 2)
    add_ik(state, "rig", "lower")
    with pytest.raises(EditRefused, match="already"):
        add_ik(state, "rig", "lower")
    remove_ik(state, "rig", "lower")
    assert state.doc.object("rig").bone("lower").ik is None
    state.undo()
    state.undo()
    assert dumps(state.doc) == text
