"""The Graph Editor driven like a user: simulated mouse and keys, headless on EGL."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from app.editor import dope_sheet as ds
from app.editor import graph_editor as ge


@pytest.fixture
def ui(open_editor, panel_doc):
    """The editor on the panel document with the ball selected: the Graph Editor shows
    the ball's curves."""
    ui = open_editor(panel_doc, size=(1280, 900))
    ui.state.selection.select_object("ball")
    ui.key("home")  # frame the curves now shown (the mouse is not over the panel yet)
    ui.move_mouse(*ui.center("graph:canvas"))
    ui.key("home")
    return ui


def whole(p):
    """ImGui floors mouse positions to whole pixels: aim at whole pixels."""
    return (float(round(p[0])), float(round(p[1])))


def key_px(ui, t, k):
    return whole(ge.key_screen_pos(ui.state, t, k))


def test_shows_only_the_selected_objects_channels(ui):
    assert ge.shown_tracks(ui.state) == [0, 1]
    assert "graph:channel:ball/location.y" in ui.state.ui_rects
    assert "graph:channel:box/rotation" not in ui.state.ui_rects


def test_drag_a_key_changes_the_document_by_the_mouse_offset(ui):
    state = ui.state
    view = ge.view_for(state)
    original = state.text()
    start = key_px(ui, 0, 1)
    # About 3 frames later and 1.5 higher, in pixels of the current view.
    end = whole((start[0] + 3 * view.px_per_frame, start[1] - 1.5 * view.px_per_value))
    ui.drag(start, end)
    key = state.fcurve(0).keys[1]
    assert key.frame == 15.0  # snapped to a whole frame
    assert key.value == pytest.approx(4.0 + (start[1] - end[1]) / view.px_per_value)
    assert state.selection.keys == {(0, 1)}
    assert state.history.undo_label == "Move keys"
    state.undo()
    assert state.text() == original  # byte-identical document


def test_ctrl_while_dragging_turns_snapping_off(ui):
    state = ui.state
    view = ge.view_for(state)
    start = key_px(ui, 0, 1)
    end = whole((start[0] + 2.4 * view.px_per_frame, start[1]))
    ui.drag(start, end, mods=("ctrl",))
    frame = state.fcurve(0).keys[1].frame
    assert frame == pytest.approx(12 + (end[0] - start[0]) / view.px_per_frame)
    assert frame != round(frame)


def test_escape_cancels_a_drag(ui):
    state = ui.state
    original = state.text()
    a = key_px(ui, 0, 2)
    ui.move_mouse(*a)
    ui.mouse_down()
    ui.move_mouse(a[0] + 60, a[1] - 40)
    ui.key("escape")
    ui.mouse_up()
    assert state.text() == original
    assert not state.history.can_undo


def test_box_selection_selects_exactly_the_keys_inside(ui):
    state = ui.state
    view = ge.view_for(state)
    # A data box around frames 5..30, values -0.5..4.5 of the shown curves.
    a = whole(view.point(5.0, 4.5))
    b = whole(view.point(30.0, -0.5))
    ui.drag(a, b)
    (f0, f1), (v1, v0) = view.to_data([a[0], b[0]], [a[1], b[1]])
    expected = {
        (t, k)
        for t in (0, 1)
        for k, key in enumerate(state.fcurve(t).keys)
        if f0 <= key.frame <= f1 and v0 <= key.value <= v1
    }
    assert state.selection.keys == expected == {(0, 1), (0, 2)}
    # Shift+click toggles one key out; a click on empty space deselects all.
    ui.click(key_px(ui, 0, 1), mods=("shift",))
    assert state.selection.keys == {(0, 2)}
    ui.click(view.point(44.0, -0.8))
    assert state.selection.keys == set()


def test_b_then_drag_box_selects_even_from_a_key(ui):
    state = ui.state
    start = key_px(ui, 0, 1)
    end = key_px(ui, 0, 3)
    ui.key("b")
    ui.drag((start[0], start[1] - 10), (end[0] + 10, end[1] + 10))
    # Key 2 (frame 24, value 0) lies below the box's lower edge (value 2).
    assert state.selection.keys == {(0, 1), (0, 3)}
    assert state.fcurve(0).keys[1].frame == 12  # nothing moved


