"""The Viewport panel: the scene drawn by the renderer, picking and direct posing.

The scene is rendered into an offscreen texture shown as an ImGui image, only
when something visible changed (frame, document revision, view, selection,
hover, size, overlays): an idle editor costs no GPU work here. Picking is a
world-space hit test on the shapes at the current pose (no GPU read-back).

Mouse: click selects (Shift adds), left drag moves an object / rotates a bone
around its head / moves a path point or handle; right click or Esc cancels
the drag; middle drag pans; wheel zooms around the cursor; Home frames all.
"""

from __future__ import annotations

import ctypes
import functools
import math
import time
from dataclasses import dataclass, field

import moderngl
import numpy as np
from imgui_bundle import imgui

from app.editor import edits as commands
from app.editor import ik_panel, motion_trails, pose_clipboard, viewport_keys
from app.editor.state import OVERLAY_NAMES, EditorState
from app.editor.viewport_tools import BoxSelect, Frame, pose_pivot, u32, v2
from app.render import geometry
from app.render.geometry import outline_loops
from app.render.overlays import SELECTION_COLOR, draw_selection
from app.render.scene_layer import RenderError
from app.skinning import skin_vertices
from app.vocabulary import parse_target

FULL_SAMPLES = 1             # the shaders smooth edges themselves; MSAA costs ~4x on software GL
DRAG_BUDGET_S = 0.002        # scene render time per frame, spread, during other panels' drags
PICK_RADIUS_PX = 7.0         # how close (pixels) a click must be to a point or a bone
ZOOM_STEP = 1.15             # one wheel notch
MIN_HEIGHT, MAX_HEIGHT = 1e-3, 1e5
HOVER_COLOR = (1.0, 1.0, 1.0, 0.35)
CAMERA_FRAME_COLOR = (1.0, 1.0, 1.0, 0.18)
EMPTY_AXES_PX = 9.0          # half-length of the cross that shows a selected empty


@dataclass
class Hit:
    kind: str                       # "object" | "bone" | "path_point"
    name: str                       # object or path name
    bone: str | None = None
    index: int = -1                 # path point index


@dataclass
class _Drag:
    hit: Hit | None                 # what is dragged (None = pan)
    start_px: np.ndarray            # mouse position at press, canvas pixels
    start_world: np.ndarray
    start_values: dict[str, float] = field(default_factory=dict)
    # Objects moved by an object drag: name → (start values, inverse parent linear part).
    movers: dict[str, tuple[dict[str, float], np.ndarray | None]] = field(default_factory=dict)
    pivot: np.ndarray | None = None  # bone head (world)
    started: bool = False
    refused: bool = False


