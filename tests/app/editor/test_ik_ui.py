"""The IK tools driven like a user: click a bone, Shift+I, drag the target empty, the
Pose menu, the IK rows of Properties, the bake dialog, and the dashed link's pixels."""

from __future__ import annotations

import numpy as np
import pytest

from app.document import Document, dumps
from app.editor import ik_panel
from app.editor.edits import EditRefused


def _doc() -> Document:
    # Two bones, the elbow bent clockwise; "lower" is the chain's end.
    return Document.from_dict({
        "format": "inbetween", "version": 2, "frame_start": 1, "frame_end": 24,
        "camera": {"center": [0.8, 0.4], "height": 3.0},
        "objects": [{"name": "rig", "kind": "armature",
                     "bones": [{"name": "upper", "head": [0, 0], "length": 1.0,
                                "rotation": 40},
                               {"name": "lower", "parent": "upper", "head": [1.0, 0],
                                "length": 0.8, "rotation": -70}]}],
        "tracks": []})


@pytest.fixture
def ui(open_editor):
    ui = open_editor(_doc(), size=(1280, 720))
    ui.state.overlays["bones"] = True
    ui.frames(2)
    return ui


def _bone_middle(ui, bone: str):
    b = ui.state.pose.bones[("rig", bone)]
    return ui.world_to_screen((np.asarray(b.head) + np.asarray(b.tail)) / 2)


def _select_lower(ui) -> None:
    ui.click(_bone_middle(ui, "lower"))
    assert ui.state.selection.active_bone == ("rig", "lower")


def _tail(ui, bone="lower") -> np.ndarray:
    return np.asarray(ui.state.pose.bones[("rig", bone)].tail, float)


def test_shift_i_adds_ik_with_a_target_at_the_tail_and_undo_takes_it_back(ui):
    text = dumps(ui.state.doc)
    tail = _tail(ui)
    _select_lower(ui)
    ui.move_mouse(*_bone_middle(ui, "lower"))
    ui.key("i", mods=("shift",))
    ik = ui.state.doc.object("rig").bone("lower").ik
    assert ik is not None and ik.chain == 2 and ik.target.kind == "object"
    target = ik.target.name
    assert ui.state.selection.active_object == target
    np.testing.assert_allclose(ui.world_position(target), tail, atol=1e-9)
    np.testing.assert_allclose(_tail(ui), tail, atol=1e-9)  # nothing jumps
    assert not ui.state.doc.tracks  # Shift+I is not "insert keys"
    ui.key("z", mods=("ctrl",))
    assert dumps(ui.state.doc) == text


def test_dragging_the_target_empty_poses_the_chain(ui):
    _select_lower(ui)
    target = ik_panel.add_to_selected(ui.state) and \
        ui.state.doc.object("rig").bone("lower").ik.target.name
    ui.frames(2)
    start = ui.world_to_screen(ui.world_position(target))
    goal_world = ui.world_position(target) + np.array([-0.3, 0.5])
    ui.drag(start, ui.world_to_screen(goal_world), steps=8)
    moved = ui.world_position(target)
    assert np.hypot(*(moved - goal_world)) < 3.0 / ui.pixels_per_unit  # a few pixels
    # the chain reaches the new place (it is within reach: 1.0 + 0.8)
    np.testing.assert_allclose(_tail(ui), moved, atol=1e-9)
    # the bones keep their lengths
    up, low = ui.state.pose.bones[("rig", "upper")], ui.state.pose.bones[("rig", "lower")]
    assert np.hypot(*(np.asarray(up.tail) - up.head)) == pytest.approx(1.0)
    assert np.hypot(*(np.asarray(low.tail) - low.head)) == pytest.approx(0.8)


def test_pose_menu_removes_the_ik_of_the_selected_target(ui):
    _select_lower(ui)
    ui.menu("Pose", "Add IK")
    bone = ui.state.doc.object("rig").bone("lower")
    target = bone.ik.target.name
    assert ui.state.selection.active_object == target
    ui.menu("Pose", "Remove IK")  # the target is what is selected now
    assert ui.state.doc.object("rig").bone("lower").ik is None
    assert any(o.name == target for o in ui.state.doc.objects)  # the empty stays
    ui.menu("Pose", "Remove IK")
    assert "select a bone" in ui.state.message_log[-1]


def test_add_ik_without_a_bone_says_so_and_changes_nothing(ui):
    text = dumps(ui.state.doc)
    ui.menu("Pose", "Add IK")
    assert "select a bone" in ui.state.message_log[-1]
    assert dumps(ui.state.doc) == text


