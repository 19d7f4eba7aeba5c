"""Modal tools of the Viewport: one owns the mouse and keys until it is done.

While ``state.tool`` holds a tool, the Viewport hands it the left mouse button
and the keys each frame (middle drag and the wheel still pan and zoom), and the
tool draws what it is making with ImGui's draw list over the scene image. What
a tool draws while the mouse moves lives in the tool, not in the document: the
document changes once, when the tool finishes (one undo step), so drawing a
polygon or a path never rebuilds the scene per mouse move.

Tools here: :class:`PolygonTool` (click points), :class:`PenTool` (a bezier
motion path) and :class:`BoxSelect` (drag a rectangle on empty space). The
transform (G / R / S), pivot, armature-edit and weight-paint tools live in
their own modules and follow the same small interface.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from imgui_bundle import imgui

from app.editor import add_objects
from app.editor.edits import EditRefused
from app.editor.state import EditorState

TOOL_COLOR = (1.0, 0.78, 0.3, 1.0)
TOOL_FAINT = (1.0, 0.78, 0.3, 0.45)
BOX_FILL = (0.45, 0.65, 1.0, 0.12)
BOX_EDGE = (0.45, 0.65, 1.0, 0.9)
CURVE_STEPS = 24          # samples per bezier segment in a preview
SAME_SPOT_PX = 3.0        # clicks closer than this to the last point are one point


def grid_step(view_height: float) -> float:
    """The snapping increment for a view ``view_height`` world units tall: the power of
    ten that gives 5-50 steps across it (the grid's own spacing)."""
    return 10.0 ** math.floor(math.log10(max(view_height, 1e-9) / 5.0))


def u32(rgba) -> int:
    return imgui.color_convert_float4_to_u32(imgui.ImVec4(*rgba))


def v2(p) -> imgui.ImVec2:
    return imgui.ImVec2(float(p[0]), float(p[1]))


@dataclass
class Frame:
    """What a tool sees of one UI frame of the Viewport."""

    viewport: object                 # app.editor.viewport.Viewport
    state: EditorState
    hovered: bool
    px: np.ndarray                   # mouse, canvas framebuffer pixels
    world: np.ndarray                # mouse, world
    keys: bool = True                # False while another panel's text field has the keys

    @property
    def io(self):
        return imgui.get_io()

    def clicked(self, button=imgui.MouseButton_.left) -> bool:
        return self.hovered and imgui.is_mouse_clicked(button)

    def key(self, key) -> bool:
        return self.keys and imgui.is_key_pressed(key, False)

    def to_screen(self, p) -> np.ndarray:
        return self.viewport.world_to_screen(np.asarray(p, float))

    def point(self) -> np.ndarray:
        """The mouse in world space; with Ctrl held, on the nearest grid point."""
        p = np.array(self.world, float)
        if self.io.key_ctrl:
            step = grid_step(self.viewport.height)
            p = np.round(p / step) * step
        return p

    def pixels_between(self, a, b) -> float:
        """Screen distance (logical pixels) between two world points."""
        return float(np.hypot(*(self.to_screen(a) - self.to_screen(b))))


class ViewportTool:
    """The interface the Viewport drives (see the module docstring)."""

    name = "Tool"
    #: A tool with a text field of its own reads the keys while ImGui wants text.
    takes_text = False

    def hint(self, state: EditorState) -> str:
        return ""

    def update(self, f: Frame) -> bool:
        """Handle this frame's input; True when the tool is finished (or cancelled)."""
        raise NotImplementedError

    def draw(self, f: Frame, dl) -> None:
        """Draw the tool's overlay (screen coordinates)."""

    def cancel(self, state: EditorState) -> None:
        """Leave without finishing (another tool starts, the document is replaced)."""


def refuse(state: EditorState, exc: Exception) -> None:
    state.notify(str(exc))


# ---------------------------------------------------------------------------
# Polygon: click points
# ---------------------------------------------------------------------------

@dataclass
class PolygonTool(ViewportTool):
    points: list = field(default_factory=list)
    name = "Polygon"

    def hint(self, state: EditorState) -> str:
        return (f"Polygon: {len(self.points)} point(s). Click to add (Ctrl: on the grid), "
                "Backspace removes the last, Enter finishes, Esc cancels")

    def update(self, f: Frame) -> bool:
        if f.key(imgui.Key.escape) or f.clicked(imgui.MouseButton_.right):
            f.state.notify("Polygon cancelled")
            return True
        if f.key(imgui.Key.backspace) and self.points:
            self.points.pop()
        if f.key(imgui.Key.enter) or f.key(imgui.Key.keypad_enter):
            return self.finish(f.state)
        if f.clicked():
            point = f.point()
            # a second click on the same spot (a double click) adds no point
            if not self.points or f.pixels_between(point, self.points[-1]) >= SAME_SPOT_PX:
                self.points.append(point)
        return False

    def finish(self, state: EditorState) -> bool:
        try:
            name = add_objects.add_polygon(state, self.points)
        except EditRefused as exc:
            refuse(state, exc)  # stay: Backspace can mend the outline
            return False
        state.notify(f"Added {name}")
        return True

    def draw(self, f: Frame, dl) -> None:
        pts = [f.to_screen(p) for p in self.points]
        if f.hovered:
            pts_open = pts + [f.to_screen(f.world)]
        else:
            pts_open = pts
        for a, b in zip(pts_open, pts_open[1:], strict=False):
            dl.add_line(v2(a), v2(b), u32(TOOL_COLOR), 2.0)
        if len(pts_open) >= 3:
            dl.add_line(v2(pts_open[-1]), v2(pts_open[0]), u32(TOOL_FAINT), 1.0)
        for p in pts:
            dl.add_circle_filled(v2(p), 4.0, u32(TOOL_COLOR))


# ---------------------------------------------------------------------------
# Pen: a bezier motion path
# ---------------------------------------------------------------------------

@dataclass
class PenAnchor:
    point: np.ndarray
    handle_in: np.ndarray | None = None      # offsets from the point; None: straight
    handle_out: np.ndarray | None = None
    joint: str = "corner"


def bezier_points(anchors: list[PenAnchor]) -> tuple[list, list]:
    """The 3n+1 control points and n-1 joints of a path through ``anchors``.

    A side with no handle gets the one a straight segment has (a third of the way
    to the neighbour), so clicked anchors make a polyline with corners.
    """
    points: list = []
    for i in range(len(anchors) - 1):
        a, b = anchors[i], anchors[i + 1]
        chord = b.point - a.point
        out = a.point + (a.handle_out if a.handle_out is not None else chord / 3)
        inn = b.point + (b.handle_in if b.handle_in is not None else -chord / 3)
        if i == 0:
            points.append(a.point)
        points.extend([out, inn, b.point])
    joints = [a.joint for a in anchors[1:-1]]
    return [tuple(map(float, p)) for p in points], joints


def sample_bezier(points) -> np.ndarray:
    """Points along the cubic segments of 3n+1 control points (for previews)."""
    from spline.bases import BEZIER, evaluate

    pts = np.asarray(points, float).reshape(-1, 2)
    if len(pts) < 4:
        return pts
    n = (len(pts) - 1) // 3
    geometry = np.stack([pts[3 * i:3 * i + 4] for i in range(n)])
    t = np.linspace(0.0, 1.0, CURVE_STEPS)
    return evaluate(BEZIER, geometry, t).reshape(-1, 2)


@dataclass
class PenTool(ViewportTool):
    """Click: an anchor with straight sides; click-drag: pull symmetric handles;
    Alt-drag: a corner (only the outgoing handle follows the mouse); Backspace removes
    the last anchor; Enter finishes (the objects selected when the pen started then
    ride the new path); Esc cancels."""

    followers: list = field(default_factory=list)
    anchors: list = field(default_factory=list)
    dragging: bool = False
    name = "Pen"

    def hint(self, state: EditorState) -> str:
        who = f"; {', '.join(self.followers)} will follow it" if self.followers else ""
        return (f"Pen: {len(self.anchors)} point(s). Click: point, drag: handles, Alt-drag: "
                f"corner, Backspace: undo point, Enter: finish{who}, Esc: cancel")

    def update(self, f: Frame) -> bool:
        if f.key(imgui.Key.escape) or f.clicked(imgui.MouseButton_.right):
            f.state.notify("Path cancelled")
            return True
        if f.key(imgui.Key.backspace) and self.anchors and not self.dragging:
            self.anchors.pop()
        if (f.key(imgui.Key.enter) or f.key(imgui.Key.keypad_enter)) and not self.dragging:
            return self.finish(f.state)
        if f.clicked():
            self.anchors.append(PenAnchor(f.point()))
            self.dragging = True
        elif self.dragging:
            anchor = self.anchors[-1]
            pull = np.asarray(f.world, float) - anchor.point
            moved = np.hypot(*f.viewport.camera.world_to_pixel(f.world)
                             - f.viewport.camera.world_to_pixel(anchor.point)) > 3.0
            if moved:
                anchor.handle_out = pull
                if f.io.key_alt:
                    anchor.joint = "corner"
                else:
                    anchor.handle_in = -pull
                    anchor.joint = "smooth"
            if not imgui.is_mouse_down(imgui.MouseButton_.left):
                self.dragging = False
        return False

    def finish(self, state: EditorState) -> bool:
        points, joints = bezier_points(self.anchors)
        try:
            with state.edit("Add path"):
                name = add_objects.add_path(state, points, joints)
                followers = [n for n in self.followers
                             if any(o.name == n for o in state.doc.objects)]
                if followers:
                    add_objects.follow(state, followers, name)
        except EditRefused as exc:
            refuse(state, exc)
            return False
        state.selection.clear_scene()
        state.selection.paths.add((name, 0))
        for n in followers:
            state.selection.objects.add(n)
        state.notify(f"Added path {name}" + (f"; {', '.join(followers)} follow(s) it"
                                             if followers else ""))
        return True

    def draw(self, f: Frame, dl) -> None:
        if not self.anchors:
            return
        anchors = list(self.anchors)
        if f.hovered and not self.dragging:
            anchors.append(PenAnchor(np.array(f.world, float)))
        if len(anchors) >= 2:
            points, _ = bezier_points(anchors)
            curve = [f.to_screen(p) for p in sample_bezier(points)]
            for a, b in zip(curve, curve[1:], strict=False):
                dl.add_line(v2(a), v2(b), u32(TOOL_COLOR), 2.0)
        for a in self.anchors:
            p = f.to_screen(a.point)
            for h in (a.handle_in, a.handle_out):
                if h is not None:
                    q = f.to_screen(a.point + h)
                    dl.add_line(v2(p), v2(q), u32(TOOL_FAINT), 1.0)
                    dl.add_circle_filled(v2(q), 3.0, u32(TOOL_FAINT))
            dl.add_rect_filled(v2(p - 3.5), v2(p + 3.5), u32(TOOL_COLOR))


# ---------------------------------------------------------------------------
# Box select: drag on empty space
# ---------------------------------------------------------------------------

@dataclass
class BoxSelect(ViewportTool):
    start: np.ndarray                 # world, where the drag began
    extend: bool = False
    end: np.ndarray | None = None
    name = "Box select"

    def update(self, f: Frame) -> bool:
        if f.key(imgui.Key.escape) or f.clicked(imgui.MouseButton_.right):
            return True
        self.end = np.asarray(f.world, float)
        if imgui.is_mouse_down(imgui.MouseButton_.left):
            return False
        select_box(f.viewport, f.state, self.start, self.end, self.extend)
        return True

    def draw(self, f: Frame, dl) -> None:
        end = self.start if self.end is None else self.end
        a, b = f.to_screen(self.start), f.to_screen(end)
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        dl.add_rect_filled(v2(lo), v2(hi), u32(BOX_FILL))
        dl.add_rect(v2(lo), v2(hi), u32(BOX_EDGE), 0.0, 1.0)


def select_box(viewport, state: EditorState, a, b, extend: bool) -> list[str]:
    """Select every object whose pivot (or, for a shape, its whole outline) lies in the
    world box ``a``-``b``; Shift keeps what was selected. Returns the names taken."""
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    sel = state.selection
    if not extend:
        sel.clear_scene()
    pose = state.pose
    taken = []
    for obj in state.doc.draw_order():
        if obj.name in viewport.hidden:
            continue
        loops = viewport._outline(state, obj)
        if loops:
            pts = np.concatenate(loops)
        elif obj.name in pose.world:
            pts = pose_pivot(state, obj.name)[None]
        else:
            continue
        if np.all((pts >= lo) & (pts <= hi)):
            sel.objects.add(obj.name)
            sel.active_object = obj.name
            taken.append(obj.name)
    for path in state.doc.paths:
        pts = viewport._editable_points(state, path)
        for i, p in enumerate(pts):
            if np.all((p >= lo) & (p <= hi)):
                sel.paths.add((path.name, i))
    return taken


def object_anchor(obj) -> np.ndarray:
    """The object's pivot in its own coordinates (format v2 ``anchor``; (0, 0) before)."""
    return np.asarray(getattr(obj, "anchor", (0.0, 0.0)), float)


def pose_pivot(state: EditorState, name: str) -> np.ndarray:
    """World position of an object's pivot at the current frame."""
    m = state.pose.world[name]
    a = object_anchor(state.doc.object(name))
    return m[:2, :2] @ a + m[:2, 2]