class Viewport:
    def __init__(self, ctx: moderngl.Context, imgui_renderer) -> None:
        self.ctx = ctx
        self.gui = imgui_renderer
        self.renderer = None
        self._renderer_doc = None
        self._seen_revision = -1
        self._render_problem: tuple[int, int] | None = None
        self._seen_geometry = -1
        self.size = (0, 0)            # framebuffer pixels
        self.texture: moderngl.Texture | None = None
        self.fbo: moderngl.Framebuffer | None = None
        self.tex_id = 0
        self.center: np.ndarray | None = None
        self.height = 10.0
        self.frame_all_next = False
        self.origin = (0.0, 0.0)       # canvas top-left, screen (logical) coordinates
        self.scale = 1.0               # framebuffer pixels per logical pixel
        self.drag: _Drag | None = None
        self.hover: Hit | None = None
        self.renders = 0               # GPU renders done (for tests and the benchmark)
        self._render_key = None
        self._render_seconds = 0.0     # how long the last render took (CPU + GPU submit)
        self._last_frame: float | None = None
        self._skipped = 0
        renderer_name = str(ctx.info.get("GL_RENDERER", "")).lower()
        # On a software rasterizer, multisampling is dropped while things move and
        # comes back for the still image (as DCC tools degrade during interaction).
        self.software_gl = any(n in renderer_name for n in ("llvmpipe", "softpipe",
                                                              "swiftshader"))
        self._outline_cache: dict = {}
        self._loops_cache: dict = {}
        self._points_cache: dict = {}
        self.tool_frame: Frame | None = None   # what the active tool saw this frame
        # Objects hidden in the Viewport (H; Alt+H shows them): not drawn, not picked. A
        # view setting, as the overlays are, not part of the document.
        self.hidden: set[str] = set()

    # -- coordinates ----------------------------------------------------------
    @property
    def camera(self):
        from app.render.camera import Camera

        center = self.center if self.center is not None else np.zeros(2)
        return Camera((float(center[0]), float(center[1])), float(self.height),
                      (max(self.size[0], 1), max(self.size[1], 1)))

    def screen_to_pixel(self, x: float, y: float) -> np.ndarray:
        return np.array([(x - self.origin[0]) * self.scale, (y - self.origin[1]) * self.scale])

    def world_to_screen(self, p) -> np.ndarray:
        """World point(s) → screen (logical ImGui) coordinates: for tests and scripts."""
        px = self.camera.world_to_pixel(np.asarray(p, dtype=float))
        return px / self.scale + np.array(self.origin)

    def reset_view(self) -> None:
        """Back to the document camera's framing (a new or reopened document)."""
        self.center = None
        self.hidden.clear()

    def _fit_document_camera(self, doc) -> None:
        cam = doc.camera
        w, h = max(self.size[0], 1), max(self.size[1], 1)
        cam_aspect = 16.0 / 9.0
        height = float(cam.height)
        # Show the whole render frame plus a margin whatever the panel's shape.
        needed = max(height, height * cam_aspect * h / w) * 1.1
        self.center = np.array(cam.center, dtype=float)
        self.height = needed

    def frame_all(self, state: EditorState) -> None:
        """Fit every shape, every object's trajectory and every path (Blender's Home)."""
        doc = state.doc
        pts = [np.asarray(doc.camera.center, float)] if not doc.objects else []
        frames = np.linspace(float(doc.frame_start), float(doc.frame_end), 48)
        try:
            for traj in state.scene.evaluate_many(frames).values():
                pts.extend(traj)
        except Exception:  # an odd document must not stop the view from framing
            pass
        for loops in self._outlines(state).values():
            for loop in loops:
                pts.extend(loop)
        for path in doc.paths:
            pts.extend(np.asarray(path.points, float))
        arr = np.asarray(pts, dtype=float).reshape(-1, 2)
        lo, hi = arr.min(axis=0), arr.max(axis=0)
        w, h = max(self.size[0], 1), max(self.size[1], 1)
        span = hi - lo
        height = max(span[1], span[0] * h / w, 1e-2) * 1.15
        self.center = (lo + hi) / 2
        self.height = float(np.clip(height, MIN_HEIGHT, MAX_HEIGHT))

    # -- GPU resources ----------------------------------------------------------
    def _ensure_target(self, size: tuple[int, int]) -> None:
        if self.texture is not None and self.size == size:
            return
        self._release_target()
        self.size = size
        self.texture = self.ctx.texture(size, 4)
        self.texture.filter = (moderngl.LINEAR, moderngl.LINEAR)
        self.fbo = self.ctx.framebuffer(color_attachments=[self.texture])
        self.tex_id = self.gui.register_texture(self.texture)
        self._render_key = None

    def _release_target(self) -> None:
        if self.texture is not None:
            self.gui.unregister_texture(self.texture)
            self.fbo.release()
            self.texture.release()
            self.texture = self.fbo = None

    def _sync_renderer(self, state: EditorState) -> None:
        from app.render import Renderer

        if (self.renderer is None or self._renderer_doc is not state.doc
                or self.renderer.scene is not state.scene):
            if self.renderer is not None:
                self.renderer.release()
            base = state.path.resolve().parent if state.path is not None else None
            # The editor's evaluator, rebuilt by every edit, serves the renderer too.
            self.renderer = Renderer(self.ctx, state.doc, base_dir=base, scene=state.scene)
            # The spacing ticks change with edits, not frames: a cached layer (playing
            # and scrubbing then draw none of their thousands of segments).
            self.renderer.cache_ticks = True
            self._renderer_doc = state.doc
        elif state.geometry_revision != self._seen_geometry:
            self.renderer.invalidate()
        elif state.revision != self._seen_revision:
            self.renderer.invalidate_animation()
        if state.geometry_revision != self._seen_geometry:
            self._outline_cache.clear()
        self._seen_revision = state.revision
        self._seen_geometry = state.geometry_revision

    # -- the panel ------------------------------------------------------------
    def draw(self, state: EditorState) -> None:
        self._draw_header(state)
        avail = imgui.get_content_region_avail()
        w, h = max(int(avail.x), 8), max(int(avail.y), 8)
        io = imgui.get_io()
        self.scale = float(io.display_framebuffer_scale.x) or 1.0
        size = (max(int(w * self.scale), 8), max(int(h * self.scale), 8))
        self._ensure_target(size)
        self._sync_renderer(state)
        if self.center is None:
            self._fit_document_camera(state.doc)
        if self.frame_all_next:
            self.frame_all_next = False
            self.frame_all(state)
        cursor = imgui.get_cursor_screen_pos()
        self.origin = (cursor.x, cursor.y)
        imgui.invisible_button("##viewport_canvas", imgui.ImVec2(w, h),
                               int(imgui.ButtonFlags_.mouse_button_left
                                   | imgui.ButtonFlags_.mouse_button_right
                                   | imgui.ButtonFlags_.mouse_button_middle))
        state.record_item("viewport:canvas")
        hovered = imgui.is_item_hovered()
        self._handle_input(state, hovered)
        self._render_if_needed(state)
        dl = imgui.get_window_draw_list()
        p0 = imgui.ImVec2(cursor.x, cursor.y)
        p1 = imgui.ImVec2(cursor.x + w, cursor.y + h)
        dl.add_image(imgui.ImTextureRef(self.tex_id), p0, p1, imgui.ImVec2(0, 1),
                     imgui.ImVec2(1, 0))
        if state.auto_key:
            dl.add_rect(p0, p1, imgui.color_convert_float4_to_u32(
                imgui.ImVec4(0.9, 0.25, 0.2, 0.9)), 0.0, 2.0)
        self._draw_hud(state, dl, p0, p1)
        self._draw_tool(state, dl)
        viewport_keys.draw_popups(state)

    def _draw_tool(self, state: EditorState, dl) -> None:
        """The 2-D cursor and the active tool's overlay, over the scene image."""
        if state.cursor is not None:
            c = self.world_to_screen(state.cursor)
            dl.add_circle(v2(c), 7.0, u32((1.0, 1.0, 1.0, 0.8)), 0, 1.5)
            dl.add_circle(v2(c), 8.5, u32((0.9, 0.25, 0.2, 0.8)), 0, 1.0)
            for d in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                dl.add_line(v2(c + np.multiply(d, 4)), v2(c + np.multiply(d, 11)),
                            u32((1.0, 1.0, 1.0, 0.8)), 1.0)
        # the pivots of the selected shapes (Blender's origin dots; an empty's cross
        # marks its own)
        pose = state.pose
        for name in state.selection.objects:
            kind = next((o.kind for o in state.doc.objects if o.name == name), "empty")
            if name in pose.world and name not in self.hidden and kind != "empty":
                try:
                    p = self.world_to_screen(pose_pivot(state, name))
                except KeyError:
                    continue
                # a ring: the shape's own colour stays visible at the pivot itself
                dl.add_circle(v2(p), 4.0, u32((1.0, 0.62, 0.2, 1.0)), 0, 2.0)
                dl.add_circle(v2(p), 5.5, u32((0.0, 0.0, 0.0, 0.6)), 0, 1.0)
        if state.tool is not None and self.tool_frame is not None:
            state.tool.draw(self.tool_frame, dl)

    def _draw_header(self, state: EditorState) -> None:
        # The panel has no background of its own (the image covers it): paint the strip.
        pos = imgui.get_cursor_screen_pos()
        height = imgui.get_frame_height() + 6
        imgui.get_window_draw_list().add_rect_filled(
            pos, imgui.ImVec2(pos.x + imgui.get_content_region_avail().x, pos.y + height),
            imgui.get_color_u32(imgui.Col_.menu_bar_bg))
        imgui.push_style_var(imgui.StyleVar_.frame_padding, imgui.ImVec2(6, 2))
        imgui.push_style_var(imgui.StyleVar_.item_spacing, imgui.ImVec2(4, 4))
        imgui.set_cursor_pos(imgui.ImVec2(6, imgui.get_cursor_pos_y() + 4))
        for name in OVERLAY_NAMES:
            on = state.overlays[name]
            if on:
                imgui.push_style_color(imgui.Col_.button,
                                       imgui.get_style().color_(imgui.Col_.header))
            if imgui.small_button(f"{name.capitalize()}##ov"):
                state.overlays[name] = not on
            state.record_item(f"viewport:overlay:{name}")
            if on:
                imgui.pop_style_color()
            imgui.same_line()
        imgui.spacing()
        imgui.same_line()
        key_on = state.auto_key
        if key_on:
            imgui.push_style_color(imgui.Col_.button, imgui.ImVec4(0.75, 0.2, 0.18, 1.0))
        if imgui.small_button("Auto-key"):
            state.auto_key = not key_on
        state.record_item("viewport:autokey")
        if key_on:
            imgui.pop_style_color()
        if imgui.is_item_hovered():
            imgui.set_tooltip("Insert keys automatically when posing (Shift+Alt+K)")
        imgui.same_line()
        if imgui.small_button("Frame All"):
            self.frame_all_next = True
        imgui.pop_style_var(2)

    def _draw_hud(self, state: EditorState, dl, p0, p1) -> None:
        """Frame number and what is under the mouse, in the canvas corner."""
        text = f"Frame {state.frame:g}"
        if state.tool is not None:
            text += "   " + state.tool.hint(state)
        elif self.drag is not None and self.drag.refused:
            text += "   (animated: turn on Auto-key or press I to key it)"
        elif self.hover is not None:
            h = self.hover
            text += f"   {h.name}" + (f" / {h.bone}" if h.bone else "") + \
                (f" point {h.index}" if h.kind == "path_point" else "")
        pad = 8
        dl.add_text(imgui.ImVec2(p0.x + pad, p1.y - imgui.get_font_size() - pad),
                    imgui.color_convert_float4_to_u32(imgui.ImVec4(1, 1, 1, 0.7)), text)

    # -- rendering ----------------------------------------------------------------
    def _overlay_set(self, state: EditorState) -> set[str]:
        names = {n for n, on in state.overlays.items() if on}
        return names | {"grid"}

    def _render_if_needed(self, state: EditorState) -> None:
        sel = state.selection
        # Scrubbing counts as moving too: the frame changed since the last picture.
        moving = (state.playing or state.dragging or self.drag is not None
                  or state.frame != self._last_frame)
        self._last_frame = state.frame
        samples = 1 if (moving and self.software_gl) else FULL_SAMPLES
        key = (
            samples,
            id(state.doc), state.revision, state.frame, self.size, float(self.center[0]),
            float(self.center[1]), self.height, tuple(sorted(self._overlay_set(state))),
            tuple(sorted(sel.objects)), tuple(sorted(sel.bones)), tuple(sorted(sel.paths)),
            tuple(sorted(self.hidden)),
            sel.active_object, sel.active_bone,
            None if self.hover is None else (self.hover.kind, self.hover.name, self.hover.bone,
                                             self.hover.index),
        )
        if key == self._render_key:
            return
        # While another panel drags (keys in the Graph Editor or Dope Sheet), the scene
        # follows every other frame, a slow one less often (its cost spread to about
        # DRAG_BUDGET_S a frame, at most every 4th): the panel being dragged stays
        # immediate. The frame after the drag differs from the last one drawn (the
        # drag moved something), so the picture is exact once the drag ends.
        if state.dragging and self.drag is None:
            every = min(max(int(self._render_seconds / DRAG_BUDGET_S) + 1, 2), 4)
            self._skipped += 1
            if self._skipped < every:
                return
        self._skipped = 0
        self._render_key = key
        started = time.perf_counter()
        camera = self.camera
        self.renderer.samples = min(samples, self.ctx.max_samples) or 1
        # A drag edits the document every frame: the ticks (every frame of every moving
        # object, re-evaluated and redrawn) follow when it ends, not on each step.
        self.renderer.hold_ticks = state.dragging
        try:
            self.renderer.render(state.frame, self.fbo, self.size, self._overlay_set(state),
                                 camera=camera, pose=self._shown_pose(state))
        except RenderError as exc:
            # e.g. a texture file that is missing: say so once per document state and show
            # an empty viewport; the rest of the editor keeps working
            problem = (id(state.doc), state.revision)
            if problem != self._render_problem:
                self._render_problem = problem
                state.notify(f"Cannot draw the scene: {exc}")
            self.fbo.clear(0.0, 0.0, 0.0, 1.0)
            self.gui.texture_changed()
            return
        self._draw_editor_overlays(state, camera)
        self._render_seconds = time.perf_counter() - started
        # Hand the scene to the rasterizer now: a software one fills it on its own
        # threads while this thread builds the other panels, instead of when the UI
        # pass first samples the image.
        _submit_gl_work()
        self.renders += 1
        self.gui.texture_changed()

    def _shown_pose(self, state: EditorState):
        """The pose to draw: hidden objects at opacity 0 (the renderer skips those)."""
        pose = state.pose
        if not self.hidden:
            return pose
        import dataclasses

        opacity = {n: (0.0 if n in self.hidden else v) for n, v in pose.opacity.items()}
        return dataclasses.replace(pose, opacity=opacity)

    def _draw_editor_overlays(self, state: EditorState, camera) -> None:
        lines, markers = self.renderer.lines, self.renderer.markers
        doc = state.doc
        cam = doc.camera
        half = np.array([cam.height * 16 / 9, cam.height]) * 0.5
        c = np.asarray(cam.center, float)
        frame_rect = np.array([c - half, [c[0] + half[0], c[1] - half[1]], c + half,
                               [c[0] - half[0], c[1] + half[1]], c - half])
        lines.draw([frame_rect], CAMERA_FRAME_COLOR, 1.0, camera=camera)
        motion_trails.draw(state, lines, markers, camera, self.scale)  # under the selection
        if state.overlays.get("bones"):
            ik_panel.draw_links(state, lines, markers, camera)  # dashed: chain end to IK target
        sel = state.selection
        selected, active = [], []
        for name in sorted(sel.objects):
            (active if name == sel.active_object else selected).extend(
                self._highlight(state, name, camera))
        pose = state.pose
        for ref in sorted(sel.bones):
            if ref in pose.bones:
                outline = _bone_outline(pose.bones[ref].head, pose.bones[ref].tail)
                (active if ref == sel.active_bone else selected).append(outline)
        draw_selection(lines, selected, active, camera=camera, scale=self.scale)
        hov = self.hover
        if hov is not None and hov.kind == "object" and hov.name not in sel.objects:
            hovered = self._highlight(state, hov.name, camera)
            if hovered:
                lines.draw(hovered, HOVER_COLOR, 1.5 * self.scale, camera=camera)
        if hov is not None and hov.kind == "bone" and (hov.name, hov.bone) in pose.bones:
            b = pose.bones[(hov.name, hov.bone)]
            lines.draw([_bone_outline(b.head, b.tail)], HOVER_COLOR, 2.0, camera=camera)
        if state.overlays.get("handles") and sel.paths:
            pts = []
            for name, index in sel.paths:
                try:
                    p = self._editable_points(state, doc.path(name))
                except KeyError:
                    continue
                if 0 <= index < len(p):
                    pts.append(p[index])
            if pts:
                markers.draw(pts, "circle", 9.0, SELECTION_COLOR, selected=True, camera=camera)

    def _highlight(self, state: EditorState, name: str, camera) -> list[np.ndarray]:
        """The world polylines that show object ``name`` selected (or hovered).

        A shape: its outline. An armature: all its bones (none when some of its
        bones are selected: those are highlighted one by one). An empty has no
        shape of its own: the outline of the shapes it carries, for a click on a
        shape selects the animated rig above it (the ball under ``ball_rig``) and
        the animator must see what was picked; a carried shape lying inside
        another (the ball's highlight spot) adds no line, as the outline of their
        union would not. An empty that carries no shape shows as a small cross.
        """
        doc = state.doc
        try:
            obj = doc.object(name)
        except KeyError:
            return []
        own = self._outline(state, obj)
        if own is not None:
            return own
        pose = state.pose
        if obj.kind == "armature":
            if any(arm == name for arm, _ in state.selection.bones):
                return []  # its selected bones are highlighted one by one
            return [_bone_outline(b.head, b.tail) for (arm, _), b in pose.bones.items()
                    if arm == name]
        if obj.kind != "empty" or name not in pose.world:
            return []
        carried = [loop for d in _descendants(doc, name)
                   for loop in (self._outline(state, d) or [])]
        if carried:
            return _outermost(carried)
        reach = EMPTY_AXES_PX * self.scale / camera.pixels_per_unit
        o = pose.world[name][:2, 2]
        return [np.array([o - (reach, 0.0), o + (reach, 0.0)]),
                np.array([o - (0.0, reach), o + (0.0, reach)])]

    # -- geometry for picking and outlines ---------------------------------------
    def _outlines(self, state: EditorState) -> dict[str, list[np.ndarray]]:
        """World outline loops of every shape at the current pose."""
        out = {}
        for obj in state.doc.objects:
            outline = self._outline(state, obj)
            if outline is not None:
                out[obj.name] = outline
        return out

    def _outline(self, state: EditorState, obj) -> list[np.ndarray] | None:
        """World outline loops of one shape at the current pose (None: not a shape),
        cached per revision and frame.

        Computed on demand: a frame draws the outlines of the selection only, and
        picking asks for the rest just when the mouse is over the canvas.
        """
        key = ("outlines", state.revision, state.frame)
        if self._outline_cache.get("_key") != key:
            self._outline_cache = {"_key": key}
        cache = self._outline_cache
        if obj.name not in cache:
            loops = self._mesh_loops(state, obj) if obj.kind == "mesh" else None
            cache[obj.name] = _world_outline(obj, state.pose, loops)
        return cache[obj.name]

    def _mesh_loops(self, state: EditorState, obj) -> list[np.ndarray]:
        """A mesh's outline as vertex-index loops: topology only, so cached until the
        geometry changes (a posed or skinned mesh keeps its loops)."""
        key = (id(state.doc), state.geometry_revision)
        if self._loops_cache.get("_key") != key:
            self._loops_cache = {"_key": key}
        if obj.name not in self._loops_cache:
            self._loops_cache[obj.name] = outline_loops(obj.vertices, obj.triangles)
        return self._loops_cache[obj.name]

    def _editable_points(self, state: EditorState, path) -> np.ndarray:
        """A path's draggable points, cached per document revision: building the Path2D
        (arc-length table included) is too slow to repeat on every hovered frame."""
        key = (id(state.doc), state.revision)
        if self._points_cache.get("_key") != key:
            self._points_cache = {"_key": key}
        if path.name not in self._points_cache:
            self._points_cache[path.name] = np.asarray(path.to_path2d().editable_points(),
                                                       dtype=float)
        return self._points_cache[path.name]

    def pick(self, state: EditorState, px: np.ndarray, exact: bool = False) -> Hit | None:
        """What a click at canvas pixel ``px`` selects.

        Path points first, then bones, then shapes. A shape that carries no
        animation of its own under an animated parent picks that parent (the
        "rig" the animator keys, as the ball under its rig in the demo) unless
        ``exact`` (Ctrl+click) asks for the shape itself.
        """
        hit = self._pick_raw(state, px)
        if hit is not None and hit.kind == "object" and not exact:
            hit = Hit("object", _animated_owner(state, hit.name))
        return hit

    def _pick_raw(self, state: EditorState, px: np.ndarray) -> Hit | None:
        camera = self.camera
        world = camera.pixel_to_world(px)
        tol_world = PICK_RADIUS_PX * self.scale / camera.pixels_per_unit
        doc = state.doc
        if state.overlays.get("handles"):
            best = None
            for path in doc.paths:
                try:
                    pts = self._editable_points(state, path)
                except Exception:
                    continue
                if len(pts) == 0:
                    continue
                d = np.hypot(*(pts - world).T)
                i = int(np.argmin(d))
                if d[i] <= tol_world and (best is None or d[i] < best[0]):
                    best = (d[i], Hit("path_point", path.name, index=i))
            if best is not None:
                return best[1]
        pose = state.pose
        # An IK target sits on its chain's end (it is made at the tail): it comes before
        # the bones, or the bone would always shadow it.
        for name in ik_panel.target_objects(doc):
            if name in pose.world and name not in self.hidden and \
                    np.hypot(*(pose.world[name][:2, 2] - world)) <= tol_world * 1.5:
                return Hit("object", name)
        if state.overlays.get("bones") or any(o.kind == "armature" for o in doc.objects):
            best = None
            for (arm, bone), bp in pose.bones.items():
                d = _segment_distance(world, np.asarray(bp.head), np.asarray(bp.tail))
                if d <= tol_world and (best is None or d < best[0]):
                    best = (d, Hit("bone", arm, bone))
            if best is not None:
                return best[1]
        outlines = self._outlines(state)
        for obj in reversed(doc.draw_order()):
            if obj.name in self.hidden:
                continue
            if obj.name in outlines and obj.kind != "armature":
                if obj.kind == "mesh":
                    if _point_in_mesh(world, obj, pose):
                        return Hit("object", obj.name)
                elif _point_in_polygon(world, outlines[obj.name][0]):
                    return Hit("object", obj.name)
            elif obj.kind == "empty" and obj.name in pose.world:
                if np.hypot(*(pose.world[obj.name][:2, 2] - world)) <= tol_world * 1.5:
                    return Hit("object", obj.name)
        return None

    # -- input ----------------------------------------------------------------------
    def _handle_input(self, state: EditorState, hovered: bool) -> None:
        io = imgui.get_io()
        mouse = imgui.get_mouse_pos()
        px = self.screen_to_pixel(mouse.x, mouse.y)
        camera = self.camera
        if hovered and self.drag is None:
            self.hover = self.pick(state, px, exact=io.key_ctrl)
        elif not hovered and self.drag is None:
            self.hover = None
        # Zoom around the cursor: the world point under it stays put.
        if hovered and io.mouse_wheel != 0.0:
            anchor = camera.pixel_to_world(px)
            factor = ZOOM_STEP ** (-io.mouse_wheel)
            new_h = float(np.clip(self.height * factor, MIN_HEIGHT, MAX_HEIGHT))
            self.center = anchor + (self.center - anchor) * (new_h / self.height)
            self.height = new_h
        if hovered and imgui.is_mouse_clicked(imgui.MouseButton_.middle):
            self.drag = _Drag(None, px, camera.pixel_to_world(px))
        if self.drag is not None and self.drag.hit is None:
            if imgui.is_mouse_down(imgui.MouseButton_.middle):
                # Pan: keep the grabbed world point under the cursor.
                now = camera.pixel_to_world(px)
                self.center = self.center - (now - self.drag.start_world)
            else:
                self.drag = None
            return
        frame = Frame(self, state, hovered, px, camera.pixel_to_world(px))
        self.tool_frame = frame
        if hovered and io.key_shift and imgui.is_mouse_clicked(imgui.MouseButton_.right):
            state.cursor = tuple(float(v) for v in frame.world)  # Blender: Shift+right click
            return
        if state.tool is not None:
            frame.keys = not io.want_text_input or state.tool.takes_text
            if self._run_tool(state, frame):
                state.tool = None
            return
        if hovered and not io.want_text_input:
            self._keyboard(state)
            viewport_keys.handle(frame)
            if state.tool is not None:
                return
        if hovered and self.drag is None and imgui.is_mouse_clicked(imgui.MouseButton_.right):
            viewport_keys.open_context_menu()
            return
        if hovered and imgui.is_mouse_clicked(imgui.MouseButton_.left):
            if motion_trails.press(state, self, frame):  # a trail's key or handle
                return
            self._press(state, px)
        drag = self.drag
        if drag is None:
            return
        cancel = imgui.is_mouse_clicked(imgui.MouseButton_.right) or \
            imgui.is_key_pressed(imgui.Key.escape)
        if cancel:
            if drag.started:
                state.cancel_drag()
            self.drag = None
            return
        if imgui.is_mouse_down(imgui.MouseButton_.left):
            moved = np.hypot(*(px - drag.start_px)) > io.mouse_drag_threshold * self.scale
            if moved and not drag.started and drag.hit is not None:
                drag.started = True
                state.begin_drag(_drag_label(drag.hit))
            if drag.started:
                self._drag_to(state, drag, px)
        else:
            if drag.started:
                state.end_drag()
            self.drag = None

    @staticmethod
    def _run_tool(state: EditorState, frame: Frame) -> bool:
        """One frame of the active tool; True when it is done. An edit the document
        refuses (a check the tool did not foresee) is a status-bar line, the drag in
        progress is undone, and the tool ends: nothing half-made stays."""
        from app.validation import DocumentError

        try:
            return state.tool.update(frame)
        except (commands.EditRefused, DocumentError) as exc:
            state.notify(f"{state.tool.name}: {exc}")
            if state.dragging:
                state.cancel_drag()
            return True

    def _keyboard(self, state: EditorState) -> None:
        io = imgui.get_io()
        if pose_clipboard.shortcuts(state):  # Ctrl+C / Ctrl+V / Ctrl+Shift+V
            return
        if imgui.is_key_pressed(imgui.Key.home, False):
            self.frame_all(state)
        # Shift+I and Ctrl+Alt+I are Add / Remove IK (app/editor/viewport_keys.py).
        if imgui.is_key_pressed(imgui.Key.i, False) and not io.key_ctrl and not io.key_shift:
            targets = commands.transform_targets(state)
            if not targets:
                state.notify("Select an object or a bone to key it")
            elif io.key_alt:
                with state.edit("Delete keys"):
                    deleted = [t for t in targets if commands.delete_key(state, t)]
                state.notify(f"Deleted {len(deleted)} key(s)")
            else:
                with state.edit("Insert keys"):
                    for t in targets:
                        commands.insert_key(state, t)
                state.notify(f"Inserted {len(targets)} key(s) at frame {state.frame:g}")
        if imgui.is_key_pressed(imgui.Key.a, False) and io.key_alt:
            state.selection.clear_scene()
        if imgui.is_key_pressed(imgui.Key.k, False) and io.key_alt and io.key_shift:
            state.auto_key = not state.auto_key

    def _press(self, state: EditorState, px: np.ndarray) -> None:
        hit = self.pick(state, px, exact=imgui.get_io().key_ctrl)
        sel = state.selection
        shift = imgui.get_io().key_shift
        if hit is None:
            # Empty space: a drag draws a selection box (a click is an empty box).
            state.tool = BoxSelect(start=self.camera.pixel_to_world(px), extend=shift)
            return
        if hit.kind == "object":
            # Pressing on a selected object keeps the selection: the drag moves them all.
            if shift or hit.name not in sel.objects or sel.bones:
                sel.select_object(hit.name, extend=shift)
            else:
                sel.active_object = hit.name
        elif hit.kind == "bone":
            sel.select_bone(hit.name, hit.bone, extend=shift)
        else:
            if not shift:
                sel.clear_scene()
            sel.paths.add((hit.name, hit.index))
        self._select_tracks_of(state, hit)
        self.drag = _Drag(hit, px, self.camera.pixel_to_world(px))
        self._prepare_drag(state, self.drag)

    @staticmethod
    def _select_tracks_of(state: EditorState, hit: Hit) -> None:
        """Make the clicked thing's first track the active channel (Graph Editor shows it)."""
        for i, track in enumerate(state.doc.tracks):
            if parse_target(track.target)[:2] == (hit.name, hit.bone or None):
                state.selection.active_track = i
                return

    def _prepare_drag(self, state: EditorState, drag: _Drag) -> None:
        hit = drag.hit
        values = state.pose.values
        pose = state.pose
        if hit.kind == "object":
            movers = sorted(state.selection.objects | {hit.name}) \
                if hit.name in state.selection.objects else [hit.name]
            chosen = set(movers)
            for name in movers:
                obj = state.doc.object(name)
                if obj.follow_path is not None and name != hit.name:
                    continue  # rides its own path: only the grabbed one slides along it
                if chosen & set(commands.ancestors(state.doc, obj.parent)):
                    continue  # follows a moved ancestor already (as in Blender)
                start = {p: float(values.get(f"{name}/{p}", obj.props[p]))
                         for p in ("location.x", "location.y", "path_offset")}
                parent = obj.parent
                inverse = None
                if parent is not None and parent in pose.world:
                    # Location is in the parent's space: world deltas map through its inverse.
                    inverse = np.linalg.inv(pose.world[parent][:2, :2])
                drag.movers[name] = (start, inverse)
            # the grabbed one may ride a selected ancestor (Shift+click on a child)
            drag.start_values = drag.movers.get(hit.name, ({}, None))[0]
        elif hit.kind == "bone":
            bp = pose.bones[(hit.name, hit.bone)]
            drag.pivot = np.asarray(bp.head, float)
            target = f"{hit.name}/{hit.bone}/rotation"
            drag.start_values["rotation"] = commands.current_value(state, target)
        elif hit.kind == "path_point":
            point = self._editable_points(state, state.doc.path(hit.name))[hit.index]
            drag.start_values["x"], drag.start_values["y"] = float(point[0]), float(point[1])

    def _drag_to(self, state: EditorState, drag: _Drag, px: np.ndarray) -> None:
        hit = drag.hit
        world = self.camera.pixel_to_world(px)
        delta = world - drag.start_world
        if hit.kind == "object":
            obj = state.doc.object(hit.name)
            if obj.follow_path is not None and len(drag.movers) == 1:
                self._drag_along_path(state, obj, world, drag)
                return
            values = {}
            for name, (start, inverse) in drag.movers.items():
                if state.doc.object(name).follow_path is not None:
                    continue
                local = inverse @ delta if inverse is not None else delta
                values[f"{name}/location.x"] = start["location.x"] + local[0]
                values[f"{name}/location.y"] = start["location.y"] + local[1]
            drag.refused = not commands.set_values(state, values, _drag_label(hit))
        elif hit.kind == "bone":
            a0 = drag.start_world - drag.pivot
            a1 = world - drag.pivot
            if np.hypot(*a1) < 1e-9 or np.hypot(*a0) < 1e-9:
                return
            turn = math.degrees(math.atan2(a0[0] * a1[1] - a0[1] * a1[0], a0 @ a1))
            target = f"{hit.name}/{hit.bone}/rotation"
            drag.refused = not commands.set_values(
                state, {target: drag.start_values["rotation"] + turn}, f"Rotate {hit.bone}")
        elif hit.kind == "path_point":
            # Relative to where it was grabbed, so a click off its centre never jumps it.
            self._move_path_point(state, hit, drag.start_values["x"] + delta[0],
                                  drag.start_values["y"] + delta[1])

    def _drag_along_path(self, state: EditorState, obj, world, drag: _Drag) -> None:
        """An object riding a path is dragged along it: the drag sets ``path_offset``."""
        path = state.doc.path(obj.follow_path.path).to_path2d()
        u, _pt, _d = path.closest_point(world)
        total = float(path.length)
        fraction = float(path.arc_length(u)) / total if total > 0 else 0.0
        target = f"{obj.name}/path_offset"
        drag.refused = not commands.set_values(state, {target: fraction}, f"Move {obj.name}")

    def _move_path_point(self, state: EditorState, hit: Hit, x: float, y: float) -> None:
        from app.document import MotionPath

        with state.edit(f"Move point of {hit.name}"):
            doc_path = state.doc.path(hit.name)
            p2 = doc_path.to_path2d()
            p2.move_point(hit.index, (float(x), float(y)))
            edited = MotionPath.from_dict({**p2.to_dict(), "name": doc_path.name})
            index = state.doc.paths.index(doc_path)
            state.doc.paths[index] = edited
            state.touch([])

    def release(self) -> None:
        self._release_target()
        if self.renderer is not None:
            self.renderer.release()
            self.renderer = None


