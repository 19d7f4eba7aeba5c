"""Discrete edits of the Graph Editor, each one undo entry.

Interpolation, easing, handle types, extrapolation and cycles, easing
presets, delete, insert, copy and paste. Selections are carried across an
edit by reference (:class:`key_edit.KeyRefs`), since keys may be re-sorted.
"""

from __future__ import annotations

from typing import Any

from app.editor import key_edit as ke
from app.editor.graph_editor.model import display_mapping, ui_for
from app.editor.panel_common import curves_of, editable_handles, editable_keys
from app.editor.state import EditorState


def _edit_keys(state: EditorState, label: str, fn) -> bool:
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


def set_interpolation(state: EditorState, mode: str) -> bool:
    return _edit_keys(state, f"Interpolation {mode}",
                      lambda c, k, h: ke.set_interpolation(c, k | {r[:2] for r in h}, mode))


def set_easing(state: EditorState, easing: str | None = None, **params: float) -> bool:
    label = f"Easing {easing}" if easing else "Easing parameters"
    return _edit_keys(state, label,
                      lambda c, k, h: ke.set_easing(c, k | {r[:2] for r in h}, easing, **params))


def set_handle_type(state: EditorState, kind: str) -> bool:
    return _edit_keys(state, f"Handle type {kind}",
                      lambda c, k, h: ke.set_handle_type(c, k, h, kind))


def selected_tracks(state: EditorState, drawn: list[int]) -> list[int]:
    """Tracks a curve-wide setting applies to: those with selected keys, else the active
    channel, else every drawn unlocked one."""
    tracks = ke.tracks_of(editable_keys(state), editable_handles(state))
    if not tracks and state.selection.active_track is not None:
        tracks = {state.selection.active_track}
    if not tracks:
        tracks = {t for t in drawn if not state.is_locked(t)}
    return sorted(tracks)


def set_extrapolation(state: EditorState, drawn: list[int], mode: str) -> None:
    tracks = selected_tracks(state, drawn)
    if tracks:
        with state.edit(f"Extrapolation {mode}"):
            state.touch(ke.set_extrapolation(curves_of(state), tracks, mode))


def set_cycles(state: EditorState, drawn: list[int], before: str, after: str) -> None:
    tracks = selected_tracks(state, drawn)
    if tracks:
        label = "Clear cycles" if before == after == "none" else "Cycles"
        with state.edit(label):
            state.touch(ke.set_cycles(curves_of(state), tracks, before, after))


def presets() -> tuple[list[Any], Any]:
    """(presets in picker order, apply function); empty when the library is missing."""
    try:
        from spline import presets as library
    except ImportError:
        return [], None
    return list(library.list_presets()), library.apply_preset


def apply_preset(state: EditorState, name: str) -> int:
    """Apply an easing preset to each selected key's outgoing segment; returns how many."""
    _, apply = presets()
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


def delete_selected(state: EditorState) -> int:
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


def _active_channels(state: EditorState, drawn: list[int]) -> list[int]:
    """Where new keys go: the active channel, else the selected ones, else all drawn."""
    active = state.selection.active_track
    if active is not None and active in drawn:
        return [active]
    chosen = ke.selected_channels(state)
    picked = [t for t in drawn if state.doc.tracks[t].target in chosen]
    return picked or list(drawn)


def insert_key_at_mouse(state: EditorState, mx: float, my: float, drawn: list[int]) -> bool:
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


def insert_keys_at_frame(state: EditorState, drawn: list[int]) -> bool:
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


def copy_selected(state: EditorState) -> int:
    n = state.copy_keys()
    if n:
        state.notify(f"Copied {n} key{'s' if n != 1 else ''}")
    return n


def _paste_destination(state: EditorState, targets: list[str]) -> list[int]:
    """Tracks the clipboard goes onto: the picked channels, else the active one; none
    (each key back to its own channel) when several channels were copied and only one
    of them is picked."""
    chosen = ke.selected_channels(state)
    dest = [i for i, name in enumerate(targets) if name in chosen]
    if not dest and state.selection.active_track is not None:
        dest = [state.selection.active_track]
    copied = {c.target for c in state.clipboard}
    if len(dest) == 1 and targets[dest[0]] in copied and len(copied) > 1:
        dest = []
    return [t for t in dest if not state.is_locked(t)]


def paste(state: EditorState) -> int:
    """Ctrl+V: the clipboard at the current frame, onto the selected channels if any."""
    if not state.clipboard:
        state.notify("Nothing to paste")
        return 0
    targets = [t.target for t in state.doc.tracks]
    dest = _paste_destination(state, targets)
    with state.edit("Paste keys"):
        refs = ke.paste_keys(curves_of(state), targets, state.clipboard, state.frame, dest)
        state.touch({t for t, _ in refs.keys})
    keys, _ = refs.resolve(curves_of(state))
    state.selection.keys, state.selection.handles = keys, set()
    return len(keys)
