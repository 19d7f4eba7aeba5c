"""Document edits shared by the panels (insert/delete keys, rename, parent, delete).

Each function is one undoable edit: it runs inside ``state.edit(label)`` (so
inside a drag it merges into the drag's entry) and ends with ``state.touch``.
Names are checked here, because the document refuses invalid text on save.
"""

from __future__ import annotations

from typing import Any

from app.editor import key_edit
from app.editor.state import EditorState
from app.vocabulary import TRANSFORM_PROPERTIES


def new_document():
    from app.document import new_document as starter

    return starter()


def split_target(target: str) -> tuple[str, str | None, str]:
    """``"obj/prop"`` → (obj, None, prop); ``"arm/bone/prop"`` → (arm, bone, prop)."""
    from app.document import parse_target

    return parse_target(target)




def transform_targets(state: EditorState) -> list[str]:
    """Transform targets of the selection: selected bones, else selected objects."""
    sel = state.selection
    targets: list[str] = []
    for arm, bone in sorted(sel.bones):
        targets.extend(f"{arm}/{bone}/{p}" for p in ("rotation", "location.x", "location.y"))
    bone_owners = {arm for arm, _ in sel.bones}
    for name in sorted(sel.objects - bone_owners):
        targets.extend(f"{name}/{p}" for p in TRANSFORM_PROPERTIES)
    return targets


# ---------------------------------------------------------------------------
# Values and keys
# ---------------------------------------------------------------------------

def current_value(state: EditorState, target: str) -> float:
    """The value of ``target`` at the current frame (animated or static)."""
    values = state.pose.values
    if target in values:
        return float(values[target])
    return float(state.doc.static_value(target))


def _set_static(doc, target: str, value: float) -> None:
    obj_name, bone, prop = split_target(target)
    obj = doc.object(obj_name)
    props = obj.bone(bone).props if bone is not None else obj.props
    props[prop] = float(value)


def insert_key(state: EditorState, target: str, frame: float | None = None,
               value: float | None = None) -> tuple[int, int]:
    """Insert (or replace) a key on ``target``; creates the track if needed.

    Returns (track index, key index) of the key.
    """
    from app.document import Track

    frame = state.frame if frame is None else float(frame)
    value = current_value(state, target) if value is None else float(value)
    with state.edit(f"Insert key {target}"):
        index = state.track_index(target)
        if index is None:
            track = Track.from_dict({"target": target, "keys": [{"frame": frame,
                                                                  "value": value}]})
            state.doc.tracks.append(track)
            index = len(state.doc.tracks) - 1
        else:
            # one insert for every panel: an existing key keeps its settings and its
            # handles move with the new value, as Blender's Insert Keyframe does
            key_edit.insert_key(state.fcurve(index), frame, value)
        state.touch([index])
    key = key_edit.find_key(state.fcurve(index), frame)
    return index, key if key is not None else 0


def delete_key(state: EditorState, target: str, frame: float | None = None) -> bool:
    """Delete the key of ``target`` at ``frame`` (default: current); the track goes with
    its last key, leaving the value it had as the static value."""
    frame = state.frame if frame is None else float(frame)
    index = state.track_index(target)
    if index is None:
        return False
    fc = state.fcurve(index)
    k = key_edit.find_key(fc, frame)
    if k is None:
        return False
    with state.edit(f"Delete key {target}"):
        if len(fc.keys) == 1:
            _set_static(state.doc, target, fc.keys[0].value)
            delete_tracks(state, [index])
        else:
            del fc.keys[k]
            state.selection.keys = {(t, i - (i > k)) for t, i in state.selection.keys
                                    if not (t == index and i == k)}
            state.selection.handles.clear()
            state.touch([index])
    return True


def set_value(state: EditorState, target: str, value: float,
              create_key: bool | None = None) -> bool:
    """Set a property as the user sees it at the current frame.

    A static property changes its static value (or gets its first key when
    auto-key is on). An animated property changes its key at the current
    frame; where there is none, a key is inserted when ``create_key`` (default:
    auto-key) allows it. Returns False when nothing could change.
    """
    index = state.track_index(target)
    if index is None:
        with state.edit(f"Set {target}"):
            if state.auto_key:
                insert_key(state, target, value=value)
            else:
                _set_static(state.doc, target, value)
                state.touch([])
        return True
    create = state.auto_key if create_key is None else create_key
    if not create and key_edit.find_key(state.fcurve(index), state.frame) is None:
        return False
    insert_key(state, target, value=value)
    return True


def set_values(state: EditorState, values: dict[str, float], label: str,
               create_key: bool | None = None) -> bool:
    """Several properties at once (a viewport drag moves x and y together)."""
    changed = True
    with state.edit(label):
        for target, value in values.items():
            changed = set_value(state, target, value, create_key) and changed
    return changed


def delete_tracks(state: EditorState, indices) -> None:
    """Remove tracks; selection indices above them shift down."""
    doomed = sorted(set(indices), reverse=True)
    if not doomed:
        return
    with state.edit("Delete track"):
        for i in doomed:
            del state.doc.tracks[i]
        state.selection.keys = {(_shift(t, doomed), k) for t, k in state.selection.keys
                                if t not in doomed}
        state.selection.handles = {(_shift(t, doomed), k, s)
                                   for t, k, s in state.selection.handles if t not in doomed}
        at = state.selection.active_track
        state.selection.active_track = None if at is None or at in doomed else _shift(at, doomed)
        state.touch([])


def _shift(index: int, removed: list[int]) -> int:
    return index - sum(1 for r in removed if r < index)


# ---------------------------------------------------------------------------
# Names, parents, deletion (the Outliner)
# ---------------------------------------------------------------------------

class EditRefused(ValueError):
    """An edit that would make the document invalid; the message says why."""


