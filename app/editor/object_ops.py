"""Operations on the selected objects: duplicate, delete, parent keeping the world
transform, clear parent, draw order, follow path. Each is one undoable edit; a refusal
raises :class:`~app.editor.edits.EditRefused` with the status-bar line.
"""

from __future__ import annotations

import math

import numpy as np

from app.editor import edits as commands
from app.editor.add_objects import object_name
from app.editor.edits import EditRefused
from app.editor.state import EditorState
from app.vocabulary import parse_target


def selected_objects(state: EditorState) -> list[str]:
    """The selected objects in document order (the active one last)."""
    names = {o.name for o in state.doc.objects}
    chosen = [o.name for o in state.doc.objects if o.name in state.selection.objects
              and o.name in names]
    active = state.selection.active_object
    if active in chosen:
        chosen.remove(active)
        chosen.append(active)
    return chosen


def delete_selected(state: EditorState) -> list[str]:
    names = selected_objects(state)
    if not names:
        raise EditRefused("Select objects to delete them")
    with state.edit(f"Delete {names[0]}" if len(names) == 1 else f"Delete {len(names)} objects"):
        for name in names:
            commands.delete_object(state, name)
    return names


def duplicate_selected(state: EditorState) -> list[str]:
    """Copies of the selected objects with their tracks (a copy of a selected parent
    carries the copies of its selected children); the copies become the selection."""
    from app.document import SceneObject, Track

    names = selected_objects(state)
    if not names:
        raise EditRefused("Select objects to duplicate them")
    doc = state.doc
    copies: dict[str, str] = {}
    with state.edit(f"Duplicate {names[0]}" if len(names) == 1 else
                    f"Duplicate {len(names)} objects"):
        for name in names:
            data = doc.object(name).to_dict()
            new = object_name(state, name)
            copies[name] = new
            data["name"] = new
            doc.objects.append(SceneObject.from_dict(data))
        for new in copies.values():
            clone = doc.object(new)
            if clone.parent in copies:
                clone.parent = copies[clone.parent]
        for track in list(doc.tracks):
            owner, bone, prop = parse_target(track.target)
            if owner in copies:
                target = "/".join(p for p in (copies[owner], bone, prop) if p is not None)
                doc.tracks.append(Track.from_dict({**track.to_dict(), "target": target}))
        state.touch(None, geometry=True)
    sel = state.selection
    sel.clear_scene()
    for new in copies.values():
        sel.objects.add(new)
    sel.active_object = copies[names[-1]]
    return list(copies.values())


# ---------------------------------------------------------------------------
# Parents, keeping what the user sees
# ---------------------------------------------------------------------------

def _similarity(m: np.ndarray) -> tuple[np.ndarray, float, float]:
    """A 3×3 transform as (translation, angle in degrees, uniform scale)."""
    a = m[:2, :2]
    scale = math.sqrt(abs(a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0]))
    return m[:2, 2], math.degrees(math.atan2(a[1, 0], a[0, 0])), scale


def reexpress(state: EditorState, name: str, change: np.ndarray) -> None:
    """Put ``change`` (old parent space → new parent space, a similarity) into the
    object's transform: its static values and every key of its transform tracks, so
    it stays where it is on screen at every frame the parents agree on."""
    doc = state.doc
    obj = doc.object(name)
    lin = change[:2, :2]
    _t, turn, scale = _similarity(change)
    tx = state.track_index(f"{name}/location.x")
    ty = state.track_index(f"{name}/location.y")
    if tx is None and ty is None:
        loc = lin @ [obj.props["location.x"], obj.props["location.y"]] + change[:2, 2]
        obj.props["location.x"], obj.props["location.y"] = float(loc[0]), float(loc[1])
    else:
        fx = state.fcurve(tx) if tx is not None else None
        fy = state.fcurve(ty) if ty is not None else None
        frames = sorted({k.frame for f in (fx, fy) if f is not None for k in f.keys})
        xs = fx.evaluate(np.asarray(frames)) if fx is not None else \
            np.full(len(frames), obj.props["location.x"])
        ys = fy.evaluate(np.asarray(frames)) if fy is not None else \
            np.full(len(frames), obj.props["location.y"])
        new = (lin @ np.stack([xs, ys]) + change[:2, 2, None]).T
        for track, column, prop in ((tx, 0, "location.x"), (ty, 1, "location.y")):
            if track is None:
                obj.props[prop] = float(new[0, column])
                continue
            by_frame = {f: v[column] for f, v in zip(frames, new, strict=True)}
            for key in state.fcurve(track).keys:
                _shift_key(key, float(by_frame[key.frame]))
    _adjust(state, obj, "rotation", lambda v: v + turn)
    for prop in ("scale.x", "scale.y"):
        _adjust(state, obj, prop, lambda v: v * scale)