# ---------------------------------------------------------------------------
# GL submission
# ---------------------------------------------------------------------------

@functools.cache
def _gl_flush():
    """``glFlush`` of the GL dispatch library (moderngl offers finish only), or None."""
    for name in ("libOpenGL.so.0", "libGL.so.1", "libGL.dylib", "opengl32"):
        try:
            return ctypes.CDLL(name).glFlush
        except (OSError, AttributeError):
            continue
    return None


def _submit_gl_work() -> None:
    """Send the queued GL commands to the driver without waiting for them."""
    flush = _gl_flush()
    if flush is not None:
        flush()


# ---------------------------------------------------------------------------
# Geometry helpers
# ---------------------------------------------------------------------------

def _animated_owner(state: EditorState, name: str) -> str:
    """``name``, or its nearest ancestor that has tracks when ``name`` has none."""
    animated = {parse_target(t.target)[0] for t in state.doc.tracks}
    if name in animated:
        return name
    for ancestor in commands.ancestors(state.doc, name)[1:]:
        if ancestor in animated:
            return ancestor
    return name


def _drag_label(hit: Hit) -> str:
    if hit.kind == "bone":
        return f"Rotate {hit.bone}"
    if hit.kind == "path_point":
        return f"Move point of {hit.name}"
    return f"Move {hit.name}"


