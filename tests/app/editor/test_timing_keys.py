"""Key types (R) and S scale in the Dope Sheet and the Graph Editor, driven like a user."""

from __future__ import annotations

import numpy as np
import pytest
from editor_helpers import frames_of, hover_sheet, key_px, open_tall, type_number, whole

from app.editor import dope_sheet as ds
from app.editor import graph_editor as ge
from app.editor import key_types


@pytest.fixture
def ui(open_editor, panel_doc):
    return open_tall(open_editor, panel_doc, collapsed=["box"])


def select_track_keys(ui, t):
    ui.state.selection.keys = {(t, k) for k in range(len(ui.state.fcurve(t).keys))}
    ui.frames(1)


def start_mouse_scale(ui, k):
    """S with the pointer on key ``k`` of track 0, every key of which is selected, about
    frame 1 (the current frame, the pivot); returns the key's screen point and the pivot's
    x."""
    ui.state.set_frame(1)
    select_track_keys(ui, 0)
    start = key_px(ui, 0, k)
    ui.move_mouse(*start)
    ui.key("s")
    return start, float(ds.view_for(ui.state).frame_to_x(1))


def typed_scale(ui, text):
    ui.key("s")
    type_number(ui, text)
    ui.key("enter")


# -- key types ---------------------------------------------------------------------------
def test_r_sets_the_type_of_the_selected_keys_and_undo(ui):
    state = ui.state
    state.selection.keys = {(0, 1), (0, 3)}
    hover_sheet(ui)
    ui.key("r")
    ui.click("menu:key_type:breakdown")
    types = [key_types.key_type_of(k) for k in state.fcurve(0).keys]
    assert types == ["keyframe", "breakdown", "keyframe", "breakdown"]
    state.undo()
    assert [key_types.key_type_of(k) for k in state.fcurve(0).keys] == ["keyframe"] * 4
    state.redo()
    assert [key_types.key_type_of(k) for k in state.fcurve(0).keys] == types


def test_each_key_type_is_drawn_in_its_blender_colour(ui):
    state = ui.state
    kinds = ("extreme", "breakdown", "jitter", "moving_hold")
    for k, kind in enumerate(kinds):
        state.selection.keys = {(0, k)}
        key_types.set_key_type(state, kind)
    state.selection.keys = set()
    state.set_frame(46)  # the current-frame line away from the keys
    ui.frames(2)
    rgb = ui.runner.read_rgb()
    for k, kind in enumerate(kinds):
        x, y = ds.key_screen_pos(state, 0, k)
        got = rgb[int(round(y)), int(round(x))].astype(int)
        fill = key_types.style_of(kind).fill
        want = np.array([fill & 255, (fill >> 8) & 255, (fill >> 16) & 255])
        assert np.abs(got - want).max() <= 3, (kind, got, want)


def test_key_type_sizes_follow_blender(ui):
    ratios = {k: key_types.style_of(k).size for k in key_types.KEY_TYPES}
    assert ratios["extreme"] > ratios["keyframe"] > ratios["moving_hold"] > ratios["breakdown"]
    assert ratios["breakdown"] > ratios["jitter"] > ratios["generated"]


def test_unknown_key_type_is_refused(ui):
    with pytest.raises(ValueError):
        key_types.set_key_type(ui.state, "bogus")


# -- S in the Dope Sheet ---------------------------------------------------------------
def test_typed_scale_about_the_current_frame_translates_handles(ui):
    state = ui.state
    key = state.fcurve(0).keys[2]  # frame 24, value 0: free handles at known places
    with state.edit("free handles"):
        key.handle_left_type = key.handle_right_type = "free"
        key.handle_left, key.handle_right = (20.0, -1.0), (27.0, 1.5)
        state.touch([0])
    state.set_frame(12)
    select_track_keys(ui, 0)
    hover_sheet(ui)
    typed_scale(ui, "2")
    want = [(f - 12) * 2 + 12 for f in (1, 12, 24, 36)]
    assert frames_of(ui, 0) == want
    assert [k.value for k in state.fcurve(0).keys] == [0, 4, 0, 2]  # values stay
    moved = state.fcurve(0).keys[2]
    assert moved.handle_left == pytest.approx((20.0 + 12, -1.0))
    assert moved.handle_right == pytest.approx((27.0 + 12, 1.5))
    assert frames_of(ui, 1) == [1, 40]  # unselected channel untouched
    state.undo()
    assert frames_of(ui, 0) == [1, 12, 24, 36]
    assert state.fcurve(0).keys[2].handle_left == pytest.approx((20.0, -1.0))


