"""Armature edit mode (Tab on an armature): the rest skeleton, edited as Blender's and
Spine's edit modes do.

Click-drag on empty space adds a bone from the press to the release (a child of
the selected bone, as Spine's create tool, else a root); E extrudes a child from
the selected bone's tail that follows the mouse until a click; dragging a head
or tail dot moves that end (children attached at a moved tail come along);
click selects a bone (Shift adds); Ctrl+P makes the selected bones children of
the active one, Alt+P makes them roots; F2 renames; X / Delete deletes (children
go to the deleted bone's parent). Tab or Esc leaves the mode.

Every edit works on the bones' ends in the armature's own space and writes
the document's fields back from them (``head`` in the parent bone's frame,
``length``, ``rest_rotation`` relative to the parent), so a child never moves
when its parent is edited unless it is attached at the moved end. Skins bound
to the armature keep their vertices' bones when bones are reordered; a deleted
bone's weight goes to its parent.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from imgui_bundle import imgui

from app.editor.add_objects import unique_name
from app.editor.edits import EditRefused
from app.editor.state import EditorState
from app.editor.viewport_tools import Frame, ViewportTool, u32, v2

END_PICK_PX = 8.0          # how close a click must be to a head or tail dot
MIN_BONE_PX = 4.0          # a click-drag shorter than this adds no bone
ATTACHED = 1e-6            # a child whose head is this close to a tail is attached to it
BONE_COLOR = (0.75, 0.75, 0.8, 0.9)
SELECTED_COLOR = (1.0, 0.62, 0.2, 1.0)


# ---------------------------------------------------------------------------
# The skeleton as bone ends in the armature's space
# ---------------------------------------------------------------------------

@dataclass
class Segment:
    name: str
    parent: str | None
    head: np.ndarray
    tail: np.ndarray
    props: dict = field(default_factory=dict)
    extra: dict = field(default_factory=dict)   # fields kept as they are (ik, physics)


def _rot(deg: float) -> np.ndarray:
    t = math.radians(deg)
    return np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])


def segments(arm) -> list[Segment]:
    """Every bone's rest head and tail in the armature's space, in bone order."""
    frames: dict[str, tuple[np.ndarray, float]] = {}
    out = []
    for bone in arm.bones:
        origin, angle = frames.get(bone.parent, (np.zeros(2), 0.0))
        head = origin + _rot(angle) @ np.asarray(bone.head, float)
        absolute = angle + float(bone.rest_rotation)
        frames[bone.name] = (head, absolute)
        tail = head + _rot(absolute) @ np.array([float(bone.length), 0.0])
        extra = {k: getattr(bone, k) for k in ("ik", "physics") if hasattr(bone, k)}
        out.append(Segment(bone.name, bone.parent, head, tail, dict(bone.props), extra))
    return out


def _parents_first(segs: list[Segment]) -> list[Segment]:
    by_name = {s.name: s for s in segs}
    done: list[Segment] = []
    seen: set[str] = set()

    def visit(s: Segment, depth: int = 0) -> None:
        if s.name in seen:
            return
        if s.parent is not None and s.parent in by_name and depth < len(segs):
            visit(by_name[s.parent], depth + 1)
        seen.add(s.name)
        done.append(s)

    for s in segs:
        visit(s)
    return done


def write_segments(state: EditorState, arm, segs: list[Segment],
                   removed_to: dict[str, str | None] | None = None) -> None:
    """Set ``arm.bones`` from armature-space ends (parents first) and remap the skins
    bound to it (``removed_to``: deleted bone → the bone that takes its weight)."""
    from app.document import Bone

    for s in segs:
        if np.hypot(*(s.tail - s.head)) <= 1e-9:
            raise EditRefused(f"bone {s.name!r} would have no length")
    segs = _parents_first(segs)
    old_names = [b.name for b in arm.bones]
    absolute: dict[str, tuple[np.ndarray, float]] = {}
    bones = []
    for s in segs:
        d = s.tail - s.head
        angle = math.degrees(math.atan2(d[1], d[0]))
        origin, parent_angle = absolute.get(s.parent, (np.zeros(2), 0.0))
        head = _rot(-parent_angle) @ (s.head - origin)
        rest = (angle - parent_angle + 180.0) % 360.0 - 180.0
        absolute[s.name] = (s.head, angle)
        bone = Bone(name=s.name, parent=s.parent, head=(float(head[0]), float(head[1])),
                    length=float(np.hypot(*d)), rest_rotation=float(rest),
                    props=dict(s.props))
        for key, value in s.extra.items():
            setattr(bone, key, value)
        bones.append(bone)
    arm.bones = bones
    _remap_skins(state, arm.name, old_names, [b.name for b in bones], removed_to or {})


def _remap_skins(state: EditorState, armature: str, old: list[str], new: list[str],
                 removed_to: dict[str, str | None]) -> None:
    if old == new:
        return
    index = {name: i for i, name in enumerate(new)}

    def target(name: str) -> int:
        while name not in index:
            name = removed_to.get(name)
            if name is None:
                return 0
        return index[name]

    mapping = [target(name) for name in old]
    for obj in state.doc.objects:
        skin = obj.skin
        if skin is None or skin.armature != armature:
            continue
        joints, weights = [], []
        for row_j, row_w in zip(skin.joints, skin.weights, strict=True):
            merged: dict[int, float] = {}
            for j, w in zip(row_j, row_w, strict=True):
                if w > 0:
                    k = mapping[j] if 0 <= j < len(mapping) else 0
                    merged[k] = merged.get(k, 0.0) + float(w)
            pairs = sorted(merged.items(), key=lambda p: -p[1])[:4]
            total = sum(w for _, w in pairs) or 1.0
            pairs += [(0, 0.0)] * (4 - len(pairs))
            joints.append(tuple(int(j) for j, _ in pairs))
            weights.append(tuple(float(w / total) for _, w in pairs))
        skin.joints, skin.weights = joints, weights


def _bone_tracks_renamed(state: EditorState, armature: str, doomed: set[str]) -> None:
    from app.vocabulary import parse_target

    keep = [t for t in state.doc.tracks
            if not (parse_target(t.target)[0] == armature
                    and parse_target(t.target)[1] in doomed)]
    if len(keep) != len(state.doc.tracks):
        state.doc.tracks = keep
        state.selection.keys.clear()
        state.selection.handles.clear()
        state.selection.active_track = None


# ---------------------------------------------------------------------------
# Edits (each one undo step)
# ---------------------------------------------------------------------------

def _to_local(state: EditorState, armature: str, world) -> np.ndarray:
    m = state.pose.world[armature]
    return np.linalg.solve(m, [float(world[0]), float(world[1]), 1.0])[:2]


def add_bone(state: EditorState, armature: str, head_world, tail_world,
             parent: str | None) -> str:
    """A bone from ``head_world`` to ``tail_world``; refused when it has no length."""
    arm = state.doc.object(armature)
    head, tail = _to_local(state, armature, head_world), _to_local(state, armature, tail_world)
    if np.hypot(*(tail - head)) <= 1e-9:
        raise EditRefused("A bone needs a length: drag from its head to its tail")
    from app.vocabulary import BONE_PROPERTIES

    name = unique_name((b.name for b in arm.bones), "bone")
    segs = segments(arm) + [Segment(name, parent, head, tail, dict(BONE_PROPERTIES))]
    with state.edit(f"Add bone {name}"):
        write_segments(state, arm, segs)
        state.touch(None, geometry=True)
    state.selection.select_bone(armature, name)
    return name


def move_end(state: EditorState, armature: str, bone: str, end: str, world) -> None:
    """Move a bone's ``end`` ("head" | "tail") to ``world``; attached children follow."""
    arm = state.doc.object(armature)
    segs = segments(arm)
    by = {s.name: s for s in segs}
    s = by[bone]
    p = _to_local(state, armature, world)
    if end == "tail":
        for child in segs:
            if child.parent == bone and np.hypot(*(child.head - s.tail)) <= ATTACHED * max(
                    1.0, float(np.hypot(*s.tail))):
                child.head = p.copy()
        s.tail = p
    else:
        s.head = p
    if np.hypot(*(s.tail - s.head)) <= 1e-9:
        raise EditRefused(f"Bone {bone} would have no length")
    with state.edit(f"Move {end} of {bone}"):
        write_segments(state, arm, segs)
        state.touch(None, geometry=True)


