"""glTF meshes as document meshes: vertices, triangles, look, skin weights.

Every primitive of a node's mesh goes into one document mesh (triangle lists, strips
and fans; points and lines are a loss); its look comes from
:mod:`.gltf_import_materials`, its skin from the rig plan
(:mod:`.gltf_import_rig`): up to 4 influences per vertex, the four largest kept of
more, rows weighed to a sum of 1, joints mapped to the armature's bones, and the
vertices moved into the armature's rest space.
"""

from __future__ import annotations

import numpy as np

from app.interchange.gltf_io import entity, read_accessor, shown

# Vertices further than this from z = 0 (relative to the mesh's size) make a 3-D mesh.
FLAT_LIMIT = 1e-6
# glTF primitive modes: points, lines, line loop, line strip; triangles, strip, fan.
TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN = 4, 5, 6


def linear_to_srgb(c) -> list[float]:
    """glTF colours are linear; document colours are sRGB."""
    c = np.clip(np.asarray(c, dtype=np.float64), 0.0, 1.0)
    return [float(v) for v in np.where(c <= 0.0031308, 12.92 * c,
                                       1.055 * np.power(c, 1 / 2.4) - 0.055)]


class MeshReader:
    """Reads meshes for an importer (its asset, losses, item count, rig and materials)."""

    def __init__(self, importer):
        self.importer = importer
        self.asset = importer.asset
        self.lose = importer.lose
        self.count_items = importer.count_items
        self.pending_skins: list[tuple[dict, object]] = []  # (skin dict, ArmaturePlan)

    def mesh_into(self, obj: dict, index: int, skin=None) -> None:
        node = self.importer.tree.nodes[index]
        mesh_index = node["mesh"]
        mesh = entity(self.asset, "meshes", mesh_index, f"nodes[{index}].mesh")
        mpath = f"meshes[{mesh_index}]"
        primitives = mesh.get("primitives")
        if not isinstance(primitives, list) or not primitives:
            raise self.asset.error(mpath + ".primitives", "must be a non-empty array")
        if skin is None and "skin" in node:
            skin = self.importer.rig.skins.get(node["skin"])
        vertices, triangles, uvs, joints, weights = [], [], [], [], []
        look, offset = None, 0
        for p, prim in enumerate(primitives):
            ppath = f"{mpath}.primitives[{p}]"
            if not isinstance(prim, dict):
                raise self.asset.error(ppath, "must be an object")
            if prim.get("targets"):
                self.lose(ppath + ".targets", "morph targets: a document mesh has one shape "
                          "(the base shape is kept)")
            part = self.primitive(prim, ppath)
            if part is None:
                continue
            pos, idx = part
            this = self.importer.materials.look(prim, ppath)
            if look is None:
                look = this
            elif this != look:
                self.lose(ppath + ".material", "differs from the first primitive's: a document "
                          "object has one colour and texture (the first is kept)")
            if look.texture is not None:
                uvs.append(self.texcoords(prim, ppath, look.texcoord, len(pos)))
            if skin is not None:
                j, w = self.influences(prim, ppath, len(pos), skin, node.get("skin"))
                joints.append(j)
                weights.append(w)
            vertices.append(pos)
            triangles.append(idx + offset)
            offset += len(pos)
        if not vertices:
            return
        points = np.vstack(vertices)
        if skin is not None and skin.frame is not None:
            points = points @ skin.frame  # into the bone's corrected frame
        extent = max(1.0, float(np.abs(points).max()))
        if np.abs(points[:, 2]).max() > FLAT_LIMIT * extent:
            self.lose(mpath, "has vertices off the z = 0 plane (a 3-D mesh): flattened onto it")
        xy = points[:, :2]
        if skin is not None:
            v = skin.vertex_matrix
            xy = xy @ v[:2, :2].T + v[:2, 2]
        obj["kind"] = "mesh"
        obj["vertices"] = xy.tolist()
        obj["triangles"] = np.vstack(triangles).tolist()
        obj["color"] = linear_to_srgb(look.color[:3])
        obj["opacity"] = float(np.clip(look.color[3], 0.0, 1.0))
        if look.texture is not None and len(uvs) == len(vertices):
            obj["texture"] = look.texture
            obj["uvs"] = np.vstack(uvs).tolist()
        if skin is not None:
            skin_dict = {"armature": "", "joints": np.vstack(joints).tolist(),
                         "weights": np.vstack(weights).tolist()}
            obj["skin"] = skin_dict
            self.pending_skins.append((skin_dict, skin.armature))

    def primitive(self, prim: dict, ppath: str):
        """(positions (n, 3), triangles (m, 3)) of a primitive, or None for points / lines."""
        mode = prim.get("mode", TRIANGLES)
        if not isinstance(mode, int) or isinstance(mode, bool) or not 0 <= mode <= 6:
            raise self.asset.error(ppath + ".mode", f"mode {shown(mode)} is not supported")
        attributes = prim.get("attributes", {})
        if not isinstance(attributes, dict) or "POSITION" not in attributes:
            raise self.asset.error(ppath + ".attributes", "has no POSITION")
        if mode not in (TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN):
            self.lose(ppath + ".mode", f"points or lines (mode {mode}): a document mesh is made "
                      "of triangles, so this primitive is left out")
            return None
        pos = read_accessor(self.asset, attributes["POSITION"], ppath + ".attributes.POSITION")
        if pos.shape[1] != 3:
            raise self.asset.error(ppath + ".attributes.POSITION", "must be VEC3")
        self.count_items(len(pos), ppath + ".attributes.POSITION", "vertices")
        if "indices" in prim:
            idx = read_accessor(self.asset, prim["indices"], ppath + ".indices")
            if idx.shape[1] != 1:
                raise self.asset.error(ppath + ".indices", "must be SCALAR")
            idx = idx[:, 0]
            if np.any(idx != np.round(idx)) or np.any(idx < 0) or np.any(idx >= len(pos)):
                raise self.asset.error(ppath + ".indices",
                                       f"an index is outside 0..{len(pos) - 1}")
        else:
            idx = np.arange(len(pos))
        idx = idx.astype(np.int64)
        if mode == TRIANGLES:
            if len(idx) % 3:
                raise self.asset.error(ppath, f"{len(idx)} indices are not whole triangles")
            return pos, idx.reshape(-1, 3)
        if len(idx) < 3:
            raise self.asset.error(ppath, f"{len(idx)} indices make no triangle")
        k = np.arange(len(idx) - 2)
        if mode == TRIANGLE_FAN:
            tris = np.stack([np.full(len(k), idx[0]), idx[k + 1], idx[k + 2]], axis=1)
        else:  # a strip: every other triangle is flipped to keep the winding
            even = (k % 2) == 0
            tris = np.stack([idx[k], np.where(even, idx[k + 1], idx[k + 2]),
                             np.where(even, idx[k + 2], idx[k + 1])], axis=1)
        return pos, tris

    def texcoords(self, prim: dict, ppath: str, texcoord: int, n: int) -> np.ndarray:
        key = f"TEXCOORD_{texcoord}"
        attributes = prim["attributes"]
        if key not in attributes:
            raise self.asset.error(ppath + ".attributes", f"has no {key} for its texture")
        uv = read_accessor(self.asset, attributes[key], f"{ppath}.attributes.{key}")
        if uv.shape != (n, 2):
            raise self.asset.error(f"{ppath}.attributes.{key}", f"must be VEC2 with {n} elements "
                                   "(one per vertex)")
        return np.column_stack([uv[:, 0], 1.0 - uv[:, 1]])

    def influences(self, prim: dict, ppath: str, n: int, skin, skin_index: int | None):
        """Joints (armature bone indices) and weights of a skinned primitive, 4 per vertex."""
        if skin.rigid:
            return (np.tile([skin.joints[0], 0, 0, 0], (n, 1)),
                    np.tile([1.0, 0.0, 0.0, 0.0], (n, 1)))
        attributes = prim["attributes"]
        sets = []
        k = 0
        while f"JOINTS_{k}" in attributes and f"WEIGHTS_{k}" in attributes:
            jpath, wpath = f"{ppath}.attributes.JOINTS_{k}", f"{ppath}.attributes.WEIGHTS_{k}"
            j = read_accessor(self.asset, attributes[f"JOINTS_{k}"], jpath)
            w = read_accessor(self.asset, attributes[f"WEIGHTS_{k}"], wpath)
            for values, where in ((j, jpath), (w, wpath)):
                if values.shape != (n, 4):
                    raise self.asset.error(where, f"must be VEC4 with {n} elements")
            if np.any(j != np.round(j)) or np.any(j < 0) or np.any(j >= len(skin.joints)):
                raise self.asset.error(jpath, f"a joint is outside 0..{len(skin.joints) - 1} "
                                       f"(skins[{skin_index}] has {len(skin.joints)})")
            if np.any(w < 0):
                raise self.asset.error(wpath, "a weight is negative")
            sets.append((j.astype(np.int64), w))
            k += 1
        if not sets:
            raise self.asset.error(ppath + ".attributes", "a skinned mesh needs JOINTS_0 and "
                                   "WEIGHTS_0")
        joints = np.hstack([s[0] for s in sets])
        weights = np.hstack([s[1] for s in sets])
        if joints.shape[1] > 4 and np.any(np.sort(weights, axis=1)[:, :-4] > 0):
            self.lose(ppath + ".attributes.JOINTS_1", "more than 4 influences on a vertex: the "
                      "4 largest are kept (and weighed to a sum of 1)")
        order = np.argsort(-weights, axis=1, kind="stable")[:, :4]
        joints = np.take_along_axis(joints, order, axis=1)
        weights = np.take_along_axis(weights, order, axis=1)
        bones = np.asarray(skin.joints)[joints]
        total = weights.sum(axis=1, keepdims=True)
        empty = total[:, 0] <= 0
        if np.any(empty):
            self.lose(ppath + ".attributes.WEIGHTS_0", f"{int(empty.sum()):,} vertices have no "
                      "weight: bound to the skin's first joint")
            weights[empty] = [1.0, 0.0, 0.0, 0.0]
            bones[empty] = skin.joints[0]
            total[empty] = 1.0
        weights = weights / total
        bones[weights == 0] = 0
        return bones, weights

    # -- animation ---------------------------------------------------------------