def test_a_scaled_key_landing_on_another_replaces_it(ui):
    state = ui.state
    state.set_frame(12)
    state.selection.keys = {(0, 3)}  # (36, 2): half way to the pivot is frame 24
    hover_sheet(ui)
    typed_scale(ui, "0.5")
    assert [(k.frame, k.value) for k in state.fcurve(0).keys] == [(1, 0), (12, 4), (24, 2)]


def test_mouse_scale_follows_the_distance_from_the_pivot(ui):
    state = ui.state
    start, pivot_x = start_mouse_scale(ui, 2)  # frame 24
    target = whole(pivot_x + (start[0] - pivot_x) * 1.5)
    ui.move_mouse(target, start[1])
    factor = (target - pivot_x) / (start[0] - pivot_x)
    expect = [round((f - 1) * factor + 1) for f in (1, 12, 24, 36)]
    assert frames_of(ui, 0) == expect  # live preview, whole frames
    ui.key("enter")
    assert frames_of(ui, 0) == expect
    assert state.history.can_undo


def test_escape_cancels_the_scale(ui):
    state = ui.state
    original = state.text()
    start, _ = start_mouse_scale(ui, 2)
    ui.move_mouse(start[0] + 80, start[1])
    assert frames_of(ui, 0) != [1, 12, 24, 36]
    ui.key("escape")
    assert state.text() == original
    assert frames_of(ui, 0) == [1, 12, 24, 36]
    assert not state.history.can_undo


@pytest.mark.parametrize("typed", ["0", "-2"])
def test_zero_or_negative_factor_is_refused(ui, typed):
    state = ui.state
    original = state.text()
    select_track_keys(ui, 0)
    hover_sheet(ui)
    typed_scale(ui, typed)
    assert state.text() == original
    assert not state.history.can_undo
    assert any("greater than 0" in m for m in state.message_log)


def test_ctrl_rounds_the_mouse_factor_to_tenths(ui):
    start, pivot_x = start_mouse_scale(ui, 3)  # frame 36
    target = whole(pivot_x + (start[0] - pivot_x) * 0.537)
    ui.io.add_key_event(__import__("imgui_bundle").imgui.Key.mod_ctrl, True)
    ui.move_mouse(target, start[1])
    ui.move_mouse(target, start[1])
    raw = (target - pivot_x) / (start[0] - pivot_x)
    f = round(raw / 0.1) * 0.1
    assert frames_of(ui, 0) == [round((x - 1) * f + 1) for x in (1, 12, 24, 36)]
    ui.io.add_key_event(__import__("imgui_bundle").imgui.Key.mod_ctrl, False)
    ui.key("escape")


# -- S in the Graph Editor ---------------------------------------------------------------
@pytest.fixture
def gui(open_editor, panel_doc):
    return open_tall(open_editor, panel_doc)


def test_graph_scale_about_the_median_scales_values_and_handles(gui):
    state = gui.state
    fc = state.fcurve(0)
    key = fc.keys[1]
    with state.edit("free handles"):
        key.handle_left_type = key.handle_right_type = "free"
        key.handle_left, key.handle_right = (9.0, 3.0), (15.0, 5.0)
        state.touch([0])
    state.selection.keys = {(0, 1), (0, 2)}  # (12, 4) and (24, 0): centroid (18, 2)
    x0, y0, x1, y1 = gui.rect("graph:canvas")
    gui.move_mouse(whole(x1 - 30), whole(y1 - 30))
    typed_scale(gui, "0.5")
    got = [(k.frame, k.value) for k in state.fcurve(0).keys]
    assert got == [(1, 0), (15, 3), (21, 1), (36, 2)]
    k1 = state.fcurve(0).keys[1]
    assert k1.handle_left == pytest.approx((15 + (9 - 12) * 0.5, 3 + (3 - 4) * 0.5))
    assert k1.handle_right == pytest.approx((15 + (15 - 12) * 0.5, 3 + (5 - 4) * 0.5))
    state.undo()
    assert [(k.frame, k.value) for k in state.fcurve(0).keys] == [(1, 0), (12, 4), (24, 0),
                                                                 (36, 2)]


