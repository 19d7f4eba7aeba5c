"""Scene evaluation of version-2 rigs: the anchor (pivot), IK constraints and physics, in
the one evaluation order (parents, then constraints, then children) every consumer uses."""

import math

import numpy as np
import pytest

from app.document import Document, dumps, loads
from app.scene import SceneEvaluator


def make_doc(objects, tracks=(), frame_end=48):
    return Document.from_dict({
        "format": "inbetween", "version": 2, "fps": 24, "frame_start": 1,
        "frame_end": frame_end, "objects": list(objects), "paths": [], "tracks": list(tracks)})


def key_track(target, *frame_values, interpolation="linear"):
    return {"target": target,
            "keys": [{"frame": f, "value": v, "interpolation": interpolation}
                     for f, v in frame_values]}


def hand_matrix(tx, ty, deg, sx, sy):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[c * sx, -s * sy, tx], [s * sx, c * sy, ty], [0.0, 0.0, 1.0]])


def translate(x, y):
    return np.array([[1.0, 0, x], [0, 1.0, y], [0, 0, 1.0]])


# -- anchor -------------------------------------------------------------------------------


def test_anchor_is_the_pivot_of_rotation_scale_and_squash():
    doc = make_doc([{"name": "box", "kind": "rectangle", "anchor": [0.5, -0.25],
                     "location.x": 2, "location.y": 1, "rotation": 30, "scale.x": 2,
                     "squash": 0.5}])
    m = SceneEvaluator(doc).evaluate(1).world["box"]
    expected = hand_matrix(2, 1, 30, 2 / 0.5, 0.5) @ translate(-0.5, 0.25)
    np.testing.assert_allclose(m, expected, atol=1e-12)
    # the anchor point sits on the location whatever the rotation / scale / squash
    np.testing.assert_allclose(m @ [0.5, -0.25, 1], [2, 1, 1], atol=1e-12)


def test_auto_stretch_stretches_about_the_anchor():
    doc = make_doc(
        [{"name": "ball", "kind": "circle", "anchor": [0, -0.5], "auto_stretch": 0.5}],
        [key_track("ball/location.x", (1, 0), (41, 12))])
    m = SceneEvaluator(doc).evaluate(20).world["ball"]
    np.testing.assert_allclose(m @ [0, -0.5, 1], [5.7, 0, 1], atol=1e-5)
    a = 1 + 0.5 * 0.3  # 0.3 units per frame along +x
    np.testing.assert_allclose(m[:2, :2], np.diag([a, 1 / a]), atol=1e-5)


def test_a_child_follows_its_anchored_parent():
    doc = make_doc([{"name": "p", "kind": "empty", "anchor": [1, 0], "rotation": 90},
                    {"name": "c", "kind": "circle", "parent": "p", "location.x": 1}])
    pose = SceneEvaluator(doc).evaluate(1)
    # the parent turns about (1, 0) of its own space: its origin goes to (0, -1)
    np.testing.assert_allclose(pose.world["c"][:2, 2], [0.0, 0.0], atol=1e-12)


# -- IK -----------------------------------------------------------------------------------


def arm_doc(ik, bones=None, goal=(1.2, 0.9), extra_tracks=(), armature=None, mix=None,
            extra_objects=()):
    bones = bones or [
        {"name": "upper", "head": [0, 0], "length": 1.0},
        {"name": "lower", "parent": "upper", "head": [1.0, 0], "length": 0.8},
        {"name": "hand", "parent": "lower", "head": [0.8, 0], "length": 0.3},
    ]
    for b in bones:
        if b["name"] == ik[0]:
            b["ik"] = ik[1]
            if mix is not None:
                b["ik_mix"] = mix
    arm = {"name": "arm", "kind": "armature", "bones": bones, **(armature or {})}
    goal_obj = {"name": "goal", "kind": "empty", "location.x": goal[0],
                "location.y": goal[1]}
    return make_doc([arm, goal_obj, *extra_objects], extra_tracks)


def _ik(chain, **fields):
    return {"target": {"object": "goal"}, "chain": chain, **fields}