def _descendants(doc, name: str) -> list:
    """Every object below ``name`` in the hierarchy, in document order."""
    children: dict[str | None, list] = {}
    for obj in doc.objects:
        children.setdefault(obj.parent, []).append(obj)
    found, stack = [], [name]
    while stack:  # the document has no parent cycles (checked on load)
        for child in children.get(stack.pop(), ()):
            found.append(child)
            stack.append(child.name)
    order = {o.name: i for i, o in enumerate(doc.objects)}
    return sorted(found, key=lambda o: order[o.name])


def _local_outline(obj) -> np.ndarray | None:
    """The closed outline of a circle, rectangle or polygon in its own coordinates, as
    the renderer tessellates it (so the highlight follows the drawn edge)."""
    if obj.kind == "circle":
        ring = geometry.circle(obj.radius)[0][1:]
        return np.vstack([ring, ring[:1]])
    if obj.kind == "rectangle":
        corners = geometry.rectangle(obj.width, obj.height)[0]
        return np.vstack([corners, corners[:1]])
    if obj.kind == "polygon" and len(obj.points) >= 3:
        pts = np.asarray(obj.points, float)
        return np.vstack([pts, pts[:1]])
    return None


def _world_outline(obj, pose, mesh_loops=None) -> list[np.ndarray] | None:
    """The closed world outline loops of a shape at ``pose`` (None: no shape or not
    posed); a mesh's from its vertex-index ``mesh_loops``."""
    if obj.name not in pose.world:
        return None
    if obj.kind == "mesh":
        world = _mesh_world_vertices(obj, pose)
        if world is None or not mesh_loops:
            return None
        return [world[loop] for loop in mesh_loops]
    local = _local_outline(obj)
    if local is None:
        return None
    m = pose.world[obj.name]
    return [local @ m[:2, :2].T + m[:2, 2]]


