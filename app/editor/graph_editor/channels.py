"""Channels: which tracks the Graph Editor shows, how they are named, the channel list.

Each row of the list shows a colour swatch, show / hide and lock toggles and
the channel's name; clicking the name makes the channel active (Shift adds it
to the picked channels, where pasted and inserted keys go).
"""

from __future__ import annotations

from imgui_bundle import imgui

from app.editor import key_edit as ke
from app.editor.channel_colors import channel_colors
from app.editor.graph_editor.widgets import draw_eye, draw_lock, icon_toggle, tip
from app.editor.playback import rgba
from app.editor.state import EditorState
from app.vocabulary import parse_target

CHANNEL_WIDTH = 200.0


def object_of(target: str) -> str:
    return parse_target(target)[0]


def shown_tracks(state: EditorState) -> list[int]:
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
        obj, bone, _ = parse_target(track.target)
        if obj not in sel.objects:
            continue
        if bone is not None and obj in bones_of and bone not in bones_of[obj]:
            continue
        out.append(i)
    return out


def drawn_tracks(state: EditorState) -> list[int]:
    """The shown tracks whose curves are not hidden: what the canvas draws and picks."""
    return [t for t in shown_tracks(state) if state.is_visible(t)]


def channel_label(target: str) -> str:
    _, bone, prop = parse_target(target)
    return f"{bone} / {prop}" if bone is not None else prop


def select_channel(state: EditorState, t: int, extend: bool = False) -> None:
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


def pick_channels(state: EditorState, tracks, extend: bool = False) -> None:
    """Channels of the keys just selected become the picked channels (as in Blender)."""
    chosen = ke.selected_channels(state)
    if not extend:
        chosen.clear()
    chosen.update(state.doc.tracks[t].target for t in tracks if 0 <= t < len(state.doc.tracks))


def channel_list(state: EditorState, shown: list[int], height: float) -> None:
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


def _channel_row(state: EditorState, t: int, target: str, color: tuple, selected: bool) -> None:
    dl = imgui.get_window_draw_list()
    visible = state.channel_visible.get(target, True)
    locked = state.channel_locked.get(target, False)
    pos = imgui.get_cursor_screen_pos()
    h = imgui.get_frame_height()
    # Colour swatch.
    dl.add_rect_filled((pos.x + 2, pos.y + 4), (pos.x + 8, pos.y + h - 4),
                       rgba(*color, 1.0 if visible else 0.35), 2.0)
    imgui.set_cursor_screen_pos((pos.x + 12, pos.y))
    if icon_toggle("##vis", visible, draw_eye, h):
        state.channel_visible[target] = not visible
    state.record_item(f"graph:visible:{target}")
    tip("Show / hide this curve")
    imgui.same_line(0, 2)
    if icon_toggle("##lock", locked, draw_lock, h):
        state.channel_locked[target] = not locked
    state.record_item(f"graph:lock:{target}")
    tip("Lock: the curve is shown but cannot be edited")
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
