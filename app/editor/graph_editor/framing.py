"""Home / F: fit the view to all keys or to the selected ones, with their handles.

In the normalized view and the speed graph the bounds are taken in display
units (the scaled values, or the range of d value / d frame between the keys).
"""

from __future__ import annotations

import numpy as np

from app.editor import key_edit as ke
from app.editor.graph_editor.model import (
    GraphEditorUI,
    display_mapping,
    track_data,
    update_mappings,
)
from app.editor.panel_common import curves_of
from app.editor.state import EditorState


def frame(state: EditorState, ui: GraphEditorUI, tracks: list[int], selected: bool) -> None:
    """Fit all keys (or the selected ones) with their handles."""
    keys = None
    ui.user_view = selected
    if selected:
        keys = {(t, k) for t, k in state.selection.keys if t in tracks}
        keys |= {(t, k) for t, k, _ in state.selection.handles if t in tracks}
        if not keys:
            return
    if ui.speed or ui.normalized:
        b = display_bounds(state, ui, tracks, keys)
    else:
        b = ke.bounds(curves_of(state), tracks, keys)
    if b is None:
        doc = state.doc
        b = (float(doc.frame_start), float(doc.frame_end), -1.0, 1.0)
    ui.view.fit(*b, margin_px=36.0)


def display_bounds(state: EditorState, ui: GraphEditorUI, tracks: list[int], keys) -> tuple | None:
    """Bounds in display units: normalized values or the speed graph's range."""
    update_mappings(ui, state, tracks)
    lo_f, hi_f, lo_v, hi_v = np.inf, -np.inf, np.inf, -np.inf
    for t in tracks:
        d = track_data(ui, state, t)
        idx = _framed_keys(len(d.frames), t, keys)
        if not len(idx):
            continue
        if ui.speed:
            probe = np.linspace(d.frames[idx].min(), d.frames[idx].max(), 128)
            vals = np.asarray(d.fc.derivative(probe), dtype=float)
        else:
            vals = np.concatenate([d.values[idx], d.handles[idx][..., 1][d.shown[idx]]])
        vals = display_mapping(state, t).to_display(vals[np.isfinite(vals)])
        lo_f, hi_f = min(lo_f, d.frames[idx].min()), max(hi_f, d.frames[idx].max())
        if len(vals):
            lo_v, hi_v = min(lo_v, vals.min()), max(hi_v, vals.max())
    if not np.isfinite(lo_f) or not np.isfinite(lo_v):
        return None
    return float(lo_f), float(hi_f), float(lo_v), float(hi_v)


def _framed_keys(n: int, t: int, keys) -> np.ndarray:
    """Indices of a track's keys to fit: all of them, or those in ``keys``."""
    if keys is None:
        return np.arange(n)
    return np.array(sorted(k for tt, k in keys if tt == t and k < n), int)
