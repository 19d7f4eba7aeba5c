"""The Graph Editor panel: f-curves as value against frame, edited directly.

``draw(state)`` runs inside the "Graph Editor" window. Left: the channel
list (show / hide / lock, pick the active channel). Right: the canvas with a
frame ruler (scrubs), the grid, every visible curve in its channel's colour
(extrapolation and cycles dimmed), handles and keys. Mouse and keys follow
Blender (see ``app/editor/shortcuts.py``); every change goes through
``state.edit`` or ``state.begin_drag``/``end_drag`` so it can be undone.

Drawing stays cheap while dragging a key of a long curve: curve samples are
cached per track and only the dragged tracks are re-sampled; keys and handles
are mapped to pixels with numpy and culled to the visible range.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field
from operator import attrgetter
from typing import Any

import numpy as np
from imgui_bundle import imgui

from app.editor import key_edit as ke
from app.editor import panel_common as pc
from app.editor import playback
from app.editor.channel_colors import channel_colors
from app.editor.graph_view import GraphView, ValueMapping, format_tick
from app.editor.panel_common import (
    KEY_SELECTED,
    curves_of,
    editable_handles,
    editable_keys,
    popup_open,
)
from app.editor.playback import RULER_HEIGHT, rgba

CHANNEL_WIDTH = 200.0
KEY_RADIUS = 4.5
HANDLE_RADIUS = 3.2
PICK_RADIUS = 8.0
SAMPLE_PX = 2.0  # one curve sample every 2 pixels
# With no active channel, all handles are drawn up to this many keys in view.
ALL_HANDLES_LIMIT = 40
# The active channel shows every handle up to this many keys in view (then: selected only).
ACTIVE_HANDLES_LIMIT = 150
SNAP_REACH_PX = 6.0

CANVAS_BG = rgba(0.225, 0.225, 0.23)
GRID_MAJOR = rgba(0.30, 0.30, 0.31)
GRID_MINOR = rgba(0.255, 0.255, 0.26)
GRID_ZERO = rgba(0.38, 0.38, 0.40)
AXIS_TEXT = rgba(0.62, 0.62, 0.64)
KEY_FILL = rgba(0.08, 0.08, 0.08)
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

HANDLE_TYPE_ORDER = tuple(HANDLE_COLORS)


# ---------------------------------------------------------------------------
# Channels: which tracks are shown and how they are named
# ---------------------------------------------------------------------------
def object_of(target: str) -> str:
    return target.split("/", 1)[0]


def shown_tracks(state: Any) -> list[int]:
    """Tracks of the selected objects (selected bones narrow an armature), else all."""
    sel = state.selection
    tracks = state.doc.tracks
    if not sel.objects:
        return list(range(len(tracks)))
    bones_of: dict[str, set[str]] = {}
    for arm, bone in sel.bones:
        bones_of.setdefault(arm, set()).add(bone)
    out = []
    for i, track in enumerate(tracks):
        parts = track.target.split("/")
        if parts[0] not in sel.objects:
            continue
        if len(parts) == 3 and parts[0] in bones_of and parts[1] not in bones_of[parts[0]]:
            continue
        out.append(i)
    return out


def channel_label(target: str) -> str:
    parts = target.split("/")
    return " / ".join(parts[1:]) if len(parts) > 1 else target


# ---------------------------------------------------------------------------
# Panel state (one per EditorState)
# ---------------------------------------------------------------------------
@dataclass
class _TrackData:
    """Arrays of one track, rebuilt only when the track changed."""

    fc: Any
    frames: np.ndarray
    values: np.ndarray
    handles: np.ndarray  # (n, 2, 2)
    shown: np.ndarray  # (n, 2) bool
    types: np.ndarray  # (n, 2) index into HANDLE_TYPE_ORDER
    revision: int
    samples: dict = field(default_factory=dict)  # view signature -> polylines


@dataclass
class GraphEditorUI(pc.KeyPanelUI):
    normalized: bool = False
    speed: bool = False
    snap: bool = True
    fit_size: tuple[float, float] = (0.0, 0.0)
    data: dict[int, _TrackData] = field(default_factory=dict)
    mappings: dict[int, ValueMapping] = field(default_factory=dict)
    frozen_mappings: bool = False
    preset_error: str | None = None


ui_for = pc.PerEditor(GraphEditorUI)


def view_for(state: Any) -> GraphView:
    """The Graph Editor's view transform (tests map keys to pixels with it)."""
    return ui_for(state).view


def display_mapping(state: Any, track: int) -> ValueMapping:
    """How a track's values are shown (normalized view, speed graph)."""
    ui = ui_for(state)
    if not ui.normalized:
        return ValueMapping()
    return ui.mappings.get(track) or ValueMapping()


def key_screen_pos(state: Any, track: int, key: int) -> tuple[float, float]:
    """Where a key is drawn, in screen pixels (for tests and tools)."""
    ui = ui_for(state)
    fc = state.fcurve(track)
    k = fc.keys[key]
    value = _display_values(ui, fc, np.array([k.frame]), np.array([k.value]))[0]
    value = float(display_mapping(state, track).to_display(value))
    return ui.view.point(k.frame, value)


def handle_screen_pos(state: Any, track: int, key: int, side: str) -> tuple[float, float]:
    ui = ui_for(state)
    h = np.asarray(state.fcurve(track).handles(), dtype=float)[key, ke.side_index(side)]
    value = float(display_mapping(state, track).to_display(h[1]))
    return ui.view.point(h[0], value)


def _display_values(ui: GraphEditorUI, fc: Any, frames: np.ndarray, values: np.ndarray):
    """Key values in the current mode (the speed graph shows d value / d frame)."""
    if ui.speed:
        return np.asarray(fc.derivative(frames), dtype=float)
    return values


# ---------------------------------------------------------------------------
# Cached track arrays
# ---------------------------------------------------------------------------
def _track_data(ui: GraphEditorUI, state: Any, t: int) -> _TrackData:
    fc = state.fcurve(t)
    d = ui.data.get(t)
    if d is not None and d.fc is fc and d.revision == state.revision:
        return d
    frames, values = pc.key_arrays(state, t)
    handles = np.asarray(fc.handles(), dtype=float).reshape(len(frames), 2, 2)
    # Type codes (an unknown name counts as the first), read without a Python loop
    # per key: this runs on every frame of a drag.
    code = defaultdict(int, {name: i for i, name in enumerate(HANDLE_TYPE_ORDER)})
    n = len(fc.keys)
    types = np.empty((n, 2), dtype=np.int8)
    for side, attr in enumerate(("handle_left_type", "handle_right_type")):
        types[:, side] = np.fromiter(map(code.__getitem__, map(attrgetter(attr), fc.keys)),
                                     dtype=np.int8, count=n)
    d = _TrackData(fc, frames, values, handles, ke.handle_shown(fc), types, state.revision)
    ui.data[t] = d
    return d