def reparent_bones(state: EditorState, armature: str, bones, parent: str | None) -> None:
    arm = state.doc.object(armature)
    segs = segments(arm)
    by = {s.name: s for s in segs}

    def ancestors(name):
        out = []
        while name is not None and name not in out:
            out.append(name)
            name = by[name].parent
        return out

    for b in bones:
        if parent is not None and b in ancestors(parent):
            raise EditRefused(f"Cannot parent bone {b} to {parent}: {parent} is {b} or below it")
    with state.edit(f"Parent bones to {parent}" if parent else "Clear bone parents"):
        for b in bones:
            by[b].parent = parent
        write_segments(state, arm, segs)
        state.touch(None, geometry=True)


def delete_bones(state: EditorState, armature: str, bones) -> None:
    arm = state.doc.object(armature)
    doomed = set(bones)
    if len(doomed) >= len(arm.bones):
        raise EditRefused("An armature keeps at least one bone (delete the armature instead)")
    segs = segments(arm)
    by = {s.name: s for s in segs}
    removed_to: dict[str, str | None] = {}
    for name in doomed:
        parent = by[name].parent
        while parent in doomed:
            parent = by[parent].parent
        removed_to[name] = parent
    kept = [s for s in segs if s.name not in doomed]
    for s in kept:
        if s.parent in doomed:
            s.parent = removed_to[s.parent]
    if any(name is None for name in removed_to.values()):
        # a root's weight goes to the first bone that stays
        first = kept[0].name
        removed_to = {k: (v if v is not None else first) for k, v in removed_to.items()}
    with state.edit(f"Delete bone {next(iter(doomed))}" if len(doomed) == 1
                    else f"Delete {len(doomed)} bones"):
        write_segments(state, arm, kept, removed_to)
        _bone_tracks_renamed(state, armature, doomed)
        state.touch(None, geometry=True)
    state.selection.bones = {b for b in state.selection.bones if b[1] not in doomed}
    if state.selection.active_bone is not None and state.selection.active_bone[1] in doomed:
        state.selection.active_bone = None


