"""The timing tools' keys and menus, shared by the Graph Editor and the Dope Sheet:
R (key type), S (scale), Alt+D (the slider operators), Alt+S (Clean Up), and the same
as context-menu submenus. Pop-ups belong to the window that opens them, so each panel
calls :func:`popups` once per frame from its own window."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from imgui_bundle import imgui

from app.editor import cleanup_ops, key_types, slider_ops
from app.editor import panel_common as pc
from app.editor.panel_common import editable_keys
from app.editor.state import EditorState

CLEANUP_POPUP = "##cleanup_menu"


def shortcuts(state: EditorState, panel: str, mouse: tuple[float, float], io: Any,
              begin_scale: Callable[[tuple[float, float]], bool]) -> bool:
    """The timing keys; True when one was pressed."""
    K, pressed = imgui.Key, pc.pressed
    if io.key_ctrl:
        return False
    if pressed(K.r) and not io.key_alt:
        imgui.open_popup(key_types.KEY_TYPE_POPUP)
    elif pressed(K.s) and io.key_alt:
        imgui.open_popup(CLEANUP_POPUP)
    elif pressed(K.s) and not io.key_shift:
        begin_scale(mouse)
    elif pressed(K.d) and io.key_alt:
        imgui.open_popup(slider_ops.SLIDER_POPUP)
    else:
        return False
    return True


def popups(state: EditorState, panel: str) -> None:
    key_types.popup(state)
    slider_ops.popup(state, panel)
    if imgui.begin_popup(CLEANUP_POPUP):
        imgui.text_disabled("Clean Up")
        cleanup_ops.menu_items(state, panel)
        imgui.end_popup()
    cleanup_ops.popups(state, panel)


def context_items(state: EditorState, panel: str) -> None:
    """A "Timing" submenu for a context menu: Keyframe Type, Blend and Clean Up (one
    entry, so the context menu keeps its size)."""
    has = bool(editable_keys(state))
    opened = imgui.begin_menu("Timing", has)
    state.record_item(f"{panel}:context:Timing")
    if not opened:
        return
    for label, body in (("Keyframe Type", lambda: key_types.menu_key_type(state)),
                        ("Blend", lambda: slider_ops.menu_items(state, panel)),
                        ("Clean Up", lambda: cleanup_ops.menu_items(state, panel))):
        sub = imgui.begin_menu(label, has)
        state.record_item(f"{panel}:context:{label}")
        if sub:
            body()
            imgui.end_menu()
    imgui.end_menu()
