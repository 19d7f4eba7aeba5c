"""Export a document as Spine 4.2 skeleton JSON: bones, slots, mesh attachments, one animation.

Mapping (docs/interchange.md, "Spine", has the full table):

* a ``root`` bone at the origin; every object is a bone under its parent's
  bone (or the root), parents first; every armature bone a bone
  ``ARMATURE/BONE`` under its parent bone (root bones under the armature's
  bone), with its length. Spine is y-up with counter-clockwise degrees, like
  Inbetween, and a bone's local matrix is T(x, y) · R(rotation) · S(scaleX,
  scaleY) when there is no shear, exactly the document's local transform.
* shapes (circle, rectangle, polygon, mesh) are ``mesh`` attachments on a
  slot of the object's bone: the renderer's triangles, the object's colour as
  the attachment colour, its effective opacity as the slot's alpha. A skinned
  mesh is a weighted mesh: each influence is (bone, bind position in that
  bone's rest space, weight), which is linear blend skinning to the letter.
  Slots are in drawing order (z, then document order).
* the animation: per bone ``translatex``/``translatey``, ``rotate``,
  ``scalex``/``scaley`` (``sheary`` for derived motion), per slot ``alpha``.
  A track that is Bézier / linear / constant over the range maps exactly
  (:mod:`app.interchange.spine_curves`); derived motion (follow path, animated
  squash, auto stretch) and tracks Spine cannot hold (easings, cycles) are
  resampled (:func:`app.interchange.resample.fit_many`) into 1/3-handle
  Béziers. Either way every Bézier is split until the 10-piece polyline that
  the runtime actually plays stays within the tolerance.

Tolerance: ``tolerance × scene size`` (the camera height) on world positions,
shared out among the channels that move a point, by how far each bone reaches
(see :class:`_Budget`).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from app.interchange import DEFAULT_TOLERANCE, as_document, frame_range
from app.interchange.gltf_angles import BranchReference, inverse_2x2
from app.interchange.resample import FitProblem, NonFiniteError, fit_many
from app.interchange.spine_curves import (
    hermite_bezier,
    is_constant,
    refine,
    spine_keys,
    track_pieces,
)
from app.limits import LimitError
from app.render.geometry import shape_geometry
from app.vocabulary import parse_target

#: The format written: Spine 4.2 (spine-cpp checks the major.minor prefix).
SPINE_VERSION = "4.2.22"
ANIMATION_NAME = "animation"
# Documents have no aspect ratio; the skeleton's size is a 16:9 view of the camera.
ASPECT = 16.0 / 9.0
# Share of the tolerance each resampled channel's fit may use; the rest is left
# for the polyline the runtime plays between its Bézier samples.
FIT_SHARE = 0.5
PLAY_SHARE = 0.45
# An exact Bézier has only the polyline to account for.
EXACT_PLAY_SHARE = 0.9
# Scene poses evaluated at once when sampling a bone's physics at its substeps.
POSE_BATCH = 4096
# Channels that together move one point: translation x and y, rotation, two
# scales, shear; each gets this share of the position budget.
CHANNEL_SHARE = 1.0 / 6.0


class SpineExportError(ValueError):
    """The document cannot be written as Spine JSON (or, strictly, not without loss)."""


@dataclass
class SpineResult:
    """What :func:`export_spine` wrote."""

    path: Path | None
    warnings: list[str] = field(default_factory=list)
    bones: int = 0
    slots: int = 0
    attachments: int = 0
    timelines: int = 0
    keys: int = 0
    exact_timelines: int = 0
    resampled_timelines: int = 0
    frame_start: float = 0.0
    frame_end: float = 0.0
    fps: float = 24.0
    atlas_images: list = field(default_factory=list)  # (region name, RGBA) with ``atlas``
    files: list[Path] = field(default_factory=list)  # every file written


# Reaches are measured at every frame and grown by this margin for the motion
# between frames; a bone that moves nothing still gets this share of the scene
# size (its rotation then only turns what Spine shows of the bone itself).
REACH_MARGIN = 1.25
MIN_REACH_SHARE = 0.01


@dataclass
class _Budget:
    """Absolute tolerances per channel kind, from the position tolerance ``eps``.

    A rotation error of δ radians moves a point at world distance r from the
    bone's origin by r·δ, a scale or shear error δ by about r·δ, and a
    translation error e by e times the parent's scale. So each bone's
    ``reach`` (the furthest world point that it moves: descendants' origins,
    vertices of its shapes and of meshes skinned to it) and ``gain`` (the
    largest scale of its parent's world matrix) turn the position budget into
    per-channel tolerances; the six channels share it equally.
    """

    eps: float  # world distance
    reach: dict[str, float]
    gain: dict[str, float]
    floor: float

    def of(self, bone: str, kind: str) -> float:
        share = self.eps * CHANNEL_SHARE
        reach = max(self.reach.get(bone, 0.0) * REACH_MARGIN, self.floor)
        if kind in ("translatex", "translatey"):
            return share / max(self.gain.get(bone, 1.0), 1e-12)
        if kind in ("rotate", "sheary"):
            return float(np.degrees(share / reach))
        if kind in ("scalex", "scaley"):
            return share / reach
        raise ValueError(kind)


def measure_reaches(doc, evaluator, frames: np.ndarray) -> tuple[dict, dict]:
    """(reach, gain) of every Spine bone (object or ``ARMATURE/BONE``) over ``frames``."""
    from app.skinning import skin_vertices

    parent: dict[str, str | None] = {}
    for obj in doc.objects:
        parent[obj.name] = obj.parent
        for bone in obj.bones:
            parent[f"{obj.name}/{bone.name}"] = (obj.name if bone.parent is None
                                                 else f"{obj.name}/{bone.parent}")

    def chain(name: str | None):
        while name is not None:
            yield name
            name = parent[name]

    poses = evaluator.evaluate_poses(frames)
    matrix = {o.name: anchor_frame(np.array([p.world[o.name] for p in poses]), o.anchor)
              for o in doc.objects}
    for obj in doc.objects:
        for bone in obj.bones:
            matrix[f"{obj.name}/{bone.name}"] = np.array(
                [p.bones[(obj.name, bone.name)].matrix for p in poses])
    reach = dict.fromkeys(parent, 0.0)

    def touch(points: np.ndarray, movers) -> None:  # points (F, m, 2)
        for name in movers:
            d = np.hypot(*(points - matrix[name][:, None, :2, 2]).transpose(2, 0, 1))
            reach[name] = max(reach[name], float(np.max(d, initial=0.0)))

    for name in parent:
        touch(matrix[name][:, None, :2, 2], chain(parent[name]))
    for obj in doc.objects:
        for bone in obj.bones:
            name = f"{obj.name}/{bone.name}"
            tail = np.einsum("fij,j->fi", matrix[name], [bone.length, 0.0, 1.0])[:, None, :2]
            touch(tail, chain(name))
        geometry = shape_geometry(obj)
        if geometry is None or len(geometry[0]) == 0:
            continue
        local = geometry[0]
        if obj.kind == "mesh" and obj.skin is not None:
            names = evaluator.bone_names(obj.skin.armature)
            joints = np.asarray(obj.skin.joints, dtype=np.int64).reshape(-1, 4)
            weights = np.asarray(obj.skin.weights, dtype=np.float64).reshape(-1, 4)
            world = np.array([skin_vertices(local, joints, weights, p.skin_matrices[obj.name])
                              for p in poses])
            for j in np.unique(joints[weights != 0]):
                rows = np.any((joints == j) & (weights != 0), axis=1)
                touch(world[:, rows], chain(f"{obj.skin.armature}/{names[j]}"))
        else:
            m = matrix[obj.name]
            local = local - np.asarray(obj.anchor, dtype=np.float64)
            touch(local @ m[:, :2, :2].transpose(0, 2, 1) + m[:, None, :2, 2], chain(obj.name))
    gain = {}
    for name, up in parent.items():
        if up is None:
            gain[name] = 1.0
        else:
            gain[name] = float(np.max(np.linalg.svd(matrix[up][:, :2, :2], compute_uv=False)))
    return reach, gain


def anchor_frame(world: np.ndarray, anchor) -> np.ndarray:
    """An object's world matrices (..., 3, 3) with its ``T(−anchor)`` undone: the frame of
    its Spine bone, whose origin is the anchor (``location`` places it) and whose
    rotation and scale are the object's. Attachments are offset by ``−anchor`` in it,
    and children's bones by their parent's ``−anchor``."""
    out = np.array(world, dtype=np.float64)
    a = np.asarray(anchor, dtype=np.float64)
    if a.any():
        out[..., :2, 2] += out[..., :2, :2] @ a
    return out


def _ratio(value: float, base: float) -> float:
    return value / base if base != 0 else 0.0


def _hex(rgb, alpha: float) -> str:
    channels = [*(float(c) for c in rgb[:3]), float(alpha)]
    return "".join(f"{int(round(min(max(c, 0.0), 1.0) * 255)):02x}" for c in channels)


class _Exporter:
    def __init__(self, doc, start: float, end: float, tolerance: float, strict: bool,
                 base_dir: Path | None, atlas: bool = False):
        from app.scene import SceneEvaluator

        self.doc, self.start, self.end = doc, start, end
        self.fps = float(doc.fps)
        self.strict = strict
        self.base_dir = base_dir  # where textures are read (with ``atlas``)
        # With ``atlas`` the textures are read and packed (see spine_atlas): texture
        # file → (region name, pixels); without, each is only named in a warning.
        self.atlas = atlas
        self.textures: dict[Path, tuple[str, np.ndarray]] = {}
        self.evaluator = SceneEvaluator(doc)
        size = float(doc.camera.height)
        self.size = size if size > 0 else 1.0
        count = int(np.floor(end - start)) + 1 if end > start else 1
        frames = start + np.arange(min(count, 4096)) * max(1.0, (end - start) / 4095)
        frames = np.unique(np.append(frames, end))
        reach, gain = measure_reaches(doc, self.evaluator, frames)
        self.budget = _Budget(tolerance * self.size, reach, gain, MIN_REACH_SHARE * self.size)
        self.alpha_tolerance = tolerance
        self.curves = {t.target: t.fcurve for t in doc.tracks}
        self.objects = {o.name: o for o in doc.objects}
        self.values0 = self.evaluator.evaluate(start).values
        self.result = SpineResult(None, frame_start=start, frame_end=end, fps=self.fps)
        self.bones: list[dict] = []
        self.bone_index: dict[str, int] = {}
        self.timelines: dict[str, dict[str, list]] = {}  # bone → kind → keys
        self.slot_timelines: dict[str, dict[str, list]] = {}
        self.ik_mix: dict[str, dict[str, list]] = {}  # IK constraint → {"mix": value keys}
        # resamplings, fitted together: (problem, timeline table, owner, kinds, tolerances)
        self.jobs: list[tuple] = []
        self.world_memo: dict[tuple, dict[str, np.ndarray]] = {}
        self.chain_evaluators: dict[str, object] = {}

    # -- warnings ---------------------------------------------------------------

    def warn(self, message: str) -> None:
        if self.strict:
            raise SpineExportError(message)
        self.result.warnings.append(message)

    # -- bones --------------------------------------------------------------------

    def add_bone(self, bone: dict) -> None:
        self.bone_index[bone["name"]] = len(self.bones)
        self.bones.append(bone)

    def root_name(self) -> str:
        name = "root"
        while name in self.objects:
            name += "_"
        return name

    def value(self, target: str) -> float:
        return float(self.values0[target])

    def build_bones(self) -> None:
        self.root = self.root_name()
        self.add_bone({"name": self.root})
        for name in self.evaluator.object_order:  # parents first
            obj = self.objects[name]
            parent = obj.parent if obj.parent is not None else self.root
            if self.derived(obj):
                self.derived_bone(obj, parent)
            else:
                self.plain_bone(obj, parent)
            if obj.kind == "armature":
                for bone in obj.bones:  # the document keeps parents first
                    self.armature_bone(obj, bone)

    def derived(self, obj) -> bool:
        """Whether the bone's local transform is not an affine map of single tracks
        (physics: the simulated lag of the location is sampled from the scene too)."""
        squash_moves = f"{obj.name}/squash" in self.curves
        return (obj.follow_path is not None or obj.auto_stretch > 0 or squash_moves
                or getattr(obj, "physics", None) is not None)

    def in_ik_chain(self, arm, bone) -> bool:
        from app.interchange.spine_ik import chain_bones

        return any(b.ik is not None and bone.name in chain_bones(arm, b) for b in arm.bones)

    def simulated(self, arm, bone) -> bool:
        """A bone whose physics the rotate timeline samples from the scene (not inside
        an IK chain: Spine's IK would act on the simulated pose again)."""
        return getattr(bone, "physics", None) is not None and not self.in_ik_chain(arm, bone)

    def physics_warnings(self) -> None:
        """Physics of a bone inside an IK chain is not exported: named, never dropped."""
        for obj in self.doc.objects:
            for bone in obj.bones:
                if getattr(bone, "physics", None) is not None and not self.simulated(obj, bone):
                    self.warn(f"armature {obj.name!r}: bone {bone.name!r}: its physics inside "
                              "an IK chain is not exported (Spine physics constraints are not "
                              "written yet); the runtime shows the chain without the lag")

    def physics_rotation(self, arm, bone, setup: float) -> None:
        """The rotate timeline of a bone with physics (:mod:`.spine_physics`): its
        rotation relative to its parent bone (or the armature) from the scene at every
        substep, exact as the track plus the offset's lines where the track and a static
        ``physics_mix`` allow, else lines through the substep values."""
        from app.interchange.spine_physics import substep_frames, with_offsets

        if not self.end > self.start:
            return
        prefix = f"{arm.name}/{bone.name}"
        curve = self.curves.get(f"{prefix}/rotation")
        knots = substep_frames(self.evaluator, self.start, self.end)
        local = np.empty(len(knots))
        for first in range(0, len(knots), POSE_BATCH):  # poses a batch at a time
            poses = self.evaluator.evaluate_poses(knots[first:first + POSE_BATCH])
            for k, pose in enumerate(poses, first):
                m = pose.bones[(arm.name, bone.name)].matrix
                up = (pose.world[arm.name] if bone.parent is None
                      else pose.bones[(arm.name, bone.parent)].matrix)
                rel = np.linalg.solve(up, m)
                local[k] = np.degrees(np.arctan2(rel[1, 0], rel[0, 0]))
        rest = float(bone.rest_rotation)
        if curve is not None:
            pieces = track_pieces(curve, self.start, self.end)
            track = rest + np.asarray(curve.evaluate(knots), dtype=np.float64)
        else:
            value = rest + float(bone.props.get("rotation", 0.0))
            pieces = [("linear", self.start, value, self.end, value)]
            track = np.full(len(knots), value)
        # the offset turns less than half a turn: keep the track's branch
        residual = (local - track + 180.0) % 360.0 - 180.0
        mix_animated = f"{prefix}/physics_mix" in self.curves
        if pieces is not None and curve is not None:  # the track's pieces, plus the rest
            pieces = [("bezier", np.column_stack([p[1][:, 0], p[1][:, 1] + rest]))
                      if p[0] == "bezier" else (p[0], p[1], p[2] + rest, p[3], p[4] + rest)
                      for p in pieces]
        exact = None if pieces is None or mix_animated else with_offsets(pieces, knots,
                                                                          residual)
        if exact is None:
            values = track + residual
            exact_flag, played = False, [("linear", knots[k], values[k], knots[k + 1],
                                           values[k + 1]) for k in range(len(knots) - 1)]
        else:
            exact_flag = True
            played = refine(exact, EXACT_PLAY_SHARE * self.budget.of(prefix, "rotate"))
        self.put(self.timelines, prefix, "rotate",
                 spine_keys(played, self.start, self.fps, 1.0, -setup), exact=exact_flag)

    def plain_bone(self, obj, parent: str) -> None:
        from app.scene import MIN_SQUASH

        n = obj.name
        q = self.value(f"{n}/squash")
        q = float(np.copysign(max(abs(q), MIN_SQUASH), q))  # as the scene holds it
        x, y, r = (self.value(f"{n}/{p}") for p in ("location.x", "location.y", "rotation"))
        base_x = self.scale_base(self.value(f"{n}/scale.x") / q, f"{n}/scale.x")
        base_y = self.scale_base(self.value(f"{n}/scale.y") * q, f"{n}/scale.y")
        # (the translate keys add to the setup: they stay location − its start value)
        ax, ay = self.parent_anchor(obj)
        self.add_bone({"name": n, "parent": parent, "x": x - ax, "y": y - ay, "rotation": r,
                       "scaleX": base_x, "scaleY": base_y})
        self.track_channel(n, "translatex", f"{n}/location.x", 1.0, -x)
        self.track_channel(n, "translatey", f"{n}/location.y", 1.0, -y)
        self.track_channel(n, "rotate", f"{n}/rotation", 1.0, -r)
        # (a setup scale of 0 has no track: scale_base keys an animated one against 1)
        self.track_channel(n, "scalex", f"{n}/scale.x", _ratio(1.0 / q, base_x), 0.0)
        self.track_channel(n, "scaley", f"{n}/scale.y", _ratio(q, base_y), 0.0)

    def armature_bone(self, arm, bone) -> None:
        prefix = f"{arm.name}/{bone.name}"
        loc = [self.value(f"{prefix}/location.{c}") for c in "xy"]
        r = self.value(f"{prefix}/rotation")
        base = [self.scale_base(self.value(f"{prefix}/scale.{c}"), f"{prefix}/scale.{c}")
                for c in "xy"]
        parent = arm.name if bone.parent is None else f"{arm.name}/{bone.parent}"
        # root bones live in the armature's own coordinates: its bone's frame less the anchor
        ax, ay = (float(v) for v in arm.anchor) if bone.parent is None else (0.0, 0.0)
        self.add_bone({"name": prefix, "parent": parent, "length": float(bone.length),
                       "x": float(bone.head[0]) + loc[0] - ax,
                       "y": float(bone.head[1]) + loc[1] - ay,
                       "rotation": float(bone.rest_rotation) + r,
                       "scaleX": base[0], "scaleY": base[1]})
        self.track_channel(prefix, "translatex", f"{prefix}/location.x", 1.0, -loc[0])
        self.track_channel(prefix, "translatey", f"{prefix}/location.y", 1.0, -loc[1])
        if self.simulated(arm, bone):
            self.physics_rotation(arm, bone, float(bone.rest_rotation) + r)
        else:
            self.track_channel(prefix, "rotate", f"{prefix}/rotation", 1.0, -r)
        self.track_channel(prefix, "scalex", f"{prefix}/scale.x", _ratio(1.0, base[0]), 0.0)
        self.track_channel(prefix, "scaley", f"{prefix}/scale.y", _ratio(1.0, base[1]), 0.0)

    def parent_anchor(self, obj) -> tuple[float, float]:
        """The anchor of the object's parent object ((0, 0) under the root)."""
        if obj.parent is None:
            return 0.0, 0.0
        a = self.objects[obj.parent].anchor
        return float(a[0]), float(a[1])

    def scale_base(self, setup: float, target: str) -> float:
        """The setup scale: Spine's scale keys multiply it, so an animated scale that
        starts at 0 is keyed against a setup of 1 instead (the keys then hold it)."""
        return 1.0 if setup == 0 and target in self.curves else setup

    # -- channels -------------------------------------------------------------------

    def track_channel(self, bone: str, kind: str, target: str, a: float, b: float) -> None:
        """Timeline ``kind`` of ``bone`` = a · track + b: exact when the track allows."""
        curve = self.curves.get(target)
        if curve is None or not self.end > self.start:
            return
        tol = self.budget.of(bone, kind)
        pieces = track_pieces(curve, self.start, self.end)
        if pieces is not None:
            if pieces and not is_constant(pieces):
                played = refine(pieces, EXACT_PLAY_SHARE * tol / max(abs(a), 1e-300))
                self.put(self.timelines, bone, kind, spine_keys(played, self.start, self.fps,
                                                                a, b), exact=True)
            return

        def sample(frames: np.ndarray) -> np.ndarray:
            return a * np.asarray(curve.evaluate(frames), dtype=np.float64) + b

        self.resample(self.timelines, bone, kind, sample, tol, curve)

    def resample(self, table: dict, owner: str, kind: str, sample, tol: float,
                 curve=None) -> None:
        """Resample one channel: ``sample(frames) → (n,)`` values in Spine's units."""
        self.resample_many(table, owner, [kind], lambda f: sample(f)[:, None],
                           np.array([tol]), curve)

    def resample_many(self, table: dict, owner: str, kinds: list, sample, tols: np.ndarray,
                      curve=None, breakpoints: np.ndarray | None = None) -> None:
        """Resample channels that come from one evaluation, ``sample(frames) → (n, k)``,
        as one fit: they share key times (so the scene is sampled once for all) and
        each is held to its own tolerance by fitting values divided by it."""
        probe = sample(np.linspace(self.start, self.end, 64 * 8 + 1))
        if not np.isfinite(probe).all():
            raise SpineExportError(f"{owner!r}: {kinds[0]}: is not a finite number")
        moving = []
        for j, kind in enumerate(kinds):
            column = probe[:, j]
            if float(np.ptp(column)) > 1e-12 * max(1.0, float(np.max(np.abs(column)))):
                moving.append(j)
                continue
            # Constant: a timeline only if it differs from the setup pose.
            neutral = 1.0 if kind in ("scalex", "scaley") else 0.0
            if kind != "alpha" and abs(float(column[0]) - neutral) > 1e-12:
                self.put(table, owner, kind, [{"time": 0.0, "value": float(column[0])}],
                         exact=False)
        if not moving:
            return
        if curve is not None:
            breakpoints = np.array([k.frame for k in curve.keys], dtype=np.float64)
        if breakpoints is not None:
            breakpoints = breakpoints[(breakpoints > self.start) & (breakpoints < self.end)]
        scale = 1.0 / np.asarray(tols, dtype=np.float64)[moving]

        def normalised(frames: np.ndarray) -> np.ndarray:
            return sample(frames)[:, moving] * scale

        problem = FitProblem(normalised, self.start, self.end, FIT_SHARE,
                             breakpoints=breakpoints)
        self.jobs.append((problem, table, owner, [kinds[j] for j in moving], 1.0 / scale))

    def run_jobs(self) -> None:
        if not self.jobs:
            return
        try:
            fitted = fit_many([job[0] for job in self.jobs])
        except NonFiniteError as err:
            _, _, owner, kinds, _ = self.jobs[err.problem]
            raise SpineExportError(f"{owner!r}: {kinds[0]}: {err}") from None
        except LimitError as err:
            raise SpineExportError(str(err)) from None
        for (_, table, owner, kinds, tols), keys in zip(self.jobs, fitted, strict=True):
            f = keys.frames
            for j, (kind, tol) in enumerate(zip(kinds, tols, strict=True)):
                v = keys.values[:, j] * tol
                b0, a1 = keys.out_tangents[:, j] * tol, keys.in_tangents[:, j] * tol
                pieces = [("bezier", hermite_bezier(f[k], f[k + 1], v[k], v[k + 1], b0[k],
                                                    a1[k + 1])) for k in range(len(f) - 1)]
                played = refine(pieces, PLAY_SHARE * tol)
                self.put(table, owner, kind, spine_keys(played, self.start, self.fps),
                         exact=False)

    def put(self, table: dict, owner: str, kind: str, keys: list, *, exact: bool) -> None:
        table.setdefault(owner, {})[kind] = keys
        self.result.timelines += 1
        self.result.keys += len(keys)
        if exact:
            self.result.exact_timelines += 1
        else:
            self.result.resampled_timelines += 1

    # -- derived bones: sampled from the scene ------------------------------------------

    def chain_evaluator(self, obj):
        """A scene evaluator of ``obj`` and its ancestors only: resampling evaluates
        one object's chain thousands of times, and the rest of the scene (other
        objects, their paths) would only cost time."""
        from dataclasses import replace

        from app.scene import SceneEvaluator

        if obj.name not in self.chain_evaluators:
            chain = set(self.opacity_chain(obj))
            paths = {self.objects[n].follow_path.path for n in chain
                     if self.objects[n].follow_path is not None}
            sub = replace(self.doc, objects=[o for o in self.doc.objects if o.name in chain],
                          paths=[p for p in self.doc.paths if p.name in paths],
                          tracks=[t for t in self.doc.tracks
                                  if parse_target(t.target)[0] in chain])
            self.chain_evaluators[obj.name] = SceneEvaluator(sub)
        return self.chain_evaluators[obj.name]

    def worlds(self, obj, frames: np.ndarray) -> dict[str, np.ndarray]:
        key = (obj.name, frames.tobytes())
        if key not in self.world_memo:
            if len(self.world_memo) > 16:
                self.world_memo.clear()
            self.world_memo[key] = self.chain_evaluator(obj).world_many(frames)
        return self.world_memo[key]

    def local_parts(self, obj, frames: np.ndarray) -> np.ndarray:
        """(n, 6): x, y, rotation (raw), scaleX, scaleY, shearY of the bone's local matrix."""
        worlds = self.worlds(obj, np.asarray(frames, dtype=np.float64))
        w = anchor_frame(worlds[obj.name], obj.anchor)
        if obj.parent is not None:
            up = anchor_frame(worlds[obj.parent], self.objects[obj.parent].anchor)
            inverse, ok = inverse_2x2(up[:, :2, :2])
            if not ok.all():
                frame = float(frames[int(np.argmin(ok))])
                raise SpineExportError(
                    f"object {obj.name!r}: its parent {obj.parent!r} is scaled to nothing at "
                    f"frame {frame:g}, so its own motion there has no Spine bone transform")
            lin = inverse @ w[:, :2, :2]
            offset = w[:, :2, 2] - up[:, :2, 2]
            xy = np.einsum("nij,nj->ni", inverse, offset)
        else:
            lin, xy = w[:, :2, :2], w[:, :2, 2]
        a, b, c, d = lin[:, 0, 0], lin[:, 0, 1], lin[:, 1, 0], lin[:, 1, 1]
        sx = np.hypot(a, c)
        rot = np.degrees(np.arctan2(c, a))
        det = a * d - b * c
        sign = np.where(det < 0, -1.0, 1.0)
        sy = sign * np.hypot(b, d)
        # Spine's second column is sY·(cos(r + 90 + shY), sin(r + 90 + shY)).
        col1 = np.degrees(np.arctan2(sign * d, sign * b))
        shear = (col1 - rot - 90.0 + 180.0) % 360.0 - 180.0
        return np.column_stack([xy[:, 0], xy[:, 1], rot, sx, sy, shear])

    def derived_bone(self, obj, parent: str) -> None:
        start_parts = self.local_parts(obj, np.array([self.start]))[0]
        x, y, r, sx, sy, sh = (float(v) for v in start_parts)
        base_x, base_y = sx if sx != 0 else 1.0, sy if sy != 0 else 1.0
        self.add_bone({"name": obj.name, "parent": parent, "x": x, "y": y, "rotation": r,
                       "scaleX": base_x, "scaleY": base_y, "shearY": sh})
        if not self.end > self.start:
            return
        reference = BranchReference.build(lambda f: self.local_parts(obj, f)[:, 2],
                                          self.start, self.end, 360.0)
        r = float(reference.align(np.array([self.start]), np.array([r]))[0])
        self.bones[-1]["rotation"] = r

        kinds = ["translatex", "translatey", "rotate", "scalex", "scaley", "sheary"]
        a = np.array([1.0, 1.0, 1.0, 1.0 / base_x, 1.0 / base_y, 1.0])
        b = np.array([-x, -y, -r, 0.0, 0.0, -sh])

        def sample(frames: np.ndarray) -> np.ndarray:
            parts = self.local_parts(obj, frames)
            parts[:, 2] = reference.align(frames, parts[:, 2])
            return parts * a + b

        self.resample_many(self.timelines, obj.name, kinds, sample,
                           np.array([self.budget.of(obj.name, kind) for kind in kinds]),
                           breakpoints=self.chain_key_frames(obj))

    def chain_key_frames(self, obj) -> np.ndarray:
        """Key frames of every track of the object and its ancestors: where derived
        motion may kink (a key of any input), offered to the fit as key times so that
        it need not search for them sample by sample."""
        from app.scene import VELOCITY_HALF_STEP

        chain = set(self.opacity_chain(obj))
        frames = {float(k.frame) for target, curve in self.curves.items()
                  if parse_target(target)[0] in chain for k in curve.keys}
        if obj.auto_stretch > 0:
            # the stretch follows a velocity taken over ± half a step: it kinks
            # that far either side of a key
            frames |= {f + d for f in frames for d in (-VELOCITY_HALF_STEP,
                                                       VELOCITY_HALF_STEP)}
        return np.array(sorted(frames), dtype=np.float64)

    # -- slots and attachments ----------------------------------------------------------

    def opacity_chain(self, obj) -> list:
        chain, name = [], obj.name
        while name is not None:
            chain.append(name)
            name = self.objects[name].parent
        return chain

    def opacity(self, chain: list, frames: np.ndarray) -> np.ndarray:
        out = np.ones(len(frames))
        for name in chain:
            curve = self.curves.get(f"{name}/opacity")
            if curve is None:
                own = np.full(len(frames), float(self.objects[name].props.get("opacity", 1.0)))
            else:
                own = np.asarray(curve.evaluate(frames), dtype=np.float64)
            out *= np.clip(own, 0.0, 1.0)
        return out

    def alpha_channel(self, obj) -> float:
        chain = self.opacity_chain(obj)
        alpha0 = float(self.opacity(chain, np.array([self.start]))[0])
        animated = [n for n in chain if f"{n}/opacity" in self.curves]
        if not animated or not self.end > self.start:
            if round(alpha0 * 255) != alpha0 * 255:
                # The setup colour holds 8 bits; an alpha key holds the float.
                self.put(self.slot_timelines, obj.name, "alpha",
                         [{"time": 0.0, "value": alpha0}], exact=True)
            return alpha0
        if animated == [obj.name]:
            # exact when the own track stays within 0..1 (no clipping) under static parents
            static = float(self.opacity(chain[1:], np.array([self.start]))[0])
            pieces = track_pieces(self.curves[f"{obj.name}/opacity"], self.start, self.end)
            if pieces is not None and self._within_unit(pieces):
                if not is_constant(pieces):
                    played = refine(pieces, EXACT_PLAY_SHARE * self.alpha_tolerance
                                    / max(static, 1e-300))
                    self.put(self.slot_timelines, obj.name, "alpha",
                             spine_keys(played, self.start, self.fps, static, 0.0), exact=True)
                return alpha0
        self.resample(self.slot_timelines, obj.name, "alpha",
                      lambda f: self.opacity(chain, np.asarray(f, dtype=np.float64)),
                      self.alpha_tolerance)
        return alpha0

    @staticmethod
    def _within_unit(pieces: list) -> bool:
        for piece in pieces:
            values = piece[1][:, 1] if piece[0] == "bezier" else np.array(
                [piece[2], piece[4]])
            if np.any(values < 0) or np.any(values > 1):
                return False
        return True

    def attachment(self, obj) -> dict | None:
        geometry = shape_geometry(obj)
        if geometry is None:
            return None
        vertices, triangles, uvs = geometry
        if len(vertices) == 0 or len(triangles) == 0:
            self.warn(f"object {obj.name!r}: a {obj.kind} with no triangles has nothing to draw; "
                      "it is written as a bone without a slot")
            return None
        hull = 0
        if obj.kind == "circle":
            # Spine lists the hull first: the ring, then the centre.
            order = np.r_[1:len(vertices), 0]
            vertices = vertices[order]
            triangles = np.argsort(order)[triangles]
            hull = len(vertices) - 1
        elif obj.kind in ("rectangle", "polygon"):
            hull = len(vertices)
        if uvs is None or obj.texture is None:
            lo, span = vertices.min(axis=0), np.ptp(vertices, axis=0)
            span = np.where(span > 0, span, 1.0)
            uvs = (vertices - lo) / span
            uvs[:, 1] = 1.0 - uvs[:, 1]  # Spine's v runs down the image
        else:
            uvs = np.column_stack([uvs[:, 0], 1.0 - uvs[:, 1]])
        attachment = {"type": "mesh", "uvs": [float(v) for v in uvs.reshape(-1)],
                      "triangles": [int(i) for i in triangles.reshape(-1)],
                      "hull": hull, "color": _hex(obj.color, 1.0)}
        if obj.texture is not None:
            attachment["path"] = self.texture_region(obj)
        if obj.kind == "mesh" and obj.skin is not None:
            attachment["vertices"] = self.weighted(obj, vertices)
        else:  # in the bone's frame, whose origin is the anchor
            placed = vertices - np.asarray(obj.anchor, dtype=np.float64)
            attachment["vertices"] = [float(v) for v in placed.reshape(-1)]
        span = np.ptp(vertices, axis=0)
        attachment["width"], attachment["height"] = float(span[0]), float(span[1])
        return attachment

    def texture_region(self, obj) -> str:
        """The atlas region of the object's texture (read now, with ``atlas``; else
        named in a warning, as standard output has no place for the atlas)."""
        from app.images import TextureError, load_texture
        from app.interchange.spine_atlas import region_name

        if not self.atlas:
            name = Path(str(obj.texture)).stem
            self.warn(f"object {obj.name!r}: texture {obj.texture!r} is not packed (Spine "
                      f"reads images through an atlas, written only beside a file): pack it "
                      f"as region {name!r}")
            return name
        try:
            path, rgba = load_texture(str(obj.texture), self.base_dir, obj.name)
        except TextureError as err:
            raise SpineExportError(str(err)) from None
        if path not in self.textures:
            taken = {name for name, _ in self.textures.values()}
            self.textures[path] = (region_name(str(obj.texture), taken), rgba)
        return self.textures[path][0]

    def weighted(self, obj, vertices: np.ndarray) -> list:
        """Spine's weighted vertices: per vertex the count, then (bone, x, y, weight) with
        x, y the rest position in that bone's rest space (document: armature space)."""
        arm = obj.skin.armature
        names = self.evaluator.bone_names(arm)
        inverse = np.linalg.inv(self.evaluator.rest_matrices(arm))
        joints = np.asarray(obj.skin.joints, dtype=np.int64).reshape(-1, 4)
        weights = np.asarray(obj.skin.weights, dtype=np.float64).reshape(-1, 4)
        out: list = []
        for v, row_j, row_w in zip(vertices, joints, weights, strict=True):
            used = [(j, w) for j, w in zip(row_j, row_w, strict=True) if w != 0]
            out.append(len(used))
            for j, w in used:
                local = inverse[j] @ np.array([v[0], v[1], 1.0])
                out += [self.bone_index[f"{arm}/{names[j]}"], float(local[0]), float(local[1]),
                        float(w)]
        return out

    def build_slots(self) -> tuple[list, dict]:
        order = sorted(range(len(self.doc.objects)),
                       key=lambda i: (float(self.doc.objects[i].z), i))  # the renderer's order
        slots, attachments = [], {}
        for i in order:
            obj = self.doc.objects[i]
            attachment = self.attachment(obj)
            if attachment is None:
                continue
            alpha0 = self.alpha_channel(obj)
            slots.append({"name": obj.name, "bone": obj.name, "color": _hex((1, 1, 1), alpha0),
                          "attachment": obj.name})
            attachments[obj.name] = {obj.name: attachment}
        return slots, attachments

    # -- the file -------------------------------------------------------------------------

    def mix_channel(self, constraint: str, target: str) -> None:
        """An IK constraint's animated ``mix`` (the end bone's ``ik_mix``, clipped to
        0..1 as the scene does): exact while the track stays inside, else resampled.
        A mix error δ turns the chain by at most δ · 180°, so the chain root's
        rotation budget over 180 bounds it."""
        curve = self.curves.get(target)
        if curve is None or not self.end > self.start:
            return
        arm, bone, _ = parse_target(target)
        tol = self.budget.of(f"{arm}/{bone}", "rotate") / 180.0
        pieces = track_pieces(curve, self.start, self.end)
        if pieces is not None and self._within_unit(pieces):
            if not is_constant(pieces):
                played = refine(pieces, EXACT_PLAY_SHARE * tol)
                self.put(self.ik_mix, constraint, "mix",
                         spine_keys(played, self.start, self.fps), exact=True)
            return
        self.resample(self.ik_mix, constraint, "mix",
                      lambda f: np.clip(np.asarray(curve.evaluate(f), dtype=np.float64), 0, 1),
                      tol, curve)

    def events(self) -> tuple[dict, list]:
        """Spine events: one per marker name, keyed at its frames inside the range, and
        the sound as an event carrying it (``audio`` = its path, relative to the
        document's folder; ``volume``), keyed where its first sample plays."""
        events: dict[str, dict] = {}
        keyed = []
        for marker in getattr(self.doc, "markers", []):
            events.setdefault(marker.name, {})
            if self.start <= marker.frame <= self.end:
                keyed.append({"time": (marker.frame - self.start) / self.fps,
                              "name": marker.name})
        sound = getattr(self.doc, "sound", None)
        if sound is not None:
            name = "sound"
            while name in events:
                name += "_"
            events[name] = {"audio": sound.path, "volume": float(sound.volume)}
            if self.start <= sound.offset <= self.end:
                # (the runtime takes a key's volume from the key, 1 if it has none)
                keyed.append({"time": (sound.offset - self.start) / self.fps, "name": name,
                              "volume": float(sound.volume)})
            else:
                self.warn(f"sound {sound.path!r}: it starts at frame {sound.offset:g}, "
                          f"outside the exported frames {self.start:g}-{self.end:g}: its "
                          "event is written but not keyed")
        keyed.sort(key=lambda key: key["time"])
        return events, keyed

    def build(self) -> dict:
        from app.interchange.spine_ik import build_constraints, ik_timelines

        self.build_bones()
        constraints = build_constraints(self)
        self.physics_warnings()
        slots, attachments = self.build_slots()
        self.run_jobs()
        cam = self.doc.camera
        height = float(cam.height)
        width = height * ASPECT
        data: dict = {
            "skeleton": {"hash": "", "spine": SPINE_VERSION,
                         "x": float(cam.center[0]) - width / 2,
                         "y": float(cam.center[1]) - height / 2,
                         "width": width, "height": height, "fps": self.fps, "images": "./",
                         "audio": ""},
            "bones": self.bones,
            "slots": slots,
            "skins": [{"name": "default", "attachments": attachments}],
        }
        if constraints:
            data["ik"] = constraints
        events, keyed = self.events()
        if events:
            data["events"] = events
        animation: dict = {}
        if keyed:
            animation["events"] = keyed
        if self.ik_mix:
            animation["ik"] = ik_timelines(self, constraints)
        if self.slot_timelines:
            animation["slots"] = self.slot_timelines
        if self.timelines:
            # Spine reads bone timelines in any order; bones order keeps the file stable.
            animation["bones"] = {b["name"]: self.timelines[b["name"]] for b in self.bones
                                  if b["name"] in self.timelines}
        data["animations"] = {ANIMATION_NAME: animation}
        r = self.result
        r.bones, r.slots = len(self.bones), len(slots)
        r.attachments = len(attachments)
        return data


def build_spine(doc, *, tolerance: float = DEFAULT_TOLERANCE,
                frames: tuple[float, float] | None = None, strict: bool = False,
                base_dir: str | Path | None = None, atlas: bool = False
                ) -> tuple[dict, SpineResult]:
    """The Spine JSON of ``doc`` as a dict, and what it holds (see :func:`export_spine`).

    With ``atlas`` the textures are read (from ``base_dir``) and
    ``result.atlas_images`` lists them as (region name, RGBA pixels) for
    :func:`app.interchange.spine_atlas.pack`; without, each is a warning.
    """
    doc = as_document(doc)
    start, end = frame_range(doc, frames)
    if not tolerance > 0:
        raise ValueError(f"tolerance must be > 0 (got {tolerance!r})")
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        exporter = _Exporter(doc, start, end, float(tolerance), strict,
                             None if base_dir is None else Path(base_dir), atlas)
        data = exporter.build()
    exporter.result.atlas_images = list(exporter.textures.values())
    return data, exporter.result


def to_json(data: dict) -> str:
    """The file's text; a value that overflowed (no JSON number) is a one-line error."""
    try:
        return json.dumps(data, separators=(",", ":"), allow_nan=False) + "\n"
    except ValueError:
        raise SpineExportError("a value overflows (not a finite number); the document's "
                               "transforms are too large for Spine") from None


def export_spine(doc, out: str | Path, *, base_dir: str | Path | None = None,
                 strict: bool = False, tolerance: float = DEFAULT_TOLERANCE,
                 frames: tuple[float, float] | None = None) -> SpineResult:
    """Write ``doc`` as Spine 4.2 skeleton JSON to ``out`` (``-`` for stdout), with its
    textures (if any) packed beside it: ``OUT.atlas`` and the page ``OUT.png``.

    Parameters
    ----------
    doc : Document or document dict
    out : destination path (written atomically)
    base_dir : the document's folder, where textures are read (only there and in
        the bundled assets); on standard output they are named in warnings instead
    strict : raise :class:`SpineExportError` instead of warning about anything
        that Spine cannot hold
    tolerance : world positions stay within ``tolerance × camera height`` of the
        document's as the Spine runtime plays them (opacity within ``tolerance``)
    frames : (start, end), optional; time 0 s is ``start``

    Returns
    -------
    SpineResult, whose ``warnings`` are one-line messages.
    """
    from app.atomic import STDOUT, atomic_write_bytes, atomic_write_text, check_destination

    to_file = str(out) != STDOUT
    data, result = build_spine(doc, tolerance=tolerance, frames=frames, strict=strict,
                               base_dir=base_dir, atlas=to_file)
    text = to_json(data)  # (every check before the first write)
    if result.atlas_images:
        from app.images import encode_png
        from app.interchange.spine_atlas import atlas_text, pack

        page, regions = pack(result.atlas_images)
        png, atlas = Path(out).with_suffix(".png"), Path(out).with_suffix(".atlas")
        if Path(out) in (png, atlas):
            raise SpineExportError(f"{out}: the skeleton file must not end in .png or .atlas "
                                   "(its atlas and page image are written beside it)")
        for path in (png, atlas):  # refused before anything is written
            check_destination(path)
        atlas_body = atlas_text(png.name, page, regions)
        atomic_write_bytes(png, encode_png(page))
        atomic_write_text(atlas, atlas_body)
        result.files += [png, atlas]
    atomic_write_text(out, text)
    result.path = Path(out) if to_file else None
    if to_file:
        result.files.append(Path(out))
    return result