# ---------------------------------------------------------------------------
# The mode
# ---------------------------------------------------------------------------

@dataclass
class ArmatureEditTool(ViewportTool):
    armature: str
    press: np.ndarray | None = None       # world point of a press on empty space
    grab: tuple | None = None             # (bone, "head" | "tail") being dragged
    extruding: str | None = None          # the bone E made, following the mouse
    sub: ViewportTool | None = None       # F2's rename popup
    name = "Armature Edit"

    @classmethod
    def start(cls, state: EditorState) -> ArmatureEditTool | None:
        name = state.selection.active_object
        if name is None or state.doc.object(name).kind != "armature":
            state.notify("Tab: select an armature to edit its bones")
            return None
        return cls(name)

    def hint(self, state: EditorState) -> str:
        return (f"Edit {self.armature}: drag on empty space: new bone, E: extrude, drag an "
                "end: move it, Ctrl+P / Alt+P: parent, F2: rename, X: delete, Tab: done")

    # -- geometry in world space -------------------------------------------------------
    def _world_segments(self, state: EditorState) -> list[tuple[str, np.ndarray, np.ndarray]]:
        arm = state.doc.object(self.armature)
        m = state.pose.world[self.armature]
        return [(s.name, m[:2, :2] @ s.head + m[:2, 2], m[:2, :2] @ s.tail + m[:2, 2])
                for s in segments(arm)]

    def _pick_end(self, f: Frame):
        best = None
        k = f.viewport.camera.pixels_per_unit / f.viewport.scale
        for name, head, tail in self._world_segments(f.state):
            for end, p in (("tail", tail), ("head", head)):
                d = np.hypot(*(p - f.world)) * k
                if d <= END_PICK_PX and (best is None or d < best[0]):
                    best = (d, name, end)
        return None if best is None else best[1:]

    def _pick_bone(self, f: Frame) -> str | None:
        from app.editor.viewport import _segment_distance

        k = f.viewport.camera.pixels_per_unit / f.viewport.scale
        best = None
        for name, head, tail in self._world_segments(f.state):
            d = _segment_distance(np.asarray(f.world, float), head, tail) * k
            if d <= END_PICK_PX and (best is None or d < best[0]):
                best = (d, name)
        return None if best is None else best[1]

    def _selected(self, state: EditorState) -> list[str]:
        """Selected bones of this armature that exist (an undo may have taken some)."""
        names = {b.name for b in state.doc.object(self.armature).bones}
        return sorted(b for a, b in state.selection.bones if a == self.armature and b in names)

    # -- input ------------------------------------------------------------------------
    def update(self, f: Frame) -> bool:
        state = f.state
        if not any(o.name == self.armature and o.kind == "armature" for o in state.doc.objects):
            return True
        if self.sub is not None:
            if self.sub.update(f):
                self.sub = None
            return False
        try:
            return self._update(f)
        except EditRefused as exc:
            state.notify(str(exc))
            if state.dragging:
                state.cancel_drag()
            self.grab = self.extruding = None
            self.press = None
        return False

    def _update(self, f: Frame) -> bool:
        state = f.state
        io = f.io
        if (self.grab is not None or self.extruding is not None) and not state.dragging:
            self.grab = self.extruding = None  # undone meanwhile
        if self.extruding is not None:
            return self._extrude_follow(f)
        if self.grab is not None:
            if imgui.is_mouse_down(imgui.MouseButton_.left):
                move_end(state, self.armature, *self.grab, f.world)
            else:
                state.end_drag()
                self.grab = None
            return False
        if self.press is not None:
            if not imgui.is_mouse_down(imgui.MouseButton_.left):
                self._release_on_empty(f)
            return False
        if f.key(imgui.Key.tab) or f.key(imgui.Key.escape):
            state.notify(f"Left the edit mode of {self.armature}")
            return True
        plain = not (io.key_ctrl or io.key_shift or io.key_alt)
        selected = self._selected(state)
        active = state.selection.active_bone
        active = active[1] if active is not None and active[0] == self.armature else None
        if active not in selected:
            active = None
        if plain and f.key(imgui.Key.e):
            self._extrude_start(f, active)
        elif plain and (f.key(imgui.Key.x) or f.key(imgui.Key.delete)):
            if not selected:
                raise EditRefused("Select bones to delete them")
            delete_bones(state, self.armature, selected)
            state.notify(f"Deleted {', '.join(selected)}")
        elif io.key_ctrl and f.key(imgui.Key.p):
            children = [b for b in selected if b != active]
            if active is None or not children:
                raise EditRefused("Ctrl+P: select the child bones, then the parent last")
            reparent_bones(state, self.armature, children, active)
        elif io.key_alt and f.key(imgui.Key.p):
            if not selected:
                raise EditRefused("Alt+P: select bones to make them roots")
            reparent_bones(state, self.armature, selected, None)
        elif plain and f.key(imgui.Key.f2):
            from app.editor.viewport_keys import RenameTool

            if active is None:
                raise EditRefused("Select a bone to rename it")
            self.sub = RenameTool(self.armature, active, active)
        elif f.clicked():
            self._press(f)
        return False

    def _press(self, f: Frame) -> None:
        state = f.state
        shift = f.io.key_shift
        end = self._pick_end(f)
        if end is not None:
            state.selection.select_bone(self.armature, end[0], extend=shift)
            self.grab = end
            state.begin_drag(f"Move {end[1]} of {end[0]}")
            return
        bone = self._pick_bone(f)
        if bone is not None:
            state.selection.select_bone(self.armature, bone, extend=shift)
            return
        self.press = np.asarray(f.world, float)

    def _release_on_empty(self, f: Frame) -> None:
        state = f.state
        start, self.press = self.press, None
        length_px = np.hypot(*(np.asarray(f.world) - start)) \
            * f.viewport.camera.pixels_per_unit / f.viewport.scale
        if length_px < MIN_BONE_PX:
            if length_px > 0.5:
                state.notify("A bone needs a length: drag from its head to its tail")
            state.selection.bones = {b for b in state.selection.bones if b[0] != self.armature}
            state.selection.active_bone = None
            return
        active = state.selection.active_bone
        parent = active[1] if active is not None and active[0] == self.armature else None
        if parent not in self._selected(state):
            parent = None
        name = add_bone(state, self.armature, start, f.world, parent)
        state.notify(f"Added bone {name}" + (f" (child of {parent})" if parent else ""))

    def _extrude_start(self, f: Frame, active: str | None) -> None:
        state = f.state
        if active is None:
            raise EditRefused("E: select the bone to extrude from")
        arm = state.doc.object(self.armature)
        seg = {s.name: s for s in segments(arm)}[active]
        m = state.pose.world[self.armature]
        tail_world = m[:2, :2] @ seg.tail + m[:2, 2]
        direction = seg.tail - seg.head
        state.begin_drag(f"Extrude from {active}")
        name = add_bone(state, self.armature, tail_world,
                        m[:2, :2] @ (seg.tail + direction * 0.5) + m[:2, 2], active)
        self.extruding = name

    def _extrude_follow(self, f: Frame) -> bool:
        state = f.state
        if f.key(imgui.Key.escape) or f.clicked(imgui.MouseButton_.right):
            state.cancel_drag()
            self.extruding = None
            return False
        head = {n: h for n, h, _t in self._world_segments(state)}[self.extruding]
        if np.hypot(*(np.asarray(f.world) - head)) > 1e-9:
            move_end(state, self.armature, self.extruding, "tail", f.world)
        if f.clicked() or f.key(imgui.Key.enter):
            state.end_drag()
            state.notify(f"Extruded {self.extruding}")
            self.extruding = None
        return False

    def cancel(self, state: EditorState) -> None:
        if state.dragging:
            state.cancel_drag()

    def draw(self, f: Frame, dl) -> None:
        state = f.state
        if self.armature not in state.pose.world:
            return
        selected = set(self._selected(state))
        for name, head, tail in self._world_segments(state):
            a, b = f.to_screen(head), f.to_screen(tail)
            color = u32(SELECTED_COLOR if name in selected else BONE_COLOR)
            axis = b - a
            across = np.array([-axis[1], axis[0]]) * 0.1
            mid = a + axis * 0.2
            dl.add_quad(v2(a), v2(mid + across), v2(b), v2(mid - across), color, 2.0)
            dl.add_circle_filled(v2(a), 4.0, color)
            dl.add_circle(v2(b), 4.0, color, 0, 2.0)
        if self.press is not None and f.hovered:
            dl.add_line(v2(f.to_screen(self.press)), v2(f.to_screen(f.world)),
                        u32(SELECTED_COLOR), 2.0)
