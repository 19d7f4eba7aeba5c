"""What is under the mouse on the canvas, and the selections made from it.

Only handles that are drawn can be picked (see :func:`handles_drawn`); a key
wins over a handle lying on top of it. Clicks, boxes and curve clicks select
as in Blender, and the channels of what was selected become the picked ones.
"""

from __future__ import annotations

import numpy as np

from app.editor import key_edit as ke
from app.editor import panel_common as pc
from app.editor.graph_editor.channels import drawn_tracks, pick_channels
from app.editor.graph_editor.geometry import handle_pixels, key_pixels, samples
from app.editor.graph_editor.model import GraphEditorUI, TrackData, track_data, ui_for
from app.editor.graph_view import GraphView
from app.editor.state import EditorState

PICK_RADIUS = 8.0
# With no active channel, all handles are drawn up to this many keys in view.
ALL_HANDLES_LIMIT = 40
# The active channel shows every handle up to this many keys in view (then: selected only).
ACTIVE_HANDLES_LIMIT = 150


def _keys_in_view(d: TrackData, view: GraphView) -> int:
    return int(((d.frames >= view.frame_min) & (d.frames <= view.frame_max)).sum())


def handles_drawn(state: EditorState, ui: GraphEditorUI, drawn: list[int]) -> dict[int, np.ndarray]:
    """Per track, which handles are drawn (and pickable): (n, 2) bool.

    Handles of the selected keys and of every key of the active channel; of
    all keys when few are in view and no channel is active. Everything else
    would bury the curves under handles.
    """
    if ui.speed:
        return {}
    view = ui.view
    active = state.selection.active_track
    total = sum(_keys_in_view(track_data(ui, state, t), view) for t in drawn)
    show_all = active not in drawn and total <= ALL_HANDLES_LIMIT
    active_all = (active in drawn
                  and _keys_in_view(track_data(ui, state, active), view) <= ACTIVE_HANDLES_LIMIT)
    chosen: dict[int, list[int]] = {}
    for t, k in state.selection.keys:
        chosen.setdefault(t, []).append(k)
    for t, k, _ in state.selection.handles:
        chosen.setdefault(t, []).append(k)
    out = {}
    for t in drawn:
        d = track_data(ui, state, t)
        if show_all or (t == active and active_all):
            out[t] = d.shown
            continue
        pick_rows = np.zeros(len(d.frames), dtype=bool)
        idx = [k for k in chosen.get(t, []) if k < len(pick_rows)]
        if idx:
            pick_rows[idx] = True
            out[t] = d.shown & pick_rows[:, None]
    return out


def pick(state: EditorState, x: float, y: float, drawn: list[int] | None = None) -> tuple | None:
    """What is under a pixel: ("key", t, k), ("handle", t, k, side) or None."""
    ui = ui_for(state)
    if drawn is None:
        drawn = drawn_tracks(state)
    best, best_d = None, PICK_RADIUS
    handles = handles_drawn(state, ui, drawn)
    for t in drawn:
        kx, ky = key_pixels(state, ui, t)
        if len(kx):
            dist = np.hypot(kx - x, ky - y)
            i = int(np.argmin(dist))
            # A key wins over a handle lying on top of it.
            if dist[i] - 1.0 < best_d:
                best, best_d = ("key", t, i), dist[i] - 1.0
        mask = handles.get(t)
        if mask is not None and mask.any():
            hx, hy = handle_pixels(state, ui, t)
            dist = np.where(mask, np.hypot(hx - x, hy - y), np.inf)
            k, s = np.unravel_index(int(np.argmin(dist)), dist.shape)
            if dist[k, s] < best_d:
                best, best_d = ("handle", t, int(k), ke.SIDES[s]), dist[k, s]
    return best


def select_box(state: EditorState, x_a: float, y_a: float, x_b: float, y_b: float,
               mode: str = "set", drawn: list[int] | None = None) -> None:
    """Select keys (and drawn handles) inside a screen rectangle.

    ``mode``: ``set`` replaces the selection, ``extend`` adds, ``subtract`` removes.
    """
    ui = ui_for(state)
    if drawn is None:
        drawn = drawn_tracks(state)
    xa, xb = sorted((x_a, x_b))
    ya, yb = sorted((y_a, y_b))
    keys, handles = set(), set()
    handle_mask = handles_drawn(state, ui, drawn)
    for t in drawn:
        kx, ky = key_pixels(state, ui, t)
        inside = (kx >= xa) & (kx <= xb) & (ky >= ya) & (ky <= yb)
        keys.update((t, int(k)) for k in np.flatnonzero(inside))
        mask = handle_mask.get(t)
        if mask is not None and mask.any():
            hx, hy = handle_pixels(state, ui, t)
            hin = mask & (hx >= xa) & (hx <= xb) & (hy >= ya) & (hy <= yb)
            for k, s in zip(*np.nonzero(hin), strict=True):
                handles.add((t, int(k), ke.SIDES[s]))
    sel = state.selection
    sel.keys = pc.combine(sel.keys, keys, mode)
    sel.handles = pc.combine(sel.handles, handles, mode)
    if keys and mode != "subtract":
        sel.active_track = min(keys)[0]
        pick_channels(state, {t for t, _ in keys}, mode == "extend")


def click_select(state: EditorState, hit: tuple | None, extend: bool) -> None:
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


def hit_selected(state: EditorState, hit: tuple) -> bool:
    if hit[0] == "key":
        return (hit[1], hit[2]) in state.selection.keys
    return (hit[1], hit[2], hit[3]) in state.selection.handles


def _distance_to_polyline(points: list, x: float, y: float) -> float:
    pts = np.asarray(points)
    if len(pts) < 2:
        return np.inf
    a, b = pts[:-1], pts[1:]
    ab = b - a
    length2 = np.maximum((ab**2).sum(axis=1), 1e-12)
    u = np.clip(((np.array([x, y]) - a) * ab).sum(axis=1) / length2, 0.0, 1.0)
    near = a + ab * u[:, None]
    return float(np.hypot(near[:, 0] - x, near[:, 1] - y).min())


def curve_at(state: EditorState, x: float, y: float, drawn: list[int]) -> int | None:
    """The track whose drawn curve passes within a few pixels of (x, y), if any."""
    best, best_d = None, 5.0
    for t in drawn:
        for points, _ in samples(state, ui_for(state), t):
            d = _distance_to_polyline(points, x, y)
            if d < best_d:
                best, best_d = t, d
    return best


def select_curve(state: EditorState, t: int, extend: bool = False) -> None:
    """A click on a curve: all its keys, and it becomes the active channel (Blender)."""
    sel = state.selection
    keys = {(t, k) for k in range(len(state.fcurve(t).keys))}
    if extend:
        sel.keys = ke.toggle(sel.keys, keys)
    else:
        sel.keys, sel.handles = keys, set()
    sel.active_track = t
    pick_channels(state, [t], extend)


def select_all(state: EditorState, drawn: list[int]) -> None:
    sel = state.selection
    sel.keys = {(t, k) for t in drawn for k in range(len(state.fcurve(t).keys))}
    sel.handles = set()
