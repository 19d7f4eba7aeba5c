"""Moving keys and handles: a drag, G (the mouse moves without a button) or Shift+D.

The whole move is one undo entry (``state.begin_drag`` / ``end_drag``); Esc or
a right click puts everything back. Keys snap to whole frames and onto the
frames of keys that stay put, unless Ctrl inverts the Snap toggle.
"""

from __future__ import annotations

import numpy as np
from imgui_bundle import imgui

from app.editor import key_edit as ke
from app.editor import panel_common as pc
from app.editor.graph_editor.model import GraphEditorUI, display_mapping, touched, ui_for
from app.editor.panel_common import curves_of, editable_handles, editable_keys
from app.editor.state import EditorState

SNAP_REACH_PX = 6.0


def begin_move(state: EditorState, drawn: list[int], mouse: tuple[float, float]) -> bool:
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


def _start_move(state: EditorState, ui: GraphEditorUI, drag: ke.KeyDrag, mouse: tuple[float, float]
                ) -> None:
    # Normalization factors hold still while the keys move, so the view does not swim.
    ui.frozen_mappings = True
    touched(ui, state, pc.start_move(state, ui, drag, mouse))


def apply_move(state: EditorState, ui: GraphEditorUI, mx: float, my: float, ctrl: bool) -> None:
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
        touched(ui, state, tracks)


def move_to(state: EditorState, mx: float, my: float, ctrl: bool = False) -> None:
    """Place the move in progress as if the mouse were at (mx, my)."""
    ui = ui_for(state)
    if ui.drag is not None:
        apply_move(state, ui, mx, my, ctrl)


def finish_move(state: EditorState) -> None:
    ui = ui_for(state)
    if pc.end_move(state, ui, cancel=False):
        ui.frozen_mappings = False


def cancel_move(state: EditorState) -> None:
    """Esc / right click: everything goes back (types of converted handles too)."""
    ui = ui_for(state)
    if pc.end_move(state, ui, cancel=True):
        ui.frozen_mappings = False


def grab_frame(state: EditorState, ui: GraphEditorUI, mx: float, my: float) -> None:
    """One UI frame of a G move: follow the mouse, confirm or cancel."""
    ctrl = imgui.get_io().key_ctrl
    pc.follow_grab(lambda: apply_move(state, ui, mx, my, ctrl),
                   lambda: finish_move(state), lambda: cancel_move(state))


def duplicate_selected(state: EditorState, drawn: list[int]) -> bool:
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