def _outermost(loops: list[np.ndarray]) -> list[np.ndarray]:
    """The loops that do not lie wholly inside another of them."""
    if len(loops) < 2:
        return loops
    lo = np.array([loop.min(axis=0) for loop in loops])
    hi = np.array([loop.max(axis=0) for loop in loops])
    # Only a loop whose box holds another's can hold that loop: the point test, which
    # costs points × edges, runs on those pairs alone (many carried shapes stay cheap).
    holds = (lo[:, None] <= lo[None]).all(axis=2) & (hi[:, None] >= hi[None]).all(axis=2)
    np.fill_diagonal(holds, False)
    inside = [any(len(loops[j]) > 3 and _points_in_polygon(loop, loops[j]).all()
                  for j in np.flatnonzero(holds[:, i]))
              for i, loop in enumerate(loops)]
    return [loop for loop, hidden in zip(loops, inside, strict=True) if not hidden]


def _mesh_world_vertices(obj, pose) -> np.ndarray | None:
    verts = np.asarray(obj.vertices, float)
    if len(verts) == 0:
        return None
    skin_m = pose.skin_matrices.get(obj.name)
    if obj.skin is not None and skin_m is not None and len(skin_m):
        return skin_vertices(verts, obj.skin.joints, obj.skin.weights, skin_m)
    m = pose.world.get(obj.name)
    if m is None:
        return None
    return verts @ m[:2, :2].T + m[:2, 2]


