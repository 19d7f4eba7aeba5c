"""Import a glTF 2.0 file as a document: nodes → objects, TRS channels → tracks.

Samplers map to keys without loss where the document can hold them:

* STEP → ``constant`` keys; LINEAR → ``linear`` keys;
* CUBICSPLINE → ``bezier`` keys with free handles at 1/3 of each segment in
  time (exactly the same cubic: docs/interchange.md shows the algebra);
* rotations must turn about z; the quaternion becomes an angle in degrees,
  unwrapped so the track is continuous. LINEAR (slerp) between rotations
  about one axis is linear in the angle along the short way, so it becomes
  linear keys exactly. A CUBICSPLINE rotation is a normalised cubic in
  quaternion space, not a cubic in angle, so it is resampled into 1/3-handle
  bezier keys within the tolerance.

Everything is checked on the way in, every field read for its type and
range: a problem raises :class:`GltfError` naming the file and the JSON path
(``anim.gltf: animations[0].samplers[2].output: ...``), never another
exception. What one import may cost is bounded too: the accessor values read
(:func:`app.interchange.gltf_io.read_accessor`), the keys, objects and
vertices written (:data:`MAX_IMPORTED_ITEMS`) and the samples a cubic rotation
is refitted from (:data:`app.limits.MAX_FRAMES_PER_COMMAND`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from app.interchange import DEFAULT_TOLERANCE
from app.interchange.gltf_io import (
    GltfAsset,
    GltfError,
    entity,
    is_finite_number,
    read_accessor,
    read_gltf,
    shown,
)
from app.interchange.resample import fit_keys, hermite
from app.limits import MAX_FRAMES_PER_COMMAND, MAX_IMPORTED_ITEMS, MAX_MAGNITUDE, LimitError
from app.vocabulary import DEFAULT_FPS, DEFAULT_FRAME_START

# A rotation quaternion whose x or y part exceeds this (relative to its norm)
# turns about some axis other than z: a 3-D rotation a 2-D document cannot hold.
OFF_AXIS_LIMIT = 1e-4
# Frames closer than this (relative) to an integer are snapped to it: float32
# seconds carry ~6e-8 relative noise, and whole frames read better.
FRAME_SNAP = 1e-6
# Samples per segment used to unwrap a cubic rotation's angle.
UNWRAP_SAMPLES = 64
# A cubic rotation is refitted to this share of the tolerance, so that an
# export (which uses up to 0.8 of it) followed by an import stays within it.
IMPORT_FIT_SHARE = 0.1
# The refit of a cubic rotation offers a key every ROTATION_FIT_GRID frames and
# checks ROTATION_FIT_CHECKS samples per grid step (fit_keys' defaults), 32
# samples a frame. Past MAX_FRAMES_PER_COMMAND samples (a span of 31,250
# frames) the grid widens so that the count stays there: a rotation over hours
# is checked a little less densely instead of costing minutes and gigabytes.
ROTATION_FIT_GRID = 0.25
ROTATION_FIT_CHECKS = 8
# Quaternion samples evaluated at once for the unwrapped angle reference, so
# its temporaries stay near 30 MB however many keys the rotation has.
UNWRAP_CHUNK = 1 << 18



@dataclass
class ImportResult:
    document: object  # app.document.Document
    objects: int
    tracks: int
    resampled: list[str]  # targets whose keys were resampled (cubic rotations)


def linear_to_srgb(c) -> list[float]:
    """glTF colours are linear; document colours are sRGB."""
    c = np.clip(np.asarray(c, dtype=np.float64), 0.0, 1.0)
    return [float(v) for v in np.where(c <= 0.0031308, 12.92 * c,
                                       1.055 * np.power(c, 1 / 2.4) - 0.055)]


def _z_angle(q: np.ndarray, asset: GltfAsset, path: str) -> np.ndarray:
    """Angles in degrees (wrapped) of quaternions (n, 4) that must turn about z."""
    q = np.asarray(q, dtype=np.float64).reshape(-1, 4)
    norm = np.linalg.norm(q, axis=1)
    if np.any(norm < 1e-6):
        raise asset.error(path, "contains a zero quaternion")
    off = np.max(np.abs(q[:, :2]), axis=1) / norm
    bad = np.nonzero(off > OFF_AXIS_LIMIT)[0]
    if len(bad):
        raise asset.error(path, f"element {int(bad[0])} rotates about an axis other than z "
                                "(3-D rotations are not supported)")
    return np.degrees(2.0 * np.arctan2(q[:, 2], q[:, 3]))


def _wrap180(a: np.ndarray) -> np.ndarray:
    return (np.asarray(a) + 180.0) % 360.0 - 180.0


class _Importer:
    def __init__(self, asset: GltfAsset, fps: float | None, tolerance: float, animation: int):
        self.asset = asset
        self.gltf = asset.gltf
        self.tolerance = tolerance
        self.animation_index = animation
        # Timing recorded by our exporter; anything unusable there is ignored.
        asset_info = self.gltf.get("asset")
        extras = asset_info.get("extras") if isinstance(asset_info, dict) else None
        extras = extras.get("inbetween") if isinstance(extras, dict) else None
        extras = extras if isinstance(extras, dict) else {}

        def recorded(key, ok):
            value = extras.get(key)
            usable = is_finite_number(value) and abs(value) <= MAX_MAGNITUDE and ok(value)
            return float(value) if usable else None

        self.fps = float(fps or recorded("fps", lambda v: v > 0) or DEFAULT_FPS)
        start = recorded("frame_start", lambda v: True)
        self.frame_start = DEFAULT_FRAME_START if start is None else start
        self.frame_end_hint = recorded("frame_end", lambda v: v >= self.frame_start)
        self.objects: list[dict] = []
        self.object_of_node: dict[int, dict] = {}
        self.tracks: list[dict] = []
        self.resampled: list[str] = []
        self.last_time = 0.0
        self.items = 0  # keys, objects and vertices so far (MAX_IMPORTED_ITEMS)
        self.next_suffix: dict[str, int] = {}  # per base name, for unique names

    def count_items(self, n: int, path: str, what: str, *, charge: bool = True) -> None:
        """Count ``n`` more keys / objects / vertices (only check, without ``charge``),
        refusing past MAX_IMPORTED_ITEMS before any of them is made."""
        if self.items + n > MAX_IMPORTED_ITEMS:
            raise self.asset.error(path, f"{n:,} {what} would bring the import to "
                                   f"{self.items + n:,} keys, objects and vertices, more "
                                   f"than the limit of {MAX_IMPORTED_ITEMS:,}")
        if charge:
            self.items += n

    # -- nodes -------------------------------------------------------------------

    def scene_roots(self) -> list[int]:
        nodes = self.gltf.get("nodes", [])
        if not isinstance(nodes, list):
            raise self.asset.error("nodes", "must be an array")
        scenes = self.gltf.get("scenes", [])
        if not isinstance(scenes, list):
            raise self.asset.error("scenes", "must be an array")
        if scenes:
            index = self.gltf.get("scene", 0)
            scene = entity(self.asset, "scenes", index, "scene")
            roots = scene.get("nodes", [])
            where = f"scenes[{index}].nodes"
        else:  # no scene: every node that is nobody's child is a root
            children = {c for i in range(len(nodes))
                        for c in self.children(i, entity(self.asset, "nodes", i, "nodes"))}
            roots = [i for i in range(len(nodes)) if i not in children]
            where = "nodes"
        if not isinstance(roots, list):
            raise self.asset.error(where, "must be an array")
        for i, r in enumerate(roots):
            entity(self.asset, "nodes", r, f"{where}[{i}]")
        return roots

    def children(self, index: int, node: dict) -> list[int]:
        """The checked ``children`` indices of node ``index``."""
        path = f"nodes[{index}].children"
        children = node.get("children", [])
        if not isinstance(children, list):
            raise self.asset.error(path, "must be an array")
        for i, c in enumerate(children):
            entity(self.asset, "nodes", c, f"{path}[{i}]")
        return children

    def walk(self) -> None:
        seen: set[int] = set()
        used_names: set[str] = set()
        stack = [(r, None) for r in reversed(self.scene_roots())]
        while stack:
            index, parent = stack.pop()
            path = f"nodes[{index}]"
            if index in seen:
                raise self.asset.error(path, "is reached twice (a node has one parent, no cycles)")
            seen.add(index)
            node = entity(self.asset, "nodes", index, path)
            children = self.children(index, node)
            if "camera" in node and "mesh" not in node and not children:
                continue  # a camera is not an object of the scene
            self.count_items(1, path, "objects")
            obj = self.node_object(index, node, parent, used_names)
            self.objects.append(obj)
            self.object_of_node[index] = obj
            stack.extend((c, obj["name"]) for c in reversed(children))

    def node_object(self, index: int, node: dict, parent: str | None, used: set[str]) -> dict:
        path = f"nodes[{index}]"
        raw = node.get("name")
        name = raw if isinstance(raw, str) and raw.strip() and _utf8(raw) else f"node{index}"
        name = name.replace("/", ".")
        # Each base name remembers its next suffix: 10^5 nodes named "a" must
        # not try "a.2", "a.3", … from the start each time.
        base, n = name, self.next_suffix.get(name, 2)
        while name in used:
            name, n = f"{base}.{n}", n + 1
        self.next_suffix[base] = n
        used.add(name)
        (x, y), angle, (sx, sy) = self.node_trs(node, path)
        obj: dict = {"name": name, "kind": "empty", "parent": parent,
                     "location.x": x, "location.y": y, "rotation": angle,
                     "scale.x": sx, "scale.y": sy}
        if "mesh" in node:
            self.mesh_into(obj, node["mesh"], path + ".mesh")
        return obj

    def node_trs(self, node: dict, path: str):
        if "matrix" in node:
            m = self.numbers(node, "matrix", 16, path, None)
            mat = np.asarray(m, dtype=np.float64).reshape(4, 4).T  # column-major
            plane = np.abs(mat[[0, 1, 3], 2]).max() + np.abs(mat[2, [0, 1]]).max()
            if plane > 1e-6 or np.abs(mat[3, :3]).max() > 1e-9:
                raise self.asset.error(path + ".matrix", "is not a transform within the x-y "
                                       "plane (3-D transforms are not supported)")
            a = mat[:2, :2]
            sx = float(np.hypot(a[0, 0], a[1, 0]))
            angle = float(np.degrees(np.arctan2(a[1, 0], a[0, 0])))
            det = float(np.linalg.det(a))
            sy = det / sx if sx > 0 else 0.0
            rebuilt = np.array([[np.cos(np.radians(angle)) * sx, -np.sin(np.radians(angle)) * sy],
                                [np.sin(np.radians(angle)) * sx, np.cos(np.radians(angle)) * sy]])
            if np.abs(rebuilt - a).max() > 1e-6 * max(1.0, np.abs(a).max()):
                raise self.asset.error(path + ".matrix", "has a shear, which an object "
                                       "transform cannot hold")
            return (float(mat[0, 3]), float(mat[1, 3])), angle, (sx, sy)
        t = self.numbers(node, "translation", 3, path, [0.0, 0.0, 0.0])
        r = self.numbers(node, "rotation", 4, path, [0.0, 0.0, 0.0, 1.0])
        s = self.numbers(node, "scale", 3, path, [1.0, 1.0, 1.0])
        angle = float(_z_angle(np.array([r]), self.asset, path + ".rotation")[0])
        return (t[0], t[1]), angle, (s[0], s[1])

    def numbers(self, obj: dict, key: str, n: int, path: str, default) -> list[float]:
        """``obj[key]``: an array of ``n`` finite numbers within ±MAX_MAGNITUDE (the
        document's own bound, which also keeps the matrix algebra from overflowing)."""
        value = obj.get(key, default)
        if not (isinstance(value, list) and len(value) == n and all(
                is_finite_number(v) and abs(v) <= MAX_MAGNITUDE for v in value)):
            raise self.asset.error(f"{path}.{key}", f"must be an array of {n} numbers "
                                   f"within ±{MAX_MAGNITUDE:g}")
        return [float(v) for v in value]

    def mesh_into(self, obj: dict, mesh_index, path: str) -> None:
        mesh = entity(self.asset, "meshes", mesh_index, path)
        mpath = f"meshes[{mesh_index}]"
        primitives = mesh.get("primitives")
        if not isinstance(primitives, list) or not primitives:
            raise self.asset.error(mpath + ".primitives", "must be a non-empty array")
        vertices, triangles, color = [], [], None
        offset = 0
        for p, prim in enumerate(primitives):
            ppath = f"{mpath}.primitives[{p}]"
            if not isinstance(prim, dict):
                raise self.asset.error(ppath, "must be an object")
            mode = prim.get("mode", 4)
            if not isinstance(mode, int) or isinstance(mode, bool) or mode != 4:
                raise self.asset.error(ppath + ".mode", f"mode {shown(mode)} is not supported "
                                       "(only triangle lists, mode 4)")
            attributes = prim.get("attributes", {})
            if not isinstance(attributes, dict) or "POSITION" not in attributes:
                raise self.asset.error(ppath + ".attributes", "has no POSITION")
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
            if len(idx) % 3:
                raise self.asset.error(ppath, f"{len(idx)} indices are not whole triangles")
            vertices.append(pos[:, :2])
            triangles.append(idx.astype(np.int64).reshape(-1, 3) + offset)
            offset += len(pos)
            if color is None and "material" in prim:
                color = self.base_color(prim["material"], ppath + ".material")
        obj["kind"] = "mesh"
        obj["vertices"] = np.vstack(vertices).tolist()
        obj["triangles"] = np.vstack(triangles).tolist()
        if color is not None:
            obj["color"] = linear_to_srgb(color[:3])
            obj["opacity"] = float(np.clip(color[3], 0.0, 1.0))

    def base_color(self, index, path: str) -> list[float]:
        """The linear RGBA ``baseColorFactor`` of material ``index`` (white by default)."""
        material = entity(self.asset, "materials", index, path)
        mpath = f"materials[{index}].pbrMetallicRoughness"
        pbr = material.get("pbrMetallicRoughness", {})
        if not isinstance(pbr, dict):
            raise self.asset.error(mpath, "must be an object")
        return self.numbers(pbr, "baseColorFactor", 4, mpath, [1.0, 1.0, 1.0, 1.0])

    # -- animation ---------------------------------------------------------------

    def animation(self) -> None:
        animations = self.gltf.get("animations", [])
        if not isinstance(animations, list):
            raise self.asset.error("animations", "must be an array")
        if not animations:
            return
        if not 0 <= self.animation_index < len(animations):
            raise self.asset.error("animations", f"there is no animation {self.animation_index} "
                                   f"({len(animations)} present)")
        a = self.animation_index
        anim = entity(self.asset, "animations", a, f"animations[{a}]")
        apath = f"animations[{a}]"
        samplers = anim.get("samplers")
        channels = anim.get("channels")
        if not isinstance(samplers, list) or not isinstance(channels, list):
            raise self.asset.error(apath, "needs arrays 'samplers' and 'channels'")
        seen: dict[tuple[int, str], int] = {}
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
            if not isinstance(prop, str) or prop not in ("translation", "rotation", "scale"):
                raise self.asset.error(cpath + ".target.path", f"{shown(prop)} channels are "
                                       "not supported (translation, rotation, scale)")
            if (node, prop) in seen:
                raise self.asset.error(cpath, f"animates nodes[{node}].{prop} again (also "
                                       f"channels[{seen[(node, prop)]}])")
            seen[(node, prop)] = c
            s = channel.get("sampler")
            if not isinstance(s, int) or isinstance(s, bool) or not 0 <= s < len(samplers):
                raise self.asset.error(cpath + ".sampler", f"sampler {shown(s)} does not exist")
            spath = f"{apath}.samplers[{s}]"
            times, kind, values, a_tan, b_tan = self.sampler(samplers[s], spath, prop)
            obj = self.object_of_node.get(node)
            if obj is None:
                continue  # a node outside the scene (or a camera): nothing to animate
            self.channel_tracks(obj, prop, times, kind, values, a_tan, b_tan, spath)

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

    def channel_tracks(self, obj, prop, times, kind, values, a_tan, b_tan, spath) -> None:
        frames = self.frames_of(times, spath)
        name = obj["name"]
        if prop == "rotation":
            self.rotation_track(obj, frames, times, kind, values, a_tan, b_tan, spath)
            return
        props = ("location.x", "location.y") if prop == "translation" else ("scale.x", "scale.y")
        for j, p in enumerate(props):
            col = values[:, j]
            tangents = None if a_tan is None else (a_tan[:, j], b_tan[:, j])
            flat = np.all(col == col[0]) and (
                tangents is None or (np.all(tangents[0] == 0) and np.all(tangents[1] == 0)))
            if flat:
                obj[p] = float(col[0])
                continue
            self.count_items(len(frames), spath + ".input", "keys")
            self.tracks.append({"target": f"{name}/{p}",
                                "keys": self.keys(frames, times, kind, col, tangents)})

    def keys(self, frames, times, kind, values, tangents) -> list[dict]:
        """Document keys for one scalar component of a sampler."""
        if kind in ("STEP", "LINEAR"):
            return plain_keys(frames, values, "constant" if kind == "STEP" else "linear")
        a_tan, b_tan = tangents
        return bezier_keys(frames, times, values, a_tan, b_tan)

    def rotation_track(self, obj, frames, times, kind, values, a_tan, b_tan, spath) -> None:
        wrapped = _z_angle(values, self.asset, spath + ".output")
        # Consecutive keys turn the short way (as slerp does): unwrap to a continuous track.
        angles = np.concatenate([[wrapped[0]], wrapped[0] + np.cumsum(_wrap180(np.diff(wrapped)))])
        target = f"{obj['name']}/rotation"
        if np.all(angles == angles[0]) and (kind != "CUBICSPLINE" or (
                np.all(a_tan == 0) and np.all(b_tan == 0))):
            obj["rotation"] = float(angles[0])
            return
        if kind in ("STEP", "LINEAR"):
            self.count_items(len(frames), spath + ".input", "keys")
            keys = plain_keys(frames, angles, "constant" if kind == "STEP" else "linear")
        else:
            keys = self.cubic_rotation_keys(frames, times, values, a_tan, b_tan, angles, spath)
            self.resampled.append(target)
        self.tracks.append({"target": target, "keys": keys})

    def cubic_rotation_keys(self, frames, times, values, a_tan, b_tan, angles,
                            spath: str) -> list[dict]:
        """A CUBICSPLINE rotation, resampled to angle keys within the tolerance.

        Costs are bounded first: the dense reference holds UNWRAP_SAMPLES
        samples per key (so the keys are counted against MAX_IMPORTED_ITEMS
        before it is built) and the refit's grid samples at most
        MAX_FRAMES_PER_COMMAND times over the whole span.
        """
        self.count_items(len(frames), spath + ".input", "keys", charge=False)
        # Room for the end sample and the rounding up of span / grid to whole steps.
        most_steps = (MAX_FRAMES_PER_COMMAND - 1 - ROTATION_FIT_CHECKS) / ROTATION_FIT_CHECKS
        grid = max(ROTATION_FIT_GRID, float(frames[-1] - frames[0]) / most_steps)

        # Only the z and w parts matter for the angle (x and y are ~0, checked at the keys).
        zw, a_zw, b_zw = values[:, 2:], a_tan[:, 2:], b_tan[:, 2:]
        n_seg = len(times) - 1

        def segment_of(t: np.ndarray) -> np.ndarray:
            return np.clip(np.searchsorted(times, t, side="right") - 1, 0, n_seg - 1)

        def raw_angles(t: np.ndarray) -> np.ndarray:
            """Wrapped angles (radians) of the spline at times ``t`` (within the keys)."""
            k = segment_of(t)
            q = hermite(times[k], times[k + 1], zw[k], zw[k + 1], b_zw[k], a_zw[k + 1], t)
            return 2.0 * np.arctan2(q[:, 0], q[:, 1])

        # A dense, unwrapped reference, so any sample time gets the angle on the
        # right turn: UNWRAP_SAMPLES per segment (then the last key), built and
        # unwrapped a chunk of segments at a time to keep temporaries small.
        steps = np.arange(UNWRAP_SAMPLES) / UNWRAP_SAMPLES
        dense = np.empty(n_seg * UNWRAP_SAMPLES + 1)
        per_chunk = max(1, UNWRAP_CHUNK // UNWRAP_SAMPLES)
        carry = None  # (raw, unwrapped) angle of the last sample so far
        for lo in range(0, n_seg, per_chunk):
            hi = min(lo + per_chunk, n_seg)
            t = (times[lo:hi, None] + np.diff(times[lo:hi + 1])[:, None] * steps).ravel()
            if hi == n_seg:
                t = np.append(t, times[-1])
            raw = raw_angles(t)
            if carry is None:
                part = np.unwrap(raw)
            else:  # continue from the last sample of the previous chunk
                part = np.unwrap(np.concatenate([[carry[0]], raw]))[1:] + (carry[1] - carry[0])
            dense[lo * UNWRAP_SAMPLES:lo * UNWRAP_SAMPLES + len(part)] = part
            carry = (raw[-1], part[-1])
        dense = np.degrees(dense, out=dense)
        dense += angles[0] - dense[0]

        def reference(t: np.ndarray) -> np.ndarray:
            """The dense reference at ``t``, linear between its samples."""
            k = segment_of(t)
            pos = (t - times[k]) / (times[k + 1] - times[k]) * UNWRAP_SAMPLES
            j = np.clip(np.floor(pos).astype(np.int64), 0, UNWRAP_SAMPLES - 1)
            i = k * UNWRAP_SAMPLES + j
            return dense[i] + (dense[i + 1] - dense[i]) * (pos - j)

        def angle_at(frames_in: np.ndarray) -> np.ndarray:
            t_sec = np.clip((np.asarray(frames_in) - self.frame_start) / self.fps,
                            times[0], times[-1])
            out = np.empty(len(t_sec))
            for lo in range(0, len(t_sec), UNWRAP_CHUNK):
                t = t_sec[lo:lo + UNWRAP_CHUNK]
                ref = reference(t)
                out[lo:lo + UNWRAP_CHUNK] = ref + _wrap180(np.degrees(raw_angles(t)) - ref)
            return out[:, None]

        span = float(np.ptp(dense))
        tol = max(self.tolerance * span, 1e-6)
        try:
            fitted = fit_keys(angle_at, frames[0], frames[-1], IMPORT_FIT_SHARE * tol,
                              breakpoints=frames, grid=grid, checks=ROTATION_FIT_CHECKS)
        except LimitError as err:  # not expected with the grid above; one line if it happens
            raise self.asset.error(spath + ".input", str(err)) from None
        self.count_items(len(fitted.frames), spath + ".input", "keys")
        return bezier_keys(fitted.frames, (fitted.frames - self.frame_start) / self.fps,
                           fitted.values[:, 0], fitted.in_tangents[:, 0] * self.fps,
                           fitted.out_tangents[:, 0] * self.fps)

    # -- the document --------------------------------------------------------------

    def document_dict(self) -> dict:
        end = self.frame_start + self.last_time * self.fps
        if self.frame_end_hint is not None and self.frame_end_hint >= end - 1e-6:
            frame_end = float(self.frame_end_hint)
        else:
            frame_end = float(np.ceil(end - 1e-6))
        frame_end = max(frame_end, self.frame_start)
        return {
            "format": "inbetween", "version": 1,
            "fps": self.fps, "frame_start": self.frame_start, "frame_end": frame_end,
            "objects": self.objects, "tracks": self.tracks,
        }


def _utf8(text: str) -> bool:
    """Whether ``text`` can be written as UTF-8 (JSON escapes can spell lone surrogates)."""
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        return False
    return True


def plain_keys(frames, values, interpolation: str) -> list[dict]:
    """Keys of one interpolation (``constant`` / ``linear``) at ``frames`` with ``values``."""
    return [{"frame": f, "value": v, "interpolation": interpolation}
            for f, v in zip(np.asarray(frames, dtype=np.float64).tolist(),
                            np.asarray(values, dtype=np.float64).tolist(), strict=True)]


def bezier_keys(frames, times, values, a_tan, b_tan) -> list[dict]:
    """Bezier keys with free handles at 1/3 reproducing a cubic Hermite spline exactly.

    ``a_tan`` / ``b_tan`` are the in/out tangents per second at ``times``: the
    right handle of key k is ``(f_k + Δf/3, v_k + b_k·Δt/3)``, the left handle
    of key k+1 is ``(f_{k+1} − Δf/3, v_{k+1} − a_{k+1}·Δt/3)``. Needs two keys
    or more; computed for all keys at once.
    """
    frames, times, values, a_tan, b_tan = (np.asarray(a, dtype=np.float64) for a in
                                           (frames, times, values, a_tan, b_tan))
    df, dt = np.diff(frames), np.diff(times)
    # The outer handles of the end keys mirror the neighbouring segment's third.
    df_l, dt_l = np.concatenate([df[:1], df]), np.concatenate([dt[:1], dt])
    df_r, dt_r = np.concatenate([df, df[-1:]]), np.concatenate([dt, dt[-1:]])
    columns = (frames, values, frames - df_l / 3, values - a_tan * dt_l / 3,
               frames + df_r / 3, values + b_tan * dt_r / 3)
    return [{"frame": f, "value": v, "interpolation": "bezier",
             "handle_left_type": "free", "handle_right_type": "free",
             "handle_left": [lf, lv], "handle_right": [rf, rv]}
            for f, v, lf, lv, rf, rv in zip(*(c.tolist() for c in columns), strict=True)]


def import_gltf(
    path: str | Path, *, fps: float | None = None, tolerance: float = DEFAULT_TOLERANCE,
    animation: int = 0,
) -> ImportResult:
    """Read a ``.gltf`` / ``.glb`` file into a checked document.

    Parameters
    ----------
    path : the glTF file
    fps : frames per second of the new document (default: the one the file was
        exported with, else 24); frame = frame_start + seconds · fps
    tolerance : resampling tolerance of cubic rotations, a fraction of the angle range
    animation : index of the animation to import

    Raises
    ------
    GltfError
        On malformed or unsupported input (message: file, JSON path, reason).
    """
    from app.document import Document
    from app.validation import DocumentError

    if fps is not None and not (is_finite_number(fps) and 0 < fps <= MAX_MAGNITUDE):
        raise ValueError(f"fps must be a number in (0, {MAX_MAGNITUDE:g}], got {fps!r}")
    if not (is_finite_number(tolerance) and 0 < tolerance <= 1):
        raise ValueError(f"tolerance must be a fraction in (0, 1], got {tolerance!r}")
    asset = read_gltf(path)
    importer = _Importer(asset, fps, tolerance, animation)
    importer.walk()
    importer.animation()
    data = importer.document_dict()
    try:
        doc = Document.from_dict(data, asset.source)
    except DocumentError as err:
        raise GltfError(asset.source, "", f"does not make a valid document: {err.path}: "
                                          f"{err.reason}") from None
    return ImportResult(doc, len(importer.objects), len(importer.tracks), importer.resampled)