def test_two_bone_ik_reaches_the_target_object_under_a_moved_armature():
    doc = arm_doc(("lower", _ik(2)), goal=(0.5, 2.0),
                  armature={"location.x": -0.3, "location.y": 0.7, "rotation": 25,
                            "scale.x": 1.3, "scale.y": 1.3})
    pose = SceneEvaluator(doc).evaluate(1)
    np.testing.assert_allclose(pose.bones[("arm", "lower")].tail, [0.5, 2.0], atol=1e-9)
    # the child of the chain's end rides along, at its own local angle (0)
    lower, hand = pose.bones[("arm", "lower")], pose.bones[("arm", "hand")]
    np.testing.assert_allclose(hand.head, lower.tail, atol=1e-12)
    np.testing.assert_allclose(hand.matrix[:2, :2], lower.matrix[:2, :2], atol=1e-12)


@pytest.mark.parametrize("bend", [1, -1])
def test_bend_sign_picks_the_elbow_side(bend):
    doc = arm_doc(("lower", _ik(2, bend=bend)), goal=(1.4, 0.0))
    pose = SceneEvaluator(doc).evaluate(1)
    upper, lower = pose.bones[("arm", "upper")], pose.bones[("arm", "lower")]
    turn = math.atan2(lower.matrix[1, 0], lower.matrix[0, 0]) - math.atan2(
        upper.matrix[1, 0], upper.matrix[0, 0])
    assert math.copysign(1, math.remainder(turn, 2 * math.pi)) == bend
    np.testing.assert_allclose(lower.tail, [1.4, 0.0], atol=1e-9)


def test_pole_object_decides_the_bend():
    doc = arm_doc(("lower", _ik(2, bend=1, pole={"object": "pole"})), goal=(1.4, 0.0),
                  extra_objects=[{"name": "pole", "kind": "empty", "location.x": 0.7,
                                  "location.y": 3}])
    pose = SceneEvaluator(doc).evaluate(1)
    assert pose.bones[("arm", "lower")].head[1] > 0.1  # elbow up, toward the pole


def test_ik_mix_blends_fk_and_ik_rotations():
    fk = SceneEvaluator(arm_doc(("lower", _ik(2)), mix=0.0)).evaluate(1)
    ik = SceneEvaluator(arm_doc(("lower", _ik(2)), mix=1.0)).evaluate(1)
    half = SceneEvaluator(arm_doc(("lower", _ik(2)), mix=0.5)).evaluate(1)
    np.testing.assert_allclose(fk.bones[("arm", "lower")].tail, [1.8, 0.0], atol=1e-12)

    def angle(pose, bone):
        m = pose.bones[("arm", bone)].matrix
        return math.atan2(m[1, 0], m[0, 0])

    for bone in ("upper", "lower"):
        assert angle(half, bone) == pytest.approx((angle(fk, bone) + angle(ik, bone)) / 2)


def test_fabrik_chain_reaches_and_unreachable_points_straight():
    bones = [{"name": f"b{i}", "parent": f"b{i - 1}" if i else None,
              "head": [0.6 if i else 0.0, 0], "length": 0.6, "rest_rotation": 20}
             for i in range(4)]
    near = SceneEvaluator(arm_doc(("b3", _ik(4)), bones=[dict(b) for b in bones],
                                  goal=(0.9, 1.2))).evaluate(1)
    assert np.linalg.norm(near.bones[("arm", "b3")].tail - [0.9, 1.2]) <= 1e-9 * 2.4
    far = SceneEvaluator(arm_doc(("b3", _ik(4)), bones=[dict(b) for b in bones],
                                 goal=(3.0, 4.0))).evaluate(1)
    for i in range(4):
        m = far.bones[("arm", f"b{i}")].matrix
        assert math.atan2(m[1, 0], m[0, 0]) == pytest.approx(math.atan2(4, 3), abs=1e-9)
    stretched = SceneEvaluator(arm_doc(("b3", _ik(4, stretch=True)),
                                       bones=[dict(b) for b in bones],
                                       goal=(3.0, 4.0))).evaluate(1)
    np.testing.assert_allclose(stretched.bones[("arm", "b3")].tail, [3.0, 4.0], atol=1e-9)