def test_dragging_an_auto_handle_turns_the_key_aligned(ui):
    state = ui.state
    ui.click(key_px(ui, 0, 2))  # select the key so its handles are drawn
    assert state.selection.keys == {(0, 2)}
    fc = state.fcurve(0)
    assert fc.keys[2].handle_right_type == "auto_clamped"
    start = whole(ge.handle_screen_pos(state, 0, 2, "right"))
    ui.drag(start, (start[0] + 10, start[1] - 25))
    key = state.fcurve(0).keys[2]
    assert (key.handle_left_type, key.handle_right_type) == ("aligned", "aligned")
    assert state.selection.handles == {(0, 2, "right")}
    h = state.fcurve(0).handles()[2]
    right, left = h[1] - [key.frame, key.value], h[0] - [key.frame, key.value]
    sine = (right[0] * left[1] - right[1] * left[0]) / np.linalg.norm(right) / np.linalg.norm(left)
    assert abs(sine) < 1e-6  # still collinear (float32 precision, as Blender stores)
    assert right[1] > 0  # dragged upwards


def test_g_moves_the_selection_with_the_mouse(ui):
    state = ui.state
    view = ge.view_for(state)
    ui.click(key_px(ui, 0, 3))
    p = key_px(ui, 0, 3)
    ui.move_mouse(*p)
    ui.key("g")
    ui.move_mouse(*whole((p[0] - 4 * view.px_per_frame, p[1])))
    ui.click()
    assert state.fcurve(0).keys[3].frame == 32
    assert state.fcurve(0).keys[3].value == pytest.approx(2.0, abs=1e-3)


def test_insert_and_delete_keys_with_shortcuts(ui):
    state = ui.state
    view = ge.view_for(state)
    fc = state.fcurve(1)
    expected = float(fc.evaluate(np.array([20.0]))[0])
    ui.click("graph:channel:ball/location.x")  # make it the active channel
    state.set_frame(20)
    ui.move_mouse(*view.point(30.0, 3.5))
    ui.key("i")
    keys = state.fcurve(1).keys
    assert [k.frame for k in keys] == [1, 20, 40]
    assert keys[1].value == pytest.approx(expected)
    assert state.selection.keys == {(1, 1)}
    ui.key("x")
    assert [k.frame for k in state.fcurve(1).keys] == [1, 40]
    # Ctrl+click: a key where the mouse is, on the active channel.
    at = whole(view.point(26.0, 1.25))
    ui.click(at, mods=("ctrl",))
    keys = state.fcurve(1).keys
    assert [k.frame for k in keys] == [1, 26, 40]
    assert keys[1].value == pytest.approx(float(view.y_to_value(at[1])))
    assert state.history.labels == ["Insert keys", "Delete keys", "Insert key"]


def test_t_menu_sets_interpolation(ui):
    state = ui.state
    ui.click(key_px(ui, 0, 1))
    ui.key("t")
    ui.click("graph:menu:interp:linear")
    assert state.fcurve(0).keys[1].interpolation == "linear"
    assert state.history.undo_label == "Interpolation linear"


def test_speed_graph_draws_the_derivative(ui):
    state = ui.state
    ui.click("graph:speed")
    ui.frames(2)
    view = ge.view_for(state)
    fc = state.fcurve(0)
    for points, _ in ge.curve_polylines(state, 0):
        xs, ys = np.asarray(points).T
        frames, shown = view.to_data(xs, ys)
        want = fc.derivative(frames)
        assert np.allclose(shown, want, atol=0.5 / view.px_per_value)
    # Keys sit on the speed curve.
    x, y = ge.key_screen_pos(state, 0, 1)
    assert view.y_to_value(y) == pytest.approx(float(fc.derivative(np.array([12.0]))[0]))


def test_normalized_view_maps_each_curve_into_minus_one_one(ui):
    state = ui.state
    ui.click("graph:normalize")
    ui.frames(2)
    view = ge.view_for(state)
    ys = [view.y_to_value(key_px(ui, 0, k)[1]) for k in range(4)]
    lo, hi = min(ys), max(ys)
    assert lo >= -1 - 1e-9 and hi <= 1 + 1e-9
    # Dragging in normalized view moves the key in the curve's own units.
    start = key_px(ui, 0, 3)
    m = ge.display_mapping(state, 0)
    end = whole((start[0], start[1] - 0.5 * view.px_per_value))
    ui.drag(start, end)
    moved = (start[1] - end[1]) / view.px_per_value  # in display units
    assert state.fcurve(0).keys[3].value == pytest.approx(2.0 + moved / m.scale)


