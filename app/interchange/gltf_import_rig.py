"""glTF skins as document armatures: which nodes are bones, their rest pose, the skins.

A glTF skin is a list of joint nodes and their inverse bind matrices (IBM); a
skinned vertex is ``Σ w · G_j(t) · IBM_j · v`` with ``G_j`` the joint's global
matrix. A document armature is an object whose bones chain
``T(head + location) · R(rest_rotation + rotation) · S(scale)`` from the armature's
world matrix ``A``, and a skinned vertex is ``Σ w · A · B_j(t) · rest_j⁻¹ · v``.
So the importer

* makes every joint a bone (and every non-joint node between two joints, unweighted);
  a root joint's parent node becomes the armature object (a new one when that node is
  the scene root, a mesh or a bone);
* turns each joint's frame by a constant **axis correction** ``K_j`` when its bind
  rotation does not turn about z: Blender's bones point along their local +y with a
  3-D rest rotation even when they move in the picture plane. ``G_j · K_j`` is planar
  then, and so are the corrected local transforms ``K_parent⁻¹ · L_j · K_j`` (their
  quaternions are ``k_p⁻¹ ⊗ q ⊗ k_j``: left and right products by constant unit
  quaternions keep slerp and the CUBICSPLINE cubic, so samplers stay exact);
* takes the rest pose from the IBMs: ``rest_j = M · (K_j⁻¹ · IBM_j)⁻¹`` in armature
  space, where ``M`` is identity when the IBMs are already in the armature's space
  (Inbetween's export) or ``A⁻¹`` when they are in world space (Blender's);
* moves each skinned mesh's vertices by ``V = rest_j · IBM'_j`` (one matrix for the
  whole skin, checked on every joint), so ``rest_j⁻¹ · V · v = IBM'_j · v`` exactly.

What a rest pose cannot hold (a bind pose with scale or shear, a skin bound in poses
that disagree between its joints) is reported as a loss, and the nearest rigid pose
is used.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from app.interchange.gltf_io import entity, read_accessor
from app.limits import MAX_BONES

# A rotation turns about z when the z axis stays within this of itself.
PLANAR_LIMIT = 1e-4
# A bind pose counts as rigid (no scale, no shear) within this.
RIGID_LIMIT = 1e-4
# A skin's vertex matrix must agree between its joints within this (relative).
BIND_AGREEMENT = 1e-4


# ----------------------------------------------------------------------------
# Quaternions (x, y, z, w) and matrices
# ----------------------------------------------------------------------------


def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton products ``a ⊗ b`` of quaternions (..., 4), broadcast."""
    ax, ay, az, aw = np.moveaxis(np.asarray(a, dtype=np.float64), -1, 0)
    bx, by, bz, bw = np.moveaxis(np.asarray(b, dtype=np.float64), -1, 0)
    return np.stack([aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw,
                     aw * bw - ax * bx - ay * by - az * bz], axis=-1)


def quat_conjugate(q: np.ndarray) -> np.ndarray:
    return np.asarray(q, dtype=np.float64) * np.array([-1.0, -1.0, -1.0, 1.0])


