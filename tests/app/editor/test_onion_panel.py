"""The Onion Skins section of Properties: edits Document.onion as undo steps, and the
Viewport's ghosts follow the settings."""

from __future__ import annotations

import pytest
from editor_helpers import open_tall

from app.document import Document
from app.editor import onion_panel


def moving_ball() -> Document:
    return Document.from_dict({
        "format": "inbetween", "version": 2, "fps": 24, "frame_start": 1, "frame_end": 30,
        "background": [0, 0, 0], "camera": {"center": [0, 0], "height": 10},
        "objects": [{"name": "ball", "kind": "circle", "radius": 0.3, "color": [1, 1, 1]}],
        "tracks": [{"target": "ball/location.x", "keys": [
            {"frame": f, "value": (f - 10.0) * 0.5, "interpolation": "linear"}
            for f in (1, 30)]}],
    }, "<ball>")


@pytest.fixture
def ui(open_editor):
    return open_tall(open_editor, moving_ball())


def open_section(ui):
    ui.click("onion:header")
    ui.frames(1)
    assert "onion:before" in ui.state.ui_rects


def test_mode_and_falloff_are_undoable_edits(ui):
    state = ui.state
    open_section(ui)
    ui.click("onion:falloff")
    assert state.doc.onion.falloff is False
    onion_panel.set_onion(state, before=4)
    assert state.doc.onion.before == 4
    state.undo()
    assert state.doc.onion.before == 2
    state.undo()
    assert state.doc.onion.falloff is True
    assert not state.history.can_undo


def test_the_viewport_ghosts_follow_the_settings(ui):
    state = ui.state
    ui.click("viewport:overlay:onion")
    assert state.overlays["onion"]
    onion_panel.set_onion(state, before=1, after=0, step=4, before_color=(1.0, 0.0, 0.0),
                          opacity=1.0, falloff=False)
    state.set_frame(10)
    ui.frames(3)
    rgb = ui.runner.read_rgb().astype(float) / 255
    gx, gy = ui.world_to_screen(((6 - 10.0) * 0.5, 0.2))  # the ghost of frame 6, off the path
    ghost = rgb[int(round(gy)), int(round(gx))]
    assert ghost[0] > ghost[1] + 0.3 and ghost[0] > ghost[2] + 0.3
    ax, ay = ui.world_to_screen(((14 - 10.0) * 0.5, 0.2))  # no ghost after
    assert rgb[int(round(ay)), int(round(ax))].max() < 0.35
