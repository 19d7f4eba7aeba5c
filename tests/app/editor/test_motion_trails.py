"""Editable motion trails in the Viewport, driven like a user: the trail passes through
the evaluated positions, dragging a key dot moves the location keys at that frame,
dragging a handle moves the x and y handles together; each is one undo step."""

from __future__ import annotations

import numpy as np
import pytest

from app.document import Document
from app.editor import motion_trails


def keyed_doc() -> Document:
    return Document.from_dict({
        "format": "inbetween", "version": 2, "fps": 24, "frame_start": 1, "frame_end": 21,
        "camera": {"center": [0, 0], "height": 10},
        "objects": [{"name": "rig", "kind": "empty", "location.x": 1.0, "rotation": 90.0},
                    {"name": "ball", "kind": "circle", "radius": 0.3, "parent": "rig"}],
        "tracks": [
            {"target": "ball/location.x", "keys": [
                {"frame": 1, "value": -3.0}, {"frame": 11, "value": 0.0},
                {"frame": 21, "value": 3.0}]},
            {"target": "ball/location.y", "keys": [
                {"frame": 1, "value": 0.0}, {"frame": 11, "value": 2.0},
                {"frame": 21, "value": 0.0}]},
        ]}, "<trail>")


@pytest.fixture
def ui(open_editor):
    ui = open_editor(keyed_doc(), size=(1280, 1080))
    ui.state.selection.select_object("ball")
    ui.frames(3)
    return ui


def parent_world(p):
    """The rig: location (1, 0), rotated 90 degrees: (x, y) -> (1 - y, x)."""
    return np.array([1.0 - p[1], p[0]])


def test_the_trail_follows_the_evaluated_pivot(ui):
    state = ui.state
    (trail,) = motion_trails.trails(state)
    assert trail.frames.tolist() == [1, 11, 21]
    for f in (1, 6, 11, 17):
        state.set_frame(f)
        want = ui.world_position("ball")
        i = int(round(f - 1))
        assert trail.points[i] == pytest.approx(want, abs=1e-9)
    # the handles shown are those of the keys' x and y curves, through the rig
    fx = state.doc.track_for("ball/location.x").fcurve
    fy = state.doc.track_for("ball/location.y").fcurve
    ok, pts = trail.handles["right"]
    assert ok.tolist() == [True, True, True]  # bezier keys: both axes keyed on each frame
    local = (np.asarray(fx.handles())[1, 1, 1], np.asarray(fy.handles())[1, 1, 1])
    assert pts[1] == pytest.approx(parent_world(local))
    assert trail.world[1] == pytest.approx(parent_world((0.0, 2.0)))


def test_dragging_a_dot_moves_the_location_keys_at_that_frame(ui):
    state = ui.state
    start = ui.world_to_screen(motion_trails.trails(state)[0].world[1])
    start = (float(round(start[0])), float(round(start[1])))
    end = (start[0] + 60.0, start[1] - 30.0)
    ui.drag(start, end)
    world_delta = np.array([60.0, 30.0]) / ui.pixels_per_unit
    local_delta = np.array([world_delta[1], -world_delta[0]])  # undo the rig's 90 degrees
    x = state.doc.track_for("ball/location.x").fcurve.keys[1]
    y = state.doc.track_for("ball/location.y").fcurve.keys[1]
    assert (x.frame, y.frame) == (11, 11)
    assert x.value == pytest.approx(0.0 + local_delta[0], abs=1.5 / ui.pixels_per_unit)
    assert y.value == pytest.approx(2.0 + local_delta[1], abs=1.5 / ui.pixels_per_unit)
    assert state.history.labels[-1] == "Move trail key"
    state.undo()
    assert state.doc.track_for("ball/location.y").fcurve.keys[1].value == 2.0
    assert not state.history.can_undo


def test_dragging_a_handle_moves_both_handles(ui):
    state = ui.state
    trail = motion_trails.trails(state)[0]
    assert {side for side, (ok, _) in trail.handles.items() if ok[1]} == {"left", "right"}
    fx = state.doc.track_for("ball/location.x").fcurve
    fy = state.doc.track_for("ball/location.y").fcurve
    hx0, hy0 = np.asarray(fx.handles())[1, 1].copy(), np.asarray(fy.handles())[1, 1].copy()
    start = ui.world_to_screen(trail.handles["right"][1][1])
    start = (float(round(start[0])), float(round(start[1])))
    ui.drag(start, (start[0], start[1] - 40.0))  # world +y = local +x under the rig
    d = 40.0 / ui.pixels_per_unit
    hx, hy = np.asarray(fx.handles())[1, 1], np.asarray(fy.handles())[1, 1]
    assert hx[1] == pytest.approx(hx0[1] + d, abs=1.5 / ui.pixels_per_unit)
    assert hy[1] == pytest.approx(hy0[1], abs=1.5 / ui.pixels_per_unit)
    assert hx[0] == pytest.approx(hx0[0])  # handle times stay
    assert fx.keys[1].handle_right_type in ("aligned", "free")
    assert [k.value for k in fx.keys] == [-3.0, 0.0, 3.0]  # the keys stay
    state.undo()  # the document is read back from before the drag: look the curve up again
    fx = state.doc.track_for("ball/location.x").fcurve
    assert np.asarray(fx.handles())[1, 1] == pytest.approx(hx0)


def test_escape_cancels_a_trail_drag(ui):
    state = ui.state
    before = state.text()
    start = ui.world_to_screen(motion_trails.trails(state)[0].world[2])
    start = (float(round(start[0])), float(round(start[1])))
    ui.move_mouse(*start)
    ui.mouse_down()
    ui.move_mouse(start[0] + 50, start[1])
    assert state.text() != before
    ui.key("escape")
    ui.mouse_up()
    assert state.text() == before