def _touched(ui: GraphEditorUI, state: Any, tracks: set[int]) -> None:
    """After our own ``state.touch(tracks)``: other tracks' caches are still right."""
    for t, d in ui.data.items():
        if t not in tracks and d.revision == state.revision - 1:
            d.revision = state.revision


def _update_mappings(ui: GraphEditorUI, state: Any, tracks: list[int]) -> None:
    """Normalization factors, frozen while dragging so the view does not swim."""
    if ui.frozen_mappings:
        return
    ui.mappings = {}
    for t in tracks:
        d = _track_data(ui, state, t)
        if ui.speed:
            if len(d.frames) < 2:
                ui.mappings[t] = ValueMapping()
                continue
            probe = np.linspace(d.frames[0], d.frames[-1], 256)
            vals = np.asarray(d.fc.derivative(probe), dtype=float)
        else:
            vals = np.concatenate([d.values, d.handles[..., 1][d.shown]])
        vals = vals[np.isfinite(vals)]
        if not len(vals):
            ui.mappings[t] = ValueMapping()
        else:
            ui.mappings[t] = ValueMapping.normalizing(float(vals.min()), float(vals.max()))


# ---------------------------------------------------------------------------
# The panel
# ---------------------------------------------------------------------------
def draw(state: Any) -> None:
    """The Graph Editor, inside a window the application has begun."""
    ui = ui_for(state)
    shown = shown_tracks(state)
    _toolbar(state, ui, shown)
    avail = imgui.get_content_region_avail()
    height = max(avail.y, 60.0)
    _channel_list(state, ui, shown, height)
    imgui.same_line(0, 4)
    drawn = [t for t in shown if state.is_visible(t)]
    _canvas(state, ui, drawn, max(imgui.get_content_region_avail().x, 60.0), height)


# -- toolbar ------------------------------------------------------------------
def _toolbar(state: Any, ui: GraphEditorUI, shown: list[int]) -> None:
    _, ui.normalized = imgui.checkbox("Normalize", ui.normalized)
    state.record_item("graph:normalize")
    _tip("Scale every curve into -1..1")
    imgui.same_line()
    changed, ui.speed = imgui.checkbox("Speed graph", ui.speed)
    state.record_item("graph:speed")
    _tip("Show d value / d frame instead of the value (keys still move in time)")
    if changed:
        ui.framed = False
    imgui.same_line()
    _, ui.snap = imgui.checkbox("Snap", ui.snap)
    _tip("Snap keys to whole frames (hold Ctrl to invert)")
    imgui.same_line()
    imgui.text_disabled("|")
    imgui.same_line()
    _preset_picker(state, ui)
    imgui.same_line()
    if imgui.small_button("Frame all"):
        _frame(state, ui, shown, selected=False)
    imgui.same_line()
    if imgui.small_button("Frame selected"):
        _frame(state, ui, shown, selected=True)


def _tip(text: str) -> None:
    if imgui.is_item_hovered(imgui.HoveredFlags_.delay_short):
        imgui.set_tooltip(text)


def _presets() -> tuple[list[Any], Any]:
    """(presets in picker order, apply function); empty when the library is missing."""
    try:
        from spline import presets
    except ImportError:
        return [], None
    return list(presets.list_presets()), presets.apply_preset


def _preset_items(on_pick) -> None:
    """Preset entries under their group headings; ``on_pick(name)`` on a click."""
    items, _ = _presets()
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


def _preset_picker(state: Any, ui: GraphEditorUI) -> None:
    items, _ = _presets()
    imgui.set_next_item_width(150)
    enabled = bool(items) and bool(state.selection.keys)
    imgui.begin_disabled(not enabled)
    if imgui.begin_combo("##preset", "Easing preset", imgui.ComboFlags_.height_large):
        _preset_items(lambda name: apply_preset(state, name))
        imgui.end_combo()
    imgui.end_disabled()
    state.record_item("graph:preset")
    _tip("Apply a named easing to the segments that start at the selected keys")


def apply_preset(state: Any, name: str) -> int:
    """Apply an easing preset to each selected key's outgoing segment; returns how many."""
    _, apply = _presets()
    if apply is None:
        return 0
    refs = editable_keys(state)
    segments = sorted((t, k) for t, k in refs if k + 1 < len(state.fcurve(t).keys))
    if not segments:
        state.notify("Select keys that start a segment to apply a preset")
        return 0
    held = ke.KeyRefs.capture(curves_of(state), state.selection.keys, state.selection.handles)
    with state.edit(f"Easing preset {name}"):
        # Apply right to left so indices of the earlier keys stay valid.
        for t, k in sorted(segments, reverse=True):
            apply(state.fcurve(t), k, name)
        state.touch({t for t, _ in segments})
    state.selection.keys, state.selection.handles = held.resolve(curves_of(state))
    return len(segments)


# -- channel list --------------------------------------------------------------------
def _channel_list(state: Any, ui: GraphEditorUI, shown: list[int], height: float) -> None:
    imgui.begin_child("##graph_channels", (CHANNEL_WIDTH, height), imgui.ChildFlags_.borders)
    lo = imgui.get_window_pos()
    state.record_rect("graph:channels", lo.x, lo.y, lo.x + CHANNEL_WIDTH, lo.y + height)
    tracks = state.doc.tracks
    if not shown:
        imgui.text_disabled("No animated channels")
    last_object = None
    sel = state.selection
    chosen = ke.selected_channels(state)
    colors = channel_colors(state)
    for t in shown:
        target = tracks[t].target
        obj = object_of(target)
        if obj != last_object:
            if last_object is not None:
                imgui.spacing()
            imgui.text_disabled(obj)
            last_object = obj
        imgui.push_id(target)
        _channel_row(state, t, target, colors[t], sel.active_track == t or target in chosen)
        imgui.pop_id()
    imgui.end_child()


