"""G / R / S, box select, Shift+D, X, Ctrl+P / Alt+P, F2 and draw order in the Viewport."""

from __future__ import annotations

import math

import numpy as np
import pytest
from authoring_helpers import check_undo_redo, click_world, drag_world, hover_world, keys

from app.document import Document
from app.editor.transform_modal import grid_step


def _doc() -> Document:
    return Document.from_dict({
        "format": "inbetween", "version": 2, "camera": {"center": [0, 0], "height": 10},
        "objects": [
            {"name": "a", "kind": "circle", "radius": 0.5, "location.x": -2.0},
            {"name": "b", "kind": "rectangle", "width": 1, "height": 1, "location.x": 2.0,
             "location.y": 1.0},
            {"name": "hub", "kind": "empty", "location.x": 1.0, "location.y": -2.0,
             "rotation": 30.0, "scale.x": 2.0, "scale.y": 2.0},
        ]})


def _loc(ui, name):
    return np.asarray(ui.state.pose.world[name][:2, 2])


def _select(ui, *names):
    click_world(ui, _loc(ui, names[0]))
    for n in names[1:]:
        click_world(ui, _loc(ui, n), mods=("shift",))
    assert ui.state.selection.objects == set(names)


def test_g_x_typed_number_moves_exactly(open_editor):
    ui = open_editor(_doc())
    _select(ui, "a")
    before = ui.state.text()
    hover_world(ui, (0, 3))
    keys(ui, "g")
    hover_world(ui, (1, 4))                        # the mouse would move it diagonally...
    keys(ui, "x _2 enter")                         # ...but X and a number decide
    assert np.allclose(_loc(ui, "a"), [0.0, 0.0])
    assert ui.state.tool is None
    check_undo_redo(ui, before)
    assert ui.state.history.labels[-1] == "Move a"


def test_g_follows_the_mouse_and_y_constrains(open_editor):
    ui = open_editor(_doc())
    _select(ui, "b")
    start = hover_world(ui, (0, 0))
    keys(ui, "g")
    end = hover_world(ui, (1.5, 0.7))
    d = end - start
    assert np.allclose(_loc(ui, "b"), [2.0 + d[0], 1.0 + d[1]])
    keys(ui, "y")
    assert np.allclose(_loc(ui, "b"), [2.0, 1.0 + d[1]])
    ui.click(button=0)                              # confirm
    assert ui.state.tool is None and np.allclose(_loc(ui, "b"), [2.0, 1.0 + d[1]])


def test_escape_puts_everything_back(open_editor):
    ui = open_editor(_doc())
    _select(ui, "a", "b")
    before = ui.state.text()
    hover_world(ui, (0, 0))
    keys(ui, "g")
    hover_world(ui, (1, 1))
    assert ui.state.text() != before
    keys(ui, "escape")
    assert ui.state.text() == before and ui.state.tool is None
    assert ui.state.history.labels == []


def test_ctrl_snaps_moves_to_the_grid(open_editor):
    ui = open_editor(_doc())
    _select(ui, "a")
    start = hover_world(ui, (0, 0))
    keys(ui, "g")
    ui._mods(("ctrl",), True)
    end = hover_world(ui, (0.37, 1.23))
    step = grid_step(ui.app.viewport.height)
    expected = np.round((end - start) / step) * step
    assert np.allclose(_loc(ui, "a"), np.array([-2.0, 0.0]) + expected)
    ui._mods(("ctrl",), False)
    keys(ui, "escape")


def test_ctrl_snaps_onto_another_pivot(open_editor):
    ui = open_editor(_doc())
    _select(ui, "a")
    start = hover_world(ui, (-2, 0))               # grab at the circle's pivot
    keys(ui, "g")
    ui._mods(("ctrl",), True)
    hover_world(ui, (2.03, 0.98))                   # near b's pivot (2, 1)
    assert np.allclose(_loc(ui, "a"), [2.0, 1.0])
    ui._mods(("ctrl",), False)
    keys(ui, "enter")
    del start


