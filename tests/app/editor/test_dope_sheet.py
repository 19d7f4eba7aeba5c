"""The Timeline / Dope Sheet driven like a user: simulated mouse and keys, headless."""

from __future__ import annotations

import pytest
from editor_helpers import frames_of, key_px, open_tall, whole

from app.editor import dope_sheet as ds


@pytest.fixture
def ui(open_editor, panel_doc):
    # summary, ball, its two channels: all in view
    return open_tall(open_editor, panel_doc, collapsed=["box"])


def test_rows_are_summary_objects_and_tracks(ui):
    rows = ds.ui_for(ui.state).rows
    assert [(r.kind, r.label, r.tracks) for r in rows] == [
        ("summary", "Summary", [0, 1, 2]),
        ("object", "ball", [0, 1]),
        ("track", "location.y", [0]),
        ("track", "location.x", [1]),
        ("object", "box", [2]),
    ]
    x0, y0, x1, y1 = ui.rect("timeline:keys")
    for r in range(len(rows)):
        assert y0 < ds.row_center(ui.state, r) < y1


def test_scrubbing_follows_the_mouse(ui):
    state = ui.state
    view = ds.view_for(state)
    x0, y0, x1, y1 = ui.rect("timeline:ruler")
    y = whole((y0 + y1) / 2)
    ui.move_mouse(whole(view.frame_to_x(3)), y)
    ui.mouse_down()
    for target in (9.6, 30.2, 17.0):
        x = whole(view.frame_to_x(target))
        ui.move_mouse(x, y)
        assert state.frame == round(float(view.x_to_frame(x)))
    ui.mouse_up()
    assert state.frame == 17.0
    assert not state.history.can_undo  # scrubbing is not an edit


def test_drag_a_key_in_whole_frames_and_undo(ui):
    state = ui.state
    view = ds.view_for(state)
    original = state.text()
    start = key_px(ui, 0, 1)
    end = (whole(start[0] + 3.4 * view.px_per_frame), start[1])
    ui.drag(start, end)
    assert frames_of(ui, 0) == [1, round(12 + (end[0] - start[0]) / view.px_per_frame), 24, 36]
    assert frames_of(ui, 0)[1] == 15
    assert state.fcurve(0).keys[1].value == 4
    state.undo()
    assert state.text() == original


def test_ripple_moves_every_later_key_of_the_channel(ui):
    state = ui.state
    view = ds.view_for(state)
    ui.click("timeline:ripple")
    assert ds.ui_for(state).ripple
    start = key_px(ui, 0, 1)
    ui.drag(start, (whole(start[0] + 5 * view.px_per_frame), start[1]))
    assert frames_of(ui, 0) == [1, 17, 29, 41]
    assert [k.value for k in state.fcurve(0).keys] == [0, 4, 0, 2]
    assert frames_of(ui, 1) == [1, 40]  # other channels keep their timing


def test_duplicate_then_place_with_the_mouse(ui):
    state = ui.state
    view = ds.view_for(state)
    p = key_px(ui, 0, 1)
    ui.click(p)
    ui.key("d", mods=("shift",))
    ui.move_mouse(whole(p[0] + 6 * view.px_per_frame), p[1])
    ui.click()
    assert frames_of(ui, 0) == [1, 12, 18, 24, 36]
    assert state.fcurve(0).keys[2].value == 4
    assert state.selection.keys == {(0, 2)}
    assert state.history.undo_label == "Duplicate keys"


def test_copy_and_paste_onto_another_channel(ui):
    state = ui.state
    ui.click(key_px(ui, 0, 1))
    ui.key("c", mods=("ctrl",))
    kx0 = ui.rect("timeline:keys")[0]
    ui.click((whole(kx0 - 100), whole(ds.row_center(state, 3))))  # the location.x name
    assert state.selection.active_track == 1
    state.set_frame(20)
    ui.move_mouse(whole(kx0 + 40), whole(ds.row_center(state, 3)))
    ui.key("v", mods=("ctrl",))
    assert [(k.frame, k.value) for k in state.fcurve(1).keys] == [(1, -1), (20, 4), (40, 3)]
    assert frames_of(ui, 0) == [1, 12, 24, 36]
    assert state.selection.keys == {(1, 1)}


