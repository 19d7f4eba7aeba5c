"""Bake constrained and simulated motion into plain keys.

IK constraints and physics make bones and objects move where no key says so.
:func:`bake_motion` samples the evaluated scene (:class:`app.scene.SceneEvaluator`,
so exactly what the renderer shows) on every frame of a range, reads back the
local channel values that would pose each affected bone or object the same way
by forward kinematics, and reduces each channel to as few keys as the tolerance
allows with the clean-up code's error-bounded decimation
(:func:`spline.decimate.decimate`: keys removed greedily while the curve stays
within ``tolerance`` of the per-frame bake).  :func:`apply_bake` writes the
result into a document and turns the baked IK and physics off (their mixes 0),
so exports and other tools see ordinary curves that give the same pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from spline.bake import bake_frames
from spline.decimate import decimate
from spline.fcurve import FCurve, Key

#: Bone channels a bake writes (the FK pose); IK only turns bones and scales them
#: along x, physics only turns them, but all five are read back.
BONE_CHANNELS = ("location.x", "location.y", "rotation", "scale.x", "scale.y")
#: Object channels a bake writes (physics moves the location only).
OBJECT_CHANNELS = ("location.x", "location.y")


@dataclass
class BakeResult:
    """Baked channels: target → curve, and what was baked (to be switched off)."""

    curves: dict[str, FCurve]
    ik_bones: list[tuple[str, str]]  # (armature, bone) carrying a baked IK constraint
    physics_bones: list[tuple[str, str]]
    physics_objects: list[str]
    start: float = -math.inf
    end: float = math.inf


def _decompose_series(matrices: np.ndarray) -> dict[str, np.ndarray]:
    """Location, rotation (degrees, unwrapped over the series) and signed scale of (F, 3, 3)."""
    a = matrices[:, :2, :2]
    sx = np.hypot(a[:, 0, 0], a[:, 1, 0])
    angle = np.degrees(np.unwrap(np.arctan2(a[:, 1, 0], a[:, 0, 0])))
    det = a[:, 0, 0] * a[:, 1, 1] - a[:, 0, 1] * a[:, 1, 0]
    sy = det / np.where(sx > 0, sx, 1.0)
    return {"location.x": matrices[:, 0, 2], "location.y": matrices[:, 1, 2],
            "rotation": angle, "scale.x": sx, "scale.y": sy}


def _tolerance_of(channel: str, tolerance: float, angle_tolerance: float) -> float:
    return angle_tolerance if channel == "rotation" else tolerance


def _reduce(frames: np.ndarray, values: np.ndarray, tolerance: float) -> FCurve:
    """A key on every frame, then decimated within ``tolerance``; a constant becomes one key."""
    if np.ptp(values) <= tolerance:
        curve = FCurve([Key(float(frames[0]), float(values.mean()), key_type="generated")])
        curve.update()
        return curve
    curve = FCurve([Key(float(f), float(v), key_type="generated")
                    for f, v in zip(frames, values, strict=True)])
    curve.update()
    return decimate(curve, error=tolerance) if len(frames) > 2 else curve


def bake_motion(doc, start: float, end: float, *, tolerance: float = 1e-3,
                angle_tolerance: float = 0.05, step: float = 1.0) -> BakeResult:
    """Bake every IK chain, physics bone and physics object of ``doc`` over ``start..end``.

    Bone channels are the local values of the shown pose relative to the shown parent
    (so a baked child keeps its own keys' meaning); an object's location is its
    anchor point in its parent's space.  ``tolerance`` bounds locations and scales (world
    units), ``angle_tolerance`` rotations (degrees), at every baked frame.
    """
    from app.scene import SceneEvaluator

    for value in (tolerance, angle_tolerance):
        if not (math.isfinite(value) and value >= 0):
            raise ValueError("tolerances must be finite numbers >= 0")
    frames = bake_frames(start, end, step)
    evaluator = SceneEvaluator(doc)
    worlds = evaluator.world_many(frames)
    poses = evaluator.evaluate_poses(frames)
    curves: dict[str, FCurve] = {}
    result = BakeResult(curves, [], [], [], float(frames[0]), float(frames[-1]))

    for obj in doc.objects:
        if obj.kind == "armature":
            _bake_bones(obj, poses, worlds[obj.name], frames, (tolerance, angle_tolerance),
                        result)
        if obj.physics is not None:
            parent = worlds[obj.parent] if obj.parent is not None else None
            anchor = np.array([obj.anchor[0], obj.anchor[1], 1.0])
            point = worlds[obj.name] @ anchor  # (F, 3)
            if parent is not None:
                point = np.einsum("fij,fj->fi", np.linalg.inv(parent), point)
            for k, channel in enumerate(OBJECT_CHANNELS):
                curves[f"{obj.name}/{channel}"] = _reduce(frames, point[:, k], tolerance)
            result.physics_objects.append(obj.name)
    return result


def _bake_bones(obj, poses, armature_world, frames, tolerances, result: BakeResult) -> None:
    index = {b.name: j for j, b in enumerate(obj.bones)}
    moved: set[int] = set()
    for j, bone in enumerate(obj.bones):
        if bone.ik is not None:
            result.ik_bones.append((obj.name, bone.name))
            chain = [j]
            while len(chain) < bone.ik.chain:
                chain.append(index[obj.bones[chain[-1]].parent])
            moved.update(chain)
        if bone.physics is not None:
            result.physics_bones.append((obj.name, bone.name))
            moved.add(j)
    for j in sorted(moved):
        bone = obj.bones[j]
        shown = np.array([p.bones[(obj.name, bone.name)].matrix for p in poses])
        parent = (np.array([p.bones[(obj.name, bone.parent)].matrix for p in poses])
                  if bone.parent is not None else armature_world)
        local = _decompose_series(np.linalg.inv(parent) @ shown)
        local["location.x"] = local["location.x"] - bone.head[0]
        local["location.y"] = local["location.y"] - bone.head[1]
        local["rotation"] = local["rotation"] - bone.rest_rotation
        # the unwrapped angle may sit a whole turn away from the keyed one
        turns = np.round((local["rotation"][0] - bone.props["rotation"]) / 360.0)
        local["rotation"] = local["rotation"] - 360.0 * turns
        for channel in BONE_CHANNELS:
            target = f"{obj.name}/{bone.name}/{channel}"
            limit = _tolerance_of(channel, *tolerances)
            keyed = np.array([p.values[target] for p in poses])
            if np.abs(local[channel] - keyed).max() > limit:  # the rig changed it
                result.curves[target] = _reduce(frames, local[channel], limit)


def apply_bake(doc, result: BakeResult) -> None:
    """Write baked curves into ``doc`` and switch the baked IK and physics off.

    Over the whole document range the baked curves replace the tracks on their targets
    and the mixes become 0 (their tracks removed).  Over part of it, keys of those
    tracks outside the range stay, and each mix gets constant keys: 0 from the range's
    first frame, its former value again after the last (and before the first).
    The document's pose is then the same through plain forward kinematics.
    """
    from app.document import Track

    whole = result.start <= doc.frame_start and result.end >= doc.frame_end
    for target, curve in result.curves.items():
        old = doc.track_for(target)
        if old is not None and not whole:
            kept = [k for k in old.fcurve.keys
                    if k.frame < result.start - MERGE_GAP or k.frame > result.end + MERGE_GAP]
            curve = FCurve(sorted(kept + list(curve.keys), key=lambda k: k.frame),
                           extrapolation=old.fcurve.extrapolation)
            curve.update()
        _replace_track(doc, target, Track(target, curve))
    mixes = [(doc.object(a).bone(b).props, f"{a}/{b}/ik_mix", "ik_mix")
             for a, b in result.ik_bones]
    mixes += [(doc.object(a).bone(b).props, f"{a}/{b}/physics_mix", "physics_mix")
              for a, b in result.physics_bones]
    mixes += [(doc.object(o).props, f"{o}/physics_mix", "physics_mix")
              for o in result.physics_objects]
    for props, target, name in mixes:
        if whole:
            _replace_track(doc, target, None)
            props[name] = 0.0
            continue
        track = doc.track_for(target)
        before = float(props[name]) if track is None else \
            float(track.fcurve.evaluate([result.start - 1.0])[0])
        after = float(props[name]) if track is None else \
            float(track.fcurve.evaluate([result.end + 1.0])[0])
        keys = [Key(result.start, 0.0, interpolation="constant", key_type="generated"),
                Key(result.end + 1.0, after, interpolation="constant", key_type="generated")]
        if result.start > doc.frame_start:
            keys.insert(0, Key(doc.frame_start, before, interpolation="constant",
                               key_type="generated"))
        curve = FCurve(keys)
        curve.update()
        _replace_track(doc, target, Track(target, curve))


#: Keys of a partly baked track this close to the range's ends are replaced too.
MERGE_GAP = 1e-6


def _replace_track(doc, target: str, track) -> None:
    """Put ``track`` in place of the track on ``target`` (appended if none; None: removed)."""
    for i, old in enumerate(doc.tracks):
        if old.target == target:
            if track is None:
                del doc.tracks[i]
            else:
                doc.tracks[i] = track
            return
    if track is not None:
        doc.tracks.append(track)
