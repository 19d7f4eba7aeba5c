"""Pose copy / paste / paste flipped in the Viewport (Blender's Ctrl+C, Ctrl+V,
Ctrl+Shift+V): the selected bones' (else objects') transform values at the current frame
are copied; pasting keys them at the current frame, one undo step; pasting flipped keys
the mirrored pose (:func:`app.flip_names.flip_pose`: ``.L`` / ``.R``, ``_l`` / ``_r``,
``left`` / ``right`` swap, ``location.x`` and ``rotation`` are negated). Targets the
document does not have (a flipped name without a partner object) are skipped and said.
"""

from __future__ import annotations

from imgui_bundle import imgui

from app.editor import edits
from app.editor import panel_common as pc
from app.editor.state import EditorState
from app.vocabulary import parse_target

_clipboard = pc.PerEditor(dict)


def copy_pose(state: EditorState) -> int:
    """Copy the selection's transform values; returns how many."""
    values = {t: edits.current_value(state, t) for t in edits.transform_targets(state)}
    if not values:
        state.notify("Copy pose: select objects or bones first")
        return 0
    clip = _clipboard(state)
    clip.clear()
    clip.update(values)
    state.notify(f"Copied the pose of {len(values)} channel(s)")
    return len(values)


def _exists(state: EditorState, target: str) -> bool:
    obj, bone, _ = parse_target(target)
    try:
        o = state.doc.object(obj)
    except KeyError:
        return False
    return bone is None or any(b.name == bone for b in (o.bones or ()))


def paste_pose(state: EditorState, flipped: bool = False) -> int:
    """Key the copied pose (mirrored if ``flipped``) at the current frame; one undo step.
    Returns how many keys were set."""
    from app.flip_names import flip_pose

    clip = dict(_clipboard(state))
    if not clip:
        state.notify("Paste pose: copy a pose first (Ctrl+C in the Viewport)")
        return 0
    pose = flip_pose(clip) if flipped else clip
    present = {t: v for t, v in pose.items() if _exists(state, t)}
    skipped = len(pose) - len(present)
    if present:
        with state.edit("Paste flipped pose" if flipped else "Paste pose"):
            for target, value in present.items():
                edits.insert_key(state, target, value=value)
    note = f"Pasted {len(present)} key(s) at frame {state.frame:g}"
    if skipped:
        note += f"; {skipped} channel(s) have no counterpart here and were skipped"
    state.notify(note)
    return len(present)


def shortcuts(state: EditorState) -> bool:
    """Ctrl+C / Ctrl+V / Ctrl+Shift+V over the Viewport; True when one was pressed."""
    io = imgui.get_io()
    if not io.key_ctrl or io.key_alt:
        return False
    if pc.pressed(imgui.Key.c) and not io.key_shift:
        copy_pose(state)
    elif pc.pressed(imgui.Key.v):
        paste_pose(state, flipped=io.key_shift)
    else:
        return False
    return True
