"""The Help window: every shortcut, grouped by area."""

from __future__ import annotations

from imgui_bundle import imgui

from app.editor.shortcuts import AREAS, SHORTCUTS
from app.editor.state import EditorState


def draw(state: EditorState, visible: bool) -> bool:
    """Draw the window; returns whether it stays open (rows recorded as ``help:ACTION``).

    Esc closes it while it has the focus (it takes the focus when it opens).
    """
    em = imgui.get_font_size()
    imgui.set_next_window_size(imgui.ImVec2(em * 34, em * 36), imgui.Cond_.first_use_ever)
    vp = imgui.get_main_viewport()
    imgui.set_next_window_pos(vp.get_center(), imgui.Cond_.first_use_ever,
                              imgui.ImVec2(0.5, 0.5))
    opened, visible = imgui.begin("Keyboard Shortcuts", visible,
                                  imgui.WindowFlags_.no_docking.value)
    if opened and _escape_pressed():
        visible = False
    if opened:
        pos, size = imgui.get_window_pos(), imgui.get_window_size()
        state.record_rect("panel:Keyboard Shortcuts", pos.x, pos.y, pos.x + size.x,
                          pos.y + size.y)
        imgui.text_disabled("Shortcuts follow Blender where Blender has one.")
        flags = int(imgui.TableFlags_.row_bg | imgui.TableFlags_.borders_inner_h
                    | imgui.TableFlags_.sizing_stretch_prop)
        for area in AREAS:
            rows = [s for s in SHORTCUTS if s.area == area]
            if not rows:
                continue
            imgui.separator_text(area)
            if imgui.begin_table(f"##keys_{area}", 2, flags):
                imgui.table_setup_column("Keys", imgui.TableColumnFlags_.width_fixed.value,
                                         em * 11)
                imgui.table_setup_column("Action")
                for s in rows:
                    imgui.table_next_row()
                    imgui.table_next_column()
                    imgui.text_colored(imgui.ImVec4(0.62, 0.75, 0.95, 1.0), s.keys)
                    state.record_item(f"help:{s.action}")
                    imgui.table_next_column()
                    imgui.text(s.description)
                imgui.end_table()
    imgui.end()
    return visible


def _escape_pressed() -> bool:
    """Esc went down while this window (or a child of it) has the keyboard focus."""
    focused = imgui.is_window_focused(imgui.FocusedFlags_.root_and_child_windows)
    return focused and imgui.is_key_pressed(imgui.Key.escape, False)