def _boundary_loop(world: np.ndarray, triangles) -> np.ndarray:
    """The longest outline loop of a mesh as points (all of them: :func:`outline_loops`)."""
    loops = outline_loops(world, triangles)
    return world[max(loops, key=len)] if loops else np.asarray(world)


def _points_in_polygon(points: np.ndarray, loop: np.ndarray) -> np.ndarray:
    """Even-odd rule on a closed polyline, vectorized over points × edges."""
    p = np.asarray(points, float).reshape(-1, 2)[:, None, :]
    a, b = loop[None, :-1], loop[None, 1:]
    crosses = (a[..., 1] > p[..., 1]) != (b[..., 1] > p[..., 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        x_at = a[..., 0] + (p[..., 1] - a[..., 1]) * (b[..., 0] - a[..., 0]) \
            / (b[..., 1] - a[..., 1])
    return np.count_nonzero(crosses & (p[..., 0] < x_at), axis=1) % 2 == 1


def _point_in_polygon(p: np.ndarray, loop: np.ndarray) -> bool:
    return bool(_points_in_polygon(p, loop)[0])


def _point_in_mesh(p: np.ndarray, obj, pose) -> bool:
    verts = _mesh_world_vertices(obj, pose)
    if verts is None:
        return False
    tris = np.asarray(obj.triangles, int).reshape(-1, 3)
    a, b, c = verts[tris[:, 0]], verts[tris[:, 1]], verts[tris[:, 2]]

    def cross(u, v, w):
        return (v[:, 0] - u[:, 0]) * (w[1] - u[:, 1]) - (v[:, 1] - u[:, 1]) * (w[0] - u[:, 0])

    d1, d2, d3 = cross(a, b, p), cross(b, c, p), cross(c, a, p)
    neg = (d1 < 0) | (d2 < 0) | (d3 < 0)
    pos = (d1 > 0) | (d2 > 0) | (d3 > 0)
    return bool(np.any(~(neg & pos)))


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    denom = float(ab @ ab)
    t = 0.0 if denom == 0 else float(np.clip((p - a) @ ab / denom, 0.0, 1.0))
    return float(np.hypot(*(a + t * ab - p)))


def _bone_outline(head, tail) -> np.ndarray:
    head, tail = np.asarray(head, float), np.asarray(tail, float)
    axis = tail - head
    across = np.array([-axis[1], axis[0]])
    return np.array([head, head + 0.2 * axis + 0.1 * across, tail,
                     head + 0.2 * axis - 0.1 * across, head])