def test_r_typed_turns_a_pair_about_their_median(open_editor):
    ui = open_editor(_doc())
    _select(ui, "a", "b")
    hover_world(ui, (3, 3))
    keys(ui, "r _9 _0 enter")
    median = np.array([0.0, 0.5])
    rot = np.array([[0, -1], [1, 0]])
    for name, start in (("a", (-2, 0)), ("b", (2, 1))):
        assert np.allclose(_loc(ui, name), median + rot @ (np.array(start) - median))
        assert ui.state.doc.object(name).props["rotation"] == pytest.approx(90.0)


def test_s_typed_scales_about_the_pivot(open_editor):
    ui = open_editor(_doc())
    _select(ui, "b")
    hover_world(ui, (3, 3))
    keys(ui, "s _0 period _5 enter")
    obj = ui.state.doc.object("b")
    assert (obj.props["scale.x"], obj.props["scale.y"]) == pytest.approx((0.5, 0.5))
    assert np.allclose(_loc(ui, "b"), [2.0, 1.0])


def test_box_select_and_shift_box_adds(open_editor):
    ui = open_editor(_doc())
    drag_world(ui, (-3, -1), (-1, 1))
    assert ui.state.selection.objects == {"a"}
    drag_world(ui, (1.2, 0.2), (2.8, 1.8), mods=("shift",))
    assert ui.state.selection.objects == {"a", "b"}
    drag_world(ui, (-4.5, 3), (-4, 4))             # nothing there: a plain box clears
    assert ui.state.selection.objects == set()


def test_shift_d_duplicates_with_tracks_then_moves(open_editor):
    doc = _doc()
    ui = open_editor(doc)
    from app.editor import edits

    edits.insert_key(ui.state, "a/location.y", frame=1, value=0.0)
    _select(ui, "a")
    hover_world(ui, (0, 0))
    keys(ui, "shift+d")
    assert ui.state.tool is not None               # moving the copy
    keys(ui, "x _1 enter")
    names = [o.name for o in ui.state.doc.objects]
    assert names[-1] == "a.001" and ui.state.selection.objects == {"a.001"}
    assert ui.state.track_index("a.001/location.y") is not None
    assert np.allclose(_loc(ui, "a.001"), [-1.0, 0.0]) and np.allclose(_loc(ui, "a"), [-2, 0])


def test_x_deletes_the_selection(open_editor):
    ui = open_editor(_doc())
    _select(ui, "a", "b")
    before = ui.state.text()
    hover_world(ui, (0, 3))
    keys(ui, "x")
    assert [o.name for o in ui.state.doc.objects] == ["hub"]
    check_undo_redo(ui, before)


def test_ctrl_p_and_alt_p_keep_the_world_transform(open_editor):
    ui = open_editor(_doc())
    world_before = ui.state.pose.world["b"].copy()
    _select(ui, "b", "hub")                          # the parent last (active)
    hover_world(ui, (0, 3))
    before = ui.state.text()
    keys(ui, "ctrl+p")
    assert ui.state.doc.object("b").parent == "hub"
    assert np.allclose(ui.state.pose.world["b"], world_before)
    obj = ui.state.doc.object("b")
    # its local transform now is the hub's inverse applied: rotation -30, scale 1/2
    assert obj.props["rotation"] == pytest.approx(-30.0)
    assert obj.props["scale.x"] == pytest.approx(0.5)
    check_undo_redo(ui, before)
    keys(ui, "alt+p")
    assert ui.state.doc.object("b").parent is None
    assert np.allclose(ui.state.pose.world["b"], world_before)
    assert ui.state.doc.object("b").props["rotation"] == pytest.approx(0.0, abs=1e-9)


def test_ctrl_p_refuses_a_cycle(open_editor):
    ui = open_editor(_doc())
    from app.editor import edits

    edits.set_parent(ui.state, "hub", "b")
    _select(ui, "b", "hub")
    before = ui.state.text()
    hover_world(ui, (0, 3))
    keys(ui, "ctrl+p")
    assert ui.state.text() == before and "children" in ui.state.messages[-1]