def test_scrubbing_the_graph_ruler_sets_the_frame(ui):
    state = ui.state
    view = ge.view_for(state)
    x0, y0, x1, y1 = ui.rect("graph:ruler")
    x = round(float(view.frame_to_x(17.3)))
    ui.drag((round(float(view.frame_to_x(5))), round((y0 + y1) / 2)), (x, round((y0 + y1) / 2)))
    assert state.frame == round(float(view.x_to_frame(x))) == 17.0


def test_home_frames_all_keys(ui):
    state = ui.state
    view = ge.view_for(state)
    ui.move_mouse(*view.point(20, 1))
    ui.scroll(3.0)
    ui.key("home")
    for t in (0, 1):
        for k in range(len(state.fcurve(t).keys)):
            x, y = key_px(ui, t, k)
            assert view.contains(x, y)


def test_copy_paste_onto_another_channel(ui):
    state = ui.state
    ui.click(key_px(ui, 0, 1))
    ui.key("c", mods=("ctrl",))
    ui.click("graph:channel:ball/location.x")
    state.set_frame(30)
    ui.move_mouse(*ge.view_for(state).point(20, 0))
    ui.key("v", mods=("ctrl",))
    keys = state.fcurve(1).keys
    assert [(k.frame, k.value) for k in keys] == [(1, -1), (30, 4), (40, 3)]


def test_hidden_channels_are_not_drawn_or_picked(ui):
    state = ui.state
    ui.click("graph:visible:ball/location.y")
    assert state.channel_visible["ball/location.y"] is False
    ui.frames(1)
    x, y = key_px(ui, 0, 1)
    assert ge.pick(state, x, y) is None


def test_easing_preset_applies_to_the_selected_segment(ui):
    state = ui.state
    ui.click(key_px(ui, 0, 1))
    from spline.presets import list_presets

    name = list_presets()[0].name
    assert ge.apply_preset(state, name) == 1
    key = state.fcurve(0).keys[1]
    assert key.handle_right_type == "free"
    assert state.history.undo_label == f"Easing preset {name}"


def test_v_menu_sets_the_handle_type(ui):
    state = ui.state
    ui.click(key_px(ui, 0, 1))
    ui.key("v")
    ui.click("graph:menu:handle:vector")
    key = state.fcurve(0).keys[1]
    assert (key.handle_left_type, key.handle_right_type) == ("vector", "vector")
    # Vector handles point a third of the way to the neighbours.
    h = state.fcurve(0).handles()[1]
    assert h[1] == pytest.approx([12 + 12 / 3, 4 + (0 - 4) / 3])


def test_ctrl_e_menu_sets_the_easing_of_the_selected_keys(ui):
    state = ui.state
    ui.click(key_px(ui, 0, 1))
    ui.key("t")
    ui.click("graph:menu:interp:back")
    ui.move_mouse(*key_px(ui, 0, 2))  # back over the curves: keys go to the area hovered
    ui.key("e", mods=("ctrl",))
    ui.click("graph:menu:easing:ease_in_out")
    key = state.fcurve(0).keys[1]
    assert (key.interpolation, key.easing) == ("back", "ease_in_out")
    assert state.history.labels[-2:] == ["Interpolation back", "Easing ease_in_out"]


def test_shift_e_menu_makes_the_curve_cyclic(ui):
    state = ui.state
    ui.click(key_px(ui, 0, 1))
    ui.key("e", mods=("shift",))
    ui.click("graph:menu:cyclic")
    fc = state.fcurve(0)
    assert fc.cycles == {"before": "repeat", "after": "repeat"}
    # The drawn curve after the last key repeats the keyed range (period 35 frames).
    view = ge.view_for(state)
    for points, extrapolated in ge.curve_polylines(state, 0):
        xs, ys = np.asarray(points).T
        frames, shown = view.to_data(xs, ys)
        assert np.allclose(shown, fc.evaluate(frames), atol=0.5 / view.px_per_value)
        if extrapolated and frames.min() > 36:
            assert np.allclose(shown, fc.evaluate(frames - 35), atol=0.5 / view.px_per_value)