def test_one_bone_ik_aims_at_a_bone_target():
    bones = [{"name": "root", "head": [0, 0], "length": 1.0},
             {"name": "aim", "parent": "root", "head": [1.0, 0], "length": 0.5,
              "ik": {"target": {"bone": "marker"}, "chain": 1}},
             {"name": "marker", "parent": "root", "head": [1.0, 2.0], "length": 0.1}]
    doc = make_doc([{"name": "arm", "kind": "armature", "bones": bones}])
    pose = SceneEvaluator(doc).evaluate(1)
    m = pose.bones[("arm", "aim")].matrix
    assert math.atan2(m[1, 0], m[0, 0]) == pytest.approx(math.pi / 2, abs=1e-12)


def test_ik_follows_an_animated_target_at_every_frame():
    doc = arm_doc(("lower", _ik(2)), extra_tracks=[
        key_track("goal/location.x", (1, 0.3), (48, 1.6)),
        key_track("goal/location.y", (1, 1.2), (48, -0.4))])
    evaluator = SceneEvaluator(doc)
    frames = np.arange(1, 49, 0.5)
    goal = evaluator.evaluate_many(frames)["goal"]
    for f, g in zip(frames, goal, strict=True):
        np.testing.assert_allclose(evaluator.evaluate(f).bones[("arm", "lower")].tail, g,
                                   atol=1e-9)


# -- physics ------------------------------------------------------------------------------


PHYSICS = {"inertia": 1.0, "strength": 60.0, "damping": 0.9, "mass": 1.0, "gravity": 0.0,
           "wind": 0.0, "step": 120.0}


def physics_doc(**settings):
    hop = [(1, 0.0), (10, 0.0), (16, 3.0), (40, 3.0)]
    return make_doc(
        [{"name": "lead", "kind": "circle", "physics": None},
         {"name": "bob", "kind": "circle", "parent": "lead", "location.y": -1,
          "physics": {**PHYSICS, **settings}},
         {"name": "tail", "kind": "armature", "parent": "lead", "bones": [
             {"name": f"t{i}", "parent": f"t{i - 1}" if i else None,
              "head": [0.5 if i else 0.0, 0], "length": 0.5, "rest_rotation": -30 if i else 180,
              "physics": {**PHYSICS, **settings}} for i in range(3)]}],
        [key_track("lead/location.x", *hop, interpolation="bezier")], frame_end=72)


def _snapshot(pose):
    return (np.array([pose.world[n] for n in ("bob",)]),
            np.array([pose.bones[("tail", f"t{i}")].matrix for i in range(3)]))


def test_physics_lags_then_overshoots_the_keyed_motion():
    evaluator = SceneEvaluator(physics_doc())
    frames = np.arange(1, 73, 1.0)
    bob = evaluator.evaluate_many(frames)["bob"][:, 0]
    lead = evaluator.evaluate_many(frames)["lead"][:, 0]
    lag = bob - lead
    assert np.all(lag[:9] == 0.0)  # at rest until the lead moves
    assert lag[12] < -0.05  # behind while accelerating
    assert lag[17:30].max() > 0.05  # past the stop: overshoot
    assert abs(lag[-1]) < 0.02  # settles
    tips = [evaluator.evaluate(f).bones[("tail", "t2")].tail for f in (14, 20)]
    assert np.all(np.isfinite(tips))


def test_physics_is_independent_of_the_order_frames_are_evaluated_in():
    frames = np.arange(1, 73, 0.5)
    sequential = SceneEvaluator(physics_doc())
    expected = [_snapshot(sequential.evaluate(f)) for f in frames]
    shuffled = SceneEvaluator(physics_doc())
    order = np.random.default_rng(5).permutation(len(frames))
    got = {k: _snapshot(shuffled.evaluate(frames[k])) for k in order}
    backwards = SceneEvaluator(physics_doc())
    back = {k: _snapshot(backwards.evaluate(frames[k])) for k in reversed(range(len(frames)))}
    for k in range(len(frames)):
        for a, b, c in zip(expected[k], got[k], back[k], strict=True):
            np.testing.assert_array_equal(a, b)
            np.testing.assert_array_equal(a, c)
    # a batch (render of a range) equals the single frames
    batch = SceneEvaluator(physics_doc()).evaluate_poses(frames[100:120])
    for k, pose in enumerate(batch):
        for a, b in zip(expected[100 + k], _snapshot(pose), strict=True):
            np.testing.assert_array_equal(a, b)


