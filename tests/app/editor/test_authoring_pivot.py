"""Set Pivot mode: the anchor moves, the shape does not."""

from __future__ import annotations

import math

import numpy as np
import pytest
from authoring_helpers import check_undo_redo, click_world, drag_world, hover_world, keys

from app.document import Document
from app.editor.viewport import _world_outline


def _doc() -> Document:
    return Document.from_dict({
        "format": "inbetween", "version": 2, "frame_start": 1, "frame_end": 24,
        "camera": {"center": [0, 0], "height": 10},
        "objects": [
            {"name": "ball", "kind": "circle", "radius": 0.5, "location.y": 1.0,
             "rotation": 30.0, "scale.x": 2.0, "scale.y": 1.5},
            {"name": "bone_mesh", "kind": "mesh", "vertices": [[3, 0], [4, 0], [4, 1]],
             "triangles": [[0, 1, 2]],
             "skin": {"armature": "rig", "joints": [[0, 0, 0, 0]] * 3,
                      "weights": [[1, 0, 0, 0]] * 3}},
            {"name": "rig", "kind": "armature",
             "bones": [{"name": "b", "head": [3, 0], "length": 1}]},
        ],
        "tracks": [{"target": "ball/location.x",
                    "keys": [{"frame": 1, "value": -2.0}, {"frame": 24, "value": 2.0}]}]})


def _outline(ui, name, frame=None):
    if frame is not None:
        ui.state.set_frame(frame)
    obj = ui.state.doc.object(name)
    return _world_outline(obj, ui.state.pose)[0]


def test_b_puts_the_pivot_at_the_bottom_without_moving_the_shape(open_editor):
    ui = open_editor(_doc())
    shapes = {f: _outline(ui, "ball", f) for f in (1, 12, 24)}
    ui.state.set_frame(1)
    click_world(ui, ui.state.pose.world["ball"][:2, 2])
    hover_world(ui, (0, 4))
    before = ui.state.text()
    keys(ui, "y b")
    ball = ui.state.doc.object("ball")
    assert ball.anchor == pytest.approx((0.0, -0.5))
    for f, outline in shapes.items():                 # at every frame, keys shifted too
        assert np.allclose(_outline(ui, "ball", f), outline, atol=1e-9)
    # the pivot is the bottom of the (rotated, scaled) circle, and the location places it
    m = ui.state.pose.world["ball"]
    bottom = m[:2, :2] @ [0, -0.5] + m[:2, 2]
    assert np.allclose(bottom, [ui.state.pose.values["ball/location.x"],
                                ui.state.pose.values["ball/location.y"]])
    # the location moved by R.S.(0, -0.5) from where the circle's centre was
    t = math.radians(30)
    shift = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]]) @ [0, -0.75]
    assert ball.props["location.y"] == pytest.approx(1.0 + shift[1])
    keys_x = [k.value for k in ui.state.fcurve(ui.state.track_index("ball/location.x")).keys]
    assert keys_x == pytest.approx([-2.0 + shift[0], 2.0 + shift[0]])
    keys(ui, "enter")
    assert ui.state.tool is None
    check_undo_redo(ui, before)


def test_r_then_turns_about_the_new_pivot(open_editor):
    ui = open_editor(_doc())
    click_world(ui, ui.state.pose.world["ball"][:2, 2])
    hover_world(ui, (0, 4))
    keys(ui, "y b enter")
    m = ui.state.pose.world["ball"]
    pivot = m[:2, :2] @ [0, -0.5] + m[:2, 2]
    keys(ui, "r _4 _5 enter")
    m2 = ui.state.pose.world["ball"]
    assert np.allclose(m2[:2, :2] @ [0, -0.5] + m2[:2, 2], pivot)   # the pivot stays put


def test_dragging_the_pivot_and_the_cursor_key(open_editor):
    ui = open_editor(_doc())
    click_world(ui, ui.state.pose.world["ball"][:2, 2])
    hover_world(ui, (0, 4))
    keys(ui, "y")
    shape = _outline(ui, "ball")
    _a, b = drag_world(ui, (-1.5, 1.0), (-1.2, 1.4))
    m = ui.state.pose.world["ball"]
    assert np.allclose(m[:2, :2] @ ui.state.doc.object("ball").anchor + m[:2, 2], b)
    assert np.allclose(_outline(ui, "ball"), shape, atol=1e-9)
    assert ui.state.history.labels[-1] == "Set pivot of ball"
    ui.state.cursor = (0.5, -1.0)
    keys(ui, "t")
    m = ui.state.pose.world["ball"]
    assert np.allclose(m[:2, :2] @ ui.state.doc.object("ball").anchor + m[:2, 2], [0.5, -1])
    assert np.allclose(_outline(ui, "ball"), shape, atol=1e-9)


def test_pivot_on_a_skinned_mesh_is_refused(open_editor):
    ui = open_editor(_doc())
    ui.state.selection.select_object("bone_mesh")
    before = ui.state.text()
    hover_world(ui, (0, 4))
    keys(ui, "y")
    assert ui.state.tool is None and ui.state.text() == before
    assert "skinned" in ui.state.messages[-1]


def test_properties_pivot_buttons(open_editor):
    ui = open_editor(_doc())
    ui.state.selection.select_object("ball")
    shape = _outline(ui, "ball")
    ui.click("properties:pivot:bottom")
    assert ui.state.doc.object("ball").anchor == pytest.approx((0.0, -0.5))
    ui.click("properties:pivot:centre")
    assert ui.state.doc.object("ball").anchor == pytest.approx((0.0, 0.0))
    assert np.allclose(_outline(ui, "ball"), shape, atol=1e-9)
    assert ui.state.history.labels[-2:] == ["Pivot of ball to its bottom",
                                            "Pivot of ball to its centre"]