def test_locked_channels_cannot_be_edited(ui):
    state = ui.state
    ui.click("graph:lock:ball/location.y")
    assert state.channel_locked["ball/location.y"]
    start = key_px(ui, 0, 1)
    ui.drag(start, (start[0] + 40, start[1] - 30))
    assert state.fcurve(0).keys[1].frame == 12 and state.fcurve(0).keys[1].value == 4
    ui.key("x")
    assert len(state.fcurve(0).keys) == 4
    assert not state.history.can_undo


def test_cancelling_a_handle_drag_restores_its_type(ui):
    state = ui.state
    original = state.text()
    ui.click(key_px(ui, 0, 2))
    start = whole(ge.handle_screen_pos(state, 0, 2, "left"))
    ui.move_mouse(*start)
    ui.mouse_down()
    ui.move_mouse(start[0] - 15, start[1] + 20)
    assert state.fcurve(0).keys[2].handle_left_type == "aligned"
    ui.mouse_down(1)  # right click cancels, as in Blender
    ui.mouse_up(1)
    ui.mouse_up()
    assert state.fcurve(0).keys[2].handle_left_type == "auto_clamped"
    assert state.text() == original
    assert not state.history.can_undo


def test_shift_d_duplicates_and_moves_the_copies(ui):
    state = ui.state
    view = ge.view_for(state)
    p = key_px(ui, 0, 1)
    ui.click(p)
    ui.move_mouse(*p)
    ui.key("d", mods=("shift",))
    ui.move_mouse(*whole((p[0] + 5 * view.px_per_frame, p[1])))
    ui.click()
    keys = state.fcurve(0).keys
    assert [k.frame for k in keys] == [1, 12, 17, 24, 36]
    assert keys[2].value == pytest.approx(4.0, abs=1.0 / view.px_per_value)
    assert state.selection.keys == {(0, 2)}
    state.undo()
    assert [k.frame for k in state.fcurve(0).keys] == [1, 12, 24, 36]


def test_clicking_a_curve_selects_its_keys_and_channel(ui):
    state = ui.state
    view = ge.view_for(state)
    fc = state.fcurve(1)  # location.x: -1 at 1 to 3 at 40
    frame = 30.0
    x = whole((float(view.frame_to_x(frame)), 0))[0]
    y = float(view.value_to_y(float(fc.evaluate(view.x_to_frame(x)))))
    ui.click((x, whole((0, y))[1]))
    assert state.selection.keys == {(1, 0), (1, 1)}
    assert state.selection.active_track == 1
    ui.click((x, whole((0, y))[1] - 40))  # well away from any curve: nothing
    assert state.selection.keys == set()


def test_context_menu_easing_parameter_drag_is_one_undo_step(ui):
    state = ui.state
    p = key_px(ui, 0, 1)
    ui.click(p)
    ui.move_mouse(p[0] + 3, p[1] + 3)
    ui.mouse_down(1)
    ui.mouse_up(1)
    ui.move_mouse(*ui.center("graph:context:Easing Mode"), frames=4)
    x0, y0, x1, y1 = ui.rect("graph:menu:param:back")
    at = (whole(((x0 + x1) / 2, 0))[0], whole((0, (y0 + y1) / 2))[1])
    ui.drag(at, (at[0] + 40, at[1]))
    assert state.fcurve(0).keys[1].back > 1.70158 + 0.1
    assert state.history.labels == ["Easing back"]
    state.undo()
    assert state.fcurve(0).keys[1].back == pytest.approx(1.70158)


# -- the view transform on its own ------------------------------------------------------
def test_view_maps_frames_and_values_both_ways():
    from app.editor.graph_view import GraphView

    v = GraphView(x0=100, y0=50, width=400, height=200, frame_min=0, frame_max=40,
                  value_min=-1, value_max=3)
    assert v.point(0, 3) == (100, 50)  # top left: first frame, highest value
    assert v.point(40, -1) == (500, 250)
    f = np.array([3.5, 17.0, 39.9])
    val = np.array([-0.5, 2.25, 1.0])
    back_f, back_v = v.to_data(*v.to_screen(f, val))
    assert np.allclose(back_f, f) and np.allclose(back_v, val)


