"""Import a glTF 2.0 file as a document: nodes → objects, skins → armatures, TRS → tracks.

* Nodes become objects, parents kept (:mod:`.gltf_import_nodes` walks them); meshes
  keep their x/y vertices, triangles, colour and texture (:mod:`.gltf_import_meshes`,
  :mod:`.gltf_import_materials`); Inbetween's own split nodes (``NAME.skinned``,
  ``NAME.anchor``) fold back into their objects.
* Skins become armature objects with their bones, and skinned meshes keep their
  joints and weights (:mod:`.gltf_import_rig`: rest pose from the inverse bind
  matrices, axis corrections for bones that point along another axis than +x).
* Channels become tracks (:mod:`.gltf_import_keys`): STEP → ``constant`` keys,
  LINEAR → ``linear`` keys, CUBICSPLINE → ``bezier`` keys with free handles at 1/3
  (the same cubic exactly); a CUBICSPLINE rotation is a normalised cubic in quaternion
  space, not a cubic in the angle, so it is refitted within the tolerance. Channels of
  bones become bone tracks (the rest pose subtracted).
* The camera, the background and the timing come back from the exporter's record
  (``scenes[0].extras.inbetween``), else from an orthographic glTF camera
  (:mod:`.gltf_import_view`).

Two kinds of trouble, kept apart. A **malformed** file (a bad type, a dangling index,
an accessor past its buffer) raises :class:`GltfError` naming the file and the JSON
path, never another exception. What a valid file holds that a 2-D document cannot (a
3-D rotation, a morph target, more than 4 influences, a perspective camera, …) is a
**loss**: the nearest 2-D value is kept and the loss is reported in
:attr:`ImportResult.warnings`, one line each (``strict=True`` raises at the first
instead). What one import may cost is bounded too: the accessor values read
(:func:`app.interchange.gltf_io.read_accessor`), the keys, objects and vertices
written (:data:`MAX_IMPORTED_ITEMS`) and the samples a cubic rotation is refitted from
(:data:`app.limits.MAX_FRAMES_PER_COMMAND`).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from app.interchange import DEFAULT_TOLERANCE
from app.interchange.gltf_import_keys import (
    bezier_keys,
    cubic_rotation_keys,
    plain_keys,
    refitted_keys,
    too_close,
    unwrapped_degrees,
)
from app.interchange.gltf_import_materials import MaterialReader
from app.interchange.gltf_import_meshes import MeshReader
from app.interchange.gltf_import_nodes import NodeTree, Target
from app.interchange.gltf_import_rig import RigPlanner
from app.interchange.gltf_import_view import camera_from_nodes, recorded_settings
from app.interchange.gltf_io import (
    GltfAsset,
    GltfError,
    entity,
    is_finite_number,
    read_accessor,
    read_gltf,
    shown,
)
from app.interchange.resample import fit_keys
from app.limits import MAX_IMPORTED_ITEMS, MAX_MAGNITUDE
from app.vocabulary import DEFAULT_FPS, DEFAULT_FRAME_START, FORMAT, VERSION

# A rotation quaternion whose x or y part exceeds this (relative to its norm)
# turns about some axis other than z: a 3-D rotation a 2-D document cannot hold.
OFF_AXIS_LIMIT = 1e-4
# Frames closer than this (relative) to an integer are snapped to it: float32
# seconds carry ~6e-8 relative noise, and whole frames read better.
FRAME_SNAP = 1e-6
# Losses kept for the report; past this many, one more line says how many followed.
MAX_REPORTED_LOSSES = 100


@dataclass
class ImportResult:
    document: object  # app.document.Document
    objects: int
    tracks: int
    resampled: list[str]  # targets whose keys were resampled (cubic rotations, close keys)
    warnings: list[str] = field(default_factory=list)  # "JSON path: what was lost", one each
    images: dict[str, bytes] = field(default_factory=dict)  # texture file name → PNG bytes


# ----------------------------------------------------------------------------
# The importer
# ----------------------------------------------------------------------------


class _Importer:
    def __init__(self, asset: GltfAsset, fps: float | None, tolerance: float,
                 animation: int | None,
                 texture_prefix: str | None):
        self.asset = asset
        self.gltf = asset.gltf
        self.tolerance = tolerance
        self.animation_index = animation
        self.losses: list[str] = []
        self.lost = 0
        self.objects: list[dict] = []
        self.tracks: list[dict] = []
        self.resampled: list[str] = []
        self.last_time = 0.0
        self.items = 0  # keys, objects and vertices so far (MAX_IMPORTED_ITEMS)
        self.next_suffix: dict[str, int] = {}  # per base name, for unique names
        self.used_names: set[str] = set()
        self.target_of_node: dict[int, Target] = {}
        self.materials = MaterialReader(asset, self.lose, texture_prefix)
        self.tree = NodeTree(self)
        self.settings = recorded_settings(self.gltf, self.tree.scene)
        self.fps = float(fps or self.settings.get("fps") or DEFAULT_FPS)
        self.frame_start = self.settings.get("frame_start", DEFAULT_FRAME_START)
        self.frame_end_hint = self.settings.get("frame_end")
        self.rig = RigPlanner(asset, self.tree, self.lose)
        self.meshes = MeshReader(self)

    def lose(self, path: str, reason: str) -> None:
        """Report what the document cannot hold (one line each)."""
        self.lost += 1
        if len(self.losses) < MAX_REPORTED_LOSSES:
            self.losses.append(f"{path}: {reason}" if path else reason)

    def warnings(self) -> list[str]:
        more = self.lost - len(self.losses)
        return self.losses + ([f"… and {more:,} more losses of the same kinds"] if more else [])

    def count_items(self, n: int, path: str, what: str, *, charge: bool = True) -> None:
        """Count ``n`` more keys / objects / vertices (only check, without ``charge``),
        refusing past MAX_IMPORTED_ITEMS before any of them is made."""
        if self.items + n > MAX_IMPORTED_ITEMS:
            raise self.asset.error(path, f"{n:,} {what} would bring the import to "
                                   f"{self.items + n:,} keys, objects and vertices, more "
                                   f"than the limit of {MAX_IMPORTED_ITEMS:,}")
        if charge:
            self.items += n

    def numbers(self, obj: dict, key: str, n: int, path: str, default) -> list[float]:
        """``obj[key]``: an array of ``n`` finite numbers within ±MAX_MAGNITUDE (the
        document's own bound, which also keeps the matrix algebra from overflowing)."""
        value = obj.get(key, default)
        if not (isinstance(value, list) and len(value) == n and all(
                is_finite_number(v) and abs(v) <= MAX_MAGNITUDE for v in value)):
            raise self.asset.error(f"{path}.{key}", f"must be an array of {n} numbers "
                                   f"within ±{MAX_MAGNITUDE:g}")
        return [float(v) for v in value]

    def unique_name(self, raw, fallback: str) -> str:
        name = NodeTree.clean_name(raw) or fallback
        # Each base name remembers its next suffix: 10^5 nodes named "a" must
        # not try "a.2", "a.3", … from the start each time.
        base, n = name, self.next_suffix.get(name, 2)
        while name in self.used_names:
            name, n = f"{base}.{n}", n + 1
        self.next_suffix[base] = n
        self.used_names.add(name)
        return name

    # -- angles -------------------------------------------------------------------

    def z_angles(self, q: np.ndarray, path: str) -> np.ndarray:
        """Angles in degrees (wrapped) of quaternions (n, 4); a 3-D one is a loss that
        keeps its turn about z (the twist of a swing-twist split)."""
        q = np.asarray(q, dtype=np.float64).reshape(-1, 4)
        norm = np.linalg.norm(q, axis=1)
        if np.any(norm < 1e-6):
            raise self.asset.error(path, "contains a zero quaternion")
        off = np.max(np.abs(q[:, :2]), axis=1) / norm
        bad = np.nonzero(off > OFF_AXIS_LIMIT)[0]
        if len(bad):
            self.lose(path, f"element {int(bad[0])} rotates about an axis other than z (a 3-D "
                      "rotation): only its turn about z is kept")
        return np.degrees(2.0 * np.arctan2(q[:, 2], q[:, 3]))

    # -- objects ------------------------------------------------------------------

    def walk(self) -> None:
        self.rig.plan()
        skinned_into = self.inbetween_skinned_meshes()
        merged = set(skinned_into.values())
        anchors = self.inbetween_anchors()
        held: dict[int | None, list] = {}  # holder node → its armatures
        for arm in self.rig.armatures:
            held.setdefault(arm.holder, []).append(arm)
        for arm in held.get(None, []):
            self.add_armature_object(arm, None)
        for index in self.tree.order:
            if index in self.rig.rigid_skins:  # a mesh under a bone: bound to it
                arm = self.rig.bone_of_node[index][0]
                self.count_items(1, f"nodes[{index}]", "objects")
                obj = {"name": self.unique_name(self.tree.nodes[index].get("name"),
                                                f"node{index}"), "kind": "empty",
                       "parent": arm.name}
                self.objects.append(obj)
                self.meshes.mesh_into(obj, index, self.rig.rigid_skins[index])
                continue
            if index in self.rig.bone_of_node or index in merged:
                continue
            node = self.tree.nodes[index]
            if "camera" in node and "mesh" not in node and not self.tree.children[index]:
                continue  # a camera is not an object of the scene
            parent = self.tree.parent[index]
            parent_name = self.target_of_node[parent].statics["name"] if parent is not None \
                else None
            if index in self.rig.orphans:  # a skinned mesh under a bone
                parent_name = self.rig.orphans[index].name
            if index in anchors:  # the pivot node of the parent object: its anchor
                obj = self.target_of_node[parent].statics
                self.target_of_node[index] = self.target_of_node[parent]
                obj["anchor"] = [float(-v) for v in self.tree.trs[index][0][:2]]
            else:
                self.count_items(1, f"nodes[{index}]", "objects")
                obj = self.node_object(index, node, parent_name)
            mesh_node = skinned_into.get(index, index)
            if "mesh" in self.tree.nodes[mesh_node]:
                self.meshes.mesh_into(obj, mesh_node)
            for arm in held.get(index, []):  # (an anchor node's: its owner's object)
                if arm.new_object:
                    self.add_armature_object(arm, obj["name"])
                else:
                    obj["kind"] = "armature"
                    arm.name = obj["name"]
                    obj["bones"] = self.bones(arm)
        for skin, arm in self.meshes.pending_skins:
            skin["armature"] = arm.name

    def inbetween_anchors(self) -> set[int]:
        """Inbetween writes an object's pivot (``anchor``) as a child node ``NAME.anchor``
        translated by −anchor, holding the shape and the children: such a node (static, a
        translation only, its parent the object's node, nothing else in it) folds back."""
        animated = set()
        animations = self.gltf.get("animations")
        for anim in animations if isinstance(animations, list) else []:
            channels = anim.get("channels") if isinstance(anim, dict) else None
            for ch in channels if isinstance(channels, list) else []:
                target = ch.get("target") if isinstance(ch, dict) else None
                node = target.get("node") if isinstance(target, dict) else None
                if isinstance(node, int):  # anything else is refused by animation()
                    animated.add(node)
        out = set()
        for index in self.tree.order:
            owner = self.tree.inbetween_extras(index).get("anchor_of")
            parent = self.tree.parent[index]
            node = self.tree.nodes[index]
            if (isinstance(owner, str) and parent is not None and index not in animated
                    and self.tree.inbetween_extras(parent).get("object") == owner
                    and not ({"rotation", "scale", "matrix", "skin", "camera"} & set(node))
                    and sum(c in out for c in self.tree.children[parent]) == 0
                    and parent not in self.rig.bone_of_node
                    and "mesh" not in self.tree.nodes[parent]):
                out.add(index)
        return out

    def inbetween_skinned_meshes(self) -> dict[int, int]:
        """Inbetween writes a skinned mesh as a root node ``NAME.skinned`` beside the
        object's own node ``NAME``: object node → the node that holds its mesh."""
        by_name = {}
        for index in self.tree.order:
            name = self.tree.inbetween_extras(index).get("object")
            if isinstance(name, str):
                by_name.setdefault(name, index)
        out = {}
        for index in self.tree.order:
            owner = self.tree.inbetween_extras(index).get("skinned_mesh")
            target = by_name.get(owner) if isinstance(owner, str) else None
            node = self.tree.nodes[index]
            if (target is not None and "mesh" in node and "mesh" not in self.tree.nodes[target]
                    and not self.tree.children[index] and target not in out):
                out[target] = index
        return out

    def node_object(self, index: int, node: dict, parent: str | None) -> dict:
        name = self.unique_name(node.get("name"), f"node{index}")
        obj: dict = {"name": name, "kind": "empty", "parent": parent}
        target = Target(name + "/", obj)
        self.target_of_node[index] = target
        self.static_values(index, target)
        self.objects.append(obj)
        return obj

    def add_armature_object(self, arm, parent: str | None) -> None:
        self.count_items(1, "skins", "objects")
        raw = "armature" if arm.holder is None else \
            self.target_of_node[arm.holder].statics["name"] + ".rig"
        obj = {"name": self.unique_name(raw, "armature"), "kind": "armature", "parent": parent}
        arm.name = obj["name"]
        obj["bones"] = self.bones(arm)
        self.objects.append(obj)

    def bones(self, arm) -> list[dict]:
        out = []
        for bone in arm.bones:
            self.count_items(1, f"nodes[{bone.node}]", "objects")
            d = {"name": bone.name,
                 "parent": arm.bones[bone.parent].name if bone.parent is not None else None,
                 "head": list(bone.head), "length": bone.length,
                 "rest_rotation": bone.rest_rotation}
            target = Target(f"{arm.name}/{bone.name}/", d, bone.head, bone.rest_rotation,
                            bone.parent_correction, bone.correction)
            self.target_of_node[bone.node] = target
            self.static_values(bone.node, target)
            out.append(d)
        return out

    def static_values(self, index: int, target: Target) -> None:
        t, q, s = self.tree.trs[index]
        path = f"nodes[{index}]"
        x, y = target.translations(t[None, :])[0, :2]
        angle = float(self.z_angles(target.quaternions(q[None, :]), path + ".rotation")[0])
        scales, mixed = target.scales(s[None, :])
        if mixed > 1e-6 * max(1.0, float(np.abs(s).max())):
            self.lose(path + ".scale", "scales along an axis that leaves the picture plane: "
                      "only the in-plane part is kept")
        target.statics.update({"location.x": float(x), "location.y": float(y),
                               "rotation": angle - target.rest,
                               "scale.x": float(scales[0, 0]), "scale.y": float(scales[0, 1])})

    def animation(self) -> None:
        """The chosen animation's channels, or (by default) every animation's, merged on
        one timeline: Blender writes one animation per object's action."""
        animations = self.gltf.get("animations", [])
        if not isinstance(animations, list):
            raise self.asset.error("animations", "must be an array")
        if not animations:
            return
        chosen = self.animation_index
        if chosen is not None and not 0 <= chosen < len(animations):
            raise self.asset.error("animations", f"there is no animation {chosen} "
                                   f"({len(animations)} present)")
        if chosen is not None and len(animations) > 1:
            self.lose("animations", f"{len(animations)} animations: only animation {chosen} "
                      "is imported (without --animation, all are merged on one timeline)")
        seen: dict[tuple[int, str], tuple[int, int]] = {}
        for a in range(len(animations)) if chosen is None else [chosen]:
            self.one_animation(a, seen)

    def one_animation(self, a: int, seen: dict) -> None:
        anim = entity(self.asset, "animations", a, f"animations[{a}]")
        apath = f"animations[{a}]"
        samplers = anim.get("samplers")
        channels = anim.get("channels")
        if not isinstance(samplers, list) or not isinstance(channels, list):
            raise self.asset.error(apath, "needs arrays 'samplers' and 'channels'")
        for c, channel in enumerate(channels):
            cpath = f"{apath}.channels[{c}]"
            if not isinstance(channel, dict) or not isinstance(channel.get("target"), dict):
                raise self.asset.error(cpath, "must be an object with a 'target'")
            target = channel["target"]
            if "node" not in target:
                continue  # the specification: no node, the channel is ignored
            node = target["node"]
            entity(self.asset, "nodes", node, cpath + ".target.node")
            prop = target.get("path")
            if not isinstance(prop, str):
                raise self.asset.error(cpath + ".target.path", f"{shown(prop)} channels are not "
                                       "supported (translation, rotation, scale)")
            s = channel.get("sampler")
            if not isinstance(s, int) or isinstance(s, bool) or not 0 <= s < len(samplers):
                raise self.asset.error(cpath + ".sampler", f"sampler {shown(s)} does not exist")
            if prop not in ("translation", "rotation", "scale"):
                self.lose(cpath + ".target.path", "animates morph target weights: a document "
                          "mesh has no morph targets" if prop == "weights" else
                          f"animates {shown(prop)}: only node translation, rotation and scale "
                          "are imported")
                continue
            if (node, prop) in seen:
                first_a, first_c = seen[(node, prop)]
                if first_a == a:
                    raise self.asset.error(cpath, f"animates nodes[{node}].{prop} again (also "
                                           f"channels[{first_c}])")
                self.lose(cpath, f"animates nodes[{node}].{prop} again (also animations"
                          f"[{first_a}]): one timeline holds one, the first is kept")
                continue
            seen[(node, prop)] = (a, c)
            spath = f"{apath}.samplers[{s}]"
            times, kind, values, a_tan, b_tan = self.sampler(samplers[s], spath, prop)
            owner = self.target_of_node.get(node)
            if owner is None:
                continue  # a node outside the scene, a camera, left out: nothing to animate
            self.channel_tracks(owner, prop, times, kind, values, a_tan, b_tan, spath)

    def sampler(self, sampler, spath: str, prop: str):
        if not isinstance(sampler, dict):
            raise self.asset.error(spath, "must be an object")
        kind = sampler.get("interpolation", "LINEAR")
        if not isinstance(kind, str) or kind not in ("STEP", "LINEAR", "CUBICSPLINE"):
            raise self.asset.error(spath + ".interpolation",
                                   f"unknown interpolation {shown(kind)}")
        if "input" not in sampler or "output" not in sampler:
            raise self.asset.error(spath, "needs 'input' and 'output' accessors")
        times = read_accessor(self.asset, sampler["input"], spath + ".input")
        if times.shape[1] != 1:
            raise self.asset.error(spath + ".input", f"accessor {sampler['input']} must be SCALAR")
        times = times[:, 0]
        bad = np.nonzero(np.diff(times) <= 0)[0]
        if len(bad):
            k = int(bad[0]) + 1
            raise self.asset.error(spath + ".input", f"times must be strictly increasing "
                                   f"(element {k}: {times[k]:g} after {times[k - 1]:g})")
        out_index = sampler["output"]
        values = read_accessor(self.asset, out_index, spath + ".output")
        width = 4 if prop == "rotation" else 3
        if values.shape[1] != width:
            raise self.asset.error(spath + ".output", f"accessor {out_index} must be "
                                   f"VEC{width} for {prop}")
        n = len(times)
        if kind == "CUBICSPLINE":
            if n < 2:
                raise self.asset.error(spath + ".input", "CUBICSPLINE needs at least 2 keys")
            if len(values) != 3 * n:
                raise self.asset.error(spath + ".output", f"accessor {out_index} has "
                                       f"{len(values)} elements, expected 3 × {n} for CUBICSPLINE")
            triples = values.reshape(n, 3, width)
            a_tan, v, b_tan = triples[:, 0], triples[:, 1], triples[:, 2]
        else:
            if len(values) != n:
                raise self.asset.error(spath + ".output", f"accessor {out_index} has "
                                       f"{len(values)} elements, expected {n} (one per input "
                                       f"time) for {kind}")
            a_tan = b_tan = None
            v = values
        self.last_time = max(self.last_time, float(times[-1]))
        return times, kind, v, a_tan, b_tan

    def frames_of(self, times: np.ndarray, spath: str) -> np.ndarray:
        frames = self.frame_start + times * self.fps
        far = np.nonzero(np.abs(frames) > MAX_MAGNITUDE)[0]
        if len(far):  # the document would refuse them; say where they come from
            k = int(far[0])
            raise self.asset.error(spath + ".input", f"time {times[k]:g} s (element {k}) is "
                                   f"frame {frames[k]:g}, beyond ±{MAX_MAGNITUDE:g}")
        whole = np.round(frames)
        snap = np.abs(frames - whole) <= FRAME_SNAP * np.maximum(1.0, np.abs(frames))
        return np.where(snap, whole, frames)

    def channel_tracks(self, owner: Target, prop, times, kind, values, a_tan, b_tan,
                       spath) -> None:
        frames = self.frames_of(times, spath)
        if prop == "rotation":
            values = owner.quaternions(values)
            if a_tan is not None:
                a_tan, b_tan = owner.quaternions(a_tan), owner.quaternions(b_tan)
            self.rotation_track(owner, frames, times, kind, values, a_tan, b_tan, spath)
            return
        if prop == "translation":
            props = ("location.x", "location.y")
            values = owner.translations(values)
            if a_tan is not None:
                a_tan = owner.translations(a_tan, offset=False)
                b_tan = owner.translations(b_tan, offset=False)
        else:
            props = ("scale.x", "scale.y")
            values, mixed = owner.scales(values)
            if mixed > 1e-6 * max(1.0, float(np.abs(values).max())):
                self.lose(spath + ".output", "scales along an axis that leaves the picture "
                          "plane: only the in-plane part is kept")
            if a_tan is not None:
                a_tan, b_tan = owner.scales(a_tan)[0], owner.scales(b_tan)[0]
        for j, p in enumerate(props):
            col = values[:, j]
            tangents = None if a_tan is None else (a_tan[:, j], b_tan[:, j])
            flat = np.all(col == col[0]) and (
                tangents is None or (np.all(tangents[0] == 0) and np.all(tangents[1] == 0)))
            if flat:
                owner.statics[p] = float(col[0])
                continue
            if kind != "STEP" and too_close(frames):
                keys = refitted_keys(self, frames, times, kind, col,
                                     *(tangents or (None, None)), spath, owner.prefix + p,
                                     fit=fit_keys)
                self.resampled.append(owner.prefix + p)
            else:
                self.count_items(len(frames), spath + ".input", "keys")
                keys = self.keys(frames, times, kind, col, tangents)
            self.tracks.append({"target": owner.prefix + p, "keys": keys})

    def keys(self, frames, times, kind, values, tangents) -> list[dict]:
        """Document keys for one scalar component of a sampler."""
        if kind in ("STEP", "LINEAR"):
            return plain_keys(frames, values, "constant" if kind == "STEP" else "linear")
        a_tan, b_tan = tangents
        return bezier_keys(frames, times, values, a_tan, b_tan)

    def rotation_track(self, owner: Target, frames, times, kind, values, a_tan, b_tan,
                       spath) -> None:
        wrapped = self.z_angles(values, spath + ".output")
        angles = unwrapped_degrees(wrapped) - owner.rest
        target = owner.prefix + "rotation"
        if np.all(angles == angles[0]) and (kind != "CUBICSPLINE" or (
                np.all(a_tan == 0) and np.all(b_tan == 0))):
            owner.statics["rotation"] = float(angles[0])
            return
        if kind == "LINEAR" and too_close(frames):  # slerp about z: linear in the angle
            keys = refitted_keys(self, frames, times, kind, angles, None, None, spath, target,
                                 fit=fit_keys)
            self.resampled.append(target)
        elif kind in ("STEP", "LINEAR"):
            self.count_items(len(frames), spath + ".input", "keys")
            keys = plain_keys(frames, angles, "constant" if kind == "STEP" else "linear")
        else:
            # Only the turn about z is kept of a 3-D cubic rotation (reported above).
            zw = np.zeros_like(values)
            zw[:, 2:] = values[:, 2:]
            keys = cubic_rotation_keys(self, frames, times, zw, a_tan, b_tan,
                                       angles + owner.rest, spath, target, fit=fit_keys)
            if owner.rest:
                for key in keys:
                    key["value"] -= owner.rest
                    key["handle_left"][1] -= owner.rest
                    key["handle_right"][1] -= owner.rest
            self.resampled.append(target)
        self.tracks.append({"target": target, "keys": keys})

    # -- the document --------------------------------------------------------------

    def view(self) -> dict:
        out = {}
        if "background" in self.settings:
            out["background"] = self.settings["background"]
        camera = self.settings.get("camera")
        if camera is None:
            camera = camera_from_nodes(self.asset, self.tree, self.lose)
        if camera is not None:
            out["camera"] = camera
        return out

    def document_dict(self) -> dict:
        end = self.frame_start + self.last_time * self.fps
        if self.frame_end_hint is not None and self.frame_end_hint >= end - 1e-6:
            frame_end = float(self.frame_end_hint)
        else:
            frame_end = float(np.ceil(end - 1e-6))
        frame_end = max(frame_end, self.frame_start)
        return {
            "format": FORMAT, "version": VERSION,
            "fps": self.fps, "frame_start": self.frame_start, "frame_end": frame_end,
            **self.view(),
            "objects": self.objects, "tracks": self.tracks,
        }


def texture_prefix_for(output: str | Path) -> str:
    """The name texture files of a document written to ``output`` start with (its stem,
    reduced to safe characters): ``shot.json`` → ``shot`` → ``shot.image0.png``."""
    stem = re.sub(r"[^A-Za-z0-9_.-]+", "_", Path(output).stem).strip("._")
    return stem or "document"


def import_gltf(
    path: str | Path, *, fps: float | None = None, tolerance: float = DEFAULT_TOLERANCE,
    animation: int | None = None, strict: bool = False, texture_prefix: str | None = None,
) -> ImportResult:
    """Read a ``.gltf`` / ``.glb`` file into a checked document.

    Parameters
    ----------
    path : the glTF file
    fps : frames per second of the new document (default: the one the file was
        exported with, else 24); frame = frame_start + seconds · fps
    tolerance : resampling tolerance of cubic rotations, a fraction of the angle range
    animation : index of the animation to import (default: all of them, merged on one
        timeline; a node property animated by two is a loss, the first is kept)
    strict : raise :class:`GltfError` at the first loss instead of reporting it
    texture_prefix : textures become PNG files named ``PREFIX.NAME.png`` (returned in
        ``images``, for the caller to write beside the document); None loses them

    Raises
    ------
    GltfError
        On malformed or unsupported input (message: file, JSON path, reason), and with
        ``strict`` on anything the document cannot hold.
    """
    from app.document import Document
    from app.validation import DocumentError

    if fps is not None and not (is_finite_number(fps) and 0 < fps <= MAX_MAGNITUDE):
        raise ValueError(f"fps must be a number in (0, {MAX_MAGNITUDE:g}], got {fps!r}")
    if not (is_finite_number(tolerance) and 0 < tolerance <= 1):
        raise ValueError(f"tolerance must be a fraction in (0, 1], got {tolerance!r}")
    asset = read_gltf(path)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        importer = _Importer(asset, fps, tolerance, animation, texture_prefix)
        importer.walk()
        importer.animation()
        data = importer.document_dict()
    if strict and importer.losses:
        raise GltfError(asset.source, "", f"{importer.losses[0]} (--strict: the import would "
                        f"lose this{' and more' if importer.lost > 1 else ''})")
    try:
        doc = Document.from_dict(data, asset.source)
    except DocumentError as err:
        raise GltfError(asset.source, "", f"does not make a valid document: {err.path}: "
                                          f"{err.reason}") from None
    return ImportResult(doc, len(importer.objects), len(importer.tracks), importer.resampled,
                        importer.warnings(), importer.materials.images)