def test_graph_scale_about_the_2d_cursor(gui):
    state = gui.state
    ui = ge.ui_for(state)
    ui.pivot = "cursor"
    ui.cursor_value = 1.0
    state.set_frame(6)
    state.selection.keys = {(0, 1)}  # (12, 4)
    x0, y0, x1, y1 = gui.rect("graph:canvas")
    gui.move_mouse(whole(x1 - 30), whole(y1 - 30))
    typed_scale(gui, "2")
    k = state.fcurve(0).keys[1]
    assert (k.frame, k.value) == (6 + (12 - 6) * 2, 1 + (4 - 1) * 2)


def test_r_in_the_graph_editor_and_ctrl_z_during_a_scale(gui):
    state = gui.state
    state.selection.keys = {(1, 1)}
    x0, y0, x1, y1 = gui.rect("graph:canvas")
    gui.move_mouse(whole(x1 - 30), whole(y1 - 30))
    gui.key("r")
    gui.click("menu:key_type:extreme")
    assert key_types.key_type_of(state.fcurve(1).keys[1]) == "extreme"
    gui.move_mouse(whole(x1 - 30), whole(y1 - 30))
    gui.key("s")
    gui.move_mouse(whole(x1 - 90), whole(y1 - 60))
    gui.key("z", mods=("ctrl",))  # undo while scaling: the scale goes, the type stays
    gui.move_mouse(whole(x1 - 120), whole(y1 - 80))
    assert [k.frame for k in state.fcurve(1).keys] == [1, 40]
    assert key_types.key_type_of(state.fcurve(1).keys[1]) == "extreme"
    from app.editor import modal_ops

    assert modal_ops.active(state) is None


@pytest.mark.parametrize("axis,want", [("x", (6 + (12 - 6) * 2, 4)), ("y", (12, 1 + (4 - 1) * 2))])
def test_graph_scale_constrained_to_one_axis(gui, axis, want):
    state = gui.state
    ui = ge.ui_for(state)
    ui.pivot, ui.cursor_value = "cursor", 1.0
    state.set_frame(6)
    state.selection.keys = {(0, 1)}  # (12, 4)
    x0, y0, x1, y1 = gui.rect("graph:canvas")
    gui.move_mouse(whole(x1 - 30), whole(y1 - 30))
    gui.key("s")
    gui.key(axis)
    gui.key("_2")
    gui.key("enter")
    k = state.fcurve(0).keys[1]
    assert (k.frame, k.value) == want


def test_summary_rows_show_the_type_unless_a_keyframe_shares_the_frame(ui):
    state = ui.state
    state.selection.keys = {(0, 0), (0, 1)}  # frames 1 (shared with other channels) and 12
    key_types.set_key_type(state, "breakdown")
    state.selection.keys = set()
    state.set_frame(46)
    ui.frames(2)
    rgb = ui.runner.read_rgb().astype(int)
    view = ds.view_for(state)
    y = int(round(ds.row_center(state, 0)))

    def colour(frame):
        return rgb[y, int(round(float(view.frame_to_x(frame))))]

    def as_rgb(c):
        return np.array([c & 255, (c >> 8) & 255, (c >> 16) & 255])

    assert np.abs(colour(12) - as_rgb(key_types.style_of("breakdown").fill)).max() <= 3
    assert np.abs(colour(1) - as_rgb(ds.KEY_SUMMARY)).max() <= 3


def test_key_types_set_with_r_are_saved_with_the_document(ui):
    from app.document import loads

    state = ui.state
    state.selection.keys = {(0, 2)}
    key_types.set_key_type(state, "moving_hold")
    saved = loads(state.text())
    assert [key_types.key_type_of(k) for k in saved.tracks[0].fcurve.keys] == [
        "keyframe", "keyframe", "moving_hold", "keyframe"]