def _channel_row(state: Any, t: int, target: str, color: tuple, selected: bool) -> None:
    dl = imgui.get_window_draw_list()
    visible = state.channel_visible.get(target, True)
    locked = state.channel_locked.get(target, False)
    pos = imgui.get_cursor_screen_pos()
    h = imgui.get_frame_height()
    # Colour swatch.
    dl.add_rect_filled((pos.x + 2, pos.y + 4), (pos.x + 8, pos.y + h - 4),
                       rgba(*color, 1.0 if visible else 0.35), 2.0)
    imgui.set_cursor_screen_pos((pos.x + 12, pos.y))
    if _icon_toggle("##vis", visible, _draw_eye, h):
        state.channel_visible[target] = not visible
    state.record_item(f"graph:visible:{target}")
    _tip("Show / hide this curve")
    imgui.same_line(0, 2)
    if _icon_toggle("##lock", locked, _draw_lock, h):
        state.channel_locked[target] = not locked
    state.record_item(f"graph:lock:{target}")
    _tip("Lock: the curve is shown but cannot be edited")
    imgui.same_line(0, 6)
    label = channel_label(target)
    if not visible:
        imgui.push_style_color(imgui.Col_.text, imgui.get_style().color_(imgui.Col_.text_disabled))
    clicked, _ = imgui.selectable(f"{label}##name", selected, 0, (0, h))
    if not visible:
        imgui.pop_style_color()
    state.record_item(f"graph:channel:{target}")
    if clicked:
        select_channel(state, t, extend=imgui.get_io().key_shift)


def select_channel(state: Any, t: int, extend: bool = False) -> None:
    """Make a channel active (Shift: add it to the channel selection)."""
    chosen = ke.selected_channels(state)
    target = state.doc.tracks[t].target
    if extend:
        if target in chosen and len(chosen) > 1:
            chosen.discard(target)
        else:
            chosen.add(target)
    else:
        chosen.clear()
        chosen.add(target)
    state.selection.active_track = t


def _icon_toggle(id_: str, on: bool, painter, h: float) -> bool:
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


def _draw_eye(dl: Any, cx: float, cy: float, on: bool, col: int) -> None:
    pts = []
    for a in np.linspace(0, 2 * np.pi, 17)[:-1]:
        pts.append((cx + 6.0 * np.cos(a), cy + 3.6 * np.sin(a)))
    dl.add_polyline(pts, col, 1.2, imgui.ImDrawFlags_.closed)
    if on:
        dl.add_circle_filled((cx, cy), 2.0, col, 10)
    else:
        dl.add_line((cx - 6, cy + 4), (cx + 6, cy - 4), col, 1.2)


def _draw_lock(dl: Any, cx: float, cy: float, on: bool, col: int) -> None:
    dl.add_rect_filled((cx - 4.5, cy - 1), (cx + 4.5, cy + 5), col, 1.5)
    dl.path_clear()
    shift = 0.0 if on else 3.0
    dl.path_arc_to((cx + shift, cy - 1), 3.2, np.pi, 2 * np.pi, 10)
    dl.path_stroke(col, 1.4, 0)


# -- canvas -----------------------------------------------------------------------------
def _canvas(state: Any, ui: GraphEditorUI, drawn: list[int], width: float, height: float
            ) -> None:
    origin = imgui.get_cursor_screen_pos()
    hovered = pc.canvas_button("##graph_canvas", width, height)
    x0, y0 = origin.x, origin.y
    x1, y1 = x0 + width, y0 + height
    state.record_rect("graph:canvas", x0, y0, x1, y1)
    state.record_rect("graph:ruler", x0, y0, x1, y0 + RULER_HEIGHT)
    view = ui.view
    view.set_rect(x0, y0 + RULER_HEIGHT, width, height - RULER_HEIGHT)
    if not ui.framed or (not ui.user_view and ui.fit_size != (width, height)):
        _frame(state, ui, drawn, selected=False)
        ui.framed = True
        ui.fit_size = (width, height)
    _update_mappings(ui, state, drawn)
    n_tracks = len(state.doc.tracks)
    _interact(state, ui, drawn, hovered)
    if len(state.doc.tracks) != n_tracks:
        # Keys deleted with their tracks: indices moved, look again.
        drawn = [t for t in shown_tracks(state) if state.is_visible(t)]
    _draw_canvas(state, ui, drawn, x0, y0, x1, y1)
    _popups(state, ui, drawn)


def _frame(state: Any, ui: GraphEditorUI, tracks: list[int], selected: bool) -> None:
    """Home / F: fit all keys (or the selected ones) with their handles."""
    view = ui.view
    curves = curves_of(state)
    keys = None
    ui.user_view = selected
    if selected:
        keys = {(t, k) for t, k in state.selection.keys if t in tracks}
        keys |= {(t, k) for t, k, _ in state.selection.handles if t in tracks}
        if not keys:
            return
    if ui.speed or ui.normalized:
        b = _display_bounds(state, ui, tracks, keys)
    else:
        b = ke.bounds(curves, tracks, keys)
    if b is None:
        doc = state.doc
        b = (float(doc.frame_start), float(doc.frame_end), -1.0, 1.0)
    view.fit(*b, margin_px=36.0)


def _display_bounds(state: Any, ui: GraphEditorUI, tracks: list[int], keys) -> tuple | None:
    """Bounds in display units: normalized values or the speed graph's range."""
    _update_mappings(ui, state, tracks)
    lo_f, hi_f, lo_v, hi_v = np.inf, -np.inf, np.inf, -np.inf
    for t in tracks:
        d = _track_data(ui, state, t)
        if not len(d.frames):
            continue
        idx = np.arange(len(d.frames))
        if keys is not None:
            idx = np.array(sorted(k for tt, k in keys if tt == t and k < len(d.frames)), int)
            if not len(idx):
                continue
        m = display_mapping(state, t)
        if ui.speed:
            probe = np.linspace(d.frames[idx].min(), d.frames[idx].max(), 128)
            vals = np.asarray(d.fc.derivative(probe), dtype=float)
        else:
            vals = np.concatenate([d.values[idx], d.handles[idx][..., 1][d.shown[idx]]])
        vals = m.to_display(vals[np.isfinite(vals)])
        lo_f, hi_f = min(lo_f, d.frames[idx].min()), max(hi_f, d.frames[idx].max())
        if len(vals):
            lo_v, hi_v = min(lo_v, vals.min()), max(hi_v, vals.max())
    if not np.isfinite(lo_f) or not np.isfinite(lo_v):
        return None
    return float(lo_f), float(hi_f), float(lo_v), float(hi_v)


# ---------------------------------------------------------------------------
# Picking
# ---------------------------------------------------------------------------
def _key_pixels(state: Any, ui: GraphEditorUI, t: int) -> tuple[np.ndarray, np.ndarray]:
    d = _track_data(ui, state, t)
    vals = _display_values(ui, d.fc, d.frames, d.values)
    return ui.view.to_screen(d.frames, display_mapping(state, t).to_display(vals))


def _handle_pixels(state: Any, ui: GraphEditorUI, t: int) -> tuple[np.ndarray, np.ndarray]:
    d = _track_data(ui, state, t)
    m = display_mapping(state, t)
    return ui.view.to_screen(d.handles[..., 0], m.to_display(d.handles[..., 1]))


