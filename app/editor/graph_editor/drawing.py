"""Drawing the canvas: grid, curves (extrapolation and cycles dimmed), handles, keys,
value labels, the frame ruler, the current frame and a hint line.

Keys and handles are culled to the visible range with numpy; keys on the same
pixel are drawn once, and a dense curve gets small dots instead of diamonds.
"""

from __future__ import annotations

import numpy as np
from imgui_bundle import imgui

from app.editor import key_edit as ke
from app.editor import markers, modal_ops, playback
from app.editor import panel_common as pc
from app.editor.channel_colors import channel_colors
from app.editor.graph_editor.geometry import handle_pixels, key_pixels, samples, visible
from app.editor.graph_editor.model import HANDLE_TYPE_ORDER, GraphEditorUI, track_data
from app.editor.graph_editor.picking import handles_drawn
from app.editor.graph_view import GraphView, format_tick
from app.editor.panel_common import KEY_SELECTED
from app.editor.playback import rgba
from app.editor.state import EditorState

KEY_RADIUS = 4.5
HANDLE_RADIUS = 3.2

CANVAS_BG = rgba(0.225, 0.225, 0.23)
GRID_MAJOR = rgba(0.30, 0.30, 0.31)
GRID_MINOR = rgba(0.255, 0.255, 0.26)
GRID_ZERO = rgba(0.38, 0.38, 0.40)
AXIS_TEXT = rgba(0.62, 0.62, 0.64)
KEY_FILL = rgba(0.08, 0.08, 0.08)
KEY_LOCKED_FILL = rgba(0.35, 0.35, 0.35)
KEY_OUTLINE = rgba(0.92, 0.92, 0.92)
KEY_SELECTED_OUTLINE = rgba(1.0, 0.95, 0.85)
KEY_DENSE = rgba(0.95, 0.95, 0.95, 0.55)
HINT_TEXT = rgba(0.75, 0.75, 0.78, 0.9)

# Blender's handle colours by type (unselected, selected), brightened for a dark canvas.
HANDLE_COLORS = {
    "free": (rgba(0.55, 0.55, 0.55), rgba(0.95, 0.95, 0.95)),
    "aligned": (rgba(0.70, 0.30, 0.55), rgba(0.96, 0.60, 0.70)),
    "vector": (rgba(0.30, 0.60, 0.25), rgba(0.40, 0.85, 0.35)),
    "auto": (rgba(0.65, 0.65, 0.15), rgba(0.95, 1.0, 0.30)),
    "auto_clamped": (rgba(0.70, 0.35, 0.28), rgba(0.96, 0.70, 0.58)),
}
_PALETTE = [HANDLE_COLORS[name] for name in HANDLE_TYPE_ORDER]


def draw_canvas(state: EditorState, ui: GraphEditorUI, drawn: list[int], x0, y0, x1, y1) -> None:
    dl = imgui.get_window_draw_list()
    view = ui.view
    gy0 = view.y0
    dl.push_clip_rect((x0, y0), (x1, y1), True)
    dl.add_rect_filled((x0, gy0), (x1, y1), CANVAS_BG)
    _draw_grid(dl, view, x0, gy0, x1, y1)
    playback.draw_out_of_range(dl, view, x0, gy0, x1, y1, state)
    markers.draw_lines(dl, state, view, gy0, y1)
    handles = handles_drawn(state, ui, drawn)
    active = state.selection.active_track
    order = sorted(drawn, key=lambda t: t == active)  # the active curve on top
    colors = channel_colors(state)
    for t in order:
        _draw_curve(dl, state, ui, t, colors[t], active == t)
    for t in order:
        if t in handles:
            _draw_handles(dl, state, ui, t, handles[t])
        _draw_keys(dl, state, ui, t)
    _draw_value_labels(dl, view, x0, gy0, y1)
    playback.draw_ruler(dl, view, x0, y0, x1, state)
    playback.draw_frame_indicator(dl, view, y0, y1, state, x0, x1)
    pc.draw_box(dl, ui.press)
    _draw_hint(dl, ui, drawn, x0, y1)
    modal_ops.draw_header(state, "graph", x0 + 6, gy0 + 4)
    dl.pop_clip_rect()


def _draw_grid(dl, view: GraphView, x0, y0, x1, y1) -> None:
    fstep, fticks = view.frame_grid(min_px=56.0)
    if fstep >= 2 and fstep / 2 * view.px_per_frame >= 14:
        for f in np.arange(fticks[0] - fstep / 2 if len(fticks) else 0, view.frame_max,
                           fstep).tolist():
            x = float(view.frame_to_x(f))
            dl.add_line((x, y0), (x, y1), GRID_MINOR, 1.0)
    for f in fticks.tolist():
        x = float(view.frame_to_x(f))
        dl.add_line((x, y0), (x, y1), GRID_MAJOR, 1.0)
    vstep, vticks = view.value_grid(min_px=36.0)
    for v in vticks.tolist():
        y = float(view.value_to_y(v))
        color = GRID_ZERO if abs(v) < vstep * 1e-6 else GRID_MAJOR
        dl.add_line((x0, y), (x1, y), color, 1.0)


