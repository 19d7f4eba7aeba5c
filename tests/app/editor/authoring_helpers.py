"""Helpers for the authoring tests: clicks at world points, key sequences, undo checks."""

from __future__ import annotations

import numpy as np


def screen_of(ui, world) -> tuple[float, float]:
    """The whole-pixel screen point nearest ``world`` (ImGui floors mouse positions)."""
    x, y = ui.world_to_screen(world)
    return float(np.floor(x)), float(np.floor(y))


def world_of(ui, screen) -> np.ndarray:
    """The world point the Viewport maps a screen point to (the camera, independently of
    any tool): what a click at ``screen`` means."""
    vp = ui.app.viewport
    return vp.camera.pixel_to_world(vp.screen_to_pixel(*screen))


def click_world(ui, world, mods=()) -> np.ndarray:
    """Click at (the pixel nearest) ``world``; returns the world point clicked."""
    s = screen_of(ui, world)
    ui.click(s, mods=mods)
    return world_of(ui, s)


def drag_world(ui, a, b, mods=(), steps=6) -> tuple[np.ndarray, np.ndarray]:
    sa, sb = screen_of(ui, a), screen_of(ui, b)
    ui.drag(sa, sb, mods=mods, steps=steps)
    return world_of(ui, sa), world_of(ui, sb)


def hover_world(ui, world) -> np.ndarray:
    s = screen_of(ui, world)
    ui.move_mouse(*s)
    return world_of(ui, s)


def keys(ui, sequence: str) -> None:
    """Press keys by ImGui name, space separated: ``"g x _2 enter"``; ``shift+d``."""
    for token in sequence.split():
        *mods, name = token.split("+")
        ui.key(name, mods=tuple(mods))


def add(ui, label: str) -> None:
    """Shift+A over the Viewport, then the item."""
    ui.move_mouse(*ui.center("viewport:canvas"))
    ui.key("a", mods=("shift",))
    ui.frames(1)
    ui.click(f"add:{label}")
    ui.frames(3)  # a tool's popup (the image file) opens and settles


def check_undo_redo(ui, before: str) -> str:
    """The last step undoes to ``before`` and redoes to what it made, byte for byte;
    returns the text after it. The selection (not part of the document) is put back
    afterwards, so that the next step starts where a user's would."""
    import copy

    selection = copy.deepcopy(ui.state.selection)
    after = ui.state.text()
    assert after != before, "the step changed nothing"
    ui.key("z", mods=("ctrl",))
    assert ui.state.text() == before
    ui.key("z", mods=("ctrl", "shift"))
    assert ui.state.text() == after
    ui.state.selection = selection
    return after
