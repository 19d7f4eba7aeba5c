"""Timeline markers driven like a user: M, drag, rename (F2 / double click), delete, jump."""

from __future__ import annotations

import pytest
from editor_helpers import hover_sheet, open_tall

from app.document import loads
from app.editor import dope_sheet as ds
from app.editor import markers


@pytest.fixture
def ui(open_editor, panel_doc):
    return open_tall(open_editor, panel_doc)


def marker_px(ui, i):
    view = ds.view_for(ui.state)
    x0, y0, x1, y1 = ui.rect("timeline:markers")
    return float(round(markers.marker_screen_x(ui.state, view, i))), float(round((y0 + y1) / 2))


def names_frames(state):
    return [(m.name, m.frame) for m in state.doc.markers]


def test_m_adds_a_marker_at_the_current_frame_saved_with_the_document(ui):
    state = ui.state
    state.set_frame(12)
    hover_sheet(ui)
    ui.key("m")
    assert names_frames(state) == [("F_12", 12.0)]
    ui.key("m")  # one marker per frame, as Blender
    assert len(state.doc.markers) == 1
    assert [(m.name, m.frame) for m in loads(state.text()).markers] == [("F_12", 12.0)]
    state.undo()
    assert state.doc.markers == []


def test_drag_a_marker_in_whole_frames_one_undo_step(ui):
    state = ui.state
    view = ds.view_for(state)
    markers.add_marker(state, 10, "hit")
    ui.frames(1)
    a = marker_px(ui, 0)
    b = (float(round(a[0] + 7.4 * view.px_per_frame)), a[1])
    ui.drag(a, b)
    moved = round(10 + (b[0] - a[0]) / view.px_per_frame)
    assert names_frames(state) == [("hit", float(moved))]
    assert moved == 17
    state.undo()
    assert names_frames(state) == [("hit", 10.0)]


def test_double_click_renames_and_an_empty_name_is_refused(ui):
    state = ui.state
    markers.add_marker(state, 20, "contact")
    ui.frames(1)
    ui.double_click(marker_px(ui, 0))
    ui.frames(2)
    field = ui.center("marker:rename:field")
    ui.click(field)
    ui.key("a", mods=("ctrl",))
    ui.type_text("passing")
    ui.key("enter")
    assert names_frames(state) == [("passing", 20.0)]
    assert not markers.rename_marker(state, 0, "   ")
    assert names_frames(state) == [("passing", 20.0)]
    assert any("must not be empty" in m for m in state.message_log)


def test_f2_renames_the_selected_marker(ui):
    state = ui.state
    markers.add_marker(state, 5, "a")
    hover_sheet(ui)
    ui.key("f2")
    ui.frames(2)
    ui.key("a", mods=("ctrl",))
    ui.type_text("key")
    ui.key("enter")
    assert names_frames(state) == [("key", 5.0)]


def test_x_over_the_marker_row_deletes_the_selected_markers(ui):
    state = ui.state
    markers.add_marker(state, 5, "a")
    markers.add_marker(state, 30, "b")
    ui.frames(1)
    ui.click(marker_px(ui, 1))
    ui.key("x")
    assert names_frames(state) == [("a", 5.0)]
    assert [len(state.fcurve(t).keys) for t in range(3)] == [4, 2, 2]  # keys untouched
    state.undo()
    assert names_frames(state) == [("a", 5.0), ("b", 30.0)]


def test_jump_to_next_and_previous_marker(ui):
    state = ui.state
    for f in (30, 8, 20):
        markers.add_marker(state, f)
    state.set_frame(10)
    ui.click("timeline:marker_next")
    assert state.frame == 20
    ui.click("timeline:marker_next")
    assert state.frame == 30
    assert not markers.jump(state, True)
    ui.click("timeline:marker_prev")
    ui.click("timeline:marker_prev")
    assert state.frame == 8


def test_markers_are_drawn_in_the_timeline_and_the_graph_editor(ui):
    state = ui.state
    state.set_frame(1)
    markers.add_marker(state, 33, "boom")
    ui.frames(2)
    rgb = ui.runner.read_rgb().astype(int)
    for panel, view in (("timeline:keys", ds.view_for(state)),
                        ("graph:canvas", __import__("app.editor.graph_editor",
                                                     fromlist=["x"]).view_for(state))):
        x0, y0, x1, y1 = ui.rect(panel)
        x = int(round(float(view.frame_to_x(33))))
        y = int(y1 - 30) if panel == "graph:canvas" else int(ui.rect("timeline:markers")[1]) - 5
        column, beside = rgb[y, x], rgb[y, x + 6]
        assert column.sum() > beside.sum() + 15, (panel, column, beside)
