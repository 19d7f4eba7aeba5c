"""Status-bar messages go away: after a few seconds, or at the next edit."""

from __future__ import annotations

import numpy as np
from imgui_bundle import imgui

from app.editor.state import STATUS_SECONDS


class FakeClock:
    def __init__(self) -> None:
        self.now = 1000.0

    def __call__(self) -> float:
        return self.now


def _status_bar(ui) -> np.ndarray:
    """The pixels of the status bar (the strip at the bottom of the window)."""
    ui.frames(1)
    imgui.set_current_context(ui.app.imgui_ctx)
    height = int(np.ceil(imgui.get_frame_height())) + 1
    return ui.runner.read_rgb()[-height:].copy()


def _nudge(ui, dx: float) -> None:
    """One undoable edit of the document (moves the dot)."""
    dot = ui.state.doc.object("dot")
    with ui.state.edit("Nudge dot"):
        dot.props["location.x"] = dot.props["location.x"] + dx
        ui.state.touch([])


def _open(open_editor, scene_file):
    ui = open_editor(scene_file)
    clock = FakeClock()
    ui.state.clock = clock
    return ui, clock


def test_undo_message_expires(open_editor, scene_file):
    ui, clock = _open(open_editor, scene_file)
    quiet = _status_bar(ui)
    _nudge(ui, 1.0)
    ui.key("z", mods=("ctrl",))
    assert ui.state.messages[-1] == "Undo: Nudge dot"
    assert not np.array_equal(_status_bar(ui), quiet)        # it is on screen
    clock.now += STATUS_SECONDS - 0.5
    assert ui.state.messages[-1] == "Undo: Nudge dot"
    assert not np.array_equal(_status_bar(ui), quiet)        # still readable
    clock.now += 1.0
    assert ui.state.messages == []
    assert np.array_equal(_status_bar(ui), quiet)            # gone from the status bar
    assert ui.state.message_log[-1] == "Undo: Nudge dot"     # but not forgotten


def test_a_newer_message_replaces_and_the_next_edit_clears(open_editor, scene_file):
    ui, clock = _open(open_editor, scene_file)
    quiet = _status_bar(ui)
    _nudge(ui, 1.0)
    ui.key("z", mods=("ctrl",))
    undo_bar = _status_bar(ui)
    ui.key("z", mods=("ctrl", "shift"))
    assert ui.state.messages[-1] == "Redo: Nudge dot"
    assert not np.array_equal(_status_bar(ui), undo_bar)     # replaced, not stacked
    _nudge(ui, 2.0)                                           # the next edit
    assert ui.state.messages == []
    assert np.array_equal(_status_bar(ui), quiet)
    ui.state.notify("Saved scene.json")                       # a message after it shows
    assert ui.state.messages == ["Saved scene.json"]
