"""Weight paint mode (Ctrl+Tab on a bound mesh): paint how much each bone moves the
mesh's vertices, shown as a heat map of the active bone's weights (blue 0 → red 1).

Left drag paints with a round brush (radius in screen pixels, strength 0..1,
falling off linearly to the edge); 1 / 2 / 3 pick add / subtract / smooth; [ and
] shrink and grow the brush, - and = change its strength; B / Shift+B step to the
next / previous bone (an Alt+click picks the bone under the mouse). Rows stay
normalised (:func:`app.skinning.paint_weights`); one stroke is one undo step.
Ctrl+Tab, Tab or Esc leaves the mode.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from imgui_bundle import imgui

from app.editor.state import EditorState
from app.editor.viewport_tools import Frame, ViewportTool, u32, v2
from app.skinning import dense_weights, pack_weights, paint_weights, vertex_neighbours

MODES = ("add", "subtract", "smooth")
#: A dab per frame scales the brush's strength by this (a stroke of ~20 frames fills).
DAB_SHARE = 0.25
#: Heat-map vertices drawn with blended colours (ImGui's 16-bit indices allow 65,536).
MAX_SMOOTH_VERTICES = 60000


def heat(w: float) -> tuple[float, float, float, float]:
    """Blender's weight colours: blue (0), cyan, green, yellow, red (1)."""
    stops = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 1.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0],
                      [1.0, 0.0, 0.0]])
    x = float(np.clip(w, 0.0, 1.0)) * (len(stops) - 1)
    i = min(int(x), len(stops) - 2)
    c = stops[i] + (stops[i + 1] - stops[i]) * (x - i)
    return float(c[0]), float(c[1]), float(c[2]), 0.55


