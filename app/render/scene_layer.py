"""The document's objects on the GPU: geometry uploaded once, drawn per pose by uniforms.

Every drawable object becomes a :class:`DrawItem` holding its vertex array. Circles,
rectangles, polygons and meshes keep local-space vertices and get their 3×3 world
matrix as ``u_model``; skinned meshes keep rest vertices and get their skin matrices
through the ``Bones`` uniform block. A frame therefore writes a few uniforms per
object and one small uniform buffer per skin: no per-vertex work on the CPU.

Triangles are stored unindexed (three vertices each) so that every vertex can carry
its triangle's outline mask (:func:`app.render.geometry.outline_edges`): the mesh
programs anti-alias the outline analytically from it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import moderngl
import numpy as np

from app.gl.shaders import load_program, set_uniforms
from app.limits import MAX_BONES
from app.messages import first_line
from app.render import geometry
from app.render.camera import Camera, mat3_bytes
from app.render.gpu import use_premultiplied_blend

NO_TINT = (0.0, 0.0, 0.0, 0.0)
BONE_BLOCK_BINDING = 0


class RenderError(ValueError):
    """A document cannot be drawn (missing texture, broken geometry); the message says where."""


@dataclass
class DrawItem:
    name: str
    kind: str  # "flat" | "textured" | "skinned"
    program: moderngl.Program
    vao: moderngl.VertexArray
    color: tuple[float, float, float]
    buffers: tuple[moderngl.Buffer, ...] = ()
    texture: moderngl.Texture | None = None
    bones: moderngl.Buffer | None = None
    armature: str | None = None


def draw_order(objects: list) -> list:
    """Objects sorted by ``z``, ties in list order (later on top)."""
    indexed = list(enumerate(objects))
    indexed.sort(key=lambda item: (float(item[1].z), item[0]))
    return [obj for _, obj in indexed]


class SceneLayer:
    """GPU resources of every drawable object of a document."""

    def __init__(self, ctx: moderngl.Context, doc, base_dir: Path | None = None,
                 textures: dict[Path, moderngl.Texture] | None = None):
        self.ctx = ctx
        self.base_dir = base_dir
        self.items: list[DrawItem] = []
        # A renderer passes its own texture cache so that rebuilding the layer after an
        # edit (a colour, a radius) does not decode every image again; it then owns them.
        self._owns_textures = textures is None
        self._textures: dict[Path, moderngl.Texture] = {} if textures is None else textures
        objects = list(doc.objects)
        bone_counts = {
            o.name: len(o.bones)
            for o in objects
            if o.kind == "armature"
        }
        try:
            for obj in draw_order(objects):
                item = self._build(obj, bone_counts)
                if item is not None:
                    self.items.append(item)
        except BaseException:
            # a bad object (e.g. a missing texture) must not leave the GPU objects of
            # the ones before it behind: the next attempt builds them all again
            self.release()
            raise

    # -- building ----------------------------------------------------------

    def _build(self, obj, bone_counts: dict[str, int]) -> DrawItem | None:
        kind = obj.kind
        name = obj.name
        color = tuple(float(c) for c in obj.color)[:3]
        if kind == "mesh":
            return self._build_mesh(obj, name, color, bone_counts)
        if kind == "polygon" and len(obj.points) < 3:
            raise RenderError(f"object {name!r}: a polygon needs at least 3 points")
        shape = geometry.shape_geometry(obj)
        if shape is None:
            return None  # empty, armature: nothing to fill
        vertices, triangles, _ = shape
        return self._flat_item(name, color, vertices, triangles)

    def _flat_item(self, name, color, vertices, triangles) -> DrawItem:
        program = load_program(self.ctx, "mesh_flat")
        data = unindexed([np.asarray(vertices)], triangles)
        vbo = self.ctx.buffer(data.tobytes())
        vao = self.ctx.vertex_array(program, [(vbo, "2f 1f", "in_pos", "in_edges")])
        return DrawItem(name, "flat", program, vao, color, buffers=(vbo,))

    def _build_mesh(self, obj, name, color, bone_counts) -> DrawItem:
        vertices = np.asarray(obj.vertices, dtype=np.float32).reshape(-1, 2)
        triangles = np.asarray(obj.triangles, dtype=np.int64).reshape(-1, 3)
        n = len(vertices)
        if len(triangles) and (triangles.min() < 0 or triangles.max() >= n):
            raise RenderError(f"object {name!r}: triangle index out of range (0..{n - 1})")
        uvs = obj.uvs
        texture_name = obj.texture
        texture = None
        if texture_name:
            if uvs is None:
                raise RenderError(f"object {name!r}: a texture needs 'uvs'")
            texture = self._texture(str(texture_name), name)
        skin = obj.skin
        columns = [vertices]
        layout = ["2f"]
        attributes = ["in_pos"]
        defines = {}
        if skin:
            armature = skin.armature
            joints = np.asarray(skin.joints, dtype=np.float32).reshape(-1, 4)
            weights = np.asarray(skin.weights, dtype=np.float32).reshape(-1, 4)
            if len(joints) != n or len(weights) != n:
                raise RenderError(f"object {name!r}: skin needs one joints/weights row per vertex")
            n_bones = bone_counts.get(armature, 0)
            if n_bones > MAX_BONES:
                # Validation refuses such armatures; a document built in code may not be.
                raise RenderError(f"object {name!r}: armature {armature!r} has {n_bones:,} "
                                  f"bones, more than the limit of {MAX_BONES} the skinning "
                                  "shader holds")
            # One size for every skin: any valid document compiles, and one program
            # (one shader compile) serves every skinned mesh.
            defines["MAX_BONES"] = MAX_BONES
            columns += [joints, weights]
            layout += ["4f", "4f"]
            attributes += ["in_joints", "in_weights"]
        if texture is not None:
            columns.append(np.asarray(uvs, dtype=np.float32).reshape(-1, 2))
            layout.append("2f")
            attributes.append("in_uv")
        if skin:
            if texture is not None:
                defines["TEXTURED"] = 1
            program = load_program(self.ctx, "mesh_skinned", defines=defines)
            kind = "skinned"
        else:
            program = load_program(self.ctx, "mesh_textured" if texture else "mesh_flat")
            kind = "textured" if texture else "flat"
        vbo = self.ctx.buffer(unindexed(columns, triangles).tobytes())
        vao = self.ctx.vertex_array(
            program, [(vbo, " ".join(layout) + " 1f", *attributes, "in_edges")]
        )
        item = DrawItem(name, kind, program, vao, color, buffers=(vbo,), texture=texture)
        if skin:
            item.armature = skin.armature
            item.bones = self.ctx.buffer(reserve=32 * defines["MAX_BONES"], dynamic=True)
            program["Bones"].binding = BONE_BLOCK_BINDING
        return item

    def _texture(self, file_name: str, object_name: str) -> moderngl.Texture:
        from app.images import TextureError, decode_image, texture_path

        try:
            path = texture_path(file_name, self.base_dir, object_name)
            cached = self._textures.get(path)
            if cached is not None:
                return cached
            rgba = decode_image(path, f"object {object_name!r}: texture {file_name!r}")
        except TextureError as err:
            raise RenderError(str(err)) from None
        # Bottom row first (UV v=0 at the bottom) and premultiplied, so linear filtering
        # does not bleed the colour of transparent texels into the edges.
        texels = rgba[::-1].astype(np.float32) / 255.0
        texels[..., :3] *= texels[..., 3:4]
        data = np.round(texels * 255.0).astype(np.uint8)
        try:
            texture = self.ctx.texture((data.shape[1], data.shape[0]), 4, data.tobytes())
        except moderngl.Error as err:  # e.g. larger than this driver's GL_MAX_TEXTURE_SIZE
            raise RenderError(f"object {object_name!r}: texture {file_name!r}: "
                              f"OpenGL refused {data.shape[1]}x{data.shape[0]} pixels: "
                              f"{first_line(err)}") from None
        texture.build_mipmaps()
        texture.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
        texture.anisotropy = 4.0
        self._textures[path] = texture
        return texture

    # -- drawing -----------------------------------------------------------

    def draw(
        self,
        pose,
        camera: Camera,
        tint=NO_TINT,
        alpha: float = 1.0,
        only: set[str] | None = None,
    ) -> None:
        """Draw every object at ``pose``; ``tint``/``alpha`` for onion skins, ``only`` a subset."""
        use_premultiplied_blend(self.ctx)
        view = mat3_bytes(camera.view_matrix())
        viewport = (float(camera.size[0]), float(camera.size[1]))
        for item in self.items:
            if only is not None and item.name not in only:
                continue
            opacity = float(pose.opacity.get(item.name, 1.0)) * alpha
            if opacity <= 0.0:
                continue
            uniforms = {"u_view": view, "u_viewport": viewport, "u_color": (*item.color, opacity),
                        "u_tint": tuple(tint)}
            if item.kind == "skinned":
                matrices = pose.skin_matrices.get(item.name)
                if matrices is None:
                    continue
                item.bones.write(bone_rows(matrices))
                item.bones.bind_to_uniform_block(BONE_BLOCK_BINDING)
            else:
                world = pose.world.get(item.name)
                if world is None:
                    continue
                uniforms["u_model"] = mat3_bytes(world)
            if item.texture is not None:
                item.texture.use(0)
                uniforms["u_texture"] = 0
            set_uniforms(item.program, **uniforms)
            item.vao.render(moderngl.TRIANGLES)

    def release(self) -> None:
        for item in self.items:
            item.vao.release()
            for buffer in item.buffers:
                buffer.release()
            if item.bones is not None:
                item.bones.release()
        self.items.clear()
        if self._owns_textures:
            for texture in self._textures.values():
                texture.release()
            self._textures.clear()


def unindexed(columns: list[np.ndarray], triangles) -> np.ndarray:
    """Per-corner vertex rows: the columns (first one = positions) then the outline mask.

    Parameters
    ----------
    columns : list of (n, k_i) arrays, per-vertex attributes; ``columns[0]`` (n, 2) positions
    triangles : (m, 3) int array

    Returns
    -------
    (3m, sum k_i + 1) float32 array, three rows per triangle in corner order.
    """
    tris = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    mask = geometry.outline_edges(columns[0], tris)
    corners = tris.reshape(-1)
    parts = [np.asarray(c, dtype=np.float64).reshape(len(columns[0]), -1)[corners]
             for c in columns]
    parts.append(np.repeat(mask, 3).astype(np.float64)[:, None])
    return np.hstack(parts).astype(np.float32)


def bone_rows(matrices: np.ndarray) -> bytes:
    """Skin matrices (n, 3, 3) as the std140 rows the ``Bones`` block expects (n × 2 vec4)."""
    m = np.asarray(matrices, dtype=np.float32)
    rows = np.zeros((len(m), 2, 4), np.float32)
    rows[:, :, :3] = m[:, :2, :3]
    return rows.tobytes()
