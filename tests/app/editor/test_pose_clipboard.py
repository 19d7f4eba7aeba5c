"""Pose copy / paste / paste flipped in the Viewport (Ctrl+C, Ctrl+V, Ctrl+Shift+V)."""

from __future__ import annotations

import pytest
from editor_helpers import open_tall

from app.document import Document


def rig_doc() -> Document:
    return Document.from_dict({
        "format": "inbetween", "version": 2, "fps": 24, "frame_start": 1, "frame_end": 24,
        "objects": [
            {"name": "arm", "kind": "armature", "bones": [
                {"name": "hand.L", "head": [0.5, 0], "length": 1.0},
                {"name": "hand.R", "head": [-0.5, 0], "length": 1.0}]},
            {"name": "ball", "kind": "circle", "radius": 0.5}],
        "tracks": [
            {"target": "arm/hand.L/rotation", "keys": [{"frame": 1, "value": 30.0}]},
            {"target": "arm/hand.L/location.x", "keys": [{"frame": 1, "value": 0.25}]},
            {"target": "arm/hand.L/location.y", "keys": [{"frame": 1, "value": 0.5}]},
            {"target": "ball/location.x", "keys": [{"frame": 1, "value": 2.0}]},
        ]}, "<rig>")


@pytest.fixture
def ui(open_editor):
    return open_tall(open_editor, rig_doc())


def hover_viewport(ui):
    x0, y0, x1, y1 = ui.rect("viewport:canvas")
    ui.move_mouse(round(x0 + 20), round(y1 - 20))


def key_at(state, target, frame):
    track = state.doc.track_for(target)
    if track is None:
        return None
    hits = [k.value for k in track.fcurve.keys if k.frame == frame]
    return hits[0] if hits else None


def test_paste_flipped_keys_the_mirrored_bone(ui):
    state = ui.state
    state.selection.select_bone("arm", "hand.L")
    hover_viewport(ui)
    ui.key("c", mods=("ctrl",))
    state.set_frame(10)
    ui.key("v", mods=("ctrl", "shift"))
    assert key_at(state, "arm/hand.R/rotation", 10) == pytest.approx(-30.0)
    assert key_at(state, "arm/hand.R/location.x", 10) == pytest.approx(-0.25)
    assert key_at(state, "arm/hand.R/location.y", 10) == pytest.approx(0.5)
    assert key_at(state, "arm/hand.L/rotation", 10) is None
    assert state.history.labels[-1] == "Paste flipped pose"
    state.undo()
    assert state.doc.track_for("arm/hand.R/rotation") is None


def test_paste_keys_the_same_channels_at_the_current_frame(ui):
    state = ui.state
    state.selection.select_object("ball")
    hover_viewport(ui)
    ui.key("c", mods=("ctrl",))
    state.set_frame(7)
    ui.key("v", mods=("ctrl",))
    assert key_at(state, "ball/location.x", 7) == pytest.approx(2.0)
    assert key_at(state, "ball/rotation", 7) == pytest.approx(0.0)
    assert len(state.history.labels) == 1  # one undo step for every channel
    ui.key("v", mods=("ctrl", "shift"))  # a centre object mirrors onto itself
    assert key_at(state, "ball/location.x", 7) == pytest.approx(-2.0)


def test_paste_without_a_copy_says_so(ui):
    state = ui.state
    hover_viewport(ui)
    ui.key("v", mods=("ctrl",))
    assert not state.history.can_undo
    assert any("copy a pose first" in m for m in state.message_log)
