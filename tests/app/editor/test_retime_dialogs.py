"""Changing the frame rate (keep seconds / keep frames) and Insert / Remove Time in the
Timeline, driven like a user; expectations computed here from the definitions."""

from __future__ import annotations

import pytest

from app.editor import markers


@pytest.fixture
def ui(open_editor, panel_doc):
    ui = open_editor(panel_doc, size=(1280, 1080))
    ui.frames(2)
    return ui


def frames_of(ui, t):
    return [k.frame for k in ui.state.fcurve(t).keys]


def set_field(ui, name, text):
    ui.double_click(name)
    ui.key("a", mods=("ctrl",))
    ui.type_text(text)


def test_keep_timing_in_seconds_rescales_keys_and_markers(ui):
    state = ui.state
    markers.add_marker(state, 25, "beat")
    ui.click("timeline:fps")
    ui.frames(2)
    set_field(ui, "fps:new", "48")
    ui.click("fps:seconds")
    assert state.doc.fps == 48
    # frame' = start + (frame - start) * 48 / 24, start = 1
    assert frames_of(ui, 0) == [1 + (f - 1) * 2 for f in (1, 12, 24, 36)]
    assert [m.frame for m in state.doc.markers] == [1 + 24 * 2]
    assert state.doc.frame_end == 1 + 47 * 2
    state.undo()
    assert state.doc.fps == 24 and frames_of(ui, 0) == [1, 12, 24, 36]


def test_keep_frame_numbers_changes_only_the_rate(ui):
    state = ui.state
    ui.click("timeline:fps")
    ui.frames(2)
    set_field(ui, "fps:new", "30")
    ui.click("fps:frames")
    assert state.doc.fps == 30
    assert frames_of(ui, 0) == [1, 12, 24, 36]
    assert state.history.can_undo


def test_a_bad_rate_is_refused(ui):
    from app.editor import retime_dialogs

    state = ui.state
    before = state.text()
    assert not retime_dialogs.change_fps(state, 0, "seconds")
    assert not retime_dialogs.change_fps(state, 10_000, "frames")
    assert state.text() == before and not state.history.can_undo


def open_time_popup(ui):
    x0, y0, x1, y1 = ui.rect("timeline:keys")
    ui.click((round(x1 - 30), round(y1 - 10)), button=1)
    ui.frames(2)
    ui.click("timeline:context:time")
    ui.frames(2)


def test_insert_and_remove_time_at_the_current_frame(ui):
    state = ui.state
    state.set_frame(20)
    open_time_popup(ui)
    set_field(ui, "time:frames", "5")
    ui.click("time:insert")
    assert frames_of(ui, 0) == [1, 12, 29, 41]
    assert frames_of(ui, 1) == [1, 45]
    open_time_popup(ui)
    set_field(ui, "time:frames", "5")
    ui.click("time:remove")
    assert frames_of(ui, 0) == [1, 12, 24, 36]
    state.undo()
    state.undo()
    assert frames_of(ui, 1) == [1, 40]


def test_the_properties_fps_button_asks_the_same_question(ui):
    state = ui.state
    ui.click("properties:document")
    ui.click("properties:fps")
    ui.frames(2)
    set_field(ui, "fps:new", "12")
    ui.click("fps:seconds")
    assert state.doc.fps == 12
    assert frames_of(ui, 0) == [1 + (f - 1) / 2 for f in (1, 12, 24, 36)]
