"""Baking IK and physics to plain keys: the FK document poses like the rigged one, with few keys."""

import numpy as np

from app.document import Document
from app.rig.bake import apply_bake, bake_motion
from app.scene import SceneEvaluator

PHYSICS = {"inertia": 1.0, "strength": 80.0, "damping": 0.9, "mass": 1.0, "gravity": 2.0,
           "wind": 0.0, "step": 120.0}


def rig_doc():
    bones = [
        {"name": "upper", "head": [0, 0], "length": 1.0},
        {"name": "lower", "parent": "upper", "head": [1.0, 0], "length": 0.8,
         "ik": {"target": {"object": "goal"}, "chain": 2}},
        {"name": "flap", "parent": "lower", "head": [0.8, 0], "length": 0.4,
         "physics": PHYSICS},
    ]
    keys = lambda *fv: [{"frame": f, "value": v} for f, v in fv]  # noqa: E731
    return Document.from_dict({
        "format": "inbetween", "version": 2, "fps": 24, "frame_start": 1, "frame_end": 48,
        "objects": [{"name": "arm", "kind": "armature", "bones": bones},
                    {"name": "goal", "kind": "empty", "location.x": 1.2},
                    {"name": "bob", "kind": "circle", "parent": "goal", "physics": PHYSICS}],
        "tracks": [{"target": "goal/location.y", "keys": keys((1, -0.8), (20, 1.1), (40, 0.2))},
                   {"target": "goal/location.x", "keys": keys((1, 1.2), (30, 0.6))}]})


def test_baked_fk_document_poses_like_the_rigged_one_within_the_tolerance():
    doc = rig_doc()
    frames = np.arange(1, 49, 1.0)
    rigged = SceneEvaluator(doc).evaluate_poses(frames)
    result = bake_motion(doc, 1, 48, tolerance=1e-3, angle_tolerance=0.05)
    assert ("arm", "lower") in result.ik_bones and ("arm", "flap") in result.physics_bones
    baked = doc.copy()
    apply_bake(baked, result)
    arm = baked.object("arm")
    assert arm.bone("lower").props["ik_mix"] == 0 and arm.bone("flap").props["physics_mix"] == 0
    assert baked.object("bob").props["physics_mix"] == 0
    plain = SceneEvaluator(baked).evaluate_poses(frames)
    for a, b in zip(rigged, plain, strict=True):
        for name in ("upper", "lower", "flap"):
            # 0.05 degree on each of up to three bones of lengths <= 1 moves a tail <= 2.7e-3
            np.testing.assert_allclose(b.bones[("arm", name)].tail, a.bones[("arm", name)].tail,
                                       atol=2.7e-3)
        np.testing.assert_allclose(b.world["bob"][:2, 2], a.world["bob"][:2, 2], atol=2e-3)
    # few keys: the smooth IK channels well under one per frame; the spring's oscillation
    # (a 17-frame period) needs more, but the whole bake stays under 60 % of the frames
    counts = {target: len(curve.keys) for target, curve in result.curves.items()}
    assert counts["arm/upper/rotation"] < 0.5 * len(frames), counts
    assert counts["arm/lower/rotation"] < 0.5 * len(frames), counts
    assert sum(counts.values()) < 0.6 * len(frames) * len(counts), counts
    # only what the rig moved is baked: the upper bone's location stays unkeyed
    assert "arm/upper/location.x" not in result.curves
    assert "arm/upper/rotation" in result.curves and "bob/location.x" in result.curves


def test_baking_part_of_the_range_keeps_the_ik_outside_it():
    doc = rig_doc()
    for obj in doc.objects:
        obj.physics = None
        for bone in obj.bones:
            bone.physics = None
    frames = np.arange(1, 49, 1.0)
    rigged = SceneEvaluator(doc).evaluate_poses(frames)
    result = bake_motion(doc, 10, 30, tolerance=1e-3, angle_tolerance=0.05)
    assert set(result.curves) == {"arm/upper/rotation", "arm/lower/rotation"}
    baked = doc.copy()
    apply_bake(baked, result)
    mix = baked.track_for("arm/lower/ik_mix").fcurve
    np.testing.assert_array_equal(mix.evaluate(np.array([5.0, 10.0, 30.5, 31.0, 40.0])),
                                  [1.0, 0.0, 0.0, 1.0, 1.0])
    plain = SceneEvaluator(baked).evaluate_poses(frames)
    for f, a, b in zip(frames, rigged, plain, strict=True):
        tail_a, tail_b = a.bones[("arm", "lower")].tail, b.bones[("arm", "lower")].tail
        # inside: the baked keys (0.05 degree on two bones); outside: the IK, exactly
        np.testing.assert_allclose(tail_b, tail_a, atol=2e-3 if 10 <= f <= 30 else 1e-9)