def _handles_drawn(state: Any, ui: GraphEditorUI, drawn: list[int]) -> dict[int, np.ndarray]:
    """Per track, which handles are drawn (and pickable): (n, 2) bool.

    Handles of the selected keys and of every key of the active channel; of
    all keys when few are in view and no channel is active. Everything else
    would bury the curves under handles.
    """
    if ui.speed:
        return {}
    view = ui.view
    active = state.selection.active_track
    total = 0
    for t in drawn:
        d = _track_data(ui, state, t)
        total += int(((d.frames >= view.frame_min) & (d.frames <= view.frame_max)).sum())
    show_all = active not in drawn and total <= ALL_HANDLES_LIMIT
    active_all = False
    if active in drawn:
        d = _track_data(ui, state, active)
        in_view = int(((d.frames >= view.frame_min) & (d.frames <= view.frame_max)).sum())
        active_all = in_view <= ACTIVE_HANDLES_LIMIT
    chosen: dict[int, list[int]] = {}
    for t, k in state.selection.keys:
        chosen.setdefault(t, []).append(k)
    for t, k, _ in state.selection.handles:
        chosen.setdefault(t, []).append(k)
    out = {}
    for t in drawn:
        d = _track_data(ui, state, t)
        if show_all or (t == active and active_all):
            out[t] = d.shown
            continue
        pick_rows = np.zeros(len(d.frames), dtype=bool)
        idx = [k for k in chosen.get(t, []) if k < len(pick_rows)]
        if not idx:
            continue
        pick_rows[idx] = True
        out[t] = d.shown & pick_rows[:, None]
    return out


def pick(state: Any, x: float, y: float, drawn: list[int] | None = None) -> tuple | None:
    """What is under a pixel: ("key", t, k), ("handle", t, k, side) or None."""
    ui = ui_for(state)
    if drawn is None:
        drawn = [t for t in shown_tracks(state) if state.is_visible(t)]
    best, best_d = None, PICK_RADIUS
    handles = _handles_drawn(state, ui, drawn)
    for t in drawn:
        kx, ky = _key_pixels(state, ui, t)
        if len(kx):
            dist = np.hypot(kx - x, ky - y)
            i = int(np.argmin(dist))
            # A key wins over a handle lying on top of it.
            if dist[i] - 1.0 < best_d:
                best, best_d = ("key", t, i), dist[i] - 1.0
        mask = handles.get(t)
        if mask is not None and mask.any():
            hx, hy = _handle_pixels(state, ui, t)
            dist = np.where(mask, np.hypot(hx - x, hy - y), np.inf)
            k, s = np.unravel_index(int(np.argmin(dist)), dist.shape)
            if dist[k, s] < best_d:
                best, best_d = ("handle", t, int(k), ke.SIDES[s]), dist[k, s]
    return best


def select_box(state: Any, x_a: float, y_a: float, x_b: float, y_b: float,
               mode: str = "set", drawn: list[int] | None = None) -> None:
    """Select keys (and drawn handles) inside a screen rectangle.

    ``mode``: ``set`` replaces the selection, ``extend`` adds, ``subtract`` removes.
    """
    ui = ui_for(state)
    if drawn is None:
        drawn = [t for t in shown_tracks(state) if state.is_visible(t)]
    xa, xb = sorted((x_a, x_b))
    ya, yb = sorted((y_a, y_b))
    keys, handles = set(), set()
    handle_mask = _handles_drawn(state, ui, drawn)
    for t in drawn:
        kx, ky = _key_pixels(state, ui, t)
        inside = (kx >= xa) & (kx <= xb) & (ky >= ya) & (ky <= yb)
        keys.update((t, int(k)) for k in np.flatnonzero(inside))
        mask = handle_mask.get(t)
        if mask is not None and mask.any():
            hx, hy = _handle_pixels(state, ui, t)
            hin = mask & (hx >= xa) & (hx <= xb) & (hy >= ya) & (hy <= yb)
            for k, s in zip(*np.nonzero(hin), strict=True):
                handles.add((t, int(k), ke.SIDES[s]))
    sel = state.selection
    sel.keys = pc.combine(sel.keys, keys, mode)
    sel.handles = pc.combine(sel.handles, handles, mode)
    if keys and mode != "subtract":
        sel.active_track = min(keys)[0]
        pick_channels(state, {t for t, _ in keys}, mode == "extend")


def pick_channels(state: Any, tracks, extend: bool = False) -> None:
    """Channels of the keys just selected become the picked channels (as in Blender)."""
    chosen = ke.selected_channels(state)
    if not extend:
        chosen.clear()
    chosen.update(state.doc.tracks[t].target for t in tracks if 0 <= t < len(state.doc.tracks))


def click_select(state: Any, hit: tuple | None, extend: bool) -> None:
    """Click: select what was hit (Shift toggles); a click on nothing deselects."""
    sel = state.selection
    if hit is None:
        pc.clear_on_miss(state, extend)
        return
    pick_channels(state, [hit[1]], extend)
    if hit[0] == "key":
        ref = (hit[1], hit[2])
        if extend:
            sel.keys = ke.toggle(sel.keys, [ref])
        else:
            sel.keys, sel.handles = {ref}, set()
    else:
        ref = (hit[1], hit[2], hit[3])
        if extend:
            sel.handles = ke.toggle(sel.handles, [ref])
        else:
            sel.keys, sel.handles = set(), {ref}
    sel.active_track = hit[1]


def curve_at(state: Any, x: float, y: float, drawn: list[int]) -> int | None:
    """The track whose drawn curve passes within a few pixels of (x, y), if any."""
    best, best_d = None, 5.0
    for t in drawn:
        for points, _ in _samples(state, ui_for(state), t):
            pts = np.asarray(points)
            if not len(pts):
                continue
            a, b = pts[:-1], pts[1:]
            ab = b - a
            length2 = np.maximum((ab**2).sum(axis=1), 1e-12)
            u = np.clip(((np.array([x, y]) - a) * ab).sum(axis=1) / length2, 0.0, 1.0)
            near = a + ab * u[:, None]
            d = float(np.hypot(near[:, 0] - x, near[:, 1] - y).min()) if len(a) else np.inf
            if d < best_d:
                best, best_d = t, d
    return best


def select_curve(state: Any, t: int, extend: bool = False) -> None:
    """A click on a curve: all its keys, and it becomes the active channel (Blender)."""
    sel = state.selection
    keys = {(t, k) for k in range(len(state.fcurve(t).keys))}
    if extend:
        sel.keys = ke.toggle(sel.keys, keys)
    else:
        sel.keys, sel.handles = keys, set()
    sel.active_track = t
    pick_channels(state, [t], extend)


def _hit_selected(state: Any, hit: tuple) -> bool:
    if hit[0] == "key":
        return (hit[1], hit[2]) in state.selection.keys
    return (hit[1], hit[2], hit[3]) in state.selection.handles


