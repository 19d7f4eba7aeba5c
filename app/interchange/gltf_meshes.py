"""glTF meshes, materials, textures and skins of a document's objects.

Shapes become triangle meshes (the renderer's own tessellation,
:func:`app.render.geometry.shape_geometry`) with an unlit material of the
object's colour; skinned meshes get JOINTS_0 / WEIGHTS_0 and a skin whose
inverse bind matrices are the bones' rest matrices inverted. Textures are read
through :mod:`app.images` (inside the document's folder or the bundled assets
only, size-checked before decoding) and embedded as PNG encoded again from the
decoded pixels, never as the file's own bytes.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from app.interchange.gltf_channels import ExportError
from app.interchange.gltf_io import (
    ARRAY_BUFFER,
    ELEMENT_ARRAY_BUFFER,
    FLOAT,
    UNSIGNED_BYTE,
    UNSIGNED_INT,
    UNSIGNED_SHORT,
    GltfBuilder,
)
from app.interchange.gltf_tolerance import box_corners
from app.render.geometry import shape_geometry  # numpy only: the renderer's own tessellation


def srgb_to_linear(c: np.ndarray) -> np.ndarray:
    """Document colours are sRGB (drawn as is); glTF's baseColorFactor is linear."""
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


class MeshWriter:
    """Writes the meshes of ``doc`` into ``builder`` and attaches them to the object nodes.

    ``node_of`` maps an object to the node that draws it, ``bone_node`` an
    (armature, bone) pair to its joint node, and ``add_node`` adds a root node
    (skinned meshes sit at the root: glTF ignores a skinned node's transform).
    """

    def __init__(self, builder: GltfBuilder, doc, base_dir: Path | None,
                 opacity: dict[str, float], node_of: dict[str, int],
                 bone_node: dict[tuple[str, str], int], add_node: Callable[..., int]):
        self.b, self.doc, self.base_dir, self.opacity = builder, doc, base_dir, opacity
        self.objects = {o.name: o for o in doc.objects}
        self.node_of, self.bone_node, self.add_node = node_of, bone_node, add_node
        self.textures: dict[Path, int] = {}
        self.geometry_accessors: dict[tuple, int] = {}
        self.used_unlit = False
        # Corners of what each node draws, in its own coordinates (for the
        # world tolerance, see gltf_tolerance): meshes, and skinned vertices in
        # the rest space of each joint they follow.
        self.points: dict[int, np.ndarray] = {}

    def meshes(self) -> None:
        shapes: dict[tuple, tuple | None] = {}  # circles and rectangles by their sizes
        for obj in self.doc.objects:
            key = {"circle": (obj.radius,), "rectangle": (obj.width, obj.height)}.get(obj.kind)
            if key is not None and (obj.kind, *key) in shapes:
                geometry = shapes[(obj.kind, *key)]
            else:
                geometry = shape_geometry(obj)
                if geometry is not None:
                    vertices, triangles, uvs = geometry
                    triangles = triangles[self.non_degenerate(vertices, triangles)]
                    geometry = (vertices, triangles, uvs) if len(triangles) else None
                if key is not None:
                    shapes[(obj.kind, *key)] = geometry
            if geometry is None:
                continue
            vertices, triangles, uvs = geometry
            skin = getattr(obj, "skin", None) if obj.kind == "mesh" else None
            mesh = self.add_mesh(obj, vertices, triangles, uvs, skin)
            if skin is None:
                self.b.gltf["nodes"][self.node_of[obj.name]]["mesh"] = mesh
                self.add_points(self.node_of[obj.name], box_corners(vertices))
            else:
                # A skinned mesh node's own transform is ignored by glTF (and must
                # sit at the root): its vertices are posed by the joints alone.
                node = self.add_node(f"{obj.name}.skinned", None, ((0, 0), 0.0, (1, 1)),
                                     {"inbetween": {"skinned_mesh": obj.name}})
                self.b.gltf["nodes"][node]["mesh"] = mesh
                self.b.gltf["nodes"][node]["skin"] = self.add_skin(obj, skin)

    @staticmethod
    def non_degenerate(vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
        p = vertices[triangles]
        cross = ((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
                 - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0]))
        scale = float(np.ptp(vertices, axis=0).max()) or 1.0
        distinct = ((triangles[:, 0] != triangles[:, 1]) & (triangles[:, 1] != triangles[:, 2])
                    & (triangles[:, 0] != triangles[:, 2]))
        return distinct & (np.abs(cross) > 1e-12 * scale * scale)

    def add_mesh(self, obj, vertices, triangles, uvs, skin) -> int:
        positions = np.column_stack([vertices, np.zeros(len(vertices))])
        attributes = {"POSITION": self.accessor(positions, FLOAT, "VEC3",
                                                target=ARRAY_BUFFER, bounds=True)}
        texture = self.add_texture(obj) if obj.kind == "mesh" and obj.texture else None
        if texture is not None and uvs is None:
            raise ExportError(f"object {obj.name!r}: a texture needs 'uvs'")
        if texture is not None:
            # Document UVs have v = 0 at the bottom of the image, glTF at the top.
            tex = np.column_stack([uvs[:, 0], 1.0 - uvs[:, 1]])
            attributes["TEXCOORD_0"] = self.accessor(tex, FLOAT, "VEC2", target=ARRAY_BUFFER)
        if skin is not None:
            joints, weights = self.skin_attributes(skin)
            ctype = UNSIGNED_BYTE if joints.max(initial=0) < 256 else UNSIGNED_SHORT
            attributes["JOINTS_0"] = self.accessor(joints, ctype, "VEC4", target=ARRAY_BUFFER)
            attributes["WEIGHTS_0"] = self.accessor(weights, FLOAT, "VEC4", target=ARRAY_BUFFER)
        index_type = UNSIGNED_SHORT if len(vertices) < 65535 else UNSIGNED_INT
        indices = self.accessor(triangles.reshape(-1), index_type, "SCALAR",
                                target=ELEMENT_ARRAY_BUFFER)
        material = self.add_material(obj, texture)
        return self.b.append("meshes", {
            "name": obj.name,
            "primitives": [{"attributes": attributes, "indices": indices,
                            "material": material, "mode": 4}],
        })

    def accessor(self, values: np.ndarray, component_type: int, accessor_type: str,
                 **options) -> int:
        """A geometry accessor, shared by every mesh with the same data: ten thousand
        circles of one radius store their vertices once (meshes differ only in
        their materials)."""
        values = np.ascontiguousarray(values)
        key = (values.tobytes(), values.dtype.str, values.shape, component_type, accessor_type,
               tuple(sorted(options.items())))
        index = self.geometry_accessors.get(key)
        if index is None:
            index = self.b.add_accessor(values, component_type, accessor_type, **options)
            self.geometry_accessors[key] = index
        return index

    @staticmethod
    def skin_attributes(skin) -> tuple[np.ndarray, np.ndarray]:
        """JOINTS_0 / WEIGHTS_0: duplicate joints merged, unused slots zeroed, sums of 1."""
        joints = np.asarray(skin.joints, dtype=np.int64).reshape(-1, 4).copy()
        weights = np.asarray(skin.weights, dtype=np.float64).reshape(-1, 4).copy()
        for slot in range(1, 4):
            for other in range(slot):
                same = (joints[:, slot] == joints[:, other]) & (weights[:, other] > 0)
                weights[same, other] += weights[same, slot]
                weights[same, slot] = 0.0
        weights[weights < 0] = 0.0
        joints[weights == 0] = 0
        total = weights.sum(axis=1, keepdims=True)
        weights = np.where(total > 0, weights / np.where(total > 0, total, 1.0), [1.0, 0, 0, 0])
        w32 = weights.astype(np.float32)
        # Put the float32 rounding residue on the largest weight so each row sums to 1.
        big = np.argmax(w32, axis=1)
        rows = np.arange(len(w32))
        w32[rows, big] += np.float32(1.0) - w32.sum(axis=1, dtype=np.float32)
        return joints, w32

    def add_skin(self, obj, skin) -> int:
        from app.scene import trs_matrices

        arm = self.objects[skin.armature]
        rest = np.zeros((len(arm.bones), 3, 3))
        index = {b.name: i for i, b in enumerate(arm.bones)}
        for i, bone in enumerate(arm.bones):
            local = trs_matrices(bone.head[0], bone.head[1], bone.rest_rotation, 1.0, 1.0)
            rest[i] = local if bone.parent is None else rest[index[bone.parent]] @ local
        inverse = np.linalg.inv(rest)
        self.joint_points(arm, inverse, obj, skin)
        ibm = np.zeros((len(arm.bones), 4, 4))
        ibm[:, :2, :2] = inverse[:, :2, :2]
        ibm[:, :2, 3] = inverse[:, :2, 2]
        ibm[:, 2, 2] = ibm[:, 3, 3] = 1.0
        columns = np.transpose(ibm, (0, 2, 1)).reshape(len(arm.bones), 16)  # column-major
        accessor = self.b.add_accessor(columns, FLOAT, "MAT4")
        joints = [self.bone_node[(arm.name, b.name)] for b in arm.bones]
        return self.b.append("skins", {
            "name": obj.name,
            "joints": joints,
            "inverseBindMatrices": accessor,
            "skeleton": self.node_of[arm.name],
        })

    def add_points(self, node: int, corners: np.ndarray) -> None:
        known = self.points.get(node)
        self.points[node] = corners if known is None else box_corners(np.vstack([known,
                                                                                  corners]))

    def joint_points(self, arm, inverse: np.ndarray, obj, skin) -> None:
        """Each joint's share of the skinned vertices, in its rest space."""
        vertices = np.asarray(obj.vertices, dtype=np.float64).reshape(-1, 2)
        joints = np.asarray(skin.joints, dtype=np.int64).reshape(-1, 4)
        weights = np.asarray(skin.weights, dtype=np.float64).reshape(-1, 4)
        for j, bone in enumerate(arm.bones):
            follows = np.any((joints == j) & (weights > 0), axis=1)
            if follows.any():
                rest = vertices[follows] @ inverse[j, :2, :2].T + inverse[j, :2, 2]
                self.add_points(self.bone_node[(arm.name, bone.name)], box_corners(rest))

    def add_texture(self, obj) -> int:
        from app.images import TextureError, decode_image, encode_png, texture_path

        try:
            path = texture_path(obj.texture, self.base_dir, obj.name)
            if path not in self.textures:
                # Decoded, checked and encoded again: only pixels leave in the file,
                # never the bytes of whatever the name pointed at.
                rgba = decode_image(path, f"object {obj.name!r}: texture {obj.texture!r}")
                image = self.b.add_image(encode_png(rgba), "image/png")
                self.textures[path] = self.b.append("textures", {"source": image})
        except TextureError as err:
            raise ExportError(str(err)) from None
        return self.textures[path]

    def add_material(self, obj, texture: int | None) -> int:
        self.used_unlit = True
        opacity = float(self.opacity.get(obj.name, 1.0))
        color = [float(c) for c in srgb_to_linear(obj.color)] + [opacity]
        pbr: dict = {"baseColorFactor": color, "metallicFactor": 0.0, "roughnessFactor": 1.0}
        if texture is not None:
            pbr["baseColorTexture"] = {"index": texture}
        material = {
            "name": obj.name,
            "pbrMetallicRoughness": pbr,
            "doubleSided": True,
            "extensions": {"KHR_materials_unlit": {}},
        }
        if opacity < 1.0 or texture is not None:
            material["alphaMode"] = "BLEND"
        return self.b.append("materials", material)

