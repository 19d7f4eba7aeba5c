"""What the Graph Editor keeps per editor: its view, flags and cached track arrays.

The arrays of a track (key frames and values, handles, handle types) are read
from the document once per revision; a drag re-reads only the dragged tracks
(see :func:`touched`). Normalization factors are frozen while keys move so the
view does not swim under the mouse.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field
from operator import attrgetter
from typing import Any

import numpy as np

from app.editor import key_edit as ke
from app.editor import panel_common as pc
from app.editor.graph_view import GraphView, ValueMapping
from app.editor.state import EditorState

# Index of each handle type in the drawing palette (and in TrackData.types).
HANDLE_TYPE_ORDER = ke.HANDLE_TYPES


@dataclass
class TrackData:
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
    data: dict[int, TrackData] = field(default_factory=dict)
    mappings: dict[int, ValueMapping] = field(default_factory=dict)
    frozen_mappings: bool = False
    preset_error: str | None = None
    pivot: str = "median"  # S scales about "median" (of the selected keys) or "cursor"
    cursor_value: float = 0.0  # the 2-D cursor's value (its frame is the current frame)


ui_for = pc.PerEditor(GraphEditorUI)


def view_for(state: EditorState) -> GraphView:
    """The Graph Editor's view transform (tests map keys to pixels with it)."""
    return ui_for(state).view


def display_mapping(state: EditorState, track: int) -> ValueMapping:
    """How a track's values are shown (normalized view, speed graph)."""
    ui = ui_for(state)
    if not ui.normalized:
        return ValueMapping()
    return ui.mappings.get(track) or ValueMapping()


def display_values(ui: GraphEditorUI, fc: Any, frames: np.ndarray, values: np.ndarray):
    """Key values in the current mode (the speed graph shows d value / d frame)."""
    if ui.speed:
        return np.asarray(fc.derivative(frames), dtype=float)
    return values


def track_data(ui: GraphEditorUI, state: EditorState, t: int) -> TrackData:
    fc = state.fcurve(t)
    d = ui.data.get(t)
    if d is not None and d.fc is fc and d.revision >= state.curve_revision(fc):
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
    d = TrackData(fc, frames, values, handles, ke.handle_shown(fc), types, state.revision)
    ui.data[t] = d
    return d


def touched(ui: GraphEditorUI, state: EditorState, tracks: set[int]) -> None:
    """After our own ``state.touch(tracks)``: other tracks' caches are still right."""
    for t, d in ui.data.items():
        if t not in tracks and d.revision == state.revision - 1:
            d.revision = state.revision


def update_mappings(ui: GraphEditorUI, state: EditorState, tracks: list[int]) -> None:
    """Normalization factors, frozen while dragging so the view does not swim."""
    if ui.frozen_mappings:
        return
    ui.mappings = {}
    for t in tracks:
        d = track_data(ui, state, t)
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
