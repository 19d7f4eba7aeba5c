"""The editor's look: a dark theme with tidy spacing, and its fonts."""

from __future__ import annotations

from pathlib import Path

from imgui_bundle import imgui

BASE_FONT_SIZE = 15.0
ACCENT = (0.28, 0.47, 0.75)


def apply_theme(scale: float) -> None:
    style = imgui.get_style()
    imgui.style_colors_dark(style)
    c = imgui.Col_

    def rgb(v: float, a: float = 1.0) -> imgui.ImVec4:
        return imgui.ImVec4(v, v, v + 0.01, a)

    def acc(a: float = 1.0, k: float = 1.0) -> imgui.ImVec4:
        return imgui.ImVec4(ACCENT[0] * k, ACCENT[1] * k, ACCENT[2] * k, a)

    colors = {
        c.text: imgui.ImVec4(0.88, 0.88, 0.89, 1.0),
        c.text_disabled: rgb(0.50),
        c.window_bg: rgb(0.165),
        c.child_bg: rgb(0.145),
        c.popup_bg: rgb(0.12, 0.98),
        c.border: rgb(0.08),
        c.border_shadow: rgb(0.0, 0.0),
        c.frame_bg: rgb(0.11),
        c.frame_bg_hovered: rgb(0.14),
        c.frame_bg_active: rgb(0.09),
        c.title_bg: rgb(0.11),
        c.title_bg_active: rgb(0.13),
        c.title_bg_collapsed: rgb(0.11),
        c.menu_bar_bg: rgb(0.135),
        c.scrollbar_bg: rgb(0.13),
        c.scrollbar_grab: rgb(0.30),
        c.scrollbar_grab_hovered: rgb(0.36),
        c.scrollbar_grab_active: rgb(0.42),
        c.check_mark: acc(1.0, 1.35),
        c.slider_grab: acc(1.0, 1.1),
        c.slider_grab_active: acc(1.0, 1.3),
        c.button: rgb(0.27),
        c.button_hovered: rgb(0.33),
        c.button_active: acc(1.0),
        c.header: acc(0.55),
        c.header_hovered: acc(0.35, 1.1),
        c.header_active: acc(0.75),
        c.separator: rgb(0.09),
        c.separator_hovered: acc(0.8),
        c.separator_active: acc(1.0),
        c.resize_grip: rgb(0.3, 0.25),
        c.resize_grip_hovered: acc(0.6),
        c.resize_grip_active: acc(0.9),
        c.tab: rgb(0.12),
        c.tab_hovered: rgb(0.22),
        c.tab_selected: rgb(0.19),
        c.tab_selected_overline: acc(1.0, 1.2),
        c.tab_dimmed: rgb(0.12),
        c.tab_dimmed_selected: rgb(0.165),
        c.tab_dimmed_selected_overline: rgb(0.3, 0.0),
        c.docking_preview: acc(0.6),
        c.docking_empty_bg: rgb(0.10),
        c.plot_lines: acc(1.0, 1.3),
        c.table_header_bg: rgb(0.19),
        c.table_border_strong: rgb(0.08),
        c.table_border_light: rgb(0.12),
        c.table_row_bg: rgb(0.0, 0.0),
        c.table_row_bg_alt: rgb(1.0, 0.025),
        c.text_selected_bg: acc(0.45),
        c.nav_cursor: acc(1.0),
        c.modal_window_dim_bg: rgb(0.0, 0.45),
    }
    for idx, value in colors.items():
        style.set_color_(idx, value)
    style.window_padding = imgui.ImVec2(8, 8)
    style.frame_padding = imgui.ImVec2(7, 4)
    style.item_spacing = imgui.ImVec2(8, 5)
    style.item_inner_spacing = imgui.ImVec2(6, 4)
    style.cell_padding = imgui.ImVec2(6, 3)
    style.indent_spacing = 16
    style.scrollbar_size = 12
    style.grab_min_size = 10
    style.window_border_size = 1
    style.child_border_size = 1
    style.popup_border_size = 1
    style.frame_border_size = 0
    style.window_rounding = 4
    style.child_rounding = 3
    style.frame_rounding = 3
    style.popup_rounding = 4
    style.scrollbar_rounding = 6
    style.grab_rounding = 3
    style.tab_rounding = 3
    style.window_title_align = imgui.ImVec2(0.0, 0.5)
    style.window_menu_button_position = imgui.Dir.none
    style.separator_text_border_size = 1
    if scale != 1.0:
        style.scale_all_sizes(scale)
        style.font_scale_dpi = scale


def _font_path(name: str) -> Path | None:
    import imgui_bundle

    path = Path(imgui_bundle.__file__).parent / "assets" / "fonts" / name
    return path if path.exists() else None


def load_fonts() -> None:
    io = imgui.get_io()
    regular = _font_path("Roboto/Roboto-Regular.ttf")
    if regular is not None:
        cfg = imgui.ImFontConfig()
        cfg.oversample_h = 2
        io.font_default = io.fonts.add_font_from_file_ttf(str(regular), BASE_FONT_SIZE, cfg)
    else:
        io.fonts.add_font_default()