@dataclass
class WeightPaintTool(ViewportTool):
    mesh: str
    bone: int = 0
    mode: str = "add"
    radius_px: float = 40.0
    strength: float = 0.5
    painting: bool = False
    _links: tuple | None = None
    name = "Weight Paint"

    @classmethod
    def start(cls, state: EditorState) -> WeightPaintTool | None:
        name = state.selection.active_object
        doc = state.doc
        meshes = [n for n in sorted(state.selection.objects) if doc.object(n).kind == "mesh"]
        if name is None or doc.object(name).kind != "mesh":
            name = meshes[0] if meshes else None
        if name is None or doc.object(name).skin is None:
            state.notify("Weight paint: select a mesh bound to an armature (bind it first)")
            return None
        tool = cls(name)
        active = state.selection.active_bone
        arm = doc.object(doc.object(name).skin.armature)
        if active is not None and active[0] == arm.name:
            tool.bone = [b.name for b in arm.bones].index(active[1])
        return tool

    def _armature(self, state: EditorState):
        return state.doc.object(state.doc.object(self.mesh).skin.armature)

    def bone_name(self, state: EditorState) -> str:
        bones = self._armature(state).bones
        return bones[min(self.bone, len(bones) - 1)].name

    def hint(self, state: EditorState) -> str:
        if not self._alive(state):
            return ""
        return (f"Weight paint {self.mesh}, bone {self.bone_name(state)}: {self.mode}, "
                f"radius {self.radius_px:.0f} px, strength {self.strength:.2f}. 1/2/3: mode, "
                "[ ]: radius, - =: strength, B: next bone, Tab: done")

    def _alive(self, state: EditorState) -> bool:
        return any(o.name == self.mesh and o.kind == "mesh" and o.skin is not None
                   for o in state.doc.objects)

    def update(self, f: Frame) -> bool:
        state = f.state
        if not self._alive(state):
            return True
        if self.painting and not state.dragging:
            self.painting = False  # undone meanwhile
        if self.painting:
            if imgui.is_mouse_down(imgui.MouseButton_.left):
                self.dab(f)
            else:
                state.end_drag()
                self.painting = False
            return False
        io = f.io
        if f.key(imgui.Key.tab) or f.key(imgui.Key.escape):
            state.notify(f"Left weight paint of {self.mesh}")
            return True
        n_bones = len(self._armature(state).bones)
        for key, mode in zip((imgui.Key._1, imgui.Key._2, imgui.Key._3), MODES, strict=True):
            if f.key(key):
                self.mode = mode
        if f.key(imgui.Key.left_bracket):
            self.radius_px = max(4.0, self.radius_px / 1.2)
        if f.key(imgui.Key.right_bracket):
            self.radius_px = min(400.0, self.radius_px * 1.2)
        if f.key(imgui.Key.minus):
            self.strength = max(0.05, round(self.strength - 0.05, 2))
        if f.key(imgui.Key.equal):
            self.strength = min(1.0, round(self.strength + 0.05, 2))
        if f.key(imgui.Key.b):
            self.bone = (self.bone + (-1 if io.key_shift else 1)) % n_bones
        if f.clicked():
            if io.key_alt:
                self._pick_bone(f)
            else:
                state.begin_drag(f"Paint weights of {self.mesh}")
                self.painting = True
                self.dab(f)
        return False

    def _pick_bone(self, f: Frame) -> None:
        from app.editor.viewport import _segment_distance

        arm = self._armature(f.state)
        best = None
        for i, bone in enumerate(arm.bones):
            bp = f.state.pose.bones.get((arm.name, bone.name))
            if bp is None:
                continue
            d = _segment_distance(np.asarray(f.world, float), np.asarray(bp.head),
                                  np.asarray(bp.tail))
            if best is None or d < best[0]:
                best = (d, i)
        if best is not None:
            self.bone = best[1]

    def _screen_vertices(self, f: Frame) -> np.ndarray:
        from app.editor.viewport import _mesh_world_vertices

        obj = f.state.doc.object(self.mesh)
        world = _mesh_world_vertices(obj, f.state.pose)
        return f.to_screen(world) if world is not None else np.zeros((0, 2))

    def dab(self, f: Frame) -> None:
        """One brush dab at the mouse: the stroke's part of this frame."""
        state = f.state
        obj = state.doc.object(self.mesh)
        screen = self._screen_vertices(f)
        mouse = np.asarray(f.to_screen(f.world), float)
        d = np.hypot(*(screen - mouse).T) if len(screen) else np.zeros(0)
        falloff = np.clip(1.0 - d / self.radius_px, 0.0, 1.0)
        if not np.any(falloff > 0):
            return
        n_bones = len(self._armature(state).bones)
        dense = dense_weights(obj.skin.joints, obj.skin.weights, n_bones)
        neighbours = self._neighbours(obj) if self.mode == "smooth" else None
        dense = paint_weights(dense, self.bone, falloff * self.strength * DAB_SHARE,
                              self.mode, neighbours)
        joints, weights = pack_weights(dense)
        with state.edit(f"Paint weights of {self.mesh}"):
            obj.skin.joints = [tuple(int(j) for j in row) for row in joints]
            obj.skin.weights = [tuple(float(w) for w in row) for row in weights]
            state.touch(None, geometry=True)

    def _neighbours(self, obj) -> list[np.ndarray]:
        """Vertex neighbours, kept while the mesh's topology stays (a whole stroke)."""
        key = (len(obj.vertices), tuple(map(tuple, obj.triangles)))
        if self._links is None or self._links[0] != key:
            self._links = (key, vertex_neighbours(len(obj.vertices), obj.triangles))
        return self._links[1]

    def cancel(self, state: EditorState) -> None:
        if self.painting:
            state.cancel_drag()

    def draw(self, f: Frame, dl) -> None:
        state = f.state
        if not self._alive(state):
            return
        obj = state.doc.object(self.mesh)
        screen = self._screen_vertices(f)
        if len(screen) == 0:
            return
        n_bones = len(self._armature(state).bones)
        w = dense_weights(obj.skin.joints, obj.skin.weights, n_bones)[:, min(self.bone,
                                                                              n_bones - 1)]
        tris = np.asarray(obj.triangles, int).reshape(-1, 3)
        colors = [u32(heat(float(x))) for x in w]
        if 3 * len(tris) <= MAX_SMOOTH_VERTICES:
            # colours blended across each triangle (ImGui's own primitive calls)
            white = imgui.get_font_tex_uv_white_pixel()
            dl.prim_reserve(3 * len(tris), 3 * len(tris))
            for tri in tris:
                for i in tri:
                    dl.prim_vtx(v2(screen[i]), white, colors[i])
        else:  # too many for one draw call's 16-bit indices: a colour per triangle
            for tri in tris:
                a, b, c = screen[tri]
                dl.add_triangle_filled(v2(a), v2(b), v2(c), u32(heat(float(w[tri].mean()))))
        for p, wi in zip(screen, w, strict=True):
            r, g, b_, _ = heat(float(wi))
            dl.add_circle_filled(v2(p), 3.0, u32((r, g, b_, 1.0)))
        bp = state.pose.bones.get((self._armature(state).name, self.bone_name(state)))
        if bp is not None:
            dl.add_line(v2(f.to_screen(bp.head)), v2(f.to_screen(bp.tail)),
                        u32((1.0, 1.0, 1.0, 0.9)), 3.0)
        if f.hovered:
            dl.add_circle(v2(f.to_screen(f.world)), self.radius_px,
                          u32((1.0, 1.0, 1.0, 0.8)), 0, 1.5)
