"""Scene evaluation: a document at a frame → world transforms, squash & stretch,
follow-path arcs, bones (forward kinematics, IK constraints, physics), skin matrices.

Everything is computed for a batch of frames at once: one ``TrackSet`` call
evaluates every track of the document, then each object (parents first) and
each bone (parents first) costs a handful of array operations over the batch.
``evaluate(frame)`` is the batch of one; ``evaluate_many(frames)`` gives the
trajectories for spacing ticks, onion skins and motion trails.  The pose, the
renderer, the editor and every exporter use this one evaluator, so they agree.

Conventions (see docs/architecture.md): 2-D transforms are 3×3 homogeneous
float64 matrices applied to column vectors ``[x, y, 1]``; angles are degrees,
counter-clockwise.

World transform of an object::

    world = parent_world · T(location) · R(rotation) · S(scale) · diag(1/q, q) · T(−anchor)

with ``q`` the squash (area kept) and ``anchor`` the pivot in the object's own
coordinates: ``location`` places the anchor, and rotation, scale, squash and
auto stretch turn and scale the shape about it.  Children inherit everything
in their parent's world matrix, squash and stretch included.

Evaluation order: objects parents first; then each armature's bones: forward
kinematics parents first, then the IK constraints (each one after whatever
moves its target), then the physics bones, then the children of all of these.

* Follow path: the path point at arc-length fraction ``path_offset``
  replaces ``location`` (in the parent's space); with ``orient`` the rotation
  is the tangent angle plus ``rotation``.
* Auto stretch (``auto_stretch`` k > 0): the linear part is further
  stretched by ``a = 1 + k·speed`` along the world velocity of the object's
  anchor point and by ``1/a`` across it (area kept), around that point.  The
  velocity is the central difference over ±half a frame of the anchor point
  computed without any auto stretch (so the stretch never feeds back into
  its own measurement).  The object's own squash channel owns the shape: the
  stretch fades out wherever the squash differs from 1 within that window
  (see :func:`squash_fade`), so a keyed contact squash and the stretch never
  fight over the axes.
* Physics (``physics`` settings, see :mod:`app.rig.physics`): an object's
  anchor point gets a spring offset (``physics_mix`` of it) that lags and
  overshoots its keyed and parented motion; a physics bone turns about its
  head.  Integrated with a fixed substep from ``frame_start`` and cached, so
  every frame is the same whatever order frames are asked in.
* Opacity multiplies down the hierarchy (a faded parent fades its children).
* Bones: local = T(head + location) · R(rest_rotation + rotation) · S(scale),
  world = armature world · parent bone world · local; the tail is
  world · (length, 0).  An IK constraint on a bone turns the ``chain`` bones
  ending at it (and scales them with ``stretch``) so that its tail reaches the
  target, blended with the FK pose by the end bone's ``ik_mix``.
* Skin matrices: bone world · inverse(bone rest matrix in armature space),
  so they take a skinned mesh's rest vertices (armature space) straight to
  world space; the mesh object's own transform does not move its vertices.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from app.rig.bones import BonePass
from app.rig.constraints import plan_constraints
from app.rig.physics import (
    BoneChains,
    PointState,
    SpringParams,
    Trajectory,
    step_points,
    substep_count,
)
from app.rig.transforms import trs_matrices

# The vocabulary (animatable property names and their static defaults) is the
# format's, defined once next to the document checks.
from app.validation import BONE_PROPERTIES, OBJECT_PROPERTIES

if TYPE_CHECKING:
    from app.document import Document, SceneObject

# A squash of 0 would collapse the shape and make 1/q infinite; below this
# magnitude the value is held at it (an animator never wants a flat line).
MIN_SQUASH = 1e-3
# Half-width, in frames, of the central difference that measures the velocity
# for auto stretch: wide enough to be smooth across a key, narrow enough to
# follow an arc (0.5 frame = the motion between two rendered frames).
VELOCITY_HALF_STEP = 0.5
# Auto stretch gives way to the object's own squash channel: it is gone once the
# squash differs from 1 by this much anywhere in the velocity window (a keyed
# contact squash owns the shape; the stretch along a velocity that turns at the
# contact would tilt the pancake).  Sampled at this many frames across the window.
SQUASH_FADE = 0.02
SQUASH_FADE_SAMPLES = 9


# --------------------------------------------------------------------------
# 2-D homogeneous matrices (vectorized over a leading batch axis)
# --------------------------------------------------------------------------


def stretch_matrices(direction: np.ndarray, factor: np.ndarray) -> np.ndarray:
    """Area-keeping stretch: ``factor`` along ``direction``, ``1/factor`` across.

    Parameters
    ----------
    direction : (B, 2) array, unit vectors (any vector where factor is 1)
    factor : (B,) array, > 0

    Returns
    -------
    (B, 2, 2) array ``a·d dᵀ + (1/a)·n nᵀ`` with n ⟂ d.
    """
    d = np.asarray(direction, dtype=np.float64)
    a = np.asarray(factor, dtype=np.float64)[:, None, None]
    n = np.stack([-d[:, 1], d[:, 0]], axis=-1)
    dd = d[:, :, None] * d[:, None, :]
    nn = n[:, :, None] * n[:, None, :]
    return a * dd + nn / a


def decompose(matrix: np.ndarray) -> tuple[tuple[float, float], float, tuple[float, float]]:
    """Split a 3×3 transform into location, rotation (degrees) and scale.

    The rotation is the angle of the transformed x axis; ``scale.x`` its
    length and ``scale.y`` is signed so that ``scale.x · scale.y`` equals the
    determinant (a mirror shows as a negative ``scale.y``). Shear, which only
    appears under a non-uniformly scaled rotated parent, is not represented.
    """
    m = np.asarray(matrix, dtype=np.float64)
    a = m[:2, :2]
    sx = float(np.hypot(a[0, 0], a[1, 0]))
    angle = float(np.degrees(np.arctan2(a[1, 0], a[0, 0])))
    det = float(a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0])
    sy = det / sx if sx > 0 else float(np.hypot(a[0, 1], a[1, 1]))
    return (float(m[0, 2]), float(m[1, 2])), angle, (sx, sy)


# --------------------------------------------------------------------------
# Results
# --------------------------------------------------------------------------


@dataclass
class BonePose:
    """A bone at one frame, in world space."""

    head: np.ndarray  # (2,)
    tail: np.ndarray  # (2,)
    matrix: np.ndarray  # (3, 3) bone world matrix; the bone points along its +x


@dataclass
class Pose:
    """Everything the renderer needs about a document at one frame.

    ``values``: every animatable target (``OBJECT/PROPERTY``,
    ``OBJECT/BONE/PROPERTY``) → its value (the track's, else the static one);
    ``world``: object name → (3, 3) world matrix, squash and stretch included;
    ``opacity``: object name → opacity multiplied down the hierarchy;
    ``bones``: (armature, bone) → :class:`BonePose`;
    ``skin_matrices``: skinned mesh name → (n_bones, 3, 3).
    """

    frame: float
    values: dict[str, float] = field(default_factory=dict)
    world: dict[str, np.ndarray] = field(default_factory=dict)
    opacity: dict[str, float] = field(default_factory=dict)
    bones: dict[tuple[str, str], BonePose] = field(default_factory=dict)
    skin_matrices: dict[str, np.ndarray] = field(default_factory=dict)


@dataclass
class _ObjectPlan:
    """Precomputed indices for one object (in evaluation order)."""

    name: str
    parent: int  # index into the evaluation order, -1 for a root
    rows: dict[str, int]  # property → row of the value table
    auto_stretch: float
    path: Any | None  # Path2D followed, or None
    orient: bool
    anchor: tuple[float, float] = (0.0, 0.0)
    physics: Any | None = None  # PhysicsSettings, or None
    squash_curve: Any | None = None  # the FCurve animating the squash, or None


@dataclass
class _BonePlan:
    name: str
    parent: int  # index into the armature's bone list, -1 for a root
    head: tuple[float, float]
    length: float
    rest_rotation: float
    rows: dict[str, int]


@dataclass
class _ArmaturePlan:
    object_index: int  # in evaluation order
    bones: list[_BonePlan]  # document order: parents first, the skin's bone indices
    rest: np.ndarray  # (n_bones, 3, 3) rest matrices in armature space
    inverse_rest: np.ndarray  # (n_bones, 3, 3)
    constraints: list = field(default_factory=list)  # app.rig.constraints.IKPlan, solve order
    chains: Any | None = None  # app.rig.physics.BoneChains of the physics bones, or None
    bone_pass: Any | None = None  # app.rig.bones.BonePass: FK and IK of every bone
    bone_index: dict[str, int] = field(default_factory=dict)  # bone name → index


@dataclass
class _Batch:
    """Internal result for a batch of F frames."""

    values: np.ndarray  # (n_targets, F)
    world: np.ndarray  # (n_objects, F, 3, 3), evaluation order
    opacity: np.ndarray  # (n_objects, F)
    bones: dict[str, np.ndarray]  # armature name → (n_bones, F, 3, 3) world


# --------------------------------------------------------------------------
# The evaluator
# --------------------------------------------------------------------------


class SceneEvaluator:
    """Evaluate a document at any frame.

    Construction packs every track into one ``TrackSet``, builds the followed
    paths (with their arc-length tables), and orders objects and bones parents
    first. Call :meth:`rebuild` after editing the document.
    """

    def __init__(self, doc: Document):
        self.doc = doc
        self.rebuild()

    # -- preparation -------------------------------------------------------

    def rebuild(self) -> None:
        """Re-read the document (objects, bones, paths, tracks)."""
        doc = self.doc
        order = _parents_first([o.name for o in doc.objects], [o.parent for o in doc.objects])
        self._index = {doc.objects[i].name: n for n, i in enumerate(order)}
        self._object_names = set(self._index)

        targets: list[str] = []
        static: list[float] = []
        sources: list[tuple[Any, str, float]] = []  # whose props, which, its default

        def add(target: str, owner, prop: str, default: float) -> int:
            targets.append(target)
            static.append(float(owner.props.get(prop, default)))
            sources.append((owner, prop, default))
            return len(targets) - 1

        paths = {p.name: p for p in doc.paths}
        built_paths: dict[str, Any] = {}  # one Path2D (and arc-length table) per path
        self._plans: list[_ObjectPlan] = []
        self._armatures: dict[str, _ArmaturePlan] = {}
        self._skins: dict[str, str] = {}  # mesh name → armature name
        for n, i in enumerate(order):
            obj = doc.objects[i]
            rows = {
                prop: add(f"{obj.name}/{prop}", obj, prop, default)
                for prop, default in OBJECT_PROPERTIES.items()
            }
            path, orient = None, False
            if obj.follow_path is not None:
                name = obj.follow_path.path
                if name not in paths:
                    raise ValueError(f"object {obj.name!r} follows unknown path {name!r}")
                if name not in built_paths:
                    built_paths[name] = paths[name].to_path2d()
                path = built_paths[name]
                orient = obj.follow_path.orient
            self._plans.append(
                _ObjectPlan(
                    name=obj.name,
                    parent=self._index[obj.parent] if obj.parent is not None else -1,
                    rows=rows,
                    auto_stretch=float(obj.auto_stretch),
                    path=path,
                    orient=orient,
                    anchor=(float(obj.anchor[0]), float(obj.anchor[1])),
                    physics=obj.physics,
                )
            )
            if obj.kind == "armature":
                self._armatures[obj.name] = self._plan_armature(n, obj, add)
            if obj.kind == "mesh" and obj.skin is not None:
                self._skins[obj.name] = obj.skin.armature
        for mesh, armature in self._skins.items():
            if armature not in self._armatures:
                raise ValueError(f"mesh {mesh!r} is skinned to {armature!r}, not an armature")

        self._targets = targets
        self._target_rows = {t: r for r, t in enumerate(targets)}
        self._static = np.asarray(static, dtype=np.float64)
        self._static_sources = sources
        self._owners = _owners_key(doc)

        # Tracks: one TrackSet for all of them; track k writes row _track_rows[k].
        curves, rows = [], []
        for track in doc.tracks:
            if track.target not in self._target_rows:
                raise ValueError(f"track target {track.target!r} names no animatable property")
            curves.append(track.fcurve)
            rows.append(self._target_rows[track.target])
        self._track_rows = np.asarray(rows, dtype=np.intp)
        if curves:
            from spline.batch import TrackSet

            self._trackset = TrackSet(curves)
        else:
            self._trackset = None
        self._animated_rows = set(rows)
        squash_curves = {row: curve for row, curve in zip(rows, curves, strict=True)}
        for plan in self._plans:
            plan.squash_curve = squash_curves.get(plan.rows["squash"])
        self._any_auto_stretch = any(p.auto_stretch > 0 for p in self._plans)
        self._moving = self._find_moving()
        self._structure = _structure_key(doc)
        self._plan_physics()

    def _plan_physics(self) -> None:
        """The physics bodies and their (empty) caches.

        Every body is integrated on one substep grid, the finest ``step`` any
        of them asks for, so that a child's driver (its parent's shown motion)
        exists at each of its own substeps.
        """
        doc = self.doc
        steps = [p.physics.step for p in self._plans if p.physics is not None]
        for obj in doc.objects:
            steps += [b.physics.step for b in obj.bones if b.physics is not None]
        self._physics_rate = float(max(steps)) if steps else 0.0
        self._object_springs = {i: None for i, p in enumerate(self._plans)
                                if p.physics is not None}
        self._bone_springs = {name: None for name, arm in self._armatures.items()
                              if arm.chains is not None}

    def tracks_changed(self, indices: Iterable[int]) -> None:
        """Follow edits to the keys or settings of existing tracks.

        Only those curves are re-packed (``TrackSet.refresh_curve``: the
        curve's own prepared arrays are reused), which gives the same poses
        as :meth:`rebuild`.  When anything else the evaluator reads changed
        (the track list or targets, objects, bones, followed paths) it falls
        back to a full :meth:`rebuild`.

        Parameters
        ----------
        indices : iterable of int
            Track indices (into ``doc.tracks``) whose curves were edited.
        """
        self.sync(indices)

    def sync(self, indices: Iterable[int] = ()) -> None:
        """Follow any edit of the document, rebuilding only what it needs.

        Static values (an object dragged or typed into Properties without
        keys) are re-read in place; the curves of ``indices`` (track indices
        whose keys changed) are re-packed; anything else the evaluator reads
        (objects, bones, paths, the track list) changing means a full
        :meth:`rebuild`. The poses are those a rebuild would give.
        """
        doc = self.doc
        if (_owners_key(doc) != self._owners or _structure_key(doc) != self._structure
                or (self._trackset is None and doc.tracks)):
            self.rebuild()
            return
        self._static = np.fromiter(
            (owner.props.get(prop, default) for owner, prop, default in self._static_sources),
            dtype=np.float64, count=len(self._static_sources))
        for i in sorted(set(indices)):
            if self._trackset is not None and 0 <= i < len(self._trackset):
                self._trackset.refresh_curve(i)
        # any key can move a physics body's driver: the simulated states start over
        self._plan_physics()

    def _plan_armature(self, index: int, obj: SceneObject, add) -> _ArmaturePlan:
        # Bones come parent-before-child (the document checks it), and skins
        # index them by list position: both orders are the list's.
        position = {b.name: j for j, b in enumerate(obj.bones)}
        plans = [
            _BonePlan(
                name=bone.name,
                parent=position[bone.parent] if bone.parent is not None else -1,
                head=(float(bone.head[0]), float(bone.head[1])),
                length=float(bone.length),
                rest_rotation=float(bone.rest_rotation),
                rows={
                    prop: add(f"{obj.name}/{bone.name}/{prop}", bone, prop, d)
                    for prop, d in BONE_PROPERTIES.items()
                },
            )
            for bone in obj.bones
        ]
        rest = np.zeros((len(plans), 3, 3))
        for j, bone in enumerate(plans):
            local = trs_matrices(bone.head[0], bone.head[1], bone.rest_rotation, 1.0, 1.0)
            rest[j] = local if bone.parent < 0 else rest[bone.parent] @ local
        plan = _ArmaturePlan(index, plans, rest, np.linalg.inv(rest) if plans else rest)
        plan.constraints = plan_constraints(obj.bones)
        plan.bone_index = position
        plan.bone_pass = BonePass(
            [b.parent for b in plans], [b.head for b in plans], [b.length for b in plans],
            [b.rest_rotation for b in plans],
            {prop: np.array([b.rows[prop] for b in plans], dtype=np.intp)
             for prop in BONE_PROPERTIES}, plan.constraints)
        for constraint in plan.constraints:
            for kind, name in (constraint.target, constraint.pole or ("bone", None)):
                if kind == "object" and (name not in self._object_names or name == obj.name):
                    raise ValueError(f"armature {obj.name!r}: IK target object {name!r} "
                                     "is unknown or the armature itself")
        physics = [b.physics for b in obj.bones if b.physics is not None]
        if physics:
            slots, n = [], 0
            for b in obj.bones:
                slots.append(n if b.physics is not None else None)
                n += b.physics is not None
            plan.chains = BoneChains([b.parent for b in plans], slots, physics,
                                     [b.length for b in plans])
        return plan

    def _find_moving(self) -> set[str]:
        """Objects whose world transform can change over time."""
        transform_props = ("location.x", "location.y", "rotation", "scale.x", "scale.y", "squash")
        moving: set[str] = set()
        for plan in self._plans:
            own = any(plan.rows[p] in self._animated_rows for p in transform_props)
            own = own or plan.physics is not None  # gravity alone can move it
            if plan.path is not None and plan.rows["path_offset"] in self._animated_rows:
                own = True
            parent_moves = plan.parent >= 0 and self._plans[plan.parent].name in moving
            if own or parent_moves:
                moving.add(plan.name)
        return moving

    # -- public queries ----------------------------------------------------

    @property
    def physics_rate(self) -> float:
        """Substeps per second of the scene's physics (the finest any body asks for; 0: none)."""
        return self._physics_rate

    @property
    def targets(self) -> list[str]:
        """Every animatable target ``OBJECT/PROPERTY`` and ``OBJECT/BONE/PROPERTY``."""
        return list(self._targets)

    @property
    def object_order(self) -> list[str]:
        """Object names, parents before children."""
        return [p.name for p in self._plans]

    def is_moving(self, name: str) -> bool:
        """True when the object's world transform is animated (own tracks or a parent's)."""
        return name in self._moving

    def rest_matrices(self, armature: str) -> np.ndarray:
        """Rest matrix of each bone in the armature's local space, (n_bones, 3, 3).

        The bind pose: skinned vertices are given in this space, and the skin
        matrices are the posed bone world matrices times their inverses.
        """
        return self._armatures[armature].rest.copy()

    def rest_segments(self, armature: str) -> np.ndarray:
        """Rest (head, tail) of each bone in the armature's local space, (n_bones, 2, 2).

        These are the segments to give :func:`app.skinning.auto_weights`.
        """
        plan = self._armatures[armature]
        heads = plan.rest[:, :2, 2]
        lengths = np.array([b.length for b in plan.bones])
        tails = heads + plan.rest[:, :2, 0] * lengths[:, None]
        return np.stack([heads, tails], axis=1)

    def bone_names(self, armature: str) -> list[str]:
        """Bone names of an armature in skin-index order."""
        return [b.name for b in self._armatures[armature].bones]

    def evaluate(self, frame: float) -> Pose:
        """The pose of the whole document at ``frame``."""
        return self.evaluate_poses([frame])[0]

    def evaluate_poses(self, frames: Iterable[float]) -> list[Pose]:
        """The poses at several frames, evaluated as one batch (onion skins, baking)."""
        frames = np.asarray(list(frames) if not isinstance(frames, np.ndarray) else frames,
                            dtype=np.float64).ravel()
        batch = self._evaluate_batch(frames)
        return [self._pose_of(batch, k, float(f)) for k, f in enumerate(frames)]

    def _pose_of(self, batch: _Batch, k: int, frame: float) -> Pose:
        """Column ``k`` of a batch as a :class:`Pose`."""
        pose = Pose(frame=frame)
        pose.values = dict(zip(self._targets, batch.values[:, k].tolist(), strict=True))
        for i, plan in enumerate(self._plans):
            pose.world[plan.name] = batch.world[i, k]
            pose.opacity[plan.name] = float(batch.opacity[i, k])
        for armature, plan in self._armatures.items():
            worlds = batch.bones[armature][:, k]
            heads = worlds[:, :2, 2]
            tails = heads + worlds[:, :2, 0] * plan.bone_pass.lengths[:, None]
            for j, bone in enumerate(plan.bones):
                pose.bones[(armature, bone.name)] = BonePose(heads[j], tails[j], worlds[j])
        for mesh, armature in self._skins.items():
            worlds = batch.bones[armature][:, k]
            pose.skin_matrices[mesh] = worlds @ self._armatures[armature].inverse_rest
        return pose

    def evaluate_many(self, frames: Iterable[float]) -> dict[str, np.ndarray]:
        """World position of every object's origin at every frame.

        Parameters
        ----------
        frames : (F,) array-like of frame numbers

        Returns
        -------
        dict object name → (F, 2) array, for spacing ticks, trails and
        onion skins (see :meth:`world_many` for the full matrices).
        """
        return {name: m[:, :2, 2].copy() for name, m in self.world_many(frames).items()}

    def world_many(self, frames: Iterable[float]) -> dict[str, np.ndarray]:
        """World matrix of every object at every frame: name → (F, 3, 3)."""
        if not isinstance(frames, np.ndarray):
            frames = list(frames)  # ranges and generators too
        batch = self._evaluate_batch(np.asarray(frames, dtype=np.float64).ravel())
        return {plan.name: batch.world[i] for i, plan in enumerate(self._plans)}

    # -- the batched core --------------------------------------------------

    def _values(self, frames: np.ndarray) -> np.ndarray:
        """(n_targets, F) property values: static, overwritten by the tracks."""
        table = np.repeat(self._static[:, None], len(frames), axis=1)
        if self._trackset is not None:
            if len(frames) == 1:
                animated = np.asarray(self._trackset.evaluate_at(float(frames[0])))[:, None]
            else:
                animated = np.asarray(self._trackset.bake(frames))
            table[self._track_rows] = animated
        return table

    def _evaluate_batch(self, frames: np.ndarray, physics_before: int | None = None,
                        with_bones: bool = True, bone_physics: bool = True) -> _Batch:
        """The scene over a batch of frames.

        ``physics_before``: only objects earlier in the evaluation order get their
        physics offset (a body's own driver is its motion without its offset);
        ``with_bones`` False skips the armatures; ``bone_physics`` False gives the
        bones' driven (FK + IK) pose.
        """
        n = len(frames)
        if self._any_auto_stretch:
            # The velocity needs the anchors half a frame either side: the
            # tracks and local matrices are evaluated over [f, f-h, f+h] at once.
            h = VELOCITY_HALF_STEP
            sample_frames = np.concatenate([frames, frames - h, frames + h])
        else:
            sample_frames = frames
        samples = self._values(sample_frames)
        values = samples[:, :n]

        world = np.zeros((len(self._plans), n, 3, 3))
        opacity = np.zeros((len(self._plans), n))
        # World matrices without auto stretch at every sampled frame, for the
        # velocities: the stretch is a deformation around the anchor and must
        # not feed back into the velocity it is measured from.
        plain = None
        if self._any_auto_stretch:
            plain = np.zeros((len(self._plans), len(sample_frames), 3, 3))
        for i, plan in enumerate(self._plans):
            local = self._local_matrices(plan, samples)
            root = plan.parent < 0
            world[i] = local[:n] if root else world[plan.parent] @ local[:n]
            own_opacity = np.clip(values[plan.rows["opacity"]], 0.0, 1.0)
            opacity[i] = own_opacity if root else opacity[plan.parent] * own_opacity
            if plain is not None:
                plain[i] = local if root else plain[plan.parent] @ local
            if i in self._object_springs and (physics_before is None or i < physics_before):
                # the spring moves the whole object (and its children) in world space
                offset = self._object_offset(i, sample_frames, samples)
                world[i][:, :2, 2] += offset[:n]
                if plain is not None:
                    plain[i][:, :2, 2] += offset
            if plain is not None and plan.auto_stretch > 0:
                world[i] = self._apply_auto_stretch(plan, world[i], plain[i], sample_frames)

        bones = {}
        if with_bones:
            for armature, arm in self._armatures.items():
                bones[armature] = self._bone_worlds(
                    armature, arm, values, world, frames, bone_physics)
        return _Batch(values=values, world=world, opacity=opacity, bones=bones)

    def _local_matrices(self, plan: _ObjectPlan, values: np.ndarray) -> np.ndarray:
        rows = plan.rows
        x, y = values[rows["location.x"]], values[rows["location.y"]]
        angle = values[rows["rotation"]]
        if plan.path is not None:
            # Path2D clamps the fraction to 0..1 (wraps it on a closed path);
            # the arc-length inversion is done once for point and tangent.
            u = plan.path.param_at_fraction(values[rows["path_offset"]])
            point = plan.path.point(u)
            x, y = point[..., 0], point[..., 1]
            if plan.orient:
                tangent = plan.path.tangent(u)
                angle = angle + np.degrees(np.arctan2(tangent[..., 1], tangent[..., 0]))
        squash = clamp_squash(values[rows["squash"]])
        m = trs_matrices(
            x, y, angle, values[rows["scale.x"]] / squash, values[rows["scale.y"]] * squash
        )
        if plan.anchor != (0.0, 0.0):
            # · T(-anchor): the anchor lands on the location, the shape turns about it
            m[..., :2, 2] -= m[..., :2, :2] @ np.asarray(plan.anchor)
        return m

    def _apply_auto_stretch(self, plan: _ObjectPlan, world: np.ndarray, plain3: np.ndarray,
                            sample_frames: np.ndarray) -> np.ndarray:
        n = len(world)
        anchor = np.array([plan.anchor[0], plan.anchor[1], 1.0])
        points = (plain3 @ anchor)[:, :2]  # the anchor in world space, (3n, 2)
        velocity = (points[2 * n :] - points[n : 2 * n]) / (2.0 * VELOCITY_HALF_STEP)
        speed = np.hypot(velocity[:, 0], velocity[:, 1])
        direction = np.where(
            speed[:, None] > 0, velocity / np.where(speed > 0, speed, 1.0)[:, None], [1.0, 0.0]
        )
        fade = self._squash_fade(plan, sample_frames[:n])
        stretch = stretch_matrices(direction, 1.0 + plan.auto_stretch * speed * fade)
        out = world.copy()
        # about the anchor's world position p: x ↦ p + S·(world·x − p)
        centre = (world @ anchor)[:, :2]
        out[:, :2, :2] = stretch @ world[:, :2, :2]
        out[:, :2, 2] = centre + np.einsum("fij,fj->fi", stretch, world[:, :2, 2] - centre)
        return out

    @staticmethod
    def _squash_fade(plan: _ObjectPlan, frames: np.ndarray) -> np.ndarray:
        """How much auto stretch an object keeps: 0 where its squash channel acts."""
        if plan.squash_curve is None:
            return np.ones(len(frames))  # a static squash is the object's shape, not a contact
        h = VELOCITY_HALF_STEP
        window = frames[:, None] + np.linspace(-h, h, SQUASH_FADE_SAMPLES)[None, :]
        q = plan.squash_curve.evaluate(window.ravel()).reshape(window.shape)
        return squash_fade(q).min(axis=1)

    # -- physics -------------------------------------------------------------

    def _substeps(self, frames: np.ndarray) -> np.ndarray:
        doc = self.doc
        return substep_count(np.asarray(frames, dtype=np.float64), doc.frame_start, doc.fps,
                             self._physics_rate)

    def _substep_frames(self, k0: int, k1: int) -> np.ndarray:
        doc = self.doc
        return doc.frame_start + np.arange(k0, k1, dtype=np.float64) * doc.fps / self._physics_rate

    def _object_offset(self, i: int, frames: np.ndarray, values: np.ndarray) -> np.ndarray:
        """The mixed spring offset of object ``i`` at ``frames``, (F, 2)."""
        trajectory = self._object_springs[i]
        if trajectory is None:
            trajectory = self._object_springs[i] = self._object_trajectory(i)
        mix = np.clip(values[self._plans[i].rows["physics_mix"]], 0.0, 1.0)
        return trajectory.sample(self._substeps(frames)) * mix[:, None]

    def _object_trajectory(self, i: int) -> Trajectory:
        plan = self._plans[i]
        params = SpringParams.from_settings([plan.physics])
        dt = 1.0 / self._physics_rate
        anchor = np.array([plan.anchor[0], plan.anchor[1], 1.0])

        def drivers(k0: int, k1: int) -> np.ndarray:
            batch = self._evaluate_batch(self._substep_frames(k0, k1), physics_before=i,
                                         with_bones=False)
            return (batch.world[i] @ anchor)[:, None, :2]  # (K, 1, 2)

        state = [PointState.at_rest(drivers(0, 1)[0])]

        def advance(k0: int, k1: int) -> np.ndarray:
            offsets, state[0] = step_points(state[0], drivers(k0, k1), params, dt)
            return offsets[:, 0]

        return Trajectory(np.zeros(2), advance)

    def _bone_trajectory(self, armature: str) -> Trajectory:
        arm = self._armatures[armature]
        chains = arm.chains
        dt = 1.0 / self._physics_rate
        mix_rows = [b.rows["physics_mix"] for b in arm.bones]

        def driven(k0: int, k1: int):
            batch = self._evaluate_batch(self._substep_frames(k0, k1), bone_physics=False)
            mixes = np.clip(batch.values[mix_rows], 0.0, 1.0).T
            return batch.bones[armature].transpose(1, 0, 2, 3), mixes

        state = [chains.rest_state(driven(0, 1)[0][0])]

        def advance(k0: int, k1: int) -> np.ndarray:
            worlds, mixes = driven(k0, k1)
            angles, state[0] = chains.step(state[0], worlds, mixes, dt)
            return angles

        return Trajectory(np.zeros(len(chains.params.inertia)), advance)

    # -- bones ---------------------------------------------------------------

    def _bone_worlds(self, armature: str, arm: _ArmaturePlan, values: np.ndarray,
                     object_world: np.ndarray, frames: np.ndarray, bone_physics: bool):
        """Bone world matrices (n_bones, F, 3, 3): FK, then IK constraints, then physics."""
        armature_world = object_world[arm.object_index]
        to_armature = np.linalg.inv(armature_world) if arm.constraints else None

        def points_of(refs, space):
            return self._ik_points(refs, space, object_world, to_armature, arm)

        space = arm.bone_pass.pose(values, points_of)
        world = armature_world[None] @ space
        if bone_physics and arm.chains is not None:
            trajectory = self._bone_springs[armature]
            if trajectory is None:
                trajectory = self._bone_springs[armature] = self._bone_trajectory(armature)
            angles = trajectory.sample(self._substeps(frames))
            mixes = np.minimum(np.maximum(values[arm.bone_pass.rows["physics_mix"]], 0.0), 1.0)
            world = arm.chains.shown(world, angles, mixes)
        return world

    def _ik_points(self, refs, space: np.ndarray, object_world: np.ndarray,
                   to_armature: np.ndarray, arm: _ArmaturePlan) -> np.ndarray:
        """IK targets or poles in armature space, (k, F, 2): an object's anchor point, or a
        bone's head."""
        out = np.empty((len(refs), space.shape[1], 2))
        objects = [(r, self._index[name]) for r, (kind, name) in enumerate(refs)
                   if kind == "object"]
        if objects:
            rows, idx = (list(v) for v in zip(*objects, strict=True))
            anchors = np.array([[*self._plans[i].anchor, 1.0] for i in idx])
            # world space, then armature space: matmul on stacked columns (einsum's setup
            # costs more than the product on these few points)
            points = object_world[idx] @ anchors[:, None, :, None]
            out[rows] = (to_armature @ points)[..., :2, 0]
        for r, (kind, name) in enumerate(refs):
            if kind == "bone":
                out[r] = space[arm.bone_index[name], :, :2, 2]
        return out


def clamp_squash(squash):
    """A squash held away from 0 (see :data:`MIN_SQUASH`), sign kept."""
    squash = np.asarray(squash, dtype=np.float64)
    return np.where(np.abs(squash) < MIN_SQUASH, np.copysign(MIN_SQUASH, squash), squash)


def squash_fade(squash) -> np.ndarray:
    """1 where the squash is 1, falling smoothly to 0 once it differs by :data:`SQUASH_FADE`."""
    x = np.clip(np.abs(np.asarray(squash, dtype=np.float64) - 1.0) / SQUASH_FADE, 0.0, 1.0)
    return 1.0 - x * x * (3.0 - 2.0 * x)


def _owners_key(doc: Document) -> tuple:
    """The identity of every object and bone, whose ``props`` the static values are read from."""
    return tuple((id(o), tuple(map(id, o.bones))) for o in doc.objects)


def _structure_key(doc: Document) -> tuple:
    """Everything :meth:`SceneEvaluator.rebuild` reads except the tracks' keys and
    the static values of animatable properties.

    Two documents with equal keys evaluate with the same plans, so an edit
    that leaves this unchanged only needs its curves re-packed and its static
    values re-read (:meth:`SceneEvaluator.sync`).  Tracks count
    by target and curve object (a replaced curve is a structural change).
    """
    def points(values) -> tuple | None:
        return None if values is None else tuple(tuple(v) for v in values)

    objects = tuple(
        (o.name, o.kind, o.parent, o.auto_stretch,
         None if o.follow_path is None else (o.follow_path.path, o.follow_path.orient),
         None if o.skin is None else o.skin.armature, tuple(o.anchor), repr(o.physics),
         tuple((b.name, b.parent, tuple(b.head), b.length, b.rest_rotation,
                repr(b.ik), repr(b.physics)) for b in o.bones))
        for o in doc.objects
    )
    paths = tuple(
        (p.name, p.kind, points(p.points), points(p.tangents), p.tension,
         None if p.joints is None else tuple(p.joints), p.closed)
        for p in doc.paths
    )
    tracks = tuple((t.target, id(t.fcurve)) for t in doc.tracks)
    # physics integrates from frame_start in seconds
    return objects, paths, tracks, doc.frame_start, doc.fps


def _parents_first(names: Sequence[str], parents: Sequence[str | None]) -> list[int]:
    """Indices of ``names`` ordered so that every parent precedes its children.

    Keeps the given order where it already satisfies that (stable), and raises
    ``ValueError`` on an unknown parent or a cycle.
    """
    index = {n: i for i, n in enumerate(names)}
    state = [0] * len(names)  # 0 new, 1 visiting, 2 done
    order: list[int] = []
    for start in range(len(names)):
        chain = []
        i = start
        while state[i] == 0:
            state[i] = 1
            chain.append(i)
            parent = parents[i]
            if parent is None:
                break
            if parent not in index:
                raise ValueError(f"object {names[i]!r} has unknown parent {parent!r}")
            i = index[parent]
            if state[i] == 1:
                raise ValueError(f"object {names[i]!r} is its own ancestor (parent cycle)")
        order.extend(reversed(chain))
        for j in chain:
            state[j] = 2
    return order