# ---------------------------------------------------------------------------
# Interaction
# ---------------------------------------------------------------------------
def _interact(state: Any, ui: GraphEditorUI, drawn: list[int], hovered: bool) -> None:
    io = imgui.get_io()
    mx, my = io.mouse_pos.x, io.mouse_pos.y
    view = ui.view
    if ui.drag is not None and ui.grab:
        _grab_frame(state, ui, drawn, mx, my)
        return
    if hovered and io.mouse_wheel != 0 and ui.press is None:
        factor = 1.15 ** io.mouse_wheel
        ui.user_view = True
        if io.key_ctrl:
            view.zoom(1.0, factor, mx, my)
        else:
            view.zoom(factor, 1.0, mx, my)
    if hovered and ui.press is None:
        _start_press(state, ui, drawn, mx, my, io)
    if ui.press is not None:
        _continue_press(state, ui, drawn, mx, my, io)
    if hovered and ui.press is None and not io.want_text_input and not popup_open():
        _shortcuts(state, ui, drawn, mx, my, io)


def _start_press(state, ui: GraphEditorUI, drawn, mx, my, io) -> None:
    view = ui.view
    if imgui.is_mouse_clicked(imgui.MouseButton_.middle):
        ui.press = pc.Press(2, mx, my, "pan", last=(mx, my))
    elif imgui.is_mouse_clicked(imgui.MouseButton_.left):
        if my < view.y0:
            ui.press = pc.Press(0, mx, my, "scrub")
            state.set_frame(playback.frame_under(view, mx))
            return
        hit = None if ui.box_armed else pick(state, mx, my, drawn)
        kind = "box" if ui.box_armed or hit is None else "select"
        ui.box_armed = False
        ui.press = pc.Press(0, mx, my, kind, hit, extend=io.key_shift,
                          subtract=io.key_ctrl and kind == "box", ctrl=io.key_ctrl)
        if hit is not None and (io.key_shift or not _hit_selected(state, hit)):
            click_select(state, hit, io.key_shift)
    elif imgui.is_mouse_clicked(imgui.MouseButton_.right):
        if io.key_ctrl and my >= view.y0:
            insert_key_at_mouse(state, mx, my, drawn)
        else:
            ui.press = pc.Press(1, mx, my, "context")


def _continue_press(state, ui: GraphEditorUI, drawn, mx, my, io) -> None:
    p = ui.press
    if p.kind == "pan":
        pc.pan_step(ui, p, mx, my, ui.view.pan_pixels)
        return
    if p.kind == "context":
        pc.context_step(ui, "##graph_context", lambda: _select_for_menu(state, mx, my, drawn))
        return
    if p.kind == "scrub":
        pc.scrub_step(state, ui, mx)
        return
    if p.travelled(mx, my) and p.kind == "select":
        begin_move(state, drawn, mouse=(p.x, p.y))
    if ui.drag is not None:
        if pc.cancel_pressed():
            cancel_move(state)
            ui.press = None
            return
        _apply_move(state, ui, mx, my, io.key_ctrl)
    if imgui.is_mouse_released(imgui.MouseButton_.left) or not imgui.is_mouse_down(
        imgui.MouseButton_.left
    ):
        _release(state, ui, drawn, mx, my)


def _select_for_menu(state, mx, my, drawn) -> None:
    """A right click on something unselected selects it before the menu opens."""
    hit = pick(state, mx, my, drawn)
    if hit is not None and not _hit_selected(state, hit):
        click_select(state, hit, False)


def _release(state, ui: GraphEditorUI, drawn, mx, my) -> None:
    p = ui.press
    ui.press = None
    if ui.drag is not None:
        finish_move(state)
        return
    if p.kind == "box":
        if p.moved:
            select_box(state, p.x, p.y, mx, my, p.box_mode(), drawn)
        elif p.ctrl:
            insert_key_at_mouse(state, mx, my, drawn)
        else:
            t = curve_at(state, mx, my, drawn)
            if t is None:
                click_select(state, None, p.extend)
            else:
                select_curve(state, t, p.extend)
    elif p.kind == "select" and not p.moved and not p.extend:
        click_select(state, p.hit, False)


def _shortcuts(state, ui: GraphEditorUI, drawn, mx, my, io) -> None:
    K, pressed = imgui.Key, pc.pressed
    ctrl, shift = io.key_ctrl, io.key_shift
    if pc.shared_shortcuts(
        state, ui, io,
        select_all=lambda: select_all(state, drawn),
        move=lambda: begin_move(state, drawn, mouse=(mx, my)),
        duplicate=lambda: duplicate_selected(state, drawn),
        delete=lambda: delete_selected(state),
        copy=lambda: copy_selected(state),
        paste=lambda: paste(state),
    ):
        return
    if pressed(K.home):
        _frame(state, ui, drawn, selected=False)
    elif pressed(K.keypad_decimal) or (pressed(K.f) and not ctrl):
        _frame(state, ui, drawn, selected=True)
    elif pressed(K.t) and not ctrl:
        imgui.open_popup("##graph_interp")
    elif pressed(K.e) and ctrl:
        imgui.open_popup("##graph_easing")
    elif pressed(K.e) and shift:
        imgui.open_popup("##graph_extrap")
    elif pressed(K.v) and not ctrl:
        imgui.open_popup("##graph_handles")
    elif pressed(K.i) and not ctrl and not io.key_alt:
        insert_keys_at_frame(state, drawn)


# -- moving keys ---------------------------------------------------------------------------
def begin_move(state: Any, drawn: list[int], mouse: tuple[float, float]) -> bool:
    """Start moving the selected keys/handles from a mouse position (drag or G)."""
    ui = ui_for(state)
    keys, handles = editable_keys(state), editable_handles(state)
    if ui.speed:
        handles = set()
    if not keys and not handles:
        return False
    state.begin_drag("Move keys" if keys else "Move handles")
    curves = curves_of(state)
    drag = ke.KeyDrag(curves, keys, handles, snap_targets=_snap_targets(curves, drawn, keys))
    _start_move(state, ui, drag, mouse)
    return True


def _snap_targets(curves: list, drawn: list[int], moving: set[tuple[int, int]]) -> np.ndarray:
    """Frames of the drawn keys that stay put: moved keys snap onto them."""
    return np.asarray([k.frame for t in drawn for i, k in enumerate(curves[t].keys)
                       if (t, i) not in moving], float)


def _start_move(state: Any, ui: GraphEditorUI, drag: ke.KeyDrag, mouse: tuple[float, float]
                ) -> None:
    # Normalization factors hold still while the keys move, so the view does not swim.
    ui.frozen_mappings = True
    _touched(ui, state, pc.start_move(state, ui, drag, mouse))


