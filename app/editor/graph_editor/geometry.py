"""Where keys, handles and curves are on the canvas, in screen pixels.

Keys and handles are mapped with numpy, whole tracks at a time. Curve
polylines are sampled over the visible frame range only and cached per track
for the current view, so a drag re-samples only the dragged tracks.
"""

from __future__ import annotations

import numpy as np

from app.editor import key_edit as ke
from app.editor.graph_editor.model import (
    GraphEditorUI,
    display_mapping,
    display_values,
    track_data,
    ui_for,
)
from app.editor.graph_view import GraphView
from app.editor.state import EditorState

SAMPLE_PX = 2.0  # one curve sample every 2 pixels


def key_pixels(state: EditorState, ui: GraphEditorUI, t: int) -> tuple[np.ndarray, np.ndarray]:
    d = track_data(ui, state, t)
    vals = display_values(ui, d.fc, d.frames, d.values)
    return ui.view.to_screen(d.frames, display_mapping(state, t).to_display(vals))


def handle_pixels(state: EditorState, ui: GraphEditorUI, t: int) -> tuple[np.ndarray, np.ndarray]:
    d = track_data(ui, state, t)
    m = display_mapping(state, t)
    return ui.view.to_screen(d.handles[..., 0], m.to_display(d.handles[..., 1]))


def key_screen_pos(state: EditorState, track: int, key: int) -> tuple[float, float]:
    """Where a key is drawn, in screen pixels (for tests and tools)."""
    ui = ui_for(state)
    fc = state.fcurve(track)
    k = fc.keys[key]
    value = display_values(ui, fc, np.array([k.frame]), np.array([k.value]))[0]
    value = float(display_mapping(state, track).to_display(value))
    return ui.view.point(k.frame, value)


def handle_screen_pos(state: EditorState, track: int, key: int, side: str) -> tuple[float, float]:
    ui = ui_for(state)
    h = np.asarray(state.fcurve(track).handles(), dtype=float)[key, ke.side_index(side)]
    value = float(display_mapping(state, track).to_display(h[1]))
    return ui.view.point(h[0], value)


def visible(view: GraphView, xs: np.ndarray, ys: np.ndarray, pad: float = 8.0) -> np.ndarray:
    return ((xs >= view.x0 - pad) & (xs <= view.x0 + view.width + pad)
            & (ys >= view.y0 - pad) & (ys <= view.y0 + view.height + pad))


def curve_polylines(state: EditorState, track: int) -> list[tuple[list, bool]]:
    """The polylines drawn for a track in the current view: [(points, extrapolated)]."""
    return samples(state, ui_for(state), track)


def samples(state: EditorState, ui: GraphEditorUI, t: int) -> list[tuple[list, bool]]:
    """Polylines of a curve over the visible range: [(points, extrapolated)]."""
    d = track_data(ui, state, t)
    view = ui.view
    m = display_mapping(state, t)
    sig = (view.frame_min, view.frame_max, view.value_min, view.value_max, view.x0, view.y0,
           view.width, view.height, ui.speed, m.offset, m.scale)
    cached = d.samples.get(sig)
    if cached is not None:
        return cached
    frames = _sample_frames(view, d.frames)
    values = d.fc.derivative(frames) if ui.speed else d.fc.evaluate(frames)
    ys = view.value_to_y(m.to_display(np.asarray(values, dtype=float)))
    ys = np.clip(np.nan_to_num(ys, nan=view.y0), view.y0 - 4000, view.y0 + view.height + 4000)
    xs = view.frame_to_x(frames)
    out = []
    for mask, extrapolated in _parts(frames, d.frames):
        if mask.sum() >= 2:
            out.append((np.column_stack([xs[mask], ys[mask]]).tolist(), extrapolated))
    d.samples = {sig: out}  # only the current view is worth keeping
    return out


def _sample_frames(view: GraphView, key_frames: np.ndarray) -> np.ndarray:
    """Evenly spaced frames over the view, plus the keys inside it."""
    n = max(int(view.width / SAMPLE_PX) + 2, 2)
    frames = np.linspace(view.frame_min, view.frame_max, n)
    if len(key_frames):
        inside = key_frames[(key_frames > view.frame_min) & (key_frames < view.frame_max)]
        if len(inside) <= 4 * n:
            # Exact key positions keep corners sharp and the curve on its keys.
            frames = np.union1d(frames, inside)
    return frames


def _parts(frames: np.ndarray, key_frames: np.ndarray) -> tuple:
    """(mask, extrapolated) of the stretches before, between and after the keys."""
    if not len(key_frames):
        return ((np.ones_like(frames, dtype=bool), True),)
    first, last = key_frames[0], key_frames[-1]
    return ((frames <= first, True), ((frames >= first) & (frames <= last), False),
            (frames >= last, True))
