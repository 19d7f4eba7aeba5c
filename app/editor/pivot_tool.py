"""Set Pivot mode (Y in the Viewport, After Effects' anchor-point key): move an object's
pivot (the format's ``anchor``) without the shape moving on screen.

Drag anywhere to carry the pivot to the mouse (Ctrl: onto the nearest snap point);
B puts it at the bottom of the shape, C at its centre, V on the shape's vertex
nearest the mouse, T on the 2-D cursor. Enter, Esc or Y leaves the mode.

The shape keeps its place because the location moves with the anchor: with the
local matrix T(location)·R·S·T(-anchor), moving the anchor by ``d`` (object
coordinates) and the location by R·S·d (parent coordinates) leaves the matrix
unchanged. R and S are read at the current frame; location keys shift by the
same amount, so the shape stays exactly put at every frame where rotation and
scale are those of the current frame (always, when they are not animated).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from imgui_bundle import imgui

from app.editor import edits as commands
from app.editor.edits import EditRefused
from app.editor.state import EditorState
from app.editor.viewport_tools import Frame, ViewportTool, object_anchor, pose_pivot, u32, v2
from app.render import geometry

SNAP_RADIUS_PX = 12.0


def local_points(state: EditorState, obj) -> np.ndarray:
    """The points of an object's shape in its own coordinates (for snapping)."""
    if obj.kind == "circle":
        r = float(obj.radius)
        return np.array([[0, 0], [r, 0], [0, r], [-r, 0], [0, -r]], float)
    if obj.kind == "rectangle":
        return np.asarray(geometry.rectangle(obj.width, obj.height)[0], float)
    if obj.kind == "polygon":
        return np.asarray(obj.points, float).reshape(-1, 2)
    if obj.kind == "mesh":
        return np.asarray(obj.vertices, float).reshape(-1, 2)
    if obj.kind == "armature" and obj.bones:
        return state.scene.rest_segments(obj.name).reshape(-1, 2)
    return np.zeros((1, 2))


def bottom_and_centre(state: EditorState, obj) -> tuple[np.ndarray, np.ndarray]:
    pts = local_points(state, obj)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre = (lo + hi) / 2
    return np.array([centre[0], lo[1]]), centre


def pivot_refusal(obj) -> str | None:
    if obj.skin is not None:
        return (f"{obj.name} is skinned: its bones move it, so it has no pivot of its own "
                "(set the armature's pivot, or unbind first)")
    if obj.follow_path is not None:
        return f"{obj.name} follows a path: the path places its pivot"
    return None


def set_anchor(state: EditorState, name: str, anchor, label: str | None = None) -> None:
    """Move ``name``'s pivot to ``anchor`` (object coordinates); the shape stays put."""
    obj = state.doc.object(name)
    problem = pivot_refusal(obj)
    if problem is not None:
        raise EditRefused(problem)
    new = np.asarray(anchor, float)
    d = new - object_anchor(obj)
    rot = math.radians(commands.current_value(state, f"{name}/rotation"))
    q = commands.current_value(state, f"{name}/squash") or 1.0
    sx = commands.current_value(state, f"{name}/scale.x") / q
    sy = commands.current_value(state, f"{name}/scale.y") * q
    c, s = math.cos(rot), math.sin(rot)
    shift = np.array([[c, -s], [s, c]]) @ (np.array([sx, sy]) * d)
    with state.edit(label or f"Set pivot of {name}"):
        obj.anchor = (float(new[0]), float(new[1]))
        for axis, prop in enumerate(("location.x", "location.y")):
            index = state.track_index(f"{name}/{prop}")
            if index is None:
                obj.props[prop] = float(obj.props[prop] + shift[axis])
                continue
            for key in state.fcurve(index).keys:
                key.value = float(key.value + shift[axis])
                for side in ("handle_left", "handle_right"):
                    h = getattr(key, side)
                    if h is not None:
                        setattr(key, side, (h[0], h[1] + float(shift[axis])))
        state.touch(None, geometry=True)


def world_to_local(state: EditorState, name: str, point) -> np.ndarray:
    m = state.pose.world[name]
    return np.linalg.solve(m, [float(point[0]), float(point[1]), 1.0])[:2]


