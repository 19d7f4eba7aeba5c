"""The "Onion Skins" section of Properties: the document's onion settings
(``Document.onion``), each change one undo step; the Viewport's Onion toggle shows them
and ``inbetween render --overlays onion`` renders the same."""

from __future__ import annotations

from collections.abc import Callable

from imgui_bundle import imgui

from app.editor.state import EditorState
from app.vocabulary import MAX_ONION_GHOSTS, ONION_MODES

COLOR_FLAGS = int(imgui.ColorEditFlags_.float | imgui.ColorEditFlags_.no_inputs)
MODE_LABELS = {"frames": "Frames (every step)", "keyframes": "Keyframes (neighbouring keys)"}


def _bracket(state: EditorState, changed: bool, apply: Callable[[], None]) -> None:
    """A widget's edits from activation to release: one undo entry."""
    if imgui.is_item_activated():
        state.begin_drag("Onion skins")
    if changed:
        apply()
        state.touch([])
    if imgui.is_item_deactivated():
        state.end_drag()


def set_onion(state: EditorState, **values) -> None:
    """Change onion settings as one undo step (scripts, tests, the combo)."""
    with state.edit("Onion skins"):
        for name, value in values.items():
            setattr(state.doc.onion, name, value)
        state.touch([])


def fields(state: EditorState) -> None:
    """The Onion Skins section's fields (Properties draws its header)."""
    onion = state.doc.onion
    if not state.overlays.get("onion", False):
        imgui.text_disabled("Shown when the Viewport's Onion toggle is on")
    for name, label in (("before", "Before"), ("after", "After")):
        imgui.set_next_item_width(120)
        changed, v = imgui.slider_int(f"{label}##onion_{name}", getattr(onion, name), 0,
                                      MAX_ONION_GHOSTS)
        state.record_item(f"onion:{name}")
        _bracket(state, changed, lambda n=name, v=v: setattr(onion, n, int(v)))
    imgui.set_next_item_width(120)
    imgui.begin_disabled(onion.mode != "frames")
    changed, step = imgui.drag_int("Step (frames)##onion_step", onion.step, 0.1, 1, 1000)
    state.record_item("onion:step")
    _bracket(state, changed, lambda: setattr(onion, "step", max(int(step), 1)))
    imgui.end_disabled()
    imgui.set_next_item_width(200)
    if imgui.begin_combo("Mode##onion_mode", MODE_LABELS[onion.mode]):
        for mode in ONION_MODES:
            if imgui.selectable(MODE_LABELS[mode], mode == onion.mode)[0] and mode != onion.mode:
                set_onion(state, mode=mode)
        imgui.end_combo()
    state.record_item("onion:mode")
    for name, label in (("before_color", "Before colour"), ("after_color", "After colour")):
        changed, c = imgui.color_edit3(f"{label}##onion_{name}", list(getattr(onion, name)),
                                       COLOR_FLAGS)
        state.record_item(f"onion:{name}")
        _bracket(state, changed, lambda n=name, c=c: setattr(onion, n, tuple(float(x) for x in c)))
    imgui.set_next_item_width(120)
    changed, op = imgui.slider_float("Opacity##onion_opacity", float(onion.opacity), 0.0, 1.0)
    state.record_item("onion:opacity")
    _bracket(state, changed, lambda: setattr(onion, "opacity", min(max(float(op), 0.0), 1.0)))
    changed, fall = imgui.checkbox("Fade further ghosts##onion_falloff", bool(onion.falloff))
    state.record_item("onion:falloff")
    if changed:
        set_onion(state, falloff=bool(fall))
