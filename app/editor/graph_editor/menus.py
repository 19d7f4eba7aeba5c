"""The Graph Editor's menus: the right-click context menu and the pop-ups of
T (interpolation), Ctrl+E (easing), V (handle type) and Shift+E (extrapolation).

The menu bodies are also used by the Timeline's menus. Each item is recorded
as ``graph:menu:...`` so tests can click it.
"""

from __future__ import annotations

from typing import Any

from imgui_bundle import imgui

from app.editor import key_edit as ke
from app.editor import timing_menus
from app.editor.graph_editor.framing import frame
from app.editor.graph_editor.model import GraphEditorUI
from app.editor.graph_editor.operations import (
    apply_preset,
    copy_selected,
    delete_selected,
    insert_keys_at_frame,
    paste,
    presets,
    selected_tracks,
    set_cycles,
    set_easing,
    set_extrapolation,
    set_handle_type,
    set_interpolation,
)
from app.editor.panel_common import curves_of, editable_handles, editable_keys
from app.editor.state import EditorState

# ImGui ids of the pop-ups (opened by interaction, drawn by popups()).
CONTEXT_POPUP = "##graph_context"
INTERPOLATION_POPUP = "##graph_interp"
EASING_POPUP = "##graph_easing"
HANDLES_POPUP = "##graph_handles"
EXTRAPOLATION_POPUP = "##graph_extrap"

_INTERP_LABELS = {
    "constant": "Constant", "linear": "Linear", "bezier": "Bezier", "sine": "Sinusoidal",
    "quad": "Quadratic", "cubic": "Cubic", "quart": "Quartic", "quint": "Quintic",
    "expo": "Exponential", "circ": "Circular", "back": "Back", "bounce": "Bounce",
    "elastic": "Elastic",
}  # fmt: skip
_EASING_LABELS = {"auto": "Automatic", "ease_in": "Ease In", "ease_out": "Ease Out",
                  "ease_in_out": "Ease In and Out"}
_HANDLE_LABELS = {"free": "Free", "aligned": "Aligned", "vector": "Vector",
                  "auto": "Automatic", "auto_clamped": "Auto Clamped"}
_CYCLE_LABELS = {"none": "No cycles", "repeat": "Repeat", "repeat_offset": "Repeat with Offset",
                 "mirror": "Mirror"}
# Easing parameters editable in the easing menu: (attribute, min, max).
_EASING_PARAMS = (("back", 0.0, 10.0), ("amplitude", 0.0, 10.0), ("period", 0.0, 20.0))


def preset_items(on_pick) -> None:
    """Preset entries under their group headings; ``on_pick(name)`` on a click."""
    items, _ = presets()
    if not items:
        imgui.text_disabled("No presets available")
    group = None
    for p in items:
        g = getattr(p, "group", "")
        if g != group:
            imgui.separator_text(g)
            group = g
        name = getattr(p, "name", str(p))
        if imgui.selectable(f"{getattr(p, 'label', name)}##{name}", False)[0]:
            on_pick(name)
        if imgui.is_item_hovered() and getattr(p, "description", ""):
            imgui.set_tooltip(p.description)


def _first_selected_key(state: EditorState):
    refs = sorted(editable_keys(state) | {r[:2] for r in editable_handles(state)})
    for t, k in refs:
        if k < len(state.fcurve(t).keys):
            return state.fcurve(t).keys[k]
    return None


def menu_interpolation(state: EditorState) -> None:
    current = _first_selected_key(state)
    now = current.interpolation if current is not None else None
    imgui.text_disabled("Interpolation")
    for mode in ke.INTERPOLATIONS:
        if mode == "sine":
            imgui.separator_text("Easing (by strength)")
        if imgui.menu_item(_INTERP_LABELS[mode], "", now == mode)[0]:
            set_interpolation(state, mode)
        state.record_item(f"graph:menu:interp:{mode}")


def menu_easing(state: EditorState) -> None:
    current = _first_selected_key(state)
    now = current.easing if current is not None else None
    for mode in ke.EASINGS:
        if imgui.menu_item(_EASING_LABELS[mode], "", now == mode)[0]:
            set_easing(state, mode)
        state.record_item(f"graph:menu:easing:{mode}")
    if current is None:
        return
    imgui.separator_text("Parameters")
    for name, lo, hi in _EASING_PARAMS:
        _easing_parameter(state, current, name, lo, hi)


def _easing_parameter(state: EditorState, current: Any, name: str, lo: float, hi: float) -> None:
    """A drag field on one easing parameter of the selected keys (one undo per drag)."""
    imgui.set_next_item_width(140)
    value = float(getattr(current, name))
    changed, v = imgui.drag_float(name.capitalize(), value, 0.01, lo, hi, "%.3f")
    state.record_item(f"graph:menu:param:{name}")
    if imgui.is_item_activated():
        state.begin_drag(f"Easing {name}")
    if changed:
        curves = curves_of(state)
        keys = editable_keys(state) | {r[:2] for r in editable_handles(state)}
        state.touch(ke.set_easing(curves, keys, None, **{name: v}))
    if imgui.is_item_deactivated():
        state.end_drag()


