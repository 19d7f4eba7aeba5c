"""Issue 10's proof: a whole shot made from `inbetween new` through the UI alone.

Every step is simulated mouse and keys on the headless editor; after each one the
undo history must give back the document before it and then the one after it,
byte for byte. The saved file must validate, and `inbetween pose` at keyed frames
must put things where this test computes them from the clicks it made (the camera's
pixel → world mapping and plain geometry, never the editor's own answer).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from authoring_helpers import (
    add,
    check_undo_redo,
    click_world,
    drag_world,
    hover_world,
    keys,
    screen_of,
    world_of,
)
from PIL import Image

from app.cli import main


def _cursor(ui, world) -> np.ndarray:
    s = screen_of(ui, world)
    ui.click(s, button=1, mods=("shift",))
    return world_of(ui, s)


def _segment_distance(p, a, b) -> float:
    ab = b - a
    t = np.clip((p - a) @ ab / (ab @ ab), 0, 1)
    return float(np.linalg.norm(a + t * ab - p))


def _typed_step(ui, sequence: str) -> None:
    """Keys typed with the pointer over an empty spot of the Viewport: one undo step."""
    before = ui.state.text()
    hover_world(ui, (2, 3))
    keys(ui, sequence)
    check_undo_redo(ui, before)


def _add_step(ui, label: str) -> None:
    """Shift+A and the item: one undo step."""
    before = ui.state.text()
    add(ui, label)
    check_undo_redo(ui, before)


def _frames(ui, n: int) -> None:
    for _ in range(n):
        ui.key("right_arrow")


def _pose(path, frame, capsys) -> dict:
    capsys.readouterr()
    assert main(["pose", str(path), "--frame", str(frame), "--vertices"]) == 0
    return json.loads(capsys.readouterr().out)


def test_make_a_shot_from_scratch(open_editor, tmp_path, capsys):
    path = tmp_path / "shot.json"
    assert main(["new", str(path)]) == 0
    rgba = np.zeros((60, 20, 4), np.uint8)
    rgba[..., :3], rgba[..., 3] = (90, 160, 230), 255
    Image.fromarray(rgba).save(tmp_path / "sleeve.png")
    ui = open_editor(path)
    state = ui.state
    size = state.doc.camera.height * 0.1                 # a new shape's size (camera 6 tall)

    # 0. the starter ball goes
    before = state.text()
    click_world(ui, state.pose.world["ball"][:2, 2])
    keys(ui, "x")
    assert state.doc.objects == []
    check_undo_redo(ui, before)

    # 1. a floor: a rectangle at the cursor, five times as wide
    floor_at = _cursor(ui, (0, -1.5))
    _add_step(ui, "Rectangle")
    _typed_step(ui, "s x _5 enter")
    floor = state.doc.object("rectangle")
    assert floor.props["scale.x"] == 5.0 and floor.props["scale.y"] == 1.0

    # 2. a ball with its pivot at its bottom
    ball_at = _cursor(ui, (-2, 0.5))
    _add_step(ui, "Circle")
    _typed_step(ui, "y b enter")
    radius = size / 2
    assert state.doc.object("circle").anchor == pytest.approx((0.0, -radius))

    # 3. an empty parent under it (Ctrl+P keeps the ball where it is)
    rig_at = _cursor(ui, (-2, -0.6))
    _add_step(ui, "Empty")
    click_world(ui, ball_at)
    click_world(ui, rig_at, mods=("shift",))
    assert state.selection.active_object == "empty"
    _typed_step(ui, "ctrl+p")
    assert state.doc.object("circle").parent == "empty"

    # 4. a clicked polygon
    before = state.text()
    add(ui, "Polygon")
    corners = [click_world(ui, p) for p in ((0.5, 0.5), (1.5, 0.5), (1.5, 1.3), (0.9, 1.6))]
    keys(ui, "enter")
    check_undo_redo(ui, before)

    # 5. a two-bone armature: click-drag a bone, extrude a second, drop the starter bone
    _cursor(ui, (3, -1))
    _add_step(ui, "Armature")
    hover_world(ui, (2, 3))
    keys(ui, "tab")
    before = state.text()
    hip, knee = drag_world(ui, (3.8, -1), (3.8, 0))
    check_undo_redo(ui, before)
    before = state.text()
    hover_world(ui, (4.0, 0.4))
    keys(ui, "e")
    toe = click_world(ui, (4.2, 0.9))
    check_undo_redo(ui, before)
    click_world(ui, (3.0, -0.5))                      # the starter bone's body
    assert state.selection.active_bone == ("armature", "bone")
    before = state.text()
    keys(ui, "x")
    check_undo_redo(ui, before)
    keys(ui, "tab")
    arm = state.doc.object("armature")
    assert [b.name for b in arm.bones] == ["bone.001", "bone.002"]
    assert arm.bone("bone.002").parent == "bone.001"

    # 6. a mesh from an image over the bones, bound with rigid weights
    mesh_at = _cursor(ui, (3.8, 0.1))     # no vertex equally near both bones
    before = state.text()
    add(ui, "Mesh from Image...")
    ui.click("add:image:outline")
    ui.click("add:image:path")
    ui.type_text("sleeve.png")
    ui.click("add:image:ok")
    check_undo_redo(ui, before)
    rest = np.asarray(state.doc.object("sleeve").vertices) + mesh_at
    click_world(ui, (3.63, -0.35))
    click_world(ui, (3.8, -0.9), mods=("shift",))     # a bone: its armature joins, active
    assert state.selection.objects == {"sleeve", "armature"}
    before = state.text()
    hover_world(ui, (2, 3))
    keys(ui, "ctrl+p")
    ui.frames(1)
    ui.click("parent:Bind with Rigid Weights")
    check_undo_redo(ui, before)
    near_lower = np.array([_segment_distance(v, knee, toe) < _segment_distance(v, hip, knee)
                           for v in rest])
    joints = [row[0] for row in state.doc.object("sleeve").skin.joints]
    assert joints == [1 if lower else 0 for lower in near_lower]
    assert 0 < near_lower.sum() < len(rest)

    # 7. a pen-drawn path that the polygon follows
    click_world(ui, np.mean(corners, axis=0))
    assert state.selection.objects == {"polygon"}
    before = state.text()
    add(ui, "Motion Path")
    start = click_world(ui, (-3.5, 3))
    drag_world(ui, (-1, 3.5), (0, 3.5))
    click_world(ui, (2, 3))
    keys(ui, "enter")
    check_undo_redo(ui, before)
    assert state.doc.object("polygon").follow_path.path == "path"

    # 8. keys at frames 1, 12 and 24: the rig hops and slides, the lower bone bends
    click_world(ui, rig_at)
    assert state.selection.objects == {"empty"}
    before = state.text()
    keys(ui, "i")
    check_undo_redo(ui, before)
    _frames(ui, 11)
    assert state.frame == 12
    keys(ui, "shift+alt+k")
    assert state.auto_key
    _typed_step(ui, "g y _1 enter")
    click_world(ui, (knee + toe) / 2)
    assert state.selection.active_bone == ("armature", "bone.002")
    _typed_step(ui, "r _4 _5 enter")
    _frames(ui, 12)
    click_world(ui, rig_at + (0, 1))
    _typed_step(ui, "g x _2 enter")

    # 9. save; the file validates
    ui.key("s", mods=("ctrl",))
    assert not state.dirty
    assert main(["validate", str(path)]) == 0

    # 10. `inbetween pose` puts everything where the clicks say
    p12 = _pose(path, 12, capsys)
    objects = p12["objects"]
    assert np.allclose(objects["empty"]["location"], rig_at + (0, 1), atol=1e-6)
    # the circle's centre rode the empty up by 1, and `location` reports its pivot,
    # which stays at the bottom of the circle
    centre = np.array(objects["circle"]["matrix"])[:2, 2]
    assert np.allclose(centre, ball_at + (0, 1), atol=1e-6)
    assert np.allclose(objects["circle"]["location"], ball_at + (0, 1 - radius), atol=1e-6)
    assert np.allclose(objects["rectangle"]["location"], floor_at, atol=1e-6)
    assert np.allclose(objects["rectangle"]["scale"], [5.0, 1.0])
    assert np.allclose(objects["polygon"]["location"], start, atol=1e-6)
    # the bound mesh: the lower bone's vertices turned 45 degrees about the knee
    t = math.radians(45)
    rot = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
    expected = np.where(near_lower[:, None], (rest - knee) @ rot.T + knee, rest)
    assert np.allclose(p12["vertices"]["sleeve"], expected, atol=1e-6)
    p24 = _pose(path, 24, capsys)
    assert np.allclose(p24["objects"]["empty"]["location"], rig_at + (2, 1), atol=1e-6)
    p1 = _pose(path, 1, capsys)
    assert np.allclose(p1["objects"]["empty"]["location"], rig_at, atol=1e-6)
    # the bone has one key (frame 12): a single key holds its value at every frame
    assert np.allclose(p1["vertices"]["sleeve"], expected, atol=1e-6)