def _apply_move(state: Any, ui: GraphEditorUI, mx: float, my: float, ctrl: bool) -> None:
    view = ui.view
    ox, oy = ui.drag_origin
    dframe = (mx - ox) / view.px_per_frame
    dvalue = 0.0 if ui.speed else -(my - oy) / view.px_per_value
    snap = ui.snap != ctrl
    scale = {t: display_mapping(state, t).scale for t in ui.drag.tracks} if ui.normalized else None
    reach = min(SNAP_REACH_PX / view.px_per_frame, 0.49)
    tracks = pc.place_move(state, ui, (dframe, dvalue, snap), lambda: ui.drag.apply(
        dframe, dvalue, snap=snap, snap_reach=reach, value_scale=scale))
    if tracks is not None:
        _touched(ui, state, tracks)


def move_to(state: Any, mx: float, my: float, ctrl: bool = False) -> None:
    """Place the move in progress as if the mouse were at (mx, my)."""
    ui = ui_for(state)
    if ui.drag is not None:
        _apply_move(state, ui, mx, my, ctrl)


def finish_move(state: Any) -> None:
    ui = ui_for(state)
    if pc.end_move(state, ui, cancel=False):
        ui.frozen_mappings = False


def cancel_move(state: Any) -> None:
    """Esc / right click: everything goes back (types of converted handles too)."""
    ui = ui_for(state)
    if pc.end_move(state, ui, cancel=True):
        ui.frozen_mappings = False


def _grab_frame(state, ui: GraphEditorUI, drawn, mx, my) -> None:
    ctrl = imgui.get_io().key_ctrl
    pc.follow_grab(lambda: _apply_move(state, ui, mx, my, ctrl),
                   lambda: finish_move(state), lambda: cancel_move(state))


# -- discrete edits ------------------------------------------------------------------------
def select_all(state: Any, drawn: list[int]) -> None:
    sel = state.selection
    sel.keys = {(t, k) for t in drawn for k in range(len(state.fcurve(t).keys))}
    sel.handles = set()


def _edit_keys(state: Any, label: str, fn) -> bool:
    """Run ``fn(curves, keys, handles) -> tracks`` as one undoable edit."""
    keys, handles = editable_keys(state), editable_handles(state)
    if not keys and not handles:
        state.notify("No keys selected")
        return False
    curves = curves_of(state)
    held = ke.KeyRefs.capture(curves, state.selection.keys, state.selection.handles)
    with state.edit(label):
        tracks = fn(curves, keys, handles)
        state.touch(tracks)
    state.selection.keys, state.selection.handles = held.resolve(curves_of(state))
    return True


def set_interpolation(state: Any, mode: str) -> bool:
    return _edit_keys(state, f"Interpolation {mode}",
                      lambda c, k, h: ke.set_interpolation(c, k | {r[:2] for r in h}, mode))


def set_easing(state: Any, easing: str | None = None, **params: float) -> bool:
    label = f"Easing {easing}" if easing else "Easing parameters"
    return _edit_keys(state, label,
                      lambda c, k, h: ke.set_easing(c, k | {r[:2] for r in h}, easing, **params))


def set_handle_type(state: Any, kind: str) -> bool:
    return _edit_keys(state, f"Handle type {kind}",
                      lambda c, k, h: ke.set_handle_type(c, k, h, kind))


def _selected_tracks(state: Any, drawn: list[int]) -> list[int]:
    tracks = ke.tracks_of(editable_keys(state), editable_handles(state))
    if not tracks and state.selection.active_track is not None:
        tracks = {state.selection.active_track}
    if not tracks:
        tracks = {t for t in drawn if not state.is_locked(t)}
    return sorted(tracks)


def set_extrapolation(state: Any, drawn: list[int], mode: str) -> None:
    tracks = _selected_tracks(state, drawn)
    if tracks:
        with state.edit(f"Extrapolation {mode}"):
            state.touch(ke.set_extrapolation(curves_of(state), tracks, mode))


def set_cycles(state: Any, drawn: list[int], before: str, after: str) -> None:
    tracks = _selected_tracks(state, drawn)
    if tracks:
        label = "Clear cycles" if before == after == "none" else "Cycles"
        with state.edit(label):
            state.touch(ke.set_cycles(curves_of(state), tracks, before, after))


def delete_selected(state: Any) -> int:
    """Delete the selected keys; a track left without keys is removed."""
    keys = editable_keys(state)
    if not keys:
        return 0
    with state.edit("Delete keys"):
        _, emptied = ke.delete_keys(curves_of(state), keys)
        for t in sorted(emptied, reverse=True):
            del state.doc.tracks[t]
        state.touch(None)
    state.selection.clear_keys()
    if emptied:
        state.selection.active_track = None
        ui_for(state).data.clear()
    return len(keys)


def _active_channels(state: Any, drawn: list[int]) -> list[int]:
    """Where new keys go: the active channel, else the selected ones, else all drawn."""
    active = state.selection.active_track
    if active is not None and active in drawn:
        return [active]
    chosen = ke.selected_channels(state)
    picked = [t for t in drawn if state.doc.tracks[t].target in chosen]
    return picked or list(drawn)


def insert_key_at_mouse(state: Any, mx: float, my: float, drawn: list[int]) -> bool:
    """Ctrl+click: a key on the active channel at the mouse (frame snapped)."""
    ui = ui_for(state)
    channels = [t for t in _active_channels(state, drawn) if not state.is_locked(t)]
    if not channels:
        return False
    t = channels[0]
    frame = float(ui.view.x_to_frame(mx))
    if ui.snap:
        frame = float(round(frame))
    value = None if ui.speed else float(display_mapping(state, t).from_display(
        float(ui.view.y_to_value(my))))
    with state.edit("Insert key"):
        key = ke.insert_key(state.fcurve(t), frame, value)
        state.touch([t])
    keys, _ = ke.KeyRefs(keys=[(t, key)]).resolve(curves_of(state))
    state.selection.keys, state.selection.handles = keys, set()
    state.selection.active_track = t
    return True


def insert_keys_at_frame(state: Any, drawn: list[int]) -> bool:
    """I: key the active channel (else the selected / all shown) at the current frame."""
    channels = [t for t in _active_channels(state, drawn) if not state.is_locked(t)]
    if not channels:
        return False
    with state.edit("Insert keys"):
        made = [(t, ke.insert_key(state.fcurve(t), state.frame)) for t in channels]
        state.touch(channels)
    keys, _ = ke.KeyRefs(keys=made).resolve(curves_of(state))
    state.selection.keys, state.selection.handles = keys, set()
    return True


def copy_selected(state: Any) -> int:
    n = state.copy_keys()
    if n:
        state.notify(f"Copied {n} key{'s' if n != 1 else ''}")
    return n


