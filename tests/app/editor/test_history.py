"""Undo history and the edit / drag brackets of EditorState (no UI needed)."""

from __future__ import annotations

import pytest

from app.document import dumps, loads
from app.editor import edits
from app.editor.history import History
from app.editor.state import EditorState


def test_history_push_undo_redo_and_redo_tail():
    h = History()
    assert not h.push("nothing", "a", "a")          # no change, no entry
    assert h.push("one", "a", "b") and h.push("two", "b", "c")
    assert h.labels == ["one", "two"] and h.undo_label == "two"
    assert h.undo().before == "b"
    assert h.redo_label == "two"
    assert h.undo().before == "a" and h.undo() is None
    assert h.redo().after == "b"
    h.push("three", "b", "x")                        # a new edit drops the redo tail
    assert h.labels == ["one", "three"] and not h.can_redo


def test_history_limit_drops_the_oldest():
    h = History(limit=3)
    texts = "abcdef"
    for i in range(5):
        h.push(f"e{i}", texts[i], texts[i + 1])
    assert h.labels == ["e2", "e3", "e4"] and h.position == 3


def test_history_jump():
    h = History()
    h.push("one", "a", "b")
    h.push("two", "b", "c")
    assert h.jump(0) == "a" and h.position == 0
    assert h.jump(2) == "c" and h.jump(2) is None


@pytest.fixture
def state(scene_doc):
    return EditorState(scene_doc, None)


def test_edit_records_one_entry_and_nested_edits_merge(state):
    original = state.text()
    with state.edit("outer"):
        state.doc.object("box").props["rotation"] = 30.0
        with state.edit("inner"):
            state.doc.object("dot").props["rotation"] = 10.0
            state.touch([])
        state.touch([])
    assert state.history.labels == ["outer"]
    assert state.dirty
    state.undo()
    assert state.text() == original and not state.dirty
    state.redo()
    assert state.doc.object("box").props["rotation"] == 30.0


def test_edit_without_change_records_nothing(state):
    with state.edit("nothing"):
        pass
    assert state.history.labels == []


def test_failed_edit_restores_the_document(state):
    original = state.text()
    with pytest.raises(RuntimeError), state.edit("broken"):
        state.doc.object("box").props["rotation"] = 99.0
        state.touch([])
        raise RuntimeError("boom")
    assert state.text() == original and state.history.labels == []


def test_drag_is_one_entry_and_cancel_restores(state):
    original = state.text()
    state.begin_drag("Move box")
    for x in (1.0, 2.0, 3.0):
        edits.set_value(state, "box/location.x", x)
    state.end_drag()
    assert state.history.labels == ["Move box"]
    assert state.doc.object("box").props["location.x"] == 3.0
    state.begin_drag("Move again")
    edits.set_value(state, "box/location.x", 7.0)
    state.cancel_drag()
    assert state.doc.object("box").props["location.x"] == 3.0
    assert state.history.labels == ["Move box"]
    state.undo()
    assert state.text() == original


def test_undo_is_byte_identical_across_many_kinds_of_edit(state):
    original = state.text()
    edits.insert_key(state, "box/rotation", frame=5, value=45.0)
    edits.insert_key(state, "box/rotation", frame=12, value=-10.0)
    edits.rename_object(state, "box", "crate")
    edits.set_parent(state, "dot", "crate")
    edits.delete_key(state, "dot/location.y", frame=24)
    edits.delete_object(state, "arm")
    edits.rename_path(state, "arc", "swoop")
    texts = [state.text()]
    while state.undo():
        texts.append(state.text())
    assert texts[-1] == original
    assert len(texts) == 8
    # Each undo step is a distinct, valid document (dumps re-checks it).
    assert len(set(texts)) == 8
    assert all(dumps(loads(t)) == t for t in texts)


def test_touch_updates_handles_and_the_scene(state):
    index = state.track_index("dot/location.y")
    fc = state.fcurve(index)
    fc.keys[1].value = 10.0
    state.touch([index])
    # Evaluated through the rebuilt scene: the end key's new value.
    state.set_frame(24)
    assert abs(state.pose.values["dot/location.y"] - 10.0) < 1e-9


def test_insert_key_replaces_a_key_on_the_same_frame(state):
    t, k = edits.insert_key(state, "dot/location.y", frame=24, value=4.0)
    fc = state.fcurve(t)
    assert [key.frame for key in fc.keys] == [1.0, 24.0] and fc.keys[k].value == 4.0


def test_inserting_over_a_key_with_free_handles_moves_them_with_the_value(state):
    t = state.track_index("dot/location.y")
    key = state.fcurve(t).keys[1]
    key.handle_left_type = key.handle_right_type = "free"
    key.handle_left, key.handle_right = (20.0, key.value), (28.0, key.value)
    state.touch([t])
    _, k = edits.insert_key(state, "dot/location.y", frame=24, value=4.0)
    key = state.fcurve(t).keys[k]
    assert key.handle_left_type == "free"  # the key keeps its settings
    assert key.handle_left == pytest.approx((20.0, 4.0))
    assert key.handle_right == pytest.approx((28.0, 4.0))


def test_renaming_refuses_bad_names(state):
    with pytest.raises(edits.EditRefused, match="exists"):
        edits.rename_object(state, "box", "dot")
    with pytest.raises(edits.EditRefused, match="/"):
        edits.rename_object(state, "box", "a/b")
    with pytest.raises(edits.EditRefused, match="children"):
        edits.set_parent(state, "box", "box")
    assert state.history.labels == []


def test_playback_clock_drops_frames_and_loops(state):
    state.set_frame(1)
    state.playing = True
    # 1/16 s at 24 fps is 1.5 frames: one whole frame now, the half carried over.
    assert state.advance_playback(1 / 16) and state.frame == 2
    assert not state.advance_playback(1 / 96)                      # 0.5 + 0.25
    assert state.advance_playback(1 / 96) and state.frame == 3     # + 0.25 = 1 frame
    state.advance_playback(1 / 24)
    assert state.frame == 4
    # A slow UI frame of 1 s jumps 24 frames: 4 + 24 = 28 wraps to 4 in 1..24.
    state.advance_playback(1.0)
    assert state.frame == 4
    state.loop = False
    state.advance_playback(10.0)
    assert state.frame == 24 and not state.playing


def test_renames_carry_ik_targets_along():
    from pathlib import Path

    from app.document import load

    lamp = EditorState(load(Path(__file__).resolve().parents[3] / "assets" / "lamp.json"))
    arm = next(o for o in lamp.doc.objects if o.kind == "armature")
    end = next(b for b in arm.bones if b.ik is not None)
    target = end.ik.target.name
    before = lamp.pose.world[arm.name].copy()
    edits.rename_object(lamp, target, "controller")
    assert end.ik.target.name == "controller"
    loads(dumps(lamp.doc))  # the renamed document is still a valid one
    assert (lamp.pose.world[arm.name] == before).all()
    # a bone target follows its bone's new name
    other = next(b for b in arm.bones if b.name not in {end.name, end.parent} and b.parent is None)
    with lamp.edit("retarget"):
        end.ik.target.kind, end.ik.target.name = "bone", other.name
        lamp.touch([])
    edits.rename_bone(lamp, arm.name, other.name, "root_renamed")
    assert (end.ik.target.kind, end.ik.target.name) == ("bone", "root_renamed")
    loads(dumps(lamp.doc))
