"""The main menu bar and the visible undo history list."""

from __future__ import annotations

from typing import TYPE_CHECKING

from imgui_bundle import imgui

from app.editor.shortcuts import keys_for
from app.editor.state import OVERLAY_NAMES, EditorState

if TYPE_CHECKING:
    from app.editor.app import EditorApp

OVERLAY_LABELS = {
    "paths": "Motion paths",
    "handles": "Path handles",
    "bones": "Bones",
    "ticks": "Spacing ticks",
    "onion": "Onion skin",
}


_current_menu: list[str] = []


def _begin_menu(app: EditorApp, label: str, enabled: bool = True) -> bool:
    """begin_menu that records the menu's rectangle as ``menu:LABEL``."""
    opened = imgui.begin_menu(label, enabled)
    name = "/".join([*_current_menu, label])
    app.state.record_item(f"menu:{name}")
    if opened:
        _current_menu.append(label)
    return opened


def _end_menu() -> None:
    _current_menu.pop()
    imgui.end_menu()


def _menu_item(app: EditorApp, label: str, shortcut: str = "", selected: bool = False,
               enabled: bool = True) -> tuple[bool, bool]:
    """menu_item that records its rectangle as ``menu:MENU/LABEL``."""
    result = imgui.menu_item(label, shortcut, selected, enabled)
    app.state.record_item("menu:" + "/".join([*_current_menu, label]))
    return result


def _item(app: EditorApp, label: str, action: str, enabled: bool = True) -> None:
    if _menu_item(app, label, keys_for(action), False, enabled)[0]:
        app.run_action(action)


def draw_main_menu(app: EditorApp) -> None:
    state = app.state
    _current_menu.clear()  # never inherit a half-walked menu path from a failed frame
    if not imgui.begin_main_menu_bar():
        return
    pos, size = imgui.get_window_pos(), imgui.get_window_size()
    state.record_rect("menubar", pos.x, pos.y, pos.x + size.x, pos.y + size.y)
    if _begin_menu(app, "File"):
        _item(app, "New", "new")
        _item(app, "Open...", "open")
        if _begin_menu(app, "Open Recent", bool(app.config.recent)):
            for path in app.config.recent:
                if _menu_item(app, path, "", False)[0]:
                    app.dialogs.guard_discard(lambda p=path: app.open_document(_as_path(p)))
            _end_menu()
        imgui.separator()
        _item(app, "Save", "save")
        _item(app, "Save As...", "save_as")
        imgui.separator()
        _item(app, "Export Keyframe JSON...", "export")
        _item(app, "Render...", "render")
        imgui.separator()
        _item(app, "Quit", "quit")
        _end_menu()
    if _begin_menu(app, "Edit"):
        undo = state.history.undo_label
        redo = state.history.redo_label
        if _menu_item(app, f"Undo {undo}" if undo else "Undo", keys_for("undo"), False,
                           state.history.can_undo)[0]:
            app.run_action("undo")
        if _menu_item(app, f"Redo {redo}" if redo else "Redo", keys_for("redo"), False,
                           state.history.can_redo)[0]:
            app.run_action("redo")
        _item(app, "Undo History", "history")
        imgui.separator()
        changed, state.auto_key = _menu_item(app, "Auto-Key", "Shift+Alt+K", state.auto_key)
        _end_menu()
    if _begin_menu(app, "View"):
        imgui.separator_text("Overlays")
        for name in OVERLAY_NAMES:
            clicked, value = _menu_item(app, OVERLAY_LABELS[name], "", state.overlays[name])
            if clicked:
                state.overlays[name] = value
        imgui.separator_text("Panels")
        for name in app.show:
            clicked, value = _menu_item(app, name, "", app.show[name])
            if clicked:
                app.show[name] = value
        imgui.separator()
        if _menu_item(app, "Frame All", "Home", False)[0]:
            app.viewport.frame_all_next = True
        if _menu_item(app, "Reset Layout", "", False)[0]:
            app.reset_layout()
            for name in app.show:
                app.show[name] = True
        clicked, app.show_metrics = _menu_item(app, "UI Metrics", "", app.show_metrics)
        _end_menu()
    if _begin_menu(app, "Help"):
        if _menu_item(app, "Keyboard Shortcuts", keys_for("help"), app.show_help)[0]:
            app.show_help = not app.show_help
        _end_menu()
    _draw_transport(app)
    imgui.end_main_menu_bar()


def _as_path(text: str):
    from pathlib import Path

    return Path(text)


def _draw_transport(app: EditorApp) -> None:
    """Document name and frame at the right end of the menu bar."""
    state = app.state
    name = state.title.removesuffix(" - Inbetween")
    text = f"{name}    frame {state.frame:g}"
    width = imgui.calc_text_size(text).x + imgui.get_style().item_spacing.x * 2
    imgui.set_cursor_pos_x(max(imgui.get_cursor_pos_x(), imgui.get_window_width() - width))
    imgui.text_disabled(text)


def draw_history_list(state: EditorState) -> None:
    """Every undo step; clicking one returns the document to that point."""
    history = state.history
    flags = imgui.SelectableFlags_.span_all_columns.value
    if imgui.selectable("Original", history.position == 0, flags)[0]:
        state.jump_history(0)
    for i, label in enumerate(history.labels):
        done = i < history.position
        if not done:
            imgui.push_style_color(imgui.Col_.text, imgui.get_style().color_(
                imgui.Col_.text_disabled))
        if imgui.selectable(f"{label}##h{i}", history.position == i + 1, flags)[0]:
            state.jump_history(i + 1)
        if not done:
            imgui.pop_style_color()
    # Follow new entries as they arrive (but let the user scroll back freely).
    n = len(history.entries)
    if n != _history_seen.get(id(state)):
        _history_seen[id(state)] = n
        imgui.set_scroll_here_y(1.0)


_history_seen: dict[int, int] = {}