def test_physics_mix_zero_is_the_driven_motion_and_edits_reset_the_cache():
    doc = physics_doc()
    evaluator = SceneEvaluator(doc)
    evaluator.evaluate(40)
    # an edit of the keys: the cache starts over and matches a fresh evaluator
    track = doc.track_for("lead/location.x")
    track.fcurve.keys[2].value = 5.0
    track.fcurve.update()
    evaluator.tracks_changed([doc.tracks.index(track)])
    fresh = SceneEvaluator(doc)
    for a, b in zip(_snapshot(evaluator.evaluate(30)), _snapshot(fresh.evaluate(30)),
                    strict=True):
        np.testing.assert_array_equal(a, b)
    for obj in doc.objects:
        obj.props["physics_mix"] = 0.0
        for bone in obj.bones:
            bone.props["physics_mix"] = 0.0
    evaluator.rebuild()
    pose = evaluator.evaluate(14)
    np.testing.assert_allclose(pose.world["bob"][:2, 2], pose.world["lead"][:2, 2] + [0, -1],
                               atol=1e-12)


def test_gravity_droops_a_physics_bone_and_the_document_round_trips():
    doc = physics_doc(gravity=9.8, strength=40.0)
    text = dumps(doc)
    again = loads(text, "rig.json")
    a = SceneEvaluator(doc).evaluate(70).bones[("tail", "t0")].matrix
    b = SceneEvaluator(again).evaluate(70).bones[("tail", "t0")].matrix
    np.testing.assert_array_equal(a, b)
    # pointing -x at rest (rest_rotation 180): gravity turns the tip down
    assert a[1, 0] < -0.05


def test_ik_reaches_under_a_non_uniformly_scaled_parent():
    """A squeezed parent bone (scale.y 0.7) skews what a local turn does; the chain still
    lands on the target (the solve repeats from the pose it reached)."""
    bones = [{"name": "base", "head": [0, 0], "length": 1.0, "scale.y": 0.7},
             {"name": "upper", "parent": "base", "head": [0.5, 0.3], "length": 1.0,
              "rest_rotation": 80},
             {"name": "lower", "parent": "upper", "head": [1.0, 0], "length": 0.8}]
    doc = arm_doc(("lower", _ik(2, bend=-1)), bones=bones, goal=(1.3, 1.1),
                  armature={"scale.x": 1.4, "scale.y": 0.8, "rotation": 10})
    pose = SceneEvaluator(doc).evaluate(1)
    np.testing.assert_allclose(pose.bones[("arm", "lower")].tail, [1.3, 1.1], atol=1e-9)


def test_a_frame_poses_the_same_alone_or_in_a_batch():
    """Renders, exports and the physics cache evaluate frames in batches of any size:
    each frame's IK pose (here with a chain bone scaled non-uniformly, which repeats the
    solve) is exactly what it is alone."""
    bones = [{"name": "upper", "head": [0, 0], "length": 1.0},
             {"name": "lower", "parent": "upper", "head": [1.0, 0], "length": 0.8}]
    doc = arm_doc(("lower", _ik(2)), bones=bones, extra_tracks=[
        key_track("arm/upper/scale.y", (1, 1.0), (48, 0.8)),
        key_track("goal/location.x", (1, 0.4), (48, 1.2)),
        key_track("goal/location.y", (1, 1.0), (48, -0.2))])
    evaluator = SceneEvaluator(doc)
    frames = np.arange(1, 49, 0.75)
    batch = evaluator.evaluate_poses(frames)
    for f, pose in zip(frames, batch, strict=True):
        alone = evaluator.evaluate(f)
        for b in ("upper", "lower"):
            np.testing.assert_array_equal(pose.bones[("arm", b)].matrix,
                                          alone.bones[("arm", b)].matrix)
        # the repeated solve lands on a reachable target
        np.testing.assert_allclose(pose.bones[("arm", "lower")].tail,
                                   pose.world["goal"][:2, 2], atol=1e-9)