def _draw_value_labels(dl, view: GraphView, x0, y0, y1) -> None:
    vstep, vticks = view.value_grid(min_px=36.0)
    for v in vticks.tolist():
        y = float(view.value_to_y(v))
        if y < y0 + 6 or y > y1 - 4:
            continue
        dl.add_text((x0 + 5, y - 15), AXIS_TEXT, format_tick(v, vstep))


def _draw_curve(dl, state: EditorState, ui: GraphEditorUI, t: int, color: tuple, active: bool
                ) -> None:
    locked = state.is_locked(t)
    strong = 1.0 if active else 0.8
    for points, extrapolated in samples(state, ui, t):
        alpha = strong * (0.4 if extrapolated else 1.0) * (0.6 if locked else 1.0)
        width = (2.0 if active else 1.5) if not extrapolated else 1.2
        dl.add_polyline(points, rgba(*color, alpha), width, 0)


def _selected_keys_of(state: EditorState, t: int, n: int) -> np.ndarray:
    """(n,) bool: which keys of track ``t`` are selected."""
    selected = np.zeros(n, dtype=bool)
    for tt, k in state.selection.keys:
        if tt == t and k < n:
            selected[k] = True
    return selected


def _selected_handles_of(state: EditorState, t: int, n: int) -> np.ndarray:
    """(n, 2) bool: which handles of track ``t`` are selected."""
    selected = np.zeros((n, 2), dtype=bool)
    for tt, k, side in state.selection.handles:
        if tt == t and k < n:
            selected[k, ke.side_index(side)] = True
    return selected


def _draw_keys(dl, state: EditorState, ui: GraphEditorUI, t: int) -> None:
    xs, ys = key_pixels(state, ui, t)
    if not len(xs):
        return
    vis = visible(ui.view, xs, ys)
    selected = _selected_keys_of(state, t, len(xs))
    r = KEY_RADIUS
    fill_n = KEY_LOCKED_FILL if state.is_locked(t) else KEY_FILL
    shown_x = np.sort(xs[vis])
    dense = len(shown_x) > 1 and float(np.median(np.diff(shown_x))) < 2 * r + 2
    for sel_pass in (False, True):  # selected keys on top
        mask = vis & (selected == sel_pass)
        if not mask.any():
            continue
        outline = KEY_SELECTED_OUTLINE if sel_pass else KEY_OUTLINE
        fill = KEY_SELECTED if sel_pass else fill_n
        # Keys on the same pixel look the same: draw each pixel once (dense curves).
        pts = np.unique(np.round(np.column_stack([xs[mask], ys[mask]])), axis=0)
        if dense:
            # Overlapping diamonds would bury the curve: small, half-transparent dots.
            pc.draw_diamonds(dl, pts.tolist(), 2.2, fill if sel_pass else KEY_DENSE)
        else:
            pc.draw_diamonds(dl, pts.tolist(), r, fill, outline, rim=1.2)


def _draw_handles(dl, state: EditorState, ui: GraphEditorUI, t: int, mask: np.ndarray) -> None:
    if not mask.any():
        return
    d = track_data(ui, state, t)
    kx, ky = key_pixels(state, ui, t)
    hx, hy = handle_pixels(state, ui, t)
    vis = mask & (visible(ui.view, kx, ky, 200.0)[:, None])
    if not vis.any():
        return
    handle_sel = _selected_handles_of(state, t, len(kx))
    bright = handle_sel | _selected_keys_of(state, t, len(kx))[:, None]
    ks, ss = np.nonzero(vis)
    rows = np.column_stack([kx[ks], ky[ks], hx[ks, ss], hy[ks, ss]]).tolist()
    types = d.types[ks, ss].tolist()
    lit = bright[ks, ss].tolist()
    picked = handle_sel[ks, ss].tolist()
    for (ax, ay, bx, by), kind, on, hsel in zip(rows, types, lit, picked, strict=True):
        col = _PALETTE[kind][1 if on else 0]
        dl.add_line((ax, ay), (bx, by), col, 1.2)
        if hsel:
            dl.add_circle_filled((bx, by), HANDLE_RADIUS + 1.0, KEY_SELECTED, 12)
            dl.add_circle((bx, by), HANDLE_RADIUS + 1.0, KEY_SELECTED_OUTLINE, 12, 1.0)
        else:
            dl.add_circle_filled((bx, by), HANDLE_RADIUS, col, 8)


def _hint(ui: GraphEditorUI, drawn: list[int]) -> str | None:
    """The line at the bottom of the canvas: the move in progress, or what mode is on."""
    if ui.drag is not None and ui.drag_applied is not None:
        df, dv, snap = ui.drag_applied
        text = f"Move  D frame {df:+.2f}" + ("" if ui.speed else f"   D value {dv:+.3f}")
        return text + ("   (snapped)" if snap else "")
    if ui.box_armed:
        return "Box select: drag a rectangle"
    if ui.speed:
        return "Speed graph: value change per frame"
    if not drawn:
        return "No curves to show: select animated objects, or show hidden channels"
    return None


def _draw_hint(dl, ui: GraphEditorUI, drawn: list[int], x0: float, y1: float) -> None:
    text = _hint(ui, drawn)
    if text:
        dl.add_text((x0 + 46, y1 - 20), HINT_TEXT, text)
