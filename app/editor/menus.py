"""The main menu bar and the visible undo history list.

Menu items run the editor's commands by name through :class:`~app.editor.actions.Actions`
(the names, and the keys shown beside them, come from the shortcut table).
"""

from __future__ import annotations

from pathlib import Path

from imgui_bundle import imgui

from app.editor.actions import Actions
from app.editor.shortcuts import keys_for
from app.editor.state import OVERLAY_NAMES, EditorState

OVERLAY_LABELS = {
    "paths": "Motion paths",
    "handles": "Path handles",
    "bones": "Bones",
    "ticks": "Spacing ticks",
    "onion": "Onion skin",
}


_current_menu: list[str] = []


def _begin_menu(actions: Actions, label: str, enabled: bool = True) -> bool:
    """begin_menu that records the menu's rectangle as ``menu:LABEL``."""
    opened = imgui.begin_menu(label, enabled)
    name = "/".join([*_current_menu, label])
    actions.state.record_item(f"menu:{name}")
    if opened:
        _current_menu.append(label)
    return opened


def _end_menu() -> None:
    _current_menu.pop()
    imgui.end_menu()


def _menu_item(actions: Actions, label: str, shortcut: str = "", selected: bool = False,
               enabled: bool = True) -> tuple[bool, bool]:
    """menu_item that records its rectangle as ``menu:MENU/LABEL``."""
    result = imgui.menu_item(label, shortcut, selected, enabled)
    actions.state.record_item("menu:" + "/".join([*_current_menu, label]))
    return result


def _item(actions: Actions, label: str, command: str, enabled: bool = True,
          selected: bool = False, keys: str | None = None) -> None:
    """A menu item that runs ``command``, showing its key from the shortcut table
    (``keys``: another entry's, for a command whose key belongs to a panel)."""
    shown = keys_for(command) if keys is None else keys
    if _menu_item(actions, label, shown, selected, enabled)[0]:
        actions.run(command)


def draw_main_menu(actions: Actions) -> None:
    _current_menu.clear()  # never inherit a half-walked menu path from a failed frame
    if not imgui.begin_main_menu_bar():
        return
    pos, size = imgui.get_window_pos(), imgui.get_window_size()
    actions.state.record_rect("menubar", pos.x, pos.y, pos.x + size.x, pos.y + size.y)
    for label, draw in (("File", _file_menu), ("Edit", _edit_menu), ("Add", _add_menu),
                        ("Object", _object_menu), ("Pose", _pose_menu), ("View", _view_menu),
                        ("Help", _help_menu)):
        if _begin_menu(actions, label):
            draw(actions)
            _end_menu()
    _draw_transport(actions.state)
    imgui.end_main_menu_bar()


def _file_menu(actions: Actions) -> None:
    _item(actions, "New", "new")
    _item(actions, "Open...", "open")
    recent = actions.recent()
    if _begin_menu(actions, "Open Recent", bool(recent)):
        for path in recent:
            if _menu_item(actions, path, "", False)[0]:
                actions.open_recent(Path(path))
        _end_menu()
    imgui.separator()
    _item(actions, "Save", "save")
    _item(actions, "Save As...", "save_as")
    imgui.separator()
    _item(actions, "Export Keyframe JSON...", "export")
    _item(actions, "Render...", "render")
    imgui.separator()
    _item(actions, "Quit", "quit")


def _edit_menu(actions: Actions) -> None:
    state = actions.state
    undo = state.history.undo_label
    redo = state.history.redo_label
    _item(actions, f"Undo {undo}" if undo else "Undo", "undo", state.history.can_undo)
    _item(actions, f"Redo {redo}" if redo else "Redo", "redo", state.history.can_redo)
    _item(actions, "Undo History", "history")
    imgui.separator()
    _, state.auto_key = _menu_item(actions, "Auto-Key", keys_for("v_autokey"), state.auto_key)


def _add_menu(actions: Actions) -> None:
    from app.editor import add_menu

    add_menu.draw_items(actions.state, "menu:Add/")


def _object_menu(actions: Actions) -> None:
    from app.editor import object_menu

    object_menu.draw_items(actions.state, "menu:Object/")


def _pose_menu(actions: Actions) -> None:
    from app.editor import ik_panel

    ik_panel.draw_items(actions.state, "menu:Pose/")


def _view_menu(actions: Actions) -> None:
    state, view = actions.state, actions.view
    imgui.separator_text("Overlays")
    for name in OVERLAY_NAMES:
        clicked, value = _menu_item(actions, OVERLAY_LABELS[name], "", state.overlays[name])
        if clicked:
            state.overlays[name] = value
    imgui.separator_text("Panels")
    for name in view.panels:
        clicked, value = _menu_item(actions, name, "", view.panels[name])
        if clicked:
            view.panels[name] = value
    imgui.separator()
    _item(actions, "Frame All", "frame_all", keys=keys_for("v_home"))
    _item(actions, "Reset Layout", "reset_layout")
    _, view.metrics = _menu_item(actions, "UI Metrics", "", view.metrics)


def _help_menu(actions: Actions) -> None:
    _item(actions, "Keyboard Shortcuts", "help", selected=actions.view.help)


def _draw_transport(state: EditorState) -> None:
    """Document name and frame at the right end of the menu bar."""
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