def test_box_select_covers_rows_and_frames(ui):
    state = ui.state
    view = ds.view_for(state)
    y_a = whole(ds.row_center(state, 2) - 4)
    y_b = whole(ds.row_center(state, 3) + 4)
    ui.drag((whole(view.frame_to_x(6)), y_a), (whole(view.frame_to_x(30)), y_b))
    assert state.selection.keys == {(0, 1), (0, 2)}
    # Shift adds, Ctrl removes.
    ui.drag((whole(view.frame_to_x(30)), y_a), (whole(view.frame_to_x(45)), y_b),
            mods=("shift",))
    assert state.selection.keys == {(0, 1), (0, 2), (0, 3), (1, 1)}
    ui.drag((whole(view.frame_to_x(20)), y_a), (whole(view.frame_to_x(38)), y_b),
            mods=("ctrl",))
    assert state.selection.keys == {(0, 1), (1, 1)}


def test_summary_diamond_selects_every_key_at_its_frame(ui):
    state = ui.state
    view = ds.view_for(state)
    ui.click((whole(view.frame_to_x(1)), whole(ds.row_center(state, 0))))
    assert state.selection.keys == {(0, 0), (1, 0), (2, 0)}
    ui.key("x")
    assert frames_of(ui, 0) == [12, 24, 36]
    assert frames_of(ui, 1) == [40] and frames_of(ui, 2) == [30]


def test_shift_click_extends_and_toggles(ui):
    state = ui.state
    ui.click(key_px(ui, 0, 1))
    ui.click(key_px(ui, 1, 1), mods=("shift",))
    assert state.selection.keys == {(0, 1), (1, 1)}
    ui.click(key_px(ui, 0, 1), mods=("shift",))
    assert state.selection.keys == {(1, 1)}


def test_frame_end_field_is_an_undoable_edit(ui):
    state = ui.state
    ui.double_click("timeline:end")
    ui.key("a", mods=("ctrl",))
    ui.type_text("60")
    ui.key("enter")
    assert state.doc.frame_end == 60
    assert state.history.undo_label == "Set end"
    state.undo()
    assert state.doc.frame_end == 48


def test_play_advances_at_the_document_fps(ui):
    state = ui.state
    ui.move_mouse(*ui.center("timeline:ripple"))
    ui.key("space")
    assert state.playing
    start = state.frame
    ui.frames(30)  # half a second at 60 Hz: 12 frames at 24 fps
    assert abs(state.frame - start - 12) <= 1
    ui.key("space")
    assert not state.playing


def test_up_arrow_jumps_to_the_next_key(ui):
    state = ui.state
    state.set_frame(5)
    ui.move_mouse(*ui.center("timeline:keys"))
    ui.key("up_arrow")
    assert state.frame == 12
    ui.key("down_arrow")
    assert state.frame == 1


def test_g_then_escape_puts_the_keys_back(ui):
    state = ui.state
    view = ds.view_for(state)
    original = state.text()
    p = key_px(ui, 0, 2)
    ui.click(p)
    ui.key("g")
    ui.move_mouse(whole(p[0] + 7 * view.px_per_frame), p[1])
    assert frames_of(ui, 0) == [1, 12, 31, 36]
    ui.key("escape")
    assert frames_of(ui, 0) == [1, 12, 24, 36]
    assert state.text() == original


def test_wheel_zooms_time_about_the_mouse_when_the_rows_fit(ui):
    state = ui.state
    ds.ui_for(state).collapsed.add("ball")  # three rows: nothing to scroll
    ui.frames(1)
    view = ds.view_for(state)
    x = whole(view.frame_to_x(20))
    y = whole(ds.row_center(state, 1))
    ui.move_mouse(x, y)
    before_frame, before_scale = float(view.x_to_frame(x)), view.px_per_frame
    ui.scroll(2.0)
    assert view.px_per_frame == pytest.approx(before_scale * 1.15**2)
    assert float(view.x_to_frame(x)) == pytest.approx(before_frame)
    ui.key("home")
    assert view.px_per_frame == pytest.approx(before_scale)
