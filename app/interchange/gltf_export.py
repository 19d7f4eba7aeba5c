"""Export a document as glTF 2.0: node hierarchy, meshes, skins and one animation.

Mapping (docs/interchange.md has the full table): every object is a node
(z = 0; translation (x, y, 0), rotation about +z as a quaternion, scale
(sx, sy, 1), squash folded into the scale), every bone a node under its
armature, shapes become triangle meshes with an unlit material of the
object's colour. Time in seconds is ``(frame − start) / fps``.

This module turns the scene into nodes and :class:`~.gltf_channels.Channel`
sources and puts the file together; the jobs around it live in their own
modules: exact conversion of piecewise-cubic tracks (:mod:`.gltf_channels`),
resampling plans (:mod:`.gltf_resample`, fitted by :mod:`.resample`),
continuous angles and the auto-stretch node split (:mod:`.gltf_angles`),
meshes, materials and skins (:mod:`.gltf_meshes`), samplers (:mod:`.gltf_writer`).

Sampling, per channel (one node property, x and y tracks combined):

* written **exactly** when every track feeding it is piecewise cubic in time
  over the range (CUBICSPLINE / LINEAR / STEP, see :mod:`.gltf_channels`).
  Rotation angles linear in time are exact as LINEAR (slerp about one axis
  is linear in the angle; segments are split below 180°).
* **resampled** otherwise (easings, other handles, cycles or extrapolation
  past the keys, follow-path, animated squash, auto stretch, rotations that
  are not linear): :func:`app.interchange.resample.fit_many` places as few
  CUBICSPLINE keys as keep every sub-frame sample within the tolerance, for
  all such channels of the document together.

Degenerate but valid documents: a shape scaled to 0 (statically or passing
through 0) is written as the zero scale it is; its auto stretch, which only
depends on how its origin moves, is measured as if it were unscaled; a path
rider's matrix is taken from the scene without inverting its parent. What
glTF cannot hold (an auto stretch under a sheared parent scaled to 0, a
rotation faster than 180° per check sample, an overflowing value, a range too
long to resample) is an :class:`ExportError` naming the object and the reason.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from app.interchange import DEFAULT_TOLERANCE, as_document, frame_range
from app.interchange.gltf_angles import (
    REFERENCE_SAMPLES_PER_FRAME,
    BranchReference,
    StretchSplit,
    VelocityStretch,
    inverse_2x2,
    quaternions,
)
from app.interchange.gltf_channels import Channel, Component, ExportError
from app.interchange.gltf_io import GltfBuilder, write_gltf
from app.interchange.gltf_meshes import MeshWriter
from app.interchange.gltf_resample import (
    INTERPOLATION_MODES,
    RANGE_SAMPLES_PER_FRAME,
    Resampling,
    choose_keys,
    exact_plan,
    plan_keys,
    resampling_plan,
)
from app.interchange.gltf_tolerance import (
    channel_tolerances,
    default_world_tolerance,
    lever_frames,
)
from app.interchange.gltf_writer import ChannelReport, channel_error, write_animation
from app.interchange.resample import NonFiniteError, fit_many
from app.limits import MAX_FRAMES_PER_COMMAND, LimitError, frame_count
from app.vocabulary import parse_target

# Tracks evaluated together by one TrackSet pass (see _Exporter.prefetch).
PREFETCH_TRACKS = 1024
# Longest range probe evaluated ahead (the range a resampling accepts, at 8 samples a frame).
MAX_PROBE = MAX_FRAMES_PER_COMMAND // 4
# World matrices of this many recent sample sets are kept (see _Exporter.world_many).
WORLD_CACHE_SIZE = 16
# Calls of an auto-stretch split remembered (its four channels sample the same frames).
SPLIT_MEMO_SIZE = 8

GENERATOR = "Inbetween"

# Re-exported for the Lottie and Spine exporters, which build on this exporter.
__all__ = [
    "BranchReference", "Channel", "ChannelReport", "Component", "ExportError", "ExportResult",
    "build_gltf", "choose_keys", "export_gltf", "inverse_2x2", "plan_keys",
]


@dataclass
class ExportResult:
    """What :func:`export_gltf` wrote: the files and how each channel was sampled."""

    files: list[Path]
    channels: list[ChannelReport]
    frame_start: float
    frame_end: float
    fps: float

    @property
    def frame_count(self) -> int:
        return int(round(self.frame_end - self.frame_start)) + 1


def solved_bones(arm) -> set[str]:
    """Bones whose local transform the scene solves (an IK chain, physics), not the tracks."""
    parents = {b.name: b.parent for b in arm.bones}
    solved = set()
    for bone in arm.bones:
        if getattr(bone, "physics", None) is not None:
            solved.add(bone.name)
        ik = getattr(bone, "ik", None)
        name = bone.name
        for _ in range(ik.chain if ik is not None else 0):
            if name is None:
                break
            solved.add(name)
            name = parents[name]
    return solved


def remembered(split):
    """``split`` (frames → tuple of arrays) remembering its last few calls by frames."""
    memo: dict[bytes, tuple] = {}

    def call(frames):
        frames = np.asarray(frames, dtype=np.float64)
        key = frames.tobytes()
        if key not in memo:
            if len(memo) >= SPLIT_MEMO_SIZE:
                memo.pop(next(iter(memo)))
            memo[key] = split(frames)
        return memo[key]

    return call


class _Exporter:
    def __init__(self, doc, start: float, end: float, tolerance: float, base_dir: Path | None,
                 *, world: float | None = None, interpolation: str = "auto",
                 measure: bool = False):
        """``tolerance``: a fraction of each channel's range, unless ``world`` gives
        the largest world distance any drawn point may be off (then each channel's
        tolerance follows from it, see :mod:`.gltf_tolerance`)."""
        from app.scene import MIN_SQUASH, SceneEvaluator

        self.doc = doc
        self.start, self.end = start, end
        self.tolerance, self.world, self.interpolation = tolerance, world, interpolation
        self.measure = measure
        self.base_dir = base_dir
        self.fps = float(doc.fps)
        self.min_squash = MIN_SQUASH
        self.evaluator = SceneEvaluator(doc)
        self.pose = self.evaluator.evaluate(start)
        self.b = GltfBuilder(generator=GENERATOR)
        self.curves = {t.target: t.fcurve for t in doc.tracks}
        self.target_of = {id(curve): target for target, curve in self.curves.items()}
        # Track values evaluated ahead for many channels: frames bytes → target → values.
        self.prefetched: dict[bytes, dict[str, np.ndarray]] = {}
        self.objects = {o.name: o for o in doc.objects}
        self.node_of: dict[str, int] = {}  # object name → node carrying its children
        self.bone_node: dict[tuple[str, str], int] = {}
        self.points: dict[int, np.ndarray] = {}  # what each node draws (gltf_tolerance)
        self.roots: list[int] = []
        self.channels: list[Channel] = []
        self.reports: list[ChannelReport] = []
        self.references: dict[tuple[str, str], BranchReference] = {}
        self.world_cache: dict[tuple[str, str, bytes], dict[str, np.ndarray]] = {}
        self.chain_evaluators: dict[tuple[str, str], object] = {}
        self.bone_worlds: dict[tuple[str, bytes], dict] = {}  # (armature, frames) → worlds

    # -- values ----------------------------------------------------------------

    def component(self, target: str, static: float, scale: float = 1.0, offset: float = 0.0):
        curve = self.curves.get(target)
        if curve is None:
            return Component(None, 1.0, scale * static + offset)
        return Component(curve, scale, offset)

    def values(self, target: str, static: float, frames: np.ndarray) -> np.ndarray:
        curve = self.curves.get(target)
        if curve is None:
            return np.full(len(frames), float(static))
        frames = np.asarray(frames, dtype=np.float64)
        if self.prefetched:
            known = self.prefetched.get(frames.tobytes())
            if known is not None and target in known:
                return known[target]
        return np.asarray(curve.evaluate(frames), dtype=np.float64)

    def prefetch(self, frames: np.ndarray, targets) -> None:
        """Evaluate the tracks of ``targets`` at ``frames`` in one pass, for :meth:`values`.

        Every channel samples its tracks at the same frames (the start, the range
        probe, the fit's check times): one TrackSet pass over thousands of tracks
        costs what a few single evaluations do. The same kernel gives the same values.
        """
        from spline.batch import TrackSet

        frames = np.asarray(frames, dtype=np.float64)
        known = self.prefetched.setdefault(frames.tobytes(), {})
        targets = [t for t in dict.fromkeys(targets) if t in self.curves and t not in known]
        for begin in range(0, len(targets), PREFETCH_TRACKS):
            part = targets[begin:begin + PREFETCH_TRACKS]
            baked = TrackSet([self.curves[t] for t in part]).bake(frames)
            known.update(zip(part, baked, strict=True))

    def channel_targets(self, channels) -> list[str]:
        return [self.target_of[id(c)] for ch in channels for c in ch.curves]

    def animated(self, *targets: str) -> bool:
        return any(t in self.curves for t in targets)

    # -- nodes -----------------------------------------------------------------

    def add_node(self, name: str, parent: int | None, trs: tuple, extras: dict | None = None):
        t, angle, s = trs
        if not np.isfinite([*t, angle, *s]).all():  # JSON (and glTF) have no infinity
            raise ExportError(f"node {name!r}: its transform at frame {self.start:g} is not "
                              "a finite number (the values overflow)")
        node: dict = {"name": name}
        if any(abs(v) > 0 for v in t):
            node["translation"] = [float(t[0]), float(t[1]), 0.0]
        if angle % 360.0 != 0.0:
            node["rotation"] = [float(v) for v in quaternions(np.array([angle]))[0]]
        if s[0] != 1.0 or s[1] != 1.0:
            node["scale"] = [float(s[0]), float(s[1]), 1.0]
        if extras:
            node["extras"] = extras
        index = self.b.append("nodes", node)
        if parent is None:
            self.roots.append(index)
        else:
            self.b.gltf["nodes"][parent].setdefault("children", []).append(index)
        return index

    def object_nodes(self) -> None:
        for name in self.evaluator.object_order:  # parents first
            obj = self.objects[name]
            parent = self.node_of[obj.parent] if obj.parent else None
            node = self.add_object_node(obj, parent)
            anchor = tuple(float(a) for a in getattr(obj, "anchor", (0.0, 0.0)))
            if anchor != (0.0, 0.0):
                # The node's TRS is location / rotation / scale; the shape and the
                # children hang off the pivot: T(−anchor) in a node of its own.
                node = self.add_node(f"{name}.anchor", node,
                                     ((-anchor[0], -anchor[1]), 0.0, (1.0, 1.0)),
                                     {"inbetween": {"anchor_of": name}})
            self.node_of[name] = node
            if obj.kind == "armature":
                self.bone_nodes(obj, node)

    def add_object_node(self, obj, parent: int | None) -> int:
        try:
            return self._add_object_node(obj, parent)
        except (LimitError, NonFiniteError) as err:
            raise ExportError(f"object {obj.name!r}: {err}") from None

    def _add_object_node(self, obj, parent: int | None) -> int:
        if obj.auto_stretch > 0:
            return self.add_stretched_nodes(obj, parent)
        name = obj.name
        p = obj.props
        x, y = self.object_translation(obj, np.array([self.start]))[0, :2]
        angle = float(self.object_rotation(obj, np.array([self.start]))[0])
        sx, sy = self.object_scale(obj, np.array([self.start]))[0, :2]
        node = self.add_node(name, parent, ((x, y), angle, (sx, sy)),
                             {"inbetween": {"object": name, "kind": obj.kind}})
        follow = obj.follow_path is not None
        orient = follow and obj.follow_path.orient
        base = f"{name}/"
        # translation (with physics: as simulated, which moves even without keys)
        moves = follow and self.animated(base + "path_offset")
        simulated = self.simulated(obj)
        if simulated or moves or (not follow and self.animated(base + "location.x",
                                                               base + "location.y")):
            comps = None if follow or simulated else [
                self.component(base + "location.x", p["location.x"]),
                self.component(base + "location.y", p["location.y"]),
                Component(None, 1.0, 0.0),
            ]
            self.channels.append(self.translation_channel(
                node, obj, comps, self.curves_of(base, ("location.x", "location.y",
                                                        "path_offset"))))
        # rotation
        turns = orient and self.animated(base + "path_offset")
        if turns or self.animated(base + "rotation"):
            comps = None if orient else [self.component(base + "rotation", p["rotation"])]
            self.channels.append(Channel(
                node, name, "rotation", lambda f, o=obj: self.object_rotation(o, f), comps,
                self.curves_of(base, ("rotation", "path_offset")),
            ))
        # scale (squash folded in: scale.x / q, scale.y · q)
        if self.animated(base + "scale.x", base + "scale.y", base + "squash"):
            comps = None
            if not self.animated(base + "squash"):
                q = self.clamp_squash(float(p["squash"]))
                comps = [self.component(base + "scale.x", p["scale.x"], 1.0 / q),
                         self.component(base + "scale.y", p["scale.y"], q),
                         Component(None, 1.0, 1.0)]
            self.channels.append(Channel(
                node, name, "scale", lambda f, o=obj: self.object_scale(o, f), comps,
                self.curves_of(base, ("scale.x", "scale.y", "squash")),
            ))
        return node

    def add_stretched_nodes(self, obj, parent: int | None) -> int:
        """Auto stretch deforms along the world velocity, which no single TRS node can
        hold: an outer node (translation, stretch rotation and scale) and an inner
        one (the rest of the rotation, the object's own scale) reproduce it."""
        name, base = obj.name, f"{obj.name}/"
        frame_count(self.start, self.end, 1.0 / REFERENCE_SAMPLES_PER_FRAME,
                    f"auto stretch over frames {self.start:g}-{self.end:g}")
        frames = np.linspace(self.start - 1, self.end + 1,
                             int((self.end - self.start + 2) * REFERENCE_SAMPLES_PER_FRAME) + 1)
        if not obj.parent or VelocityStretch.applies(self.world_many(frames, name)[obj.parent]):
            def world(f, o=obj):
                unscaled = self.world_many(f, o.name, "unscaled")[o.name]
                parent_world = (self.world_many(f, o.name)[o.parent] if o.parent
                                else np.broadcast_to(np.eye(3), (len(f), 3, 3)))
                return unscaled, parent_world

            def own(f, o=obj):
                q = self.clamp_squash(self.values(f"{o.name}/squash", o.props["squash"], f))
                return self.object_rotation(o, f), self.object_scale(o, f, q), q

            split = VelocityStretch(world, own, self.start, self.end)
            # The inner scale is the object's own (squash included): no world chain.
            own_scale = lambda f, o=obj: self.object_scale(o, f)  # noqa: E731
        else:
            split = StretchSplit(lambda f, o=obj: self.stretched_local(o, f), self.start,
                                 self.end)
            own_scale = None
        # The four channels of the pair are bisected on the same intervals.
        split_kind = type(split)
        split = remembered(split)
        if own_scale is None:
            own_scale = lambda f: split(f)[3]  # noqa: E731
        f0 = np.array([self.start])
        outer_rot, outer_scale, inner_rot, inner_scale = split(f0)
        x, y = self.object_translation(obj, f0)[0, :2]
        outer = self.add_node(name, parent, ((x, y), float(outer_rot[0]), tuple(outer_scale[0])),
                              {"inbetween": {"object": name, "kind": obj.kind}})
        inner = self.add_node(f"{name}.stretch", outer,
                              ((0.0, 0.0), float(inner_rot[0]), tuple(inner_scale[0])),
                              {"inbetween": {"stretch_of": name}})
        p = obj.props
        follow = obj.follow_path is not None
        comps = None if follow or self.simulated(obj) else [
            self.component(base + "location.x", p["location.x"]),
            self.component(base + "location.y", p["location.y"]),
            Component(None, 1.0, 0.0),
        ]
        curves = self.curves_of(base, tuple(p for p in obj.props))
        self.channels.append(self.translation_channel(outer, obj, comps, curves))
        if self.evaluator.is_moving(name):
            inner_name = f"{name}.stretch"
            outer_rotation = Channel(outer, name, "rotation", lambda f: split(f)[0], None,
                                     curves)
            # Under a VelocityStretch the inner rotation is θ − ψ: with θ constant it
            # mirrors the outer one exactly.
            steady = (split_kind is VelocityStretch and not self.animated(base + "rotation")
                      and not (obj.follow_path is not None and obj.follow_path.orient))
            self.channels += [
                outer_rotation,
                Channel(outer, name, "scale", lambda f: split(f)[1], None, curves),
                Channel(inner, inner_name, "rotation", lambda f: split(f)[2], None, curves,
                        mirrors=outer_rotation if steady else None),
                Channel(inner, inner_name, "scale", own_scale, None, curves),
            ]
        return inner

    def curves_of(self, base: str, props: tuple[str, ...]) -> list:
        return [self.curves[base + p] for p in props if base + p in self.curves]

    def clamp_squash(self, q):
        q = np.asarray(q, dtype=np.float64)
        return np.where(np.abs(q) < self.min_squash, np.copysign(self.min_squash, q), q)

    def world_many(self, frames: np.ndarray, name: str,
                   variant: str = "chain") -> dict[str, np.ndarray]:
        """World matrices of object ``name`` and its ancestors at ``frames`` (see
        :meth:`chain_evaluator` for ``variant``), remembering the last few calls:
        the channels of one node are fitted on the same sample times."""
        frames = np.asarray(frames, dtype=np.float64)
        key = (name, variant, frames.tobytes())
        cache = self.world_cache
        if key not in cache:
            if len(cache) >= WORLD_CACHE_SIZE:
                cache.pop(next(iter(cache)))
            cache[key] = self.chain_evaluator(name, variant).world_many(frames)
        return cache[key]

    def chain_evaluator(self, name: str, variant: str = "chain"):
        """A scene evaluator of ``name`` and its ancestors only.

        An object's world matrix depends on nothing else, and the resampler asks
        for it thousands of times (every bisection of a stretch channel): over
        the chain alone, each ask costs one object's work instead of the scene's.

        ``variant`` ``"unscaled"``: the object's own scale is 1 (its auto stretch,
        which depends only on how its anchor moves and on its squash, can then be
        read off even while it is scaled to 0); ``"rooted"``: the object alone, without
        parent or auto stretch, so that its world matrix is its matrix relative to
        its parent (a path rider's), found without inverting a parent that may
        be scaled to 0.
        """
        evaluator = self.chain_evaluators.get((name, variant))
        if evaluator is None:
            from dataclasses import replace

            from app.scene import SceneEvaluator

            chain, parent = set(), name
            while parent is not None and variant != "rooted":
                chain.add(parent)
                parent = self.objects[parent].parent
            chain.add(name)
            # (The squash stays: the scene fades the auto stretch where it acts.)
            dropped = {"scale.x", "scale.y"} if variant == "unscaled" else set()
            objects = []
            for o in self.doc.objects:
                if o.name not in chain:
                    continue
                # Only what world matrices read: no bones, skins or shapes.
                o = replace(o, kind="empty", skin=None, bones=[])
                if o.name == name and variant == "unscaled":
                    o = replace(o, props={**o.props, **dict.fromkeys(dropped, 1.0)})
                if variant == "rooted":
                    o = replace(o, parent=None, auto_stretch=0.0)
                objects.append(o)
            tracks = []
            for t in self.doc.tracks:
                owner, bone, prop = parse_target(t.target)
                if bone is None and owner in chain and not (owner == name and prop in dropped):
                    tracks.append(t)  # object tracks of the chain (not the dropped scales)
            evaluator = SceneEvaluator(replace(self.doc, objects=objects, tracks=tracks))
            self.chain_evaluators[(name, variant)] = evaluator
        return evaluator

    def local_matrices(self, obj, frames: np.ndarray) -> np.ndarray:
        """(n, 3, 3) object matrices relative to the parent (follow-path objects),
        without auto stretch."""
        return self.world_many(frames, obj.name, "rooted")[obj.name]

    def stretched_local(self, obj, frames: np.ndarray) -> np.ndarray:
        """(n, 3, 3) matrices of an auto-stretched object relative to its parent.

        The stretch is applied in world space, so this needs the parent's inverse:
        where the parent is scaled to 0 no local matrix gives the object's world
        one, and the export says so rather than failing on a singular matrix.
        """
        worlds = self.world_many(frames, obj.name)
        own = worlds[obj.name]
        if not obj.parent:
            return own
        parent = worlds[obj.parent]
        inverse, regular = inverse_2x2(parent[:, :2, :2])
        if not regular.all():
            bad = int(np.argmin(regular))
            frame = float(np.asarray(frames)[bad])
            why = ("whose world transform overflows" if not np.isfinite(parent[bad]).all()
                   else "which is scaled to 0")
            raise ExportError(
                f"object {obj.name!r}: auto stretch under {obj.parent!r}, {why} at frame "
                f"{frame:g}, cannot be written as glTF nodes (no local transform under it "
                "gives the stretched shape)")
        local = np.zeros_like(own)
        local[:, :2, :2] = inverse @ own[:, :2, :2]
        local[:, :2, 2] = np.einsum("nij,nj->ni", inverse, own[:, :2, 2] - parent[:, :2, 2])
        local[:, 2, 2] = 1.0
        return local

    @staticmethod
    def simulated(obj) -> bool:
        """True when the scene's physics moves the object's location (its lag)."""
        return getattr(obj, "physics", None) is not None

    def translation_channel(self, node: int, obj, comps, curves: list) -> Channel:
        """The translation channel of ``obj``'s node: under physics any track may move
        its driver, and the motion kinks at the substeps (keys go on them)."""
        if self.simulated(obj):
            return Channel(node, obj.name, "translation",
                           lambda f, o=obj: self.object_translation(o, f), None,
                           [t.fcurve for t in self.doc.tracks], kinks=self.physics_substeps())
        return Channel(node, obj.name, "translation",
                       lambda f, o=obj: self.object_translation(o, f), comps, curves)

    def simulated_translation(self, obj, frames: np.ndarray) -> np.ndarray:
        """(n, 3) location of an object with physics as the scene shows it, lag
        included: its anchor point's world position in its parent's frame (the node's
        translation places the anchor, see :meth:`add_object_node`)."""
        worlds = self.world_many(frames, obj.name)
        point = worlds[obj.name] @ np.array([*getattr(obj, "anchor", (0.0, 0.0)), 1.0])
        if obj.parent:
            parent = worlds[obj.parent]
            inverse, regular = inverse_2x2(parent[:, :2, :2])
            if not regular.all():
                frame = float(np.asarray(frames)[int(np.argmin(regular))])
                raise ExportError(f"object {obj.name!r}: physics under {obj.parent!r}, which "
                                  f"is scaled to 0 at frame {frame:g}: no location gives "
                                  "its simulated position")
            point = np.einsum("nij,nj->ni", inverse, point[:, :2] - parent[:, :2, 2])
        return np.column_stack([point[:, :2], np.zeros(len(frames))])

    def object_translation(self, obj, frames: np.ndarray) -> np.ndarray:
        if self.simulated(obj):
            return self.simulated_translation(obj, np.asarray(frames, dtype=np.float64))
        base, p = f"{obj.name}/", obj.props
        if obj.follow_path is not None:
            # The rider's matrix ends in T(−anchor): its anchor point is the location.
            anchor = np.array([*getattr(obj, "anchor", (0.0, 0.0)), 1.0])
            xy = (self.local_matrices(obj, frames) @ anchor)[:, :2]
        else:
            xy = np.stack([self.values(base + "location.x", p["location.x"], frames),
                           self.values(base + "location.y", p["location.y"], frames)], axis=1)
        return np.column_stack([xy, np.zeros(len(frames))])

    def object_rotation(self, obj, frames: np.ndarray) -> np.ndarray:
        base, p = f"{obj.name}/", obj.props
        angle = self.values(base + "rotation", p["rotation"], frames)
        if obj.follow_path is not None and obj.follow_path.orient:
            angle = angle + self.tangent_angle(obj, frames)
        return angle

    def tangent_angle(self, obj, frames: np.ndarray) -> np.ndarray:
        """What orienting along the path adds to the rotation, continuous over time."""
        def raw(f):
            scale = self.object_scale(obj, f)
            lin = self.local_matrices(obj, f)[:, :2, :2]
            sx, sy = scale[:, 0], scale[:, 1]
            with np.errstate(divide="ignore", invalid="ignore"):
                # The turned x axis gives the angle; with scale.x at 0, the y axis does;
                # scaled to nothing, the object has no angle (NaN, filled in below).
                by_x = np.arctan2(lin[:, 1, 0] / sx, lin[:, 0, 0] / sx)
                by_y = np.arctan2(-lin[:, 0, 1] / sy, lin[:, 1, 1] / sy)
            angle = np.where(sx != 0, by_x, np.where(sy != 0, by_y, np.nan))
            own = self.values(f"{obj.name}/rotation", obj.props["rotation"], f)
            return np.degrees(angle) - own

        ref = self.references.get(("tangent", obj.name))
        if ref is None:
            ref = self.references[("tangent", obj.name)] = BranchReference.build(
                raw, self.start, self.end, 360.0, valid=lambda f: np.isfinite(raw(f)))
        angle = ref.align(frames, raw(frames))
        return np.where(np.isfinite(angle), angle, ref.reference(frames))

    def object_scale(self, obj, frames: np.ndarray, q: np.ndarray | None = None) -> np.ndarray:
        """(n, 3) scale with squash ``q`` (n,) applied; ``q``: the clamped squash at
        ``frames`` when the caller has it already (else it is evaluated here)."""
        base, p = f"{obj.name}/", obj.props
        if q is None:
            q = self.clamp_squash(self.values(base + "squash", p["squash"], frames))
        sx = self.values(base + "scale.x", p["scale.x"], frames) / q
        sy = self.values(base + "scale.y", p["scale.y"], frames) * q
        return np.column_stack([sx, sy, np.ones(len(frames))])

    def bone_nodes(self, arm, arm_node: int) -> None:
        driven = solved_bones(arm)
        for bone in arm.bones:  # parent-before-child order
            parent = arm_node if bone.parent is None else self.bone_node[(arm.name, bone.parent)]
            base = f"{arm.name}/{bone.name}/"
            p = bone.props
            hx, hy = bone.head
            rest = float(bone.rest_rotation)
            f0 = np.array([self.start])
            if bone.name in driven:
                self.solved_bone_node(arm, bone, parent)
                continue
            trs = ((hx + self.values(base + "location.x", p["location.x"], f0)[0],
                    hy + self.values(base + "location.y", p["location.y"], f0)[0]),
                   rest + self.values(base + "rotation", p["rotation"], f0)[0],
                   (self.values(base + "scale.x", p["scale.x"], f0)[0],
                    self.values(base + "scale.y", p["scale.y"], f0)[0]))
            name = f"{arm.name}/{bone.name}"
            node = self.add_node(name, parent, trs,
                                 {"inbetween": {"armature": arm.name, "bone": bone.name,
                                                "length": float(bone.length)}})
            self.bone_node[(arm.name, bone.name)] = node
            self.points[node] = np.array([[0.0, 0.0], [float(bone.length), 0.0]])  # head, tail
            specs = {
                "translation": ([base + "location.x", base + "location.y"],
                                [self.component(base + "location.x", p["location.x"], 1.0, hx),
                                 self.component(base + "location.y", p["location.y"], 1.0, hy),
                                 Component(None, 1.0, 0.0)]),
                "rotation": ([base + "rotation"],
                             [self.component(base + "rotation", p["rotation"], 1.0, rest)]),
                "scale": ([base + "scale.x", base + "scale.y"],
                          [self.component(base + "scale.x", p["scale.x"]),
                           self.component(base + "scale.y", p["scale.y"]),
                           Component(None, 1.0, 1.0)]),
            }
            for path, (targets, comps) in specs.items():
                if not self.animated(*targets):
                    continue
                if path == "rotation":
                    sample = lambda f, c=comps[0]: c.evaluate(f)  # noqa: E731
                else:
                    sample = lambda f, cs=comps: np.stack(  # noqa: E731
                        [c.evaluate(f) for c in cs], axis=1)
                self.channels.append(Channel(node, name, path, sample, comps,
                                             [self.curves[t] for t in targets if t in self.curves]))

    def solved_bone_node(self, arm, bone, parent: int) -> None:
        """A bone that IK or physics moves: its node's channels are the scene's
        solved local transform (relative to its parent bone or the armature)."""
        name = f"{arm.name}/{bone.name}"
        f0 = np.array([self.start])
        t, angle, scale = self.bone_local(arm, bone, f0)
        node = self.add_node(name, parent, (tuple(t[0, :2]), float(angle[0]), tuple(scale[0, :2])),
                             {"inbetween": {"armature": arm.name, "bone": bone.name,
                                            "length": float(bone.length)}})
        self.bone_node[(arm.name, bone.name)] = node
        self.points[node] = np.array([[0.0, 0.0], [float(bone.length), 0.0]])
        curves = [t.fcurve for t in self.doc.tracks]  # any track may drive a solve
        kinks = self.physics_substeps()
        for k, path in enumerate(("translation", "rotation", "scale")):
            self.channels.append(Channel(
                node, name, path, lambda f, k=k, b=bone: self.bone_local(arm, b, f)[k],
                None, curves, kinks=kinks))

    def physics_substeps(self) -> np.ndarray | None:
        """The frames of the physics substeps inside the range: the scene integrates
        every body on one grid from ``frame_start`` (the finest ``step`` any asks for)
        and blends linearly between substeps, so simulated motion kinks there (keys
        go on them)."""
        doc = self.doc
        rates = [float(o.physics.step) for o in doc.objects if self.simulated(o)]
        rates += [float(b.physics.step) for o in doc.objects for b in getattr(o, "bones", [])
                  if getattr(b, "physics", None) is not None]
        if not rates:
            return None
        spacing = self.fps / max(rates)  # frames per substep
        frame_count(self.start, self.end, spacing, "the physics substeps")
        origin = float(doc.frame_start)
        k0 = int(np.ceil((self.start - origin) / spacing))
        k1 = int(np.floor((self.end - origin) / spacing))
        return origin + spacing * np.arange(k0, k1 + 1, dtype=np.float64)

    def bone_local(self, arm, bone, frames: np.ndarray):
        """(translation (n, 3), rotation °, scale (n, 3)) of a bone relative to its
        parent as the scene solves it (IK, physics), continuous in angle."""
        t, raw, scale = self.solved_parts(arm, bone, frames)
        ref = self.references.get(("bone", arm.name, bone.name))
        if ref is None:
            ref = self.references[("bone", arm.name, bone.name)] = BranchReference.build(
                lambda f: self.solved_parts(arm, bone, f)[1], self.start, self.end, 360.0)
        return t, ref.align(np.asarray(frames, dtype=np.float64), raw), scale

    def solved_parts(self, arm, bone, frames: np.ndarray):
        """:meth:`bone_local` with the angle in (−180°, 180°]."""
        frames = np.asarray(frames, dtype=np.float64)
        key = (arm.name, frames.tobytes())
        worlds = self.bone_worlds.get(key)
        if worlds is None:
            # (The batch, not evaluate_poses: building a Pose per sample costs 8 times
            # the evaluation. The scene owner is asked for a public bone_worlds_many.)
            batch = self.evaluator._evaluate_batch(frames)
            bones = batch.bones[arm.name]  # (bones, frames, 3, 3), skin-index order
            worlds = {b.name: bones[j] for j, b in enumerate(arm.bones)}
            order = [plan.name for plan in self.evaluator._plans]
            worlds[None] = batch.world[order.index(arm.name)]
            if len(self.bone_worlds) >= WORLD_CACHE_SIZE:
                self.bone_worlds.pop(next(iter(self.bone_worlds)))
            self.bone_worlds[key] = worlds
        parent = worlds[bone.parent]
        inverse, _ = inverse_2x2(parent[:, :2, :2])
        own = worlds[bone.name]
        lin = inverse @ own[:, :2, :2]
        t = np.einsum("nij,nj->ni", inverse, own[:, :2, 2] - parent[:, :2, 2])
        raw = np.degrees(np.arctan2(lin[:, 1, 0], lin[:, 0, 0]))
        sx = np.hypot(lin[:, 0, 0], lin[:, 1, 0])
        det = lin[:, 0, 0] * lin[:, 1, 1] - lin[:, 0, 1] * lin[:, 1, 0]
        sy = np.where(sx > 0, det / np.where(sx > 0, sx, 1.0), np.hypot(lin[:, 0, 1],
                                                                       lin[:, 1, 1]))
        ones = np.ones(len(frames))
        return (np.column_stack([t, np.zeros(len(frames))]), raw,
                np.column_stack([sx, sy, ones]))

    # -- animation ---------------------------------------------------------------

    def plan_animation(self) -> list:
        """Every channel's keys (None where it is constant): exact ones, then every
        resampling of the document fitted together (one sweep for thousands)."""
        exact = [self.guarded(ch, exact_plan, ch, self.start, self.end, self.interpolation)
                 for ch in self.channels]
        # The range probes of a block of channels share their frames, so their
        # tracks are evaluated in one pass first.
        n_range = max(2, int(np.ceil((self.end - self.start) * RANGE_SAMPLES_PER_FRAME)) + 1)
        # (A range too long to resample is refused by resampling_plan, channel by channel.)
        probe = np.linspace(self.start, self.end, n_range) if n_range <= MAX_PROBE else None
        plans = list(exact)
        pending = [k for k, keys in enumerate(exact) if keys is None]
        for begin in range(0, len(pending), PREFETCH_TRACKS):
            block = pending[begin:begin + PREFETCH_TRACKS]
            if probe is not None:
                self.prefetch(probe, self.channel_targets([self.channels[k] for k in block]))
            for k in block:
                plans[k] = self.guarded(self.channels[k], resampling_plan, self.channels[k],
                                        self.start, self.end, self.tolerance, self.fps,
                                        self.interpolation)
            self.prefetched.clear()
        jobs = [k for k, plan in enumerate(plans) if isinstance(plan, Resampling)]
        if self.world is not None and jobs:
            # The channels that do move share the world distance (constant ones not).
            frames = lever_frames(self.start, self.end, len(self.b.gltf["nodes"]))
            absolute = channel_tolerances(self.b.gltf["nodes"], self.roots, self.channels,
                                          jobs, self.points, frames, self.world,
                                          float(self.doc.camera.height))
            for k in jobs:
                plans[k].hold(absolute[k])

        def prepare(window: list[tuple[int, np.ndarray]]) -> None:
            self.prefetched.clear()
            by_times: dict[bytes, tuple[np.ndarray, list]] = {}
            for index, times in window:
                entry = by_times.setdefault(times.tobytes(), (times, []))
                entry[1].append(self.channels[jobs[index]])
            for times, channels in by_times.values():
                self.prefetch(times, self.channel_targets(channels))

        try:
            fitted = fit_many([plans[k].problem for k in jobs], prepare)
        except NonFiniteError as err:
            raise channel_error(self.channels[jobs[err.problem]], err) from None
        finally:
            self.prefetched.clear()
        for k, keys in zip(jobs, fitted, strict=True):
            plans[k] = plans[k].keys(keys)
        return plans

    def guarded(self, channel: Channel, fn, *args):
        """``fn(*args)`` with what goes wrong said as one line about ``channel``."""
        try:
            return fn(*args)
        except (NonFiniteError, LimitError) as err:
            raise channel_error(channel, err) from None

    # -- the camera and the scene ----------------------------------------------------

    def camera(self) -> None:
        cam = self.doc.camera
        half = float(cam.height) / 2
        aspect = 16.0 / 9.0  # documents store only the view's height
        index = self.b.append("cameras", {
            "name": "camera",
            "type": "orthographic",
            "orthographic": {"xmag": half * aspect, "ymag": half, "znear": 0.01, "zfar": 100.0},
        })
        node = {"name": "camera", "camera": index,
                "translation": [float(cam.center[0]), float(cam.center[1]), 10.0],
                "extras": {"inbetween": {"camera": True}}}
        self.roots.append(self.b.append("nodes", node))

    def build(self) -> GltfBuilder:
        # The nodes' static transforms are every track at the first frame.
        self.prefetch(np.array([self.start]), list(self.curves))
        self.object_nodes()
        self.prefetched.clear()
        meshes = MeshWriter(self.b, self.doc, self.base_dir, self.pose.opacity, self.node_of,
                            self.bone_node, self.add_node)
        meshes.meshes()
        for node, corners in meshes.points.items():
            known = self.points.get(node)
            self.points[node] = corners if known is None else np.vstack([known, corners])
        self.camera()
        if self.end > self.start:
            self.reports = write_animation(self.b, self.channels, self.plan_animation(),
                                           self.start, self.end, self.fps, self.measure)
        if meshes.used_unlit:
            self.b.gltf["extensionsUsed"] = ["KHR_materials_unlit"]
        cam = self.doc.camera
        self.b.gltf["scenes"] = [{"name": "scene", "nodes": self.roots, "extras": {"inbetween": {
            "camera": {"center": [float(c) for c in cam.center], "height": float(cam.height)},
            "background": [float(c) for c in self.doc.background],
            "fps": self.fps, "frame_start": self.start, "frame_end": self.end}}}]
        self.b.gltf["scene"] = 0
        # Lets an import restore the timing: time 0 s is frame_start.
        self.b.gltf["asset"]["extras"] = {"inbetween": {
            "fps": self.fps, "frame_start": self.start, "frame_end": self.end}}
        return self.b


def build_gltf(
    doc, *, tolerance: float | None = None, interpolation: str = "auto",
    frames: tuple[float, float] | None = None, base_dir: str | Path | None = None,
    measure: bool = False,
) -> tuple[GltfBuilder, list[ChannelReport], tuple[float, float]]:
    """Build the glTF asset of ``doc`` in memory (see :func:`export_gltf`)."""
    doc = as_document(doc)
    start, end = frame_range(doc, frames)
    world = default_world_tolerance(doc, interpolation) if tolerance is None else tolerance
    if not world > 0:
        raise ValueError(f"tolerance must be > 0 (got {tolerance!r})")
    if interpolation not in INTERPOLATION_MODES:
        raise ValueError(f"interpolation must be one of {', '.join(INTERPOLATION_MODES)} "
                         f"(got {interpolation!r})")
    # Degenerate documents (scales of 0, overflowing hierarchies) make numpy warn on
    # stderr; every value written is checked for being finite instead, and what is
    # not is reported as one line naming the object.
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        exporter = _Exporter(doc, start, end, DEFAULT_TOLERANCE,
                             None if base_dir is None else Path(base_dir),
                             world=float(world), interpolation=interpolation,
                             measure=measure)
        return exporter.build(), exporter.reports, (start, end)


def export_gltf(
    doc, out: str | Path, *, tolerance: float | None = None, interpolation: str = "auto",
    frames: tuple[float, float] | None = None, separate_bin: bool = False,
    base_dir: str | Path | None = None, measure: bool = False,
) -> ExportResult:
    """Write ``doc`` as ``out`` (``.gltf`` or ``.glb``).

    Parameters
    ----------
    doc : Document or document dict
    out : path ending in ``.gltf`` (buffer embedded as a data URI, or in
        ``<stem>.bin`` with ``separate_bin``) or ``.glb``
    tolerance : float, optional
        The largest world distance (scene units) any drawn point of a resampled
        channel may be off the document, at every sub-frame; default 1e-5 of
        the camera height, 1e-4 with ``interpolation="linear"``
        (:func:`.gltf_tolerance.default_world_tolerance`).
    interpolation : {"auto", "linear"}
        ``"auto"``: exact CUBICSPLINE / LINEAR / STEP where the tracks allow,
        CUBICSPLINE resampling elsewhere. ``"linear"``: LINEAR samplers only
        (STEP where constant), keyed so that slerp and nlerp playback of
        rotations both hold the tolerance (for importers that drop
        CUBICSPLINE tangents, such as Blender's).
    frames : (start, end), optional
        Frame range; default the document's. Time 0 s is ``start``.
    base_dir : directory where textures are looked up first (the document's)
    measure : bool
        Also measure each written channel's worst error (``ChannelReport.worst``).
    """
    builder, reports, (start, end) = build_gltf(doc, tolerance=tolerance, frames=frames,
                                                base_dir=base_dir, interpolation=interpolation,
                                                measure=measure)
    files = write_gltf(builder, out, separate_bin=separate_bin)
    return ExportResult(files, reports, start, end, float(as_document(doc).fps))
