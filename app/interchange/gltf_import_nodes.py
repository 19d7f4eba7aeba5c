"""The scene's nodes for the glTF importer, and where a node's channels go.

:class:`NodeTree` walks the scene once (parents first, every index and transform
checked, cycles refused) and keeps each node's static TRS and world matrix (3-D:
the rig planner needs them before anything is flattened). :class:`Target` is an
object or a bone as the destination of a node's channels, with the linear maps
(axis corrections, rest pose) that turn glTF values into document values.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.interchange.gltf_import_rig import (
    matrix_quat,
    quat_conjugate,
    quat_multiply,
    rotation_part,
    trs_matrix,
)
from app.interchange.gltf_io import entity


def _utf8(text: str) -> bool:
    """Whether ``text`` can be written as UTF-8 (JSON escapes can spell lone surrogates)."""
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        return False
    return True


# ----------------------------------------------------------------------------
# The scene's nodes
# ----------------------------------------------------------------------------


class NodeTree:
    """The scene's nodes: parents first, parent and children, static TRS, world matrices."""

    def __init__(self, importer):
        self.asset = importer.asset
        self.importer = importer
        nodes = self.asset.gltf.get("nodes", [])
        if not isinstance(nodes, list):
            raise self.asset.error("nodes", "must be an array")
        self.nodes = nodes
        self.order: list[int] = []
        self.parent: dict[int, int | None] = {}
        self.children: dict[int, list[int]] = {}
        self.trs: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self.world: dict[int, np.ndarray] = {}
        stack = [(r, None) for r in reversed(self.scene_roots())]
        while stack:
            index, parent = stack.pop()
            path = f"nodes[{index}]"
            if index in self.parent:
                raise self.asset.error(path, "is reached twice (a node has one parent, no cycles)")
            node = entity(self.asset, "nodes", index, path)
            self.parent[index] = parent
            self.order.append(index)
            self.children[index] = self.checked_children(index, node)
            self.trs[index] = self.static_trs(node, path)
            local = trs_matrix(*self.trs[index])
            self.world[index] = local if parent is None else self.world[parent] @ local
            stack.extend((c, index) for c in reversed(self.children[index]))

    def scene_roots(self) -> list[int]:
        scenes = self.asset.gltf.get("scenes", [])
        if not isinstance(scenes, list):
            raise self.asset.error("scenes", "must be an array")
        self.scene: dict | None = None
        if scenes:
            index = self.asset.gltf.get("scene", 0)
            self.scene = entity(self.asset, "scenes", index, "scene")
            roots = self.scene.get("nodes", [])
            where = f"scenes[{index}].nodes"
        else:  # no scene: every node that is nobody's child is a root
            children = {c for i in range(len(self.nodes))
                        for c in self.checked_children(i, entity(self.asset, "nodes", i,
                                                                 "nodes"))}
            roots = [i for i in range(len(self.nodes)) if i not in children]
            where = "nodes"
        if not isinstance(roots, list):
            raise self.asset.error(where, "must be an array")
        for i, r in enumerate(roots):
            entity(self.asset, "nodes", r, f"{where}[{i}]")
        return roots

    def checked_children(self, index: int, node: dict) -> list[int]:
        path = f"nodes[{index}].children"
        children = node.get("children", [])
        if not isinstance(children, list):
            raise self.asset.error(path, "must be an array")
        for i, c in enumerate(children):
            entity(self.asset, "nodes", c, f"{path}[{i}]")
        return children

    def static_trs(self, node: dict, path: str):
        """(translation, rotation quaternion, scale) of a node, from TRS or its matrix."""
        numbers = self.importer.numbers
        if "matrix" in node:
            m = np.asarray(numbers(node, "matrix", 16, path, None)).reshape(4, 4).T
            if np.abs(m[3] - [0, 0, 0, 1]).max() > 1e-9:
                raise self.asset.error(path + ".matrix", "is not an affine transform (its last "
                                       "row must be 0, 0, 0, 1)")
            rotation = rotation_part(m)
            stretch = rotation.T @ m[:3, :3]
            off = stretch - np.diag(np.diag(stretch))
            if np.abs(off).max() > 1e-6 * max(1.0, np.abs(stretch).max()):
                self.importer.lose(path + ".matrix", "has a shear, which an object transform "
                                   "cannot hold: only its rotation and scale are kept")
            return m[:3, 3].copy(), matrix_quat(rotation), np.diag(stretch).copy()
        t = numbers(node, "translation", 3, path, [0.0, 0.0, 0.0])
        r = numbers(node, "rotation", 4, path, [0.0, 0.0, 0.0, 1.0])
        s = numbers(node, "scale", 3, path, [1.0, 1.0, 1.0])
        if np.linalg.norm(r) < 1e-6:
            raise self.asset.error(path + ".rotation", "is a zero quaternion")
        return np.asarray(t), np.asarray(r) / np.linalg.norm(r), np.asarray(s)

    def inbetween_extras(self, index: int) -> dict:
        extras = self.nodes[index].get("extras")
        record = extras.get("inbetween") if isinstance(extras, dict) else None
        return record if isinstance(record, dict) else {}

    @staticmethod
    def clean_name(raw) -> str | None:
        """A node name usable as a document name (no ``/``, valid UTF-8), or None."""
        if not isinstance(raw, str) or not raw.strip() or not _utf8(raw):
            return None
        return raw.replace("/", ".")


# ----------------------------------------------------------------------------
# Where a node's channels go
# ----------------------------------------------------------------------------


@dataclass
class Target:
    """An object or a bone as a channel's destination.

    Translations are ``t · left − head`` (``left`` = the parent's axis correction K,
    as rows), rotations ``k_left⁻¹ ⊗ q ⊗ k_right`` less ``rest`` degrees, scales the
    diagonal of ``K⁻¹ · diag(s) · K``; all linear in the sampler values, so tangents
    follow the same maps (without the offsets).
    """

    prefix: str  # "OBJECT/" or "ARMATURE/BONE/"
    statics: dict  # where static values go (the object's or the bone's dict)
    head: tuple[float, float] = (0.0, 0.0)
    rest: float = 0.0
    left: np.ndarray | None = None
    right: np.ndarray | None = None

    def translations(self, rows: np.ndarray, offset: bool = True) -> np.ndarray:
        out = rows @ self.left if self.left is not None else rows.copy()
        if offset:
            out[:, :2] -= self.head
        return out

    def quaternions(self, rows: np.ndarray) -> np.ndarray:
        out = rows
        if self.left is not None:
            out = quat_multiply(quat_conjugate(matrix_quat(self.left)), out)
        if self.right is not None:
            out = quat_multiply(out, matrix_quat(self.right))
        return out

    def scales(self, rows: np.ndarray) -> tuple[np.ndarray, float]:
        """The corrected scales and the largest off-diagonal part (a scale mixed by K)."""
        if self.right is None:
            return rows.copy(), 0.0
        k = self.right
        full = np.einsum("ki,nk,kj->nij", k, rows, k)
        off = full - np.einsum("nii->ni", full)[:, :, None] * np.eye(3)
        return np.einsum("nii->ni", full).copy(), float(np.abs(off).max(initial=0.0))