@dataclass
class PivotTool(ViewportTool):
    target: str
    dragging: bool = False
    name = "Set Pivot"

    @classmethod
    def start(cls, state: EditorState) -> PivotTool | None:
        name = state.selection.active_object
        if name is None:
            state.notify("Set Pivot: select an object first")
            return None
        problem = pivot_refusal(state.doc.object(name))
        if problem is not None:
            state.notify(f"Cannot set the pivot: {problem}")
            return None
        tool = cls(name)
        state.notify(tool.hint(state))
        return tool

    def hint(self, state: EditorState) -> str:
        return (f"Set Pivot of {self.target}: drag it (Ctrl: snap), B: bottom, C: centre, "
                "V: nearest vertex, T: 2-D cursor; Enter / Esc / Y: done")

    def update(self, f: Frame) -> bool:
        state = f.state
        if not any(o.name == self.target for o in state.doc.objects):
            return True  # undone or deleted
        obj = state.doc.object(self.target)
        if self.dragging and not state.dragging:
            self.dragging = False  # undone meanwhile
        if self.dragging:
            if imgui.is_mouse_down(imgui.MouseButton_.left):
                self._drag(f, obj)
                return False
            state.end_drag()
            self.dragging = False
            return False
        if f.key(imgui.Key.escape) or f.key(imgui.Key.enter) or f.key(imgui.Key.y) \
                or f.clicked(imgui.MouseButton_.right):
            state.notify(f"Pivot of {self.target} set")
            return True
        try:
            bottom, centre = bottom_and_centre(state, obj)
            if f.key(imgui.Key.b):
                set_anchor(state, self.target, bottom, f"Pivot of {self.target} to its bottom")
            elif f.key(imgui.Key.c):
                set_anchor(state, self.target, centre, f"Pivot of {self.target} to its centre")
            elif f.key(imgui.Key.v):
                set_anchor(state, self.target, self._nearest(f, obj),
                           f"Pivot of {self.target} to a vertex")
            elif f.key(imgui.Key.t):
                cursor = state.cursor if state.cursor is not None else state.doc.camera.center
                set_anchor(state, self.target, world_to_local(state, self.target, cursor),
                           f"Pivot of {self.target} to the cursor")
            elif f.clicked():
                state.begin_drag(f"Set pivot of {self.target}")
                self.dragging = True
                self._drag(f, obj)
        except EditRefused as exc:
            state.notify(str(exc))
        return False

    def _nearest(self, f: Frame, obj) -> np.ndarray:
        pts = local_points(f.state, obj)
        mouse = world_to_local(f.state, self.target, f.world)
        return pts[int(np.argmin(np.hypot(*(pts - mouse).T)))]

    def _drag(self, f: Frame, obj) -> None:
        state = f.state
        local = world_to_local(state, self.target, f.world)
        if f.io.key_ctrl:
            bottom, centre = bottom_and_centre(state, obj)
            candidates = np.vstack([local_points(state, obj), bottom, centre])
            m = state.pose.world[self.target]
            world = candidates @ m[:2, :2].T + m[:2, 2]
            d_px = np.hypot(*(world - f.world).T) * f.viewport.camera.pixels_per_unit \
                / f.viewport.scale
            i = int(np.argmin(d_px))
            if d_px[i] <= SNAP_RADIUS_PX:
                local = candidates[i]
        set_anchor(state, self.target, local)

    def cancel(self, state: EditorState) -> None:
        if self.dragging:
            state.cancel_drag()

    def draw(self, f: Frame, dl) -> None:
        state = f.state
        if self.target not in state.pose.world:
            return
        p = f.to_screen(pose_pivot(state, self.target))
        color = u32((1.0, 0.85, 0.2, 1.0))
        dl.add_circle(v2(p), 7.0, color, 0, 2.0)
        dl.add_line(v2(p - (11, 0)), v2(p + (11, 0)), color, 1.5)
        dl.add_line(v2(p - (0, 11)), v2(p + (0, 11)), color, 1.5)
        m = state.pose.world[self.target]
        for q in local_points(state, state.doc.object(self.target)):
            w = m[:2, :2] @ q + m[:2, 2]
            dl.add_circle_filled(v2(f.to_screen(w)), 2.5, u32((1.0, 1.0, 1.0, 0.7)))