def test_properties_fields_edit_chain_bend_stretch_and_key_the_mix(ui):
    _select_lower(ui)
    ik_panel.add_to_selected(ui.state)
    ui.state.selection.select_bone("rig", "lower")
    ui.frames(2)
    ik = ui.state.doc.object("rig").bone("lower").ik
    assert ik.bend == -1
    ui.click("properties:ik_bend+")
    assert ui.state.doc.object("rig").bone("lower").ik.bend == 1
    ui.click("properties:ik_stretch")
    assert ui.state.doc.object("rig").bone("lower").ik.stretch is True
    # a chain of 3 is longer than the ancestry (2): refused, with a line saying why
    with pytest.raises(EditRefused, match=r"within 1\.\.2"):
        ik_panel.set_field(ui.state, "rig", "lower", "chain", 3)
    x0, y0, x1, y1 = ui.rect("properties:ik_chain")
    ui.double_click((x0 + (x1 - x0) * 0.25, (y0 + y1) / 2))  # the text, not +/-
    ui.key("a", mods=("ctrl",))
    ui.type_text("1")
    ui.key("enter")
    assert ui.state.doc.object("rig").bone("lower").ik.chain == 1
    # the FK/IK mix is animatable: its key button keys it
    ui.click("properties:key:rig/lower/ik_mix")
    track = ui.state.doc.tracks[-1]
    assert track.target == "rig/lower/ik_mix"
    keys = ui.state.fcurve(len(ui.state.doc.tracks) - 1).keys
    assert [(k.frame, k.value) for k in keys] == [(ui.state.frame, 1.0)]
    # each was one undo step
    ui.state.undo()
    assert not ui.state.doc.tracks
    ui.state.undo()
    assert ui.state.doc.object("rig").bone("lower").ik.chain == 2
    ui.state.undo()
    assert ui.state.doc.object("rig").bone("lower").ik.stretch is False


def test_bake_dialog_turns_ik_into_keys(ui):
    from app.editor.edits import set_value

    _select_lower(ui)
    target = ik_panel.add_to_selected(ui.state) and \
        ui.state.doc.object("rig").bone("lower").ik.target.name
    with ui.state.edit("animate the target"):
        set_value(ui.state, f"{target}/location.y", 0.2, create_key=True)
    ui.state.frame = 24
    with ui.state.edit("animate the target"):
        set_value(ui.state, f"{target}/location.y", 1.1, create_key=True)
    ui.frames(2)
    frames = np.arange(1.0, 25.0)
    rigged = ui.state.scene.evaluate_poses(frames)
    ui.menu("Pose", "Bake IK to FK Keys...")
    assert ui.app.viewport is not None
    ui.click("bake:ok")
    assert "Baked" in ui.state.message_log[-1]
    bone = ui.state.doc.object("rig").bone("lower")
    assert any(t.target == "rig/upper/rotation" for t in ui.state.doc.tracks)
    baked = ui.state.scene.evaluate_poses(frames)
    for f in range(len(frames)):
        np.testing.assert_allclose(baked[f].bones[("rig", "lower")].tail,
                                   rigged[f].bones[("rig", "lower")].tail, atol=5e-3)
    assert bone.ik is not None  # the constraint stays, its mix keyed to 0


def test_dashed_link_from_chain_end_to_target_in_the_pixels(ui):
    from app.editor.edits import set_value

    _select_lower(ui)
    target = ik_panel.add_to_selected(ui.state) and \
        ui.state.doc.object("rig").bone("lower").ik.target.name
    # out of reach: the chain points at the target and a long link shows
    with ui.state.edit("move the target"):
        set_value(ui.state, f"{target}/location.x", 3.0)
        set_value(ui.state, f"{target}/location.y", -0.8)
    ui.state.selection.clear_scene()
    ui.frames(3)
    (a, b), = ik_panel.links(ui.state.doc, ui.state.pose)
    np.testing.assert_allclose(b, ui.world_position(target))
    image = ui.runner.read_rgb().astype(float)
    scale = ui.runner.scale
    dash = ik_panel.DASH_PIXELS / ui.app.viewport.camera.pixels_per_unit
    u = (b - a) / np.hypot(*(b - a))
    length = float(np.hypot(*(b - a)))
    colour = np.asarray(ik_panel.LINK_COLOR[:3]) * 255

    def near(s: float) -> bool:
        x, y = np.array(ui.world_to_screen(a + s * u)) * scale
        patch = image[int(y) - 1:int(y) + 2, int(x) - 1:int(x) + 2].reshape(-1, 3)
        return bool((np.abs(patch - colour).max(axis=1) <= 40).any())

    # dash centres (in the middle third, away from the bone and the empty) carry the
    # colour, gap centres do not
    k0 = int(length / 3 / (2 * dash))
    ks = range(k0, k0 + 6)
    assert all(near((2 * k + 0.5) * dash) for k in ks)
    assert not any(near((2 * k + 1.5) * dash) for k in ks)


def test_dashes_cover_half_the_segment():
    a, b = np.array([0.0, 0.0]), np.array([3.0, 4.0])
    pieces = ik_panel.dashes(a, b, 0.5)
    assert len(pieces) == 5  # starts at 0, 1, 2, 3, 4 along a length of 5
    total = sum(float(np.hypot(*(p[1] - p[0]))) for p in pieces)
    assert total == pytest.approx(2.5)
    np.testing.assert_allclose(pieces[0][0], a)
    assert ik_panel.dashes(a, a, 0.5) == []