def quat_matrix(q) -> np.ndarray:
    """The 3×3 rotation of a (normalised) quaternion."""
    x, y, z, w = np.asarray(q, dtype=np.float64) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def matrix_quat(m: np.ndarray) -> np.ndarray:
    """The unit quaternion of a 3×3 rotation matrix (Shepperd's method)."""
    m = np.asarray(m, dtype=np.float64)
    trace = np.trace(m)
    if trace > 0:
        s = 2.0 * np.sqrt(trace + 1.0)
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, s / 4]
    else:
        i = int(np.argmax(np.diag(m)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(max(1.0 + m[i, i] - m[j, j] - m[k, k], 1e-300))
        q = [0.0, 0.0, 0.0, (m[k, j] - m[j, k]) / s]
        q[i] = s / 4
        q[j] = (m[j, i] + m[i, j]) / s
        q[k] = (m[k, i] + m[i, k]) / s
    q = np.asarray(q)
    return q / np.linalg.norm(q)


def trs_matrix(t, q, s) -> np.ndarray:
    """4×4 ``T · R · S`` of a glTF node."""
    m = np.eye(4)
    m[:3, :3] = quat_matrix(q) * np.asarray(s, dtype=np.float64)
    m[:3, 3] = t
    return m


def is_planar(rotation: np.ndarray) -> bool:
    """Whether a 3×3 rotation turns about +z only (keeps z, hence the x–y plane)."""
    r = np.asarray(rotation)
    return bool(abs(r[2, 2] - 1.0) <= PLANAR_LIMIT and np.abs(r[2, :2]).max() <= PLANAR_LIMIT
                and np.abs(r[:2, 2]).max() <= PLANAR_LIMIT)


def rotation_part(m: np.ndarray) -> np.ndarray:
    """The rotation of a 4×4 affine matrix's linear part (polar decomposition)."""
    u, _, vt = np.linalg.svd(m[:3, :3])
    r = u @ vt
    if np.linalg.det(r) < 0:  # a mirror: keep a rotation, the scale takes the sign
        u[:, -1] *= -1
        r = u @ vt
    return r


def z_rotation(degrees: float) -> np.ndarray:
    c, s = np.cos(np.radians(degrees)), np.sin(np.radians(degrees))
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def axis_correction(rotation: np.ndarray) -> np.ndarray | None:
    """``K`` with ``rotation · K`` about z, or None when ``rotation`` already is.

    The corrected frame's +x is the node's local +y when that lies in the picture
    plane (Blender's bones point along +y), else its local +x, else the plane's +x:
    so a bone drawn in the document points along its glTF bone.
    """
    if is_planar(rotation):
        return None
    for column in (1, 0):
        d = rotation[:, column]
        if abs(d[2]) <= 0.01:
            return rotation.T @ z_rotation(np.degrees(np.arctan2(d[1], d[0])))
    return rotation.T.copy()


def planar3(m4: np.ndarray) -> np.ndarray:
    """The x–y part of a 4×4 affine matrix as a 3×3 homogeneous 2-D matrix."""
    out = np.eye(3)
    out[:2, :2] = m4[:2, :2]
    out[:2, 2] = m4[:2, 3]
    return out


def rigid_parts(m: np.ndarray) -> tuple[tuple[float, float], float, bool]:
    """Head, angle (degrees) and whether a 2-D matrix is rigid (rotation + translation)."""
    a = m[:2, :2]
    angle = float(np.degrees(np.arctan2(a[1, 0] - a[0, 1], a[0, 0] + a[1, 1])))
    rebuilt = z_rotation(angle)[:2, :2]
    rigid = bool(np.abs(a - rebuilt).max() <= RIGID_LIMIT * max(1.0, np.abs(a).max()))
    return (float(m[0, 2]), float(m[1, 2])), angle, rigid


def inverse(m: np.ndarray, asset, path: str) -> np.ndarray:
    """``m⁻¹``, or an error naming ``path`` when ``m`` is singular (scaled to nothing)."""
    scale = max(1.0, float(np.abs(m).max()))
    if not np.isfinite(m).all() or abs(np.linalg.det(m)) <= 1e-12 * scale ** len(m):
        raise asset.error(path, "is scaled to nothing (a singular matrix): its bones cannot "
                          "be placed")
    return np.linalg.inv(m)


def rigid(head, angle: float) -> np.ndarray:
    m = z_rotation(angle)
    m[:2, 2] = head
    return m


# ----------------------------------------------------------------------------
# The plan
# ----------------------------------------------------------------------------


@dataclass
class BonePlan:
    node: int
    name: str
    parent: int | None  # index into the armature's bones
    head: tuple[float, float] = (0.0, 0.0)
    rest_rotation: float = 0.0
    length: float = 1.0
    correction: np.ndarray | None = None  # K (3×3), None for identity
    parent_correction: np.ndarray | None = None


@dataclass
class ArmaturePlan:
    holder: int | None  # the node that becomes the armature object (None: a new object)
    new_object: bool  # a new armature object (child of ``holder``'s object, if any)
    name: str = ""
    bones: list[BonePlan] = field(default_factory=list)
    index_of_node: dict[int, int] = field(default_factory=dict)
    bone_names: set[str] = field(default_factory=set)


@dataclass
class SkinPlan:
    armature: ArmaturePlan
    joints: list[int]  # per skin joint, the armature's bone index
    vertex_matrix: np.ndarray  # (3, 3) mesh positions → the armature's rest space
    rigid: bool = False  # a mesh under a bone: every vertex follows joints[0] alone
    frame: np.ndarray | None = None  # (3, 3) turns its 3-D positions first (rows @ frame)


class RigPlanner:
    """Reads the skins of a scene and plans its armatures (see the module docstring)."""

    def __init__(self, asset, tree, lose):
        self.asset = asset
        self.tree = tree  # the importer's NodeTree
        self.lose = lose  # lose(json_path, reason)
        self.armatures: list[ArmaturePlan] = []
        self.bone_of_node: dict[int, tuple[ArmaturePlan, BonePlan]] = {}
        self.skins: dict[int, SkinPlan] = {}  # skin index → plan
        self.ibm: dict[int, dict[int, np.ndarray]] = {}  # skin → joint node → 4×4 IBM
        self.orphans: dict[int, ArmaturePlan] = {}  # skinned meshes under bones: objects
        self.rigid_skins: dict[int, SkinPlan] = {}  # meshes under bones, bound to them

    # -- reading ---------------------------------------------------------------

    def used_skins(self) -> dict[int, list[int]]:
        """Skin index → its checked joint nodes, for the skins that scene meshes use."""
        out: dict[int, list[int]] = {}
        for n in self.tree.order:
            node = self.tree.nodes[n]
            if "skin" not in node:
                continue
            s = node["skin"]
            path = f"nodes[{n}].skin"
            skin = entity(self.asset, "skins", s, path)
            if "mesh" not in node:
                continue  # a skin on nothing: glTF ignores it too
            if s in out:
                continue
            joints = skin.get("joints")
            spath = f"skins[{s}].joints"
            if not isinstance(joints, list) or not joints:
                raise self.asset.error(spath, "must be a non-empty array")
            for i, j in enumerate(joints):
                entity(self.asset, "nodes", j, f"{spath}[{i}]")
            if len(set(joints)) != len(joints):
                raise self.asset.error(spath, "names a node twice")
            outside = [j for j in joints if j not in self.tree.parent]
            if outside:
                self.lose(spath, f"joint node {outside[0]} is not in the scene: the mesh of "
                          f"nodes[{n}] is left unskinned")
                continue
            self.ibm[s] = self.inverse_binds(skin, s, joints)
            out[s] = joints
        return out

    def inverse_binds(self, skin: dict, s: int, joints: list[int]) -> dict[int, np.ndarray]:
        if "inverseBindMatrices" not in skin:
            return {j: np.eye(4) for j in joints}
        path = f"skins[{s}].inverseBindMatrices"
        values = read_accessor(self.asset, skin["inverseBindMatrices"], path)
        if values.shape[1] != 16:
            raise self.asset.error(path, "must be MAT4")
        if len(values) < len(joints):
            raise self.asset.error(path, f"has {len(values)} matrices for {len(joints)} joints")
        mats = values[:len(joints)].reshape(-1, 4, 4).transpose(0, 2, 1)  # column-major
        if np.abs(mats[:, 3] - [0, 0, 0, 1]).max(initial=0.0) > 1e-6:
            raise self.asset.error(path, "a matrix is not affine (its last row must be "
                                   "0, 0, 0, 1)")
        bad = np.nonzero(np.abs(np.linalg.det(mats[:, :3, :3])) < 1e-12)[0]
        if len(bad):
            raise self.asset.error(path, f"matrix {int(bad[0])} cannot be inverted")
        return dict(zip(joints, mats, strict=True))

    # -- planning -----------------------------------------------------------------

    def plan(self) -> None:
        skins = self.used_skins()
        self.binds = {}  # joint node → its first skin's IBM
        for per_skin in self.ibm.values():
            for j, m in per_skin.items():
                self.binds.setdefault(j, m)
        joints = {j for js in skins.values() for j in js}
        if not joints:
            return
        bones = set(joints)
        holders: dict[int, int | None] = {}  # root bone node → its parent node
        for j in joints:
            p, chain = self.tree.parent[j], []
            while p is not None and p not in joints:
                chain.append(p)
                p = self.tree.parent[p]
            if p is not None:
                bones.update(chain)  # nodes between two joints: unweighted bones
        for b in bones:
            if self.tree.parent[b] not in bones:
                holders[b] = self.tree.parent[b]
        by_holder: dict[int | None, list[int]] = {}
        for b in self.tree.order:  # scene order: parents first, siblings in file order
            if b in holders:
                by_holder.setdefault(holders[b], []).append(b)
        for holder, roots in by_holder.items():
            self.armatures.append(self.armature(holder, roots, bones))
        for s, js in skins.items():
            plan = self.skin_plan(s, js)
            if plan is not None:
                self.skins[s] = plan

    def armature(self, holder: int | None, roots: list[int], bones: set[int]) -> ArmaturePlan:
        tree = self.tree
        usable = (holder is not None and "mesh" not in tree.nodes[holder]
                  and holder not in self.bone_of_node)
        arm = ArmaturePlan(holder, new_object=not usable)
        stack = list(reversed([(r, None) for r in roots]))
        while stack:
            n, parent = stack.pop()
            index = len(arm.bones)
            if index >= MAX_BONES:  # checked before any more work on them
                raise self.asset.error(f"nodes[{n}]", f"is bone {index + 1:,} of one armature, "
                                       f"more than the limit of {MAX_BONES} (the skinning "
                                       "shader's)")
            bone = BonePlan(n, self.bone_name(n, arm), parent)
            arm.bones.append(bone)
            arm.index_of_node[n] = index
            self.bone_of_node[n] = (arm, bone)
            for c in reversed(tree.children[n]):
                node = tree.nodes[c]
                if c not in bones and "skin" in node and "mesh" in node:
                    self.orphans[c] = arm  # its transform does not move it: any parent does
                else:
                    # A document object cannot follow a bone: a node under one becomes a
                    # bone too, and its mesh a mesh bound to that bone alone.
                    stack.append((c, index))
        self.rest_pose(arm)
        rests = self.rest_matrices(arm)
        for k, bone in enumerate(arm.bones):
            if "mesh" in tree.nodes[bone.node]:
                self.rigid_skins[bone.node] = SkinPlan(arm, [k], rests[k], rigid=True,
                                                       frame=bone.correction)
        return arm

    def bone_name(self, n: int, arm: ArmaturePlan) -> str:
        node = self.tree.nodes[n]
        extras = self.tree.inbetween_extras(n)
        raw = extras.get("bone") if isinstance(extras.get("bone"), str) else node.get("name")
        name = raw if isinstance(raw, str) and raw.strip() else f"bone{n}"
        name = re.sub(r".*/", "", name)  # Inbetween names bone nodes "ARMATURE/BONE"
        name = self.tree.clean_name(name) or f"bone{n}"
        base, k = name, 2
        while name in arm.bone_names:
            name, k = f"{base}.{k}", k + 1
        arm.bone_names.add(name)
        return name

    def armature_world(self, arm: ArmaturePlan) -> np.ndarray:
        return self.tree.world[arm.holder] if arm.holder is not None else np.eye(4)

    def rest_pose(self, arm: ArmaturePlan) -> None:
        """Corrections, then each bone's rest in armature space, then heads and angles."""
        tree = self.tree
        binds = self.binds
        for bone in arm.bones:
            n = bone.node
            reference = np.linalg.inv(binds[n]) if n in binds else tree.world[n]
            bone.correction = axis_correction(rotation_part(reference))
            if bone.parent is not None:
                bone.parent_correction = arm.bones[bone.parent].correction
        a_inv = inverse(self.armature_world(arm), self.asset, f"nodes[{arm.holder}]")
        # Mesh space: the armature's (IBMs relative to it) or the world's (relative to the
        # scene root). The one whose rest is nearer the bones' static pose is meant.
        roots = [b for b in arm.bones if b.parent is None and b.node in binds]
        m_space = np.eye(4)
        if roots:
            def miss(space):
                return sum(np.abs(space @ self.bind_world(binds, b)
                                  - a_inv @ self.corrected_world(b)).max() for b in roots)
            if miss(a_inv) < miss(np.eye(4)):
                m_space = a_inv
        rests = []
        for bone in arm.bones:
            n = bone.node
            if n in binds:
                rest = planar3(m_space @ self.bind_world(binds, bone))
            else:  # an unweighted bone between joints: its static pose is its rest
                rest = planar3(a_inv @ self.corrected_world(bone))
            rests.append(rest)
        for bone, rest in zip(arm.bones, rests, strict=True):
            parent_rest = rests[bone.parent] if bone.parent is not None else np.eye(3)
            local = inverse(parent_rest, self.asset, f"nodes[{bone.node}]") @ rest
            bone.head, bone.rest_rotation, ok = rigid_parts(local)
            if not ok:
                self.lose(f"nodes[{bone.node}]", "the bind pose of this bone scales or shears: "
                          "its rest pose keeps only the rotation, so the skin deforms differently")
        self.lengths(arm)

    def bind_world(self, binds, bone: BonePlan) -> np.ndarray:
        """The corrected bind matrix ``(K⁻¹ · IBM)⁻¹`` of a joint (4×4)."""
        return inverse(self.correct_left(bone.correction, binds[bone.node]), self.asset,
                       f"nodes[{bone.node}]")

    def corrected_world(self, bone: BonePlan) -> np.ndarray:
        world = self.tree.world[bone.node].copy()
        if bone.correction is not None:
            world[:3, :3] = world[:3, :3] @ bone.correction
        return world

    @staticmethod
    def correct_left(k: np.ndarray | None, m: np.ndarray) -> np.ndarray:
        if k is None:
            return m
        out = m.copy()
        out[:3, :] = k.T @ m[:3, :]
        return out

    def lengths(self, arm: ArmaturePlan) -> None:
        """A bone reaches its first child's head (the exporter's record first)."""
        reach: dict[int, float] = {}  # bone → the nearest child head along it
        for child in arm.bones:
            if child.parent is not None and child.head[0] > 1e-9:
                reach[child.parent] = min(reach.get(child.parent, np.inf), child.head[0])
        for k, bone in enumerate(arm.bones):
            recorded = self.tree.inbetween_extras(bone.node).get("length")
            if isinstance(recorded, (int, float)) and not isinstance(recorded, bool) and \
                    np.isfinite(recorded) and recorded > 0:
                bone.length = float(recorded)
                continue
            if k in reach:
                bone.length = float(reach[k])
            elif bone.parent is not None:
                bone.length = arm.bones[bone.parent].length / 2
            else:
                bone.length = 1.0

    def rest_matrices(self, arm: ArmaturePlan) -> list[np.ndarray]:
        """The rests the document will compute from the heads and angles (armature space)."""
        out: list[np.ndarray] = []
        for bone in arm.bones:
            local = rigid(bone.head, bone.rest_rotation)
            out.append(local if bone.parent is None else out[bone.parent] @ local)
        return out

    def skin_plan(self, s: int, joints: list[int]) -> SkinPlan | None:
        arms = {id(self.bone_of_node[j][0]) for j in joints}
        arm = self.bone_of_node[joints[0]][0]
        if len(arms) > 1:
            self.lose(f"skins[{s}].joints", "the joints hang under different parents (more "
                      "than one armature): the mesh is left unskinned")
            return None
        rests = self.rest_matrices(arm)
        matrices = []
        for j in joints:
            bone = self.bone_of_node[j][1]
            ibm = planar3(self.correct_left(bone.correction, self.ibm[s][j]))
            matrices.append(rests[arm.index_of_node[j]] @ ibm)
        v = matrices[0]
        scale = max(1.0, float(np.abs(v).max()))
        if max(float(np.abs(m - v).max()) for m in matrices) > BIND_AGREEMENT * scale:
            self.lose(f"skins[{s}].inverseBindMatrices", "the joints were bound in poses that "
                      "disagree with the armature's rest pose: the skin deforms differently")
        return SkinPlan(arm, [arm.index_of_node[j] for j in joints], v)