def check_name(name: str) -> str:
    name = name.strip()
    if not name:
        raise EditRefused("a name cannot be empty")
    if "/" in name:
        raise EditRefused("a name cannot contain '/'")
    return name


def _retarget(state: EditorState, old_prefix: str, new_prefix: str) -> None:
    for track in state.doc.tracks:
        if track.target.startswith(old_prefix):
            track.target = new_prefix + track.target[len(old_prefix):]
    for table in (state.channel_visible, state.channel_locked):
        for key in [k for k in table if k.startswith(old_prefix)]:
            table[new_prefix + key[len(old_prefix):]] = table.pop(key)


def rename_object(state: EditorState, old: str, new: str) -> None:
    new = check_name(new)
    if new == old:
        return
    doc = state.doc
    if any(o.name == new for o in doc.objects):
        raise EditRefused(f"an object called {new!r} exists already")
    with state.edit(f"Rename {old} to {new}"):
        doc.object(old).name = new
        for obj in doc.objects:
            if obj.parent == old:
                obj.parent = new
            if obj.skin is not None and obj.skin.armature == old:
                obj.skin.armature = new
        _rename_ik_refs(doc.objects, "object", old, new)
        _retarget(state, old + "/", new + "/")
        sel = state.selection
        if old in sel.objects:
            sel.objects.discard(old)
            sel.objects.add(new)
        if sel.active_object == old:
            sel.active_object = new
        sel.bones = {(new if a == old else a, b) for a, b in sel.bones}
        if sel.active_bone is not None and sel.active_bone[0] == old:
            sel.active_bone = (new, sel.active_bone[1])
        state.touch([], geometry=True)


def rename_bone(state: EditorState, armature: str, old: str, new: str) -> None:
    new = check_name(new)
    if new == old:
        return
    arm = state.doc.object(armature)
    if any(b.name == new for b in arm.bones):
        raise EditRefused(f"{armature} has a bone called {new!r} already")
    with state.edit(f"Rename bone {old} to {new}"):
        arm.bone(old).name = new
        for bone in arm.bones:
            if bone.parent == old:
                bone.parent = new
        _rename_ik_refs([arm], "bone", old, new)  # bone targets name bones of the same armature
        _retarget(state, f"{armature}/{old}/", f"{armature}/{new}/")
        sel = state.selection
        sel.bones = {(a, new if (a, b) == (armature, old) else b) for a, b in sel.bones}
        if sel.active_bone == (armature, old):
            sel.active_bone = (armature, new)
        state.touch([], geometry=True)


def _rename_ik_refs(armatures, kind: str, old: str, new: str) -> None:
    """IK targets and poles of ``kind`` ("object" / "bone") that name ``old`` name ``new``."""
    for arm in armatures:
        for bone in arm.bones:
            ik = bone.ik
            if ik is None:
                continue
            for ref in (ik.target, ik.pole):
                if ref is not None and ref.kind == kind and ref.name == old:
                    ref.name = new


def rename_path(state: EditorState, old: str, new: str) -> None:
    new = check_name(new)
    if new == old:
        return
    if any(p.name == new for p in state.doc.paths):
        raise EditRefused(f"a path called {new!r} exists already")
    with state.edit(f"Rename path {old} to {new}"):
        state.doc.path(old).name = new
        for obj in state.doc.objects:
            if obj.follow_path is not None and obj.follow_path.path == old:
                obj.follow_path.path = new
        state.selection.paths = {(new if p == old else p, i) for p, i in state.selection.paths}
        state.touch([], geometry=True)


def ancestors(doc, name: str | None) -> list[str]:
    out: list[str] = []
    while name is not None and name not in out:
        out.append(name)
        name = doc.object(name).parent
    return out


def set_parent(state: EditorState, child: str, parent: str | None) -> None:
    doc = state.doc
    if parent is not None and child in ancestors(doc, parent):
        raise EditRefused(f"{parent!r} is {child!r} itself or one of its children")
    obj = doc.object(child)
    if obj.parent == parent:
        return
    with state.edit(f"Parent {child} to {parent or 'nothing'}"):
        obj.parent = parent
        state.touch([])


def delete_object(state: EditorState, name: str) -> None:
    """Delete an object with its tracks; children move to its parent, skins unbind."""
    doc = state.doc
    obj = doc.object(name)
    with state.edit(f"Delete {name}"):
        prefix = name + "/"
        delete_tracks(state, [i for i, t in enumerate(doc.tracks)
                              if t.target.startswith(prefix)])
        for other in doc.objects:
            if other.parent == name:
                other.parent = obj.parent
            if other.skin is not None and other.skin.armature == name:
                other.skin = None
        doc.objects.remove(obj)
        sel = state.selection
        sel.objects.discard(name)
        sel.bones = {b for b in sel.bones if b[0] != name}
        if sel.active_object == name:
            sel.active_object = None
        if sel.active_bone is not None and sel.active_bone[0] == name:
            sel.active_bone = None
        state.touch([], geometry=True)


def delete_path(state: EditorState, name: str) -> None:
    with state.edit(f"Delete path {name}"):
        state.doc.paths.remove(state.doc.path(name))
        for obj in state.doc.objects:
            if obj.follow_path is not None and obj.follow_path.path == name:
                obj.follow_path = None
        state.selection.paths = {p for p in state.selection.paths if p[0] != name}
        state.touch([], geometry=True)


def set_attribute(state: EditorState, owner: Any, attribute: str, value: Any,
                  label: str) -> None:
    """A plain (non-animatable) field: fps, radius, colour, joint type..."""
    if getattr(owner, attribute) == value:
        return
    with state.edit(label):
        setattr(owner, attribute, value)
        state.touch([], geometry=True)