def paste(state: Any) -> int:
    """Ctrl+V: the clipboard at the current frame, onto the selected channels if any."""
    if not state.clipboard:
        state.notify("Nothing to paste")
        return 0
    chosen = ke.selected_channels(state)
    targets = [t.target for t in state.doc.tracks]
    dest = [i for i, name in enumerate(targets) if name in chosen]
    if not dest and state.selection.active_track is not None:
        dest = [state.selection.active_track]
    if len(dest) == 1 and targets[dest[0]] in {c.target for c in state.clipboard} and len(
        {c.target for c in state.clipboard}
    ) > 1:
        dest = []  # several channels copied, their own one picked: back to their own
    dest = [t for t in dest if not state.is_locked(t)]
    with state.edit("Paste keys"):
        refs = ke.paste_keys(curves_of(state), targets, state.clipboard, state.frame, dest)
        state.touch({t for t, _ in refs.keys})
    keys, _ = refs.resolve(curves_of(state))
    state.selection.keys, state.selection.handles = keys, set()
    return len(keys)


def duplicate_selected(state: Any, drawn: list[int]) -> bool:
    """Shift+D: copies of the selected keys, then move them (G)."""
    keys = editable_keys(state)
    if not keys:
        return False
    ui = ui_for(state)
    state.begin_drag("Duplicate keys")
    curves = curves_of(state)
    refs = ke.duplicate_keys(curves, keys)
    new_keys, _ = refs.resolve(curves)
    state.selection.keys, state.selection.handles = new_keys, set()
    drag = ke.KeyDrag(curves, new_keys, snap_targets=_snap_targets(curves, drawn, new_keys))
    mouse = imgui.get_io().mouse_pos
    _start_move(state, ui, drag, (mouse.x, mouse.y))
    return True


# ---------------------------------------------------------------------------
# Menus (context menu and the T / Ctrl+E / V / Shift+E pop-ups)
# ---------------------------------------------------------------------------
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


def _first_selected_key(state: Any):
    refs = sorted(editable_keys(state) | {r[:2] for r in editable_handles(state)})
    for t, k in refs:
        if k < len(state.fcurve(t).keys):
            return state.fcurve(t).keys[k]
    return None


def menu_interpolation(state: Any) -> None:
    current = _first_selected_key(state)
    now = current.interpolation if current is not None else None
    imgui.text_disabled("Interpolation")
    for mode in ke.INTERPOLATIONS:
        if mode == "sine":
            imgui.separator_text("Easing (by strength)")
        if imgui.menu_item(_INTERP_LABELS[mode], "", now == mode)[0]:
            set_interpolation(state, mode)
        state.record_item(f"graph:menu:interp:{mode}")


def menu_easing(state: Any) -> None:
    current = _first_selected_key(state)
    now = current.easing if current is not None else None
    for mode in ke.EASINGS:
        if imgui.menu_item(_EASING_LABELS[mode], "", now == mode)[0]:
            set_easing(state, mode)
        state.record_item(f"graph:menu:easing:{mode}")
    if current is None:
        return
    imgui.separator_text("Parameters")
    for name, lo, hi in (("back", 0.0, 10.0), ("amplitude", 0.0, 10.0), ("period", 0.0, 20.0)):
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


def menu_handles(state: Any) -> None:
    for kind in ("free", "aligned", "vector", "auto", "auto_clamped"):
        if imgui.menu_item(_HANDLE_LABELS[kind], "", False)[0]:
            set_handle_type(state, kind)
        state.record_item(f"graph:menu:handle:{kind}")


def menu_extrapolation(state: Any, drawn: list[int]) -> None:
    tracks = _selected_tracks(state, drawn)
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
    before = cyc.get("before", "none") if cyc else "none"
    after = cyc.get("after", "none") if cyc else "none"
    for side in ("before", "after"):
        if imgui.begin_menu(f"Cycles {side}"):
            now = before if side == "before" else after
            for mode in ke.CYCLE_MODES:
                if imgui.menu_item(_CYCLE_LABELS[mode], "", now == mode)[0]:
                    if side == "before":
                        set_cycles(state, drawn, mode, after)
                    else:
                        set_cycles(state, drawn, before, mode)
            imgui.end_menu()


def menu_presets(state: Any) -> None:
    _preset_items(lambda name: apply_preset(state, name))


def _popups(state: Any, ui: GraphEditorUI, drawn: list[int]) -> None:
    if imgui.begin_popup("##graph_interp"):
        menu_interpolation(state)
        imgui.end_popup()
    if imgui.begin_popup("##graph_easing"):
        menu_easing(state)
        imgui.end_popup()
    if imgui.begin_popup("##graph_handles"):
        imgui.text_disabled("Set Keyframe Handle Type")
        menu_handles(state)
        imgui.end_popup()
    if imgui.begin_popup("##graph_extrap"):
        menu_extrapolation(state, drawn)
        imgui.end_popup()
    if imgui.begin_popup("##graph_context"):
        _context_menu(state, ui, drawn)
        imgui.end_popup()


def _context_menu(state: Any, ui: GraphEditorUI, drawn: list[int]) -> None:
    has_keys = bool(editable_keys(state) or editable_handles(state))
    for label, fn in (("Interpolation Mode", menu_interpolation),
                      ("Easing Mode", menu_easing),
                      ("Handle Type", menu_handles),
                      ("Easing Preset", menu_presets)):
        opened = imgui.begin_menu(label, has_keys)
        state.record_item(f"graph:context:{label}")
        if opened:
            fn(state)
            imgui.end_menu()
    if imgui.begin_menu("Extrapolation Mode"):
        menu_extrapolation(state, drawn)
        imgui.end_menu()
    imgui.separator()
    if imgui.menu_item("Insert Key at Current Frame", "I", False)[0]:
        insert_keys_at_frame(state, drawn)
    if imgui.menu_item("Delete Keys", "X", False, has_keys)[0]:
        delete_selected(state)
    if imgui.menu_item("Copy", "Ctrl+C", False, has_keys)[0]:
        copy_selected(state)
    if imgui.menu_item("Paste", "Ctrl+V", False, bool(state.clipboard))[0]:
        paste(state)
    imgui.separator()
    if imgui.menu_item("Frame All", "Home", False)[0]:
        _frame(state, ui, drawn, selected=False)
    if imgui.menu_item("Frame Selected", "F", False, has_keys)[0]:
        _frame(state, ui, drawn, selected=True)
    ui.normalized = imgui.menu_item("Normalize", "", ui.normalized)[1]
    changed, ui.speed = imgui.menu_item("Speed Graph", "", ui.speed)
    if changed:
        ui.framed = False