def test_zoom_keeps_the_point_under_the_mouse_and_pan_moves_by_pixels():
    from app.editor.graph_view import GraphView

    v = GraphView(x0=0, y0=0, width=500, height=300, frame_min=0, frame_max=50,
                  value_min=0, value_max=10)
    before = v.to_data(123.0, 77.0)
    v.zoom(1.5, 2.0, 123.0, 77.0)
    assert np.allclose(v.to_data(123.0, 77.0), before)
    assert v.frame_max - v.frame_min == pytest.approx(50 / 1.5)
    assert v.value_max - v.value_min == pytest.approx(10 / 2.0)
    x, y = v.point(20.0, 4.0)
    v.pan_pixels(30.0, -12.0)
    assert np.allclose(v.point(20.0, 4.0), (x + 30.0, y - 12.0))


def test_fit_shows_the_box_inside_the_margins():
    from app.editor.graph_view import GraphView

    v = GraphView(x0=10, y0=20, width=600, height=300)
    v.fit(5.0, 25.0, -2.0, 8.0, margin_px=30.0)
    assert np.allclose(v.point(5.0, 8.0), (40.0, 50.0))
    assert np.allclose(v.point(25.0, -2.0), (580.0, 290.0))
    v.fit(12.0, 12.0, 3.0, 3.0)  # one key: still a readable, centred view
    x, y = v.point(12.0, 3.0)
    assert x == pytest.approx(310.0) and y == pytest.approx(170.0)


def test_grid_steps_are_one_two_five_and_labels_fit_the_step():
    from app.editor.graph_view import format_tick, nice_step

    assert [nice_step(r) for r in (0.7, 1.0, 1.3, 3.0, 7.0, 42.0)] == [1, 1, 2, 5, 10, 50]
    assert nice_step(0.03) == pytest.approx(0.05)
    assert nice_step(0.2, minimum=1.0) == 1.0
    assert format_tick(2.5, 0.5) == "2.5" and format_tick(-0.0, 0.1) == "0"
    assert format_tick(30.0, 10.0) == "30"


# -- channel colours --------------------------------------------------------------------
ASSETS = Path(__file__).resolve().parents[3] / "assets"


def _swatch_rgb(ui, target: str) -> np.ndarray:
    """The colour swatch left of a channel's eye toggle, as drawn (0..1)."""
    x0, y0, _, y1 = ui.rect(f"graph:visible:{target}")
    # The swatch spans 2..8 px right of the row start, which is 12 px left of the eye.
    px = ui.runner.read_rgb()[int((y0 + y1) / 2), int(x0 - 7)]
    return px / 255.0


@pytest.mark.parametrize("name", ["lamp.json", "ball.json"])
def test_every_channel_has_its_own_colour_kept_when_others_are_hidden(open_editor, name):
    ui = open_editor(ASSETS / name, size=(1280, 1600))
    state = ui.state
    targets = [t.target for t in state.doc.tracks]
    # Same-property channels of different objects (four bone rotations in the lamp)
    # must not look alike: every pair clearly apart.
    drawn = np.array([_swatch_rgb(ui, t) for t in targets])
    dist = np.linalg.norm(drawn[:, None, :] - drawn[None, :, :], axis=2)
    np.fill_diagonal(dist, np.inf)
    assert dist.min() > 0.2, targets[int(np.argmin(dist)) // len(targets)]
    # The Dope Sheet paints each channel row in the same colour.
    sheet = ds.ui_for(state)
    rgb = ui.runner.read_rgb()
    in_view = 0
    for t, target in enumerate(targets):
        y = ds.row_center(state, ds.track_row(state, t))
        if sheet.area[1] <= y < sheet.area[3] - 2:
            x = int(sheet.area[0] - ds.NAME_WIDTH + 26)  # the row's swatch
            assert np.abs(rgb[int(y), x] / 255.0 - drawn[t]).max() < 2.5 / 255, target
            in_view += 1
    assert in_view >= 3
    # Hiding a channel leaves every other channel's colour as it was.
    state.channel_visible[targets[0]] = False
    ui.frames(2)
    after = np.array([_swatch_rgb(ui, t) for t in targets[1:]])
    np.testing.assert_allclose(after, drawn[1:], atol=1.5 / 255)