def _adjust(state: EditorState, obj, prop: str, fn) -> None:
    index = state.track_index(f"{obj.name}/{prop}")
    if index is None:
        obj.props[prop] = float(fn(obj.props[prop]))
        return
    for key in state.fcurve(index).keys:
        _shift_key(key, float(fn(key.value)))


def _shift_key(key, value: float) -> None:
    """Give a key a new value, its handles moving with it."""
    dv = value - key.value
    key.value = value
    for side in ("handle_left", "handle_right"):
        h = getattr(key, side)
        if h is not None:
            setattr(key, side, (h[0], h[1] + dv))


def _parent_world(state: EditorState, parent: str | None) -> np.ndarray:
    return np.eye(3) if parent is None else state.pose.world[parent]


def set_parent_keep(state: EditorState, children, parent: str | None) -> None:
    """Ctrl+P / Alt+P: parent ``children`` to ``parent`` (None: clear) keeping their
    world transform at the current frame."""
    doc = state.doc
    for child in children:
        if parent is not None and child in commands.ancestors(doc, parent):
            raise EditRefused(f"Cannot parent {child} to {parent}: {parent} is {child} "
                              "itself or one of its children")
        if doc.object(child).skin is not None:
            raise EditRefused(f"{child} is skinned: its armature places it, not a parent")
    label = f"Parent to {parent}" if parent else "Clear parent"
    with state.edit(label):
        for child in children:
            obj = doc.object(child)
            if obj.parent == parent:
                continue
            old = _parent_world(state, obj.parent)
            new = _parent_world(state, parent)
            change = np.linalg.solve(new, old)
            reexpress(state, child, change)
            obj.parent = parent
        state.touch(None, geometry=True)


def parent_selected(state: EditorState) -> str:
    names = selected_objects(state)
    if len(names) < 2:
        raise EditRefused("Ctrl+P: select the children, then the parent last (Shift+click)")
    parent = names[-1]
    set_parent_keep(state, names[:-1], parent)
    return parent


def clear_parent_selected(state: EditorState) -> list[str]:
    names = [n for n in selected_objects(state) if state.doc.object(n).parent is not None]
    if not names:
        raise EditRefused("Alt+P: none of the selected objects has a parent")
    set_parent_keep(state, names, None)
    return names


# ---------------------------------------------------------------------------
# Draw order
# ---------------------------------------------------------------------------

def move_in_draw_order(state: EditorState, name: str, step: int) -> bool:
    """One place up (``step`` 1, drawn later) or down (-1) in the draw order; False when
    it is at that end already. Equal ``z`` is list order, so neighbours with the same z
    swap places in the list; otherwise they swap their z values."""
    doc = state.doc
    order = doc.draw_order()
    i = next(k for k, o in enumerate(order) if o.name == name)
    j = i + step
    if not 0 <= j < len(order):
        return False
    a, b = order[i], order[j]
    with state.edit(f"Draw {name} {'higher' if step > 0 else 'lower'}"):
        if a.z == b.z:
            ia, ib = doc.objects.index(a), doc.objects.index(b)
            doc.objects[ia], doc.objects[ib] = b, a
        else:
            a.z, b.z = b.z, a.z
        state.touch([], geometry=True)
    return True