def test_f2_renames_the_active_object(open_editor):
    ui = open_editor(_doc())
    _select(ui, "a")
    hover_world(ui, (0, 3))
    keys(ui, "f2")
    ui.frames(2)
    ui.key("backspace")
    ui.type_text("ball")
    keys(ui, "enter")
    assert [o.name for o in ui.state.doc.objects][0] == "ball"


def test_page_up_and_down_change_the_draw_order(open_editor):
    ui = open_editor(_doc())
    _select(ui, "a")
    hover_world(ui, (0, 3))
    keys(ui, "page_up")
    assert [o.name for o in ui.state.doc.draw_order()] == ["b", "a", "hub"]
    keys(ui, "page_down page_down")
    assert [o.name for o in ui.state.doc.draw_order()][0] == "a"
    assert "first" in ui.state.messages[-1]


def test_grid_step_is_a_power_of_ten():
    assert grid_step(10.0) == 1.0 and grid_step(100.0) == 10.0 and grid_step(1.0) == 0.1
    assert math.isclose(grid_step(49.0), 1.0)


def test_h_hides_and_alt_h_shows(open_editor, tmp_path):
    from PIL import Image

    ui = open_editor(_doc())
    where = tuple(int(v) for v in np.floor(ui.world_to_screen((-2.0, 0.25))))  # off the pivot dot

    def pixel():
        ui.frames(2)
        return np.asarray(Image.open(ui.screenshot(tmp_path / "v.png")).convert("RGB"))[
            where[1], where[0]].astype(int)

    circle = pixel()
    assert np.abs(circle - np.array([0.8, 0.8, 0.8]) * 255).max() <= 3   # the circle's grey
    _select(ui, "a")
    before = ui.state.text()
    keys(ui, "h")
    assert not np.abs(pixel() - circle).max() <= 3              # gone from the picture
    assert ui.state.text() == before                              # a view setting only
    click_world(ui, (-2.0, 0.0))
    assert ui.state.selection.objects == set()                    # and not picked
    hover_world(ui, (0, 3))
    keys(ui, "alt+h")
    assert np.abs(pixel() - circle).max() <= 3
    assert ui.state.selection.objects == {"a"}


def test_g_moves_a_posed_bone_and_ctrl_z_ends_the_transform(open_editor):
    ui = open_editor(Document.from_dict({
        "format": "inbetween", "version": 2, "camera": {"center": [0, 0], "height": 10},
        "objects": [{"name": "rig", "kind": "armature", "rotation": 90.0,
                     "bones": [{"name": "b", "head": [0, 0], "length": 2.0}]}]}))
    ui.state.selection.select_bone("rig", "b")
    head = np.asarray(ui.state.pose.bones[("rig", "b")].head)
    hover_world(ui, (3, 3))
    keys(ui, "g x _1 enter")
    # one unit along world x is local -y for an armature turned 90 degrees
    assert np.allclose(ui.state.pose.bones[("rig", "b")].head, head + (1, 0))
    assert ui.state.doc.object("rig").bone("b").props["location.y"] == pytest.approx(-1.0)
    before = ui.state.text()
    keys(ui, "g")
    hover_world(ui, (2, 2))
    ui.key("z", mods=("ctrl",))                   # undo while moving: the move is dropped
    assert ui.state.text() == before
    hover_world(ui, (1, 1))
    assert ui.state.tool is None and ui.state.text() == before


def test_g_moves_selected_path_points(open_editor, scene_file):
    ui = open_editor(scene_file)              # the shared test scene: path "arc"
    before = np.asarray(ui.state.doc.path("arc").points)
    ui.state.selection.paths = {("arc", 3)}   # the middle anchor
    hover_world(ui, (2, -4))
    keys(ui, "g y _1 enter")
    after = np.asarray(ui.state.doc.path("arc").points)
    assert np.allclose(after[[2, 3, 4]] - before[[2, 3, 4]], [[0, 1]] * 3)   # with its handles
    assert np.allclose(after[[0, 1, 5, 6]], before[[0, 1, 5, 6]])
    assert ui.state.history.labels[-1] == "Move points of arc"