def menu_handles(state: EditorState) -> None:
    for kind in ke.HANDLE_TYPES:
        if imgui.menu_item(_HANDLE_LABELS[kind], "", False)[0]:
            set_handle_type(state, kind)
        state.record_item(f"graph:menu:handle:{kind}")


def menu_extrapolation(state: EditorState, drawn: list[int]) -> None:
    tracks = selected_tracks(state, drawn)
    fc = state.fcurve(tracks[0]) if tracks else None
    for mode, label in (("constant", "Constant Extrapolation"),
                        ("linear", "Linear Extrapolation")):
        if imgui.menu_item(label, "", fc is not None and fc.extrapolation == mode)[0]:
            set_extrapolation(state, drawn, mode)
        state.record_item(f"graph:menu:extrapolation:{mode}")
    imgui.separator()
    cyc = fc.cycles if fc is not None else None
    if imgui.menu_item("Make Cyclic", "", cyc is not None)[0]:
        set_cycles(state, drawn, "repeat", "repeat")
    state.record_item("graph:menu:cyclic")
    if imgui.menu_item("Clear Cyclic", "", False, cyc is not None)[0]:
        set_cycles(state, drawn, "none", "none")
    state.record_item("graph:menu:clear_cyclic")
    _cycle_menus(state, drawn, cyc)


def _cycle_menus(state: EditorState, drawn: list[int], cyc: dict | None) -> None:
    """"Cycles before" / "Cycles after": the mode of one side, the other side kept."""
    before = cyc.get("before", "none") if cyc else "none"
    after = cyc.get("after", "none") if cyc else "none"
    for side in ("before", "after"):
        if not imgui.begin_menu(f"Cycles {side}"):
            continue
        now = before if side == "before" else after
        for mode in ke.CYCLE_MODES:
            if imgui.menu_item(_CYCLE_LABELS[mode], "", now == mode)[0]:
                if side == "before":
                    set_cycles(state, drawn, mode, after)
                else:
                    set_cycles(state, drawn, before, mode)
        imgui.end_menu()


def menu_presets(state: EditorState) -> None:
    preset_items(lambda name: apply_preset(state, name))


def _menu_handles_titled(state: EditorState) -> None:
    imgui.text_disabled("Set Keyframe Handle Type")
    menu_handles(state)


def popups(state: EditorState, ui: GraphEditorUI, drawn: list[int]) -> None:
    """Draw whichever of the panel's pop-ups is open."""
    timing_menus.popups(state, "graph")
    for popup, body in ((INTERPOLATION_POPUP, lambda: menu_interpolation(state)),
                        (EASING_POPUP, lambda: menu_easing(state)),
                        (HANDLES_POPUP, lambda: _menu_handles_titled(state)),
                        (EXTRAPOLATION_POPUP, lambda: menu_extrapolation(state, drawn)),
                        (CONTEXT_POPUP, lambda: _context_menu(state, ui, drawn))):
        if imgui.begin_popup(popup):
            body()
            imgui.end_popup()


def _context_menu(state: EditorState, ui: GraphEditorUI, drawn: list[int]) -> None:
    has_keys = bool(editable_keys(state) or editable_handles(state))
    _key_submenus(state, has_keys)
    timing_menus.context_items(state, "graph")
    if imgui.begin_menu("Extrapolation Mode"):
        menu_extrapolation(state, drawn)
        imgui.end_menu()
    imgui.separator()
    _edit_items(state, drawn, has_keys)
    imgui.separator()
    _view_items(state, ui, drawn, has_keys)


def _key_submenus(state: EditorState, has_keys: bool) -> None:
    for label, fn in (("Interpolation Mode", menu_interpolation),
                      ("Easing Mode", menu_easing),
                      ("Handle Type", menu_handles),
                      ("Easing Preset", menu_presets)):
        opened = imgui.begin_menu(label, has_keys)
        state.record_item(f"graph:context:{label}")
        if opened:
            fn(state)
            imgui.end_menu()


def _edit_items(state: EditorState, drawn: list[int], has_keys: bool) -> None:
    if imgui.menu_item("Insert Key at Current Frame", "I", False)[0]:
        insert_keys_at_frame(state, drawn)
    if imgui.menu_item("Delete Keys", "X", False, has_keys)[0]:
        delete_selected(state)
    if imgui.menu_item("Copy", "Ctrl+C", False, has_keys)[0]:
        copy_selected(state)
    if imgui.menu_item("Paste", "Ctrl+V", False, bool(state.clipboard))[0]:
        paste(state)


def _view_items(state: EditorState, ui: GraphEditorUI, drawn: list[int], has_keys: bool) -> None:
    if imgui.menu_item("Frame All", "Home", False)[0]:
        frame(state, ui, drawn, selected=False)
    if imgui.menu_item("Frame Selected", "F", False, has_keys)[0]:
        frame(state, ui, drawn, selected=True)
    ui.normalized = imgui.menu_item("Normalize", "", ui.normalized)[1]
    changed, ui.speed = imgui.menu_item("Speed Graph", "", ui.speed)
    if changed:
        ui.framed = False
