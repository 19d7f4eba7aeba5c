"""G / R / S in the Viewport: Blender's modal move, rotate and scale of the selection.

The mouse moves, turns or scales the selected objects about the median of
their pivots; X or Y constrains to that world axis (press again to free it);
typed digits give the exact amount (``G X 2 Enter`` moves 2 units along x;
``R 90``; ``S 0.5``; ``-`` negates); holding Ctrl snaps: moves to the grid
step (or onto another object's pivot or a path point when one is near), turns
to 5°, scales to 0.1. Left click or Enter confirms, right click or Esc puts
everything back. The whole transform is one undo step (a drag of the history).

Selected bones (pose mode) move by their location, turn about their heads (R, as
the drag does) and scale along their own axes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from imgui_bundle import imgui

from app.editor import edits as commands
from app.editor.state import EditorState
from app.editor.viewport_tools import Frame, ViewportTool, grid_step, pose_pivot, u32, v2

MODES = {"move": "Move", "rotate": "Rotate", "scale": "Scale"}
DONE = {"move": "Moved", "rotate": "Rotated", "scale": "Scaled"}
ANGLE_SNAP = 5.0
SCALE_SNAP = 0.1
SNAP_RADIUS_PX = 10.0

_DIGITS = {getattr(imgui.Key, f"_{d}"): str(d) for d in range(10)}
_DIGITS.update({getattr(imgui.Key, f"keypad{d}"): str(d) for d in range(10)})
_DIGITS.update({imgui.Key.period: ".", imgui.Key.keypad_decimal: "."})


@dataclass
class _Mover:
    name: str
    start: dict                     # property → value at the start
    pivot: np.ndarray               # world pivot at the start
    to_parent: np.ndarray | None    # world → parent-space linear map (None: identity)


@dataclass
class TransformTool(ViewportTool):
    mode: str                                   # "move" | "rotate" | "scale"
    start_world: np.ndarray
    movers: list = field(default_factory=list)
    bones: list = field(default_factory=list)   # (armature, bone, head, start, to parent)
    points: dict = field(default_factory=dict)  # path name → [(index, start xy)], anchors first
    center: np.ndarray = None
    axis: str | None = None                     # "x" | "y" | None
    typed: str = ""
    refused: bool = False

    @property
    def name(self) -> str:
        return MODES[self.mode]

    @classmethod
    def start(cls, f: Frame, mode: str) -> TransformTool | None:
        """A transform of the selection, or None (and a message) when nothing can move."""
        state = f.state
        tool = cls(mode, np.asarray(f.world, float))
        sel = state.selection
        pose = state.pose
        if sel.bones:
            for arm, bone in sorted(sel.bones):
                if (arm, bone) not in pose.bones:
                    continue
                head = np.asarray(pose.bones[(arm, bone)].head, float)
                start = {p: commands.current_value(state, f"{arm}/{bone}/{p}")
                         for p in ("rotation", "location.x", "location.y", "scale.x",
                                   "scale.y")}
                parent = state.doc.object(arm).bone(bone).parent
                space = pose.bones[(arm, parent)].matrix if parent is not None \
                    else pose.world[arm]
                tool.bones.append((arm, bone, head, start, np.linalg.inv(space[:2, :2])))
            if tool.bones:
                tool.center = np.mean([b[2] for b in tool.bones], axis=0)
        else:
            chosen = set(sel.objects) - {a for a, _ in sel.bones}
            for name in sorted(chosen):
                if name not in pose.world:
                    continue
                if chosen & set(commands.ancestors(state.doc, state.doc.object(name).parent)):
                    continue  # rides a moved ancestor already
                obj = state.doc.object(name)
                start = {p: commands.current_value(state, f"{name}/{p}")
                         for p in ("location.x", "location.y", "rotation", "scale.x",
                                   "scale.y")}
                to_parent = None
                if obj.parent is not None and obj.parent in pose.world:
                    to_parent = np.linalg.inv(pose.world[obj.parent][:2, :2])
                tool.movers.append(_Mover(name, start, pose_pivot(state, name), to_parent))
            if tool.movers:
                tool.center = np.mean([m.pivot for m in tool.movers], axis=0)
        if tool.center is None and sel.paths:
            tool._grab_points(f)
        if tool.center is None:
            state.notify("Select objects or bones to transform them")
            return None
        state.begin_drag(f"{tool.name} {_names(tool)}")
        return tool

    def _grab_points(self, f: Frame) -> None:
        """Selected path points (only when no object or bone is selected): anchors first,
        so that a selected handle lands where it should after its anchor carried it."""
        state = f.state
        for name in sorted({p for p, _ in state.selection.paths}):
            try:
                path = state.doc.path(name)
            except KeyError:
                continue
            p2 = path.to_path2d()
            pts = np.asarray(p2.editable_points(), float)
            roles = p2.editable_roles()
            chosen = sorted((i for p, i in state.selection.paths if p == name and i < len(pts)),
                            key=lambda i: (roles[i] != "anchor", i))
            if chosen:
                self.points[name] = [(i, pts[i].copy()) for i in chosen]
        starts = [xy for entries in self.points.values() for _, xy in entries]
        if starts:
            self.center = np.mean(starts, axis=0)

    def _move_points(self, state: EditorState, amount) -> None:
        from app.document import MotionPath

        for name, entries in self.points.items():
            path = state.doc.path(name)
            p2 = path.to_path2d()
            for index, start in entries:
                p2.move_point(index, tuple(float(v) for v in self._transformed(start, amount)))
            with state.edit(f"Move points of {name}"):
                state.doc.paths[state.doc.paths.index(path)] = MotionPath.from_dict(
                    {**p2.to_dict(), "name": name})
                state.touch([])

    def _transformed(self, p: np.ndarray, amount) -> np.ndarray:
        """Where the move, turn or scale about the centre puts world point ``p``."""
        if self.mode == "move":
            return p + amount
        if self.mode == "rotate":
            t = math.radians(float(amount))
            rot = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
            return self.center + rot @ (p - self.center)
        return self.center + amount * (p - self.center)

    def hint(self, state: EditorState) -> str:
        axis = f" along {self.axis.upper()}" if self.axis else ""
        amount = f": {self.typed}" if self.typed else ""
        why = "   (animated: turn on Auto-key or key it first)" if self.refused else ""
        return (f"{self.name}{axis}{amount}  X / Y: axis, type a number, Ctrl: snap, "
                f"Enter / click: confirm, Esc / right click: cancel{why}")

    # -- input -------------------------------------------------------------------
    def update(self, f: Frame) -> bool:
        state = f.state
        if not state.dragging:
            return True  # undone (Ctrl+Z) or cancelled from elsewhere
        if f.key(imgui.Key.escape) or f.clicked(imgui.MouseButton_.right):
            state.cancel_drag()
            return True
        for key, axis in ((imgui.Key.x, "x"), (imgui.Key.y, "y")):
            if f.key(key):
                self.axis = None if self.axis == axis else axis
        self._read_number(f)
        self.apply(f, self.amount(f))
        if f.key(imgui.Key.enter) or f.key(imgui.Key.keypad_enter) or f.clicked():
            state.end_drag()
            state.notify(f"{DONE[self.mode]} {_names(self)}")
            return True
        return False

    def _read_number(self, f: Frame) -> None:
        for key, ch in _DIGITS.items():
            if f.key(key) and not (ch == "." and "." in self.typed):
                self.typed += ch
        if f.key(imgui.Key.minus) or f.key(imgui.Key.keypad_subtract):
            self.typed = self.typed[1:] if self.typed.startswith("-") else "-" + self.typed
        if f.key(imgui.Key.backspace):
            self.typed = self.typed[:-1]

    def typed_value(self) -> float | None:
        try:
            return float(self.typed)
        except ValueError:
            return None

    def amount(self, f: Frame):
        """The move (world vector), turn (degrees) or scale (x, y factors) asked for."""
        typed = self.typed_value()
        snap = f.io.key_ctrl
        if self.mode == "move":
            if typed is not None:
                delta = np.array([typed, 0.0]) if self.axis != "y" else np.array([0.0, typed])
            else:
                delta = np.asarray(f.world, float) - self.start_world
                if snap:
                    delta = self._snap_move(f, delta)
            if self.axis == "x":
                delta[1] = 0.0
            elif self.axis == "y":
                delta[0] = 0.0
            return delta
        if self.mode == "rotate":
            if typed is not None:
                return typed
            a0, a1 = self.start_world - self.center, np.asarray(f.world, float) - self.center
            if np.hypot(*a0) < 1e-12 or np.hypot(*a1) < 1e-12:
                return 0.0
            angle = math.degrees(math.atan2(a0[0] * a1[1] - a0[1] * a1[0], a0 @ a1))
            return round(angle / ANGLE_SNAP) * ANGLE_SNAP if snap else angle
        if typed is not None:
            factor = typed
        else:
            d0 = np.hypot(*(self.start_world - self.center))
            d1 = np.hypot(*(np.asarray(f.world, float) - self.center))
            factor = d1 / d0 if d0 > 1e-12 else 1.0
            if snap:
                factor = round(factor / SCALE_SNAP) * SCALE_SNAP
        return np.array([factor if self.axis != "y" else 1.0,
                         factor if self.axis != "x" else 1.0])

    def _snap_move(self, f: Frame, delta: np.ndarray) -> np.ndarray:
        """Ctrl: onto a pivot or path point near where the first pivot would land, else
        whole grid steps."""
        vp = f.viewport
        lead = self.movers[0].pivot if self.movers else self.center
        landing = lead + delta
        moved = {m.name for m in self.movers}
        targets = [pose_pivot(f.state, o.name) for o in f.state.doc.objects
                   if o.name not in moved and o.name in f.state.pose.world]
        for path in f.state.doc.paths:
            targets.extend(vp._editable_points(f.state, path))
        if targets:
            pts = np.asarray(targets, float)
            d_px = np.hypot(*(pts - landing).T) * vp.camera.pixels_per_unit / vp.scale
            i = int(np.argmin(d_px))
            if d_px[i] <= SNAP_RADIUS_PX:
                return pts[i] - lead
        step = grid_step(vp.height)
        return np.round(delta / step) * step

    # -- the edit ------------------------------------------------------------------
    def apply(self, f: Frame, amount) -> None:
        state = f.state
        values: dict[str, float] = {}
        for arm, bone, _head, start, to_parent in self.bones:
            # a bone moves by its location (in its parent bone's frame), turns about its
            # head and scales along its own axes, as in pose mode in Blender
            if self.mode == "rotate":
                values[f"{arm}/{bone}/rotation"] = start["rotation"] + float(amount)
            elif self.mode == "move":
                local = to_parent @ amount
                values[f"{arm}/{bone}/location.x"] = start["location.x"] + float(local[0])
                values[f"{arm}/{bone}/location.y"] = start["location.y"] + float(local[1])
            else:
                values[f"{arm}/{bone}/scale.x"] = start["scale.x"] * float(amount[0])
                values[f"{arm}/{bone}/scale.y"] = start["scale.y"] * float(amount[1])
        for m in self.movers:
            s = m.start
            new_pivot = m.pivot
            if self.mode == "move":
                new_pivot = m.pivot + amount
            elif self.mode == "rotate":
                values[f"{m.name}/rotation"] = s["rotation"] + float(amount)
                t = math.radians(float(amount))
                rot = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
                new_pivot = self.center + rot @ (m.pivot - self.center)
            else:
                values[f"{m.name}/scale.x"] = s["scale.x"] * float(amount[0])
                values[f"{m.name}/scale.y"] = s["scale.y"] * float(amount[1])
                new_pivot = self.center + amount * (m.pivot - self.center)
            shift = new_pivot - m.pivot
            if np.any(np.abs(shift) > 0) or self.mode == "move":
                if state.doc.object(m.name).follow_path is None:
                    local = m.to_parent @ shift if m.to_parent is not None else shift
                    values[f"{m.name}/location.x"] = s["location.x"] + float(local[0])
                    values[f"{m.name}/location.y"] = s["location.y"] + float(local[1])
        if values:
            self.refused = not commands.set_values(state, values, self.name)
        if self.points:
            self._move_points(state, amount)

    def draw(self, f: Frame, dl) -> None:
        c = f.to_screen(self.center)
        color = u32((1.0, 1.0, 1.0, 0.6))
        if self.mode != "move" and f.hovered:
            dl.add_line(v2(c), v2(f.to_screen(f.world)), color, 1.0)
        dl.add_circle(v2(c), 4.0, color, 0, 1.5)
        if self.axis is not None:
            span = f.viewport.height * 4
            d = np.array([span, 0.0]) if self.axis == "x" else np.array([0.0, span])
            axis_color = (0.95, 0.3, 0.3, 0.8) if self.axis == "x" else (0.4, 0.9, 0.3, 0.8)
            dl.add_line(v2(f.to_screen(self.center - d)), v2(f.to_screen(self.center + d)),
                        u32(axis_color), 1.0)

    def cancel(self, state: EditorState) -> None:
        state.cancel_drag()


def _names(tool: TransformTool) -> str:
    names = [m.name for m in tool.movers] + [b[1] for b in tool.bones] + \
        [f"points of {p}" for p in tool.points]
    return names[0] if len(names) == 1 else f"{len(names)} items"
