"""The Graph Editor panel: f-curves as value against frame, edited directly.

``draw(state)`` runs inside the "Graph Editor" window. Left: the channel
list (show / hide / lock, pick the active channel). Right: the canvas with a
frame ruler (scrubs), the grid, every visible curve in its channel's colour
(extrapolation and cycles dimmed), handles and keys. Mouse and keys follow
Blender (see ``app/editor/shortcuts.py``); every change goes through
``state.edit`` or ``state.begin_drag``/``end_drag`` so it can be undone.

One job per module, imports in one direction (each only from those above it)::

    model        per-editor state, cached track arrays, normalization
    widgets      tooltips, the channel row's icons
    geometry     keys, handles and curve polylines in screen pixels
    channels     which tracks are shown, their names, the channel list
    picking      what is under the mouse; click, box and curve selection
    framing      Home / F: fit the view
    moving       drag, G and Shift+D moves
    timing       S (scale about the median / 2-D cursor), the modal operators' share
    operations   discrete edits (interpolation, easing, handles, insert, paste...)
    menus        the context menu and the T / Ctrl+E / V / Shift+E pop-ups
    interaction  mouse and keys on the canvas
    drawing      the canvas
    panel        the window's layout: toolbar, channel list, canvas

This package re-exports the names the rest of the editor and the tests use.
"""

from app.editor.graph_editor.channels import (
    CHANNEL_WIDTH,
    channel_label,
    drawn_tracks,
    object_of,
    pick_channels,
    select_channel,
    shown_tracks,
)
from app.editor.graph_editor.drawing import HANDLE_COLORS, HANDLE_RADIUS, KEY_RADIUS
from app.editor.graph_editor.framing import frame
from app.editor.graph_editor.geometry import (
    SAMPLE_PX,
    curve_polylines,
    handle_screen_pos,
    key_screen_pos,
)
from app.editor.graph_editor.menus import (
    menu_easing,
    menu_extrapolation,
    menu_handles,
    menu_interpolation,
    menu_presets,
)
from app.editor.graph_editor.model import (
    HANDLE_TYPE_ORDER,
    GraphEditorUI,
    display_mapping,
    ui_for,
    view_for,
)
from app.editor.graph_editor.moving import (
    SNAP_REACH_PX,
    begin_move,
    cancel_move,
    duplicate_selected,
    finish_move,
    move_to,
)
from app.editor.graph_editor.operations import (
    apply_preset,
    copy_selected,
    delete_selected,
    insert_key_at_mouse,
    insert_keys_at_frame,
    paste,
    set_cycles,
    set_easing,
    set_extrapolation,
    set_handle_type,
    set_interpolation,
)
from app.editor.graph_editor.panel import draw
from app.editor.graph_editor.picking import (
    ACTIVE_HANDLES_LIMIT,
    ALL_HANDLES_LIMIT,
    PICK_RADIUS,
    click_select,
    curve_at,
    pick,
    select_all,
    select_box,
    select_curve,
)

__all__ = [
    "ACTIVE_HANDLES_LIMIT", "ALL_HANDLES_LIMIT", "CHANNEL_WIDTH", "HANDLE_COLORS",
    "HANDLE_RADIUS", "HANDLE_TYPE_ORDER", "KEY_RADIUS", "PICK_RADIUS", "SAMPLE_PX",
    "SNAP_REACH_PX", "GraphEditorUI", "apply_preset", "begin_move", "cancel_move",
    "channel_label", "click_select", "copy_selected", "curve_at", "curve_polylines",
    "delete_selected", "display_mapping", "draw", "drawn_tracks", "duplicate_selected",
    "finish_move", "frame", "handle_screen_pos", "insert_key_at_mouse",
    "insert_keys_at_frame", "key_screen_pos", "menu_easing", "menu_extrapolation",
    "menu_handles", "menu_interpolation", "menu_presets", "move_to", "object_of", "paste",
    "pick", "pick_channels", "select_all", "select_box", "select_channel", "select_curve",
    "set_cycles", "set_easing", "set_extrapolation", "set_handle_type",
    "set_interpolation", "shown_tracks", "ui_for", "view_for",
]
