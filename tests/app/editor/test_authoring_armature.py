"""Armature edit mode: bones made and changed by clicks and drags."""

from __future__ import annotations

import numpy as np
import pytest
from authoring_helpers import check_undo_redo, click_world, drag_world, hover_world, keys

from app.document import Document
from app.editor.armature_edit import segments


def _doc(mesh: bool = False) -> Document:
    objects = [{"name": "rig", "kind": "armature", "location.x": 1.0, "rotation": 90.0,
                "bones": [{"name": "root", "head": [0, 0], "length": 1.0}]}]
    if mesh:
        objects.append({"name": "skin", "kind": "mesh", "vertices": [[0, 0], [1, 0], [0, 1]],
                        "triangles": [[0, 1, 2]],
                        "skin": {"armature": "rig", "joints": [[0, 0, 0, 0]] * 3,
                                 "weights": [[1, 0, 0, 0]] * 3}})
    return Document.from_dict({"format": "inbetween", "version": 2,
                               "camera": {"center": [0, 0], "height": 10},
                               "objects": objects})


def _edit(ui):
    ui.state.selection.select_object("rig")
    hover_world(ui, (-4, 4))
    keys(ui, "tab")
    assert ui.state.tool is not None and ui.state.tool.name == "Armature Edit"


def _ends(ui, bone):
    bp = ui.state.pose.bones[("rig", bone)]
    return np.asarray(bp.head), np.asarray(bp.tail)


def test_drag_adds_a_bone_and_e_extrudes_a_child(open_editor):
    ui = open_editor(_doc())
    _edit(ui)
    before = ui.state.text()
    a, b = drag_world(ui, (-2, -2), (-2, 0))
    assert [x.name for x in ui.state.doc.object("rig").bones] == ["root", "bone"]
    head, tail = _ends(ui, "bone")
    assert np.allclose(head, a) and np.allclose(tail, b)
    assert ui.state.doc.object("rig").bone("bone").parent is None
    check_undo_redo(ui, before)
    ui.state.selection.select_bone("rig", "bone")
    before = ui.state.text()
    keys(ui, "e")
    end = click_world(ui, (0, 1))
    child = ui.state.doc.object("rig").bone("bone.001")
    assert child.parent == "bone"
    head, tail = _ends(ui, "bone.001")
    assert np.allclose(head, b) and np.allclose(tail, end)
    assert child.length == pytest.approx(np.hypot(*(end - b)))
    check_undo_redo(ui, before)
    assert ui.state.history.labels[-1] == "Extrude from bone"


def test_a_bone_without_length_is_refused(open_editor):
    ui = open_editor(_doc())
    _edit(ui)
    before = ui.state.text()
    start = np.floor(ui.world_to_screen((-2, -2)))
    ui.drag(tuple(start), (start[0] + 2, start[1]))
    assert ui.state.text() == before
    assert "length" in ui.state.messages[-1]


def test_dragging_a_tail_carries_an_attached_child(open_editor):
    ui = open_editor(_doc())
    _edit(ui)
    ui.state.selection.select_bone("rig", "root")
    keys(ui, "e")
    click_world(ui, (1, 2.5))
    _h, root_tail = _ends(ui, "root")
    _a, b = drag_world(ui, root_tail, (0.4, 1.6))
    head, _t = _ends(ui, "bone")
    assert np.allclose(_ends(ui, "root")[1], b) and np.allclose(head, b)
    assert np.allclose(_ends(ui, "bone")[1], _t)         # its tail stays


def test_reparent_rename_and_delete(open_editor):
    ui = open_editor(_doc(mesh=True))
    _edit(ui)
    drag_world(ui, (-2, -2), (-2, 0))                   # "bone", a root
    before_world = {n: _ends(ui, n) for n in ("root", "bone")}
    ui.state.selection.select_bone("rig", "bone")
    ui.state.selection.select_bone("rig", "root", extend=True)   # active: root
    keys(ui, "ctrl+p")
    assert ui.state.doc.object("rig").bone("bone").parent == "root"
    for n, (h, t) in before_world.items():               # nothing moved
        assert np.allclose(_ends(ui, n)[0], h) and np.allclose(_ends(ui, n)[1], t)
    ui.state.selection.select_bone("rig", "bone")
    keys(ui, "alt+p")
    assert ui.state.doc.object("rig").bone("bone").parent is None
    keys(ui, "f2")
    ui.frames(2)
    ui.type_text("shin")
    keys(ui, "enter")
    assert [b.name for b in ui.state.doc.object("rig").bones] == ["root", "shin"]
    # vertex 0 on root (bone 0), the others on shin (bone 1); delete root: every vertex
    # goes to shin, now bone 0 (its index moved down with the deletion)
    skin = ui.state.doc.object("skin").skin
    skin.joints = [(0, 0, 0, 0), (1, 0, 0, 0), (1, 0, 0, 0)]
    ui.state.touch(None, geometry=True)
    ui.state.selection.select_bone("rig", "root")
    before = ui.state.text()
    keys(ui, "x")
    assert [b.name for b in ui.state.doc.object("rig").bones] == ["shin"]
    skin = ui.state.doc.object("skin").skin
    assert [row[0] for row in skin.joints] == [0, 0, 0]
    assert [row[0] for row in skin.weights] == [1.0, 1.0, 1.0]
    check_undo_redo(ui, before)
    keys(ui, "tab")
    assert ui.state.tool is None


def test_segments_round_trip_through_the_fields():
    from app.editor.armature_edit import write_segments

    doc = Document.from_dict({"format": "inbetween", "version": 2, "objects": [
        {"name": "rig", "kind": "armature", "bones": [
            {"name": "a", "head": [1, 2], "length": 2.0, "rest_rotation": 30},
            {"name": "b", "parent": "a", "head": [2, 0.5], "length": 1.0,
             "rest_rotation": -70}]}]})
    arm = doc.object("rig")
    segs = segments(arm)

    class S:  # write_segments needs only the document for skins
        pass

    state = S()
    state.doc = doc
    write_segments(state, arm, segs)
    again = segments(arm)
    for s, t in zip(segs, again, strict=True):
        assert np.allclose(s.head, t.head) and np.allclose(s.tail, t.tail)
    assert arm.bone("b").head == pytest.approx((2.0, 0.5))
    assert arm.bone("b").rest_rotation == pytest.approx(-70.0)
