"""The animator's timing tools in the Graph Editor: R (key type), S (scale about the
median or the 2-D cursor) and the modal operators' share of the canvas."""

from __future__ import annotations

from app.editor import modal_ops, time_scale
from app.editor.graph_editor.model import ui_for
from app.editor.panel_common import editable_keys
from app.editor.state import EditorState

PANEL = "graph"  # the name modal operators know this panel by
PIVOTS = ("median", "cursor")
PIVOT_LABELS = {"median": "Median Point", "cursor": "2D Cursor"}


def pivot_point(state: EditorState, keys) -> tuple[float, float]:
    """Where S scales about: the keys' median point, or the 2-D cursor (current frame,
    cursor value)."""
    ui = ui_for(state)
    if ui.pivot == "cursor":
        return float(state.frame), float(ui.cursor_value)
    return time_scale.median_pivot(state, keys)


def begin_scale(state: EditorState, mouse: tuple[float, float]) -> bool:
    """S: scale the selected keys (frames and values; handles scale with them)."""
    keys = editable_keys(state)
    ui = ui_for(state)
    if not keys or ui.speed:
        return False
    view = ui.view
    op = time_scale.ScaleKeys(state, keys, pivot_point(state, keys), "both",
                              lambda f, v: view.point(f, v), mouse, snap_frames=ui.snap)
    ui.frozen_mappings = True
    modal_ops.start(state, PANEL, op, mouse)
    return True


def step(state: EditorState) -> bool:
    """One frame of a modal operator running in the Graph Editor (True: it took the input)."""
    running = modal_ops.step(state, PANEL)
    if modal_ops.active(state, PANEL) is None:
        ui_for(state).frozen_mappings = False
    return running
