"""Small ImGui pieces of the Graph Editor: tooltips and the channel row's icon toggles."""

from __future__ import annotations

from typing import Any

import numpy as np
from imgui_bundle import imgui

from app.editor.playback import rgba


def tip(text: str) -> None:
    if imgui.is_item_hovered(imgui.HoveredFlags_.delay_short):
        imgui.set_tooltip(text)


def icon_toggle(id_: str, on: bool, painter, h: float) -> bool:
    size = h
    clicked = imgui.invisible_button(id_, (size, size))
    lo = imgui.get_item_rect_min()
    hovered = imgui.is_item_hovered()
    col = rgba(0.88, 0.88, 0.9) if on else rgba(0.45, 0.45, 0.47)
    if hovered:
        imgui.get_window_draw_list().add_rect_filled(
            (lo.x, lo.y), (lo.x + size, lo.y + size), rgba(1, 1, 1, 0.08), 3.0
        )
    painter(imgui.get_window_draw_list(), lo.x + size / 2, lo.y + size / 2, on, col)
    return clicked


def draw_eye(dl: Any, cx: float, cy: float, on: bool, col: int) -> None:
    pts = []
    for a in np.linspace(0, 2 * np.pi, 17)[:-1]:
        pts.append((cx + 6.0 * np.cos(a), cy + 3.6 * np.sin(a)))
    dl.add_polyline(pts, col, 1.2, imgui.ImDrawFlags_.closed)
    if on:
        dl.add_circle_filled((cx, cy), 2.0, col, 10)
    else:
        dl.add_line((cx - 6, cy + 4), (cx + 6, cy - 4), col, 1.2)


def draw_lock(dl: Any, cx: float, cy: float, on: bool, col: int) -> None:
    dl.add_rect_filled((cx - 4.5, cy - 1), (cx + 4.5, cy + 5), col, 1.5)
    dl.path_clear()
    shift = 0.0 if on else 3.0
    dl.path_arc_to((cx + shift, cy - 1), 3.2, np.pi, 2 * np.pi, 10)
    dl.path_stroke(col, 1.4, 0)