# ---------------------------------------------------------------------------
# Drawing
# ---------------------------------------------------------------------------
def _draw_canvas(state: Any, ui: GraphEditorUI, drawn: list[int], x0, y0, x1, y1) -> None:
    dl = imgui.get_window_draw_list()
    view = ui.view
    gy0 = view.y0
    dl.push_clip_rect((x0, y0), (x1, y1), True)
    dl.add_rect_filled((x0, gy0), (x1, y1), CANVAS_BG)
    _draw_grid(dl, view, x0, gy0, x1, y1, ui)
    playback.draw_out_of_range(dl, view, x0, gy0, x1, y1, state)
    handles = _handles_drawn(state, ui, drawn)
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
    _draw_hint(dl, state, ui, drawn, x0, y1)
    dl.pop_clip_rect()


def _draw_grid(dl, view: GraphView, x0, y0, x1, y1, ui: GraphEditorUI) -> None:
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


def curve_polylines(state: Any, track: int) -> list[tuple[list, bool]]:
    """The polylines drawn for a track in the current view: [(points, extrapolated)]."""
    return _samples(state, ui_for(state), track)


def _samples(state: Any, ui: GraphEditorUI, t: int) -> list[tuple[list, bool]]:
    """Polylines of a curve over the visible range: [(points, extrapolated)]."""
    d = _track_data(ui, state, t)
    view = ui.view
    m = display_mapping(state, t)
    sig = (view.frame_min, view.frame_max, view.value_min, view.value_max, view.x0, view.y0,
           view.width, view.height, ui.speed, m.offset, m.scale)
    cached = d.samples.get(sig)
    if cached is not None:
        return cached
    n = max(int(view.width / SAMPLE_PX) + 2, 2)
    frames = np.linspace(view.frame_min, view.frame_max, n)
    if len(d.frames):
        inside = d.frames[(d.frames > view.frame_min) & (d.frames < view.frame_max)]
        if len(inside) <= 4 * n:
            # Exact key positions keep corners sharp and the curve on its keys.
            frames = np.union1d(frames, inside)
    values = d.fc.derivative(frames) if ui.speed else d.fc.evaluate(frames)
    ys = view.value_to_y(m.to_display(np.asarray(values, dtype=float)))
    ys = np.clip(np.nan_to_num(ys, nan=view.y0), view.y0 - 4000, view.y0 + view.height + 4000)
    xs = view.frame_to_x(frames)
    out = []
    if len(d.frames):
        first, last = d.frames[0], d.frames[-1]
        parts = ((frames <= first, True), ((frames >= first) & (frames <= last), False),
                 (frames >= last, True))
    else:
        parts = ((np.ones_like(frames, dtype=bool), True),)
    for mask, extrapolated in parts:
        if mask.sum() >= 2:
            out.append((np.column_stack([xs[mask], ys[mask]]).tolist(), extrapolated))
    d.samples = {sig: out}  # only the current view is worth keeping
    return out


def _draw_curve(dl, state: Any, ui: GraphEditorUI, t: int, color: tuple, active: bool
                ) -> None:
    locked = state.is_locked(t)
    strong = 1.0 if active else 0.8
    for points, extrapolated in _samples(state, ui, t):
        alpha = strong * (0.4 if extrapolated else 1.0) * (0.6 if locked else 1.0)
        width = (2.0 if active else 1.5) if not extrapolated else 1.2
        dl.add_polyline(points, rgba(*color, alpha), width, 0)


def _visible(view: GraphView, xs: np.ndarray, ys: np.ndarray, pad: float = 8.0) -> np.ndarray:
    return ((xs >= view.x0 - pad) & (xs <= view.x0 + view.width + pad)
            & (ys >= view.y0 - pad) & (ys <= view.y0 + view.height + pad))


def _draw_keys(dl, state: Any, ui: GraphEditorUI, t: int) -> None:
    xs, ys = _key_pixels(state, ui, t)
    if not len(xs):
        return
    vis = _visible(ui.view, xs, ys)
    selected = np.zeros(len(xs), dtype=bool)
    for tt, k in state.selection.keys:
        if tt == t and k < len(selected):
            selected[k] = True
    r = KEY_RADIUS
    locked = state.is_locked(t)
    fill_n = rgba(0.35, 0.35, 0.35) if locked else KEY_FILL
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


def _draw_handles(dl, state: Any, ui: GraphEditorUI, t: int, mask: np.ndarray) -> None:
    if not mask.any():
        return
    d = _track_data(ui, state, t)
    kx, ky = _key_pixels(state, ui, t)
    hx, hy = _handle_pixels(state, ui, t)
    view = ui.view
    vis = mask & (_visible(view, kx, ky, 200.0)[:, None])
    if not vis.any():
        return
    key_sel = np.zeros(len(kx), dtype=bool)
    for tt, k in state.selection.keys:
        if tt == t and k < len(key_sel):
            key_sel[k] = True
    handle_sel = np.zeros(vis.shape, dtype=bool)
    for tt, k, side in state.selection.handles:
        if tt == t and k < len(key_sel):
            handle_sel[k, ke.side_index(side)] = True
    bright = handle_sel | key_sel[:, None]
    ks, ss = np.nonzero(vis)
    rows = np.column_stack([kx[ks], ky[ks], hx[ks, ss], hy[ks, ss]]).tolist()
    types = d.types[ks, ss].tolist()
    lit = bright[ks, ss].tolist()
    picked = handle_sel[ks, ss].tolist()
    palette = [HANDLE_COLORS[name] for name in HANDLE_TYPE_ORDER]
    for (ax, ay, bx, by), kind, on, hsel in zip(rows, types, lit, picked, strict=True):
        col = palette[kind][1 if on else 0]
        dl.add_line((ax, ay), (bx, by), col, 1.2)
        if hsel:
            dl.add_circle_filled((bx, by), HANDLE_RADIUS + 1.0, KEY_SELECTED, 12)
            dl.add_circle((bx, by), HANDLE_RADIUS + 1.0, KEY_SELECTED_OUTLINE, 12, 1.0)
        else:
            dl.add_circle_filled((bx, by), HANDLE_RADIUS, col, 8)


def _draw_hint(dl, state: Any, ui: GraphEditorUI, drawn: list[int], x0: float, y1: float
               ) -> None:
    text = None
    if ui.drag is not None and ui.drag_applied is not None:
        df, dv, snap = ui.drag_applied
        text = f"Move  D frame {df:+.2f}" + ("" if ui.speed else f"   D value {dv:+.3f}")
        text += "   (snapped)" if snap else ""
    elif ui.box_armed:
        text = "Box select: drag a rectangle"
    elif ui.speed:
        text = "Speed graph: value change per frame"
    elif not drawn:
        text = "No curves to show: select animated objects, or show hidden channels"
    if text:
        dl.add_text((x0 + 46, y1 - 20), HINT_TEXT, text)
