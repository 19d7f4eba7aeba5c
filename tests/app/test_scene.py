"""Scene evaluation: transforms, hierarchy, squash & stretch, follow-path, bones, skins."""

import math

import numpy as np
import pytest

from app.document import Document
from app.scene import SceneEvaluator, decompose, stretch_matrices, trs_matrices


def make_doc(objects, tracks=(), paths=()):
    return Document.from_dict(
        {
            "format": "inbetween",
            "version": 1,
            "fps": 24,
            "frame_start": 1,
            "frame_end": 48,
            "objects": list(objects),
            "paths": list(paths),
            "tracks": list(tracks),
        }
    )


def linear_track(target, *frame_values):
    return {
        "target": target,
        "keys": [{"frame": f, "value": v, "interpolation": "linear"} for f, v in frame_values],
    }


def bezier_track(target, *frame_values):
    """Keys with the default (auto-clamped bezier) interpolation."""
    return {"target": target, "keys": [{"frame": f, "value": v} for f, v in frame_values]}


def hand_trs(tx, ty, deg, sx, sy):
    """T · R · S written out entry by entry (independent of trs_matrices)."""
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[c * sx, -s * sy, tx], [s * sx, c * sy, ty], [0.0, 0.0, 1.0]])


# -- matrices -----------------------------------------------------------------


def test_trs_matches_product_of_elementary_matrices():
    t = np.array([[1, 0, 2.0], [0, 1, -3.0], [0, 0, 1]])
    r = np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]])  # 90 degrees CCW
    s = np.diag([2.0, 0.5, 1.0])
    np.testing.assert_allclose(trs_matrices(2, -3, 90, 2, 0.5), t @ r @ s, atol=1e-15)


def test_decompose_round_trip():
    m = hand_trs(1.5, -2.0, 33.0, 1.2, 0.7)
    location, rotation, scale = decompose(m)
    np.testing.assert_allclose(location, (1.5, -2.0))
    assert rotation == pytest.approx(33.0)
    np.testing.assert_allclose(scale, (1.2, 0.7))
    # a mirror shows as a negative scale.y
    _, _, (sx, sy) = decompose(hand_trs(0, 0, 10, 2.0, -3.0))
    assert sx == pytest.approx(2.0) and sy == pytest.approx(-3.0)


def test_stretch_matrix_keeps_area_and_stretches_along_direction():
    d = np.array([[math.cos(0.7), math.sin(0.7)]])
    q = stretch_matrices(d, np.array([1.6]))[0]
    assert np.linalg.det(q) == pytest.approx(1.0)
    np.testing.assert_allclose(q @ d[0], 1.6 * d[0])
    n = np.array([-d[0, 1], d[0, 0]])
    np.testing.assert_allclose(q @ n, n / 1.6)


# -- objects --------------------------------------------------------------------


def test_static_object_world_matrix():
    doc = make_doc(
        [
            {"name": "box", "kind": "rectangle", "location.x": 2, "location.y": -1,
             "rotation": 30, "scale.x": 2, "scale.y": 3}
        ]
    )
    pose = SceneEvaluator(doc).evaluate(5)
    np.testing.assert_allclose(pose.world["box"], hand_trs(2, -1, 30, 2, 3), atol=1e-14)
    assert pose.values["box/rotation"] == 30.0
    assert pose.values["box/opacity"] == 1.0  # default
    assert pose.frame == 5.0


def test_known_keys_give_the_expected_world_matrix():
    doc = make_doc(
        [{"name": "ball", "kind": "circle"}],
        tracks=[
            bezier_track("ball/location.x", (1, -4), (11, 6)),
            linear_track("ball/location.y", (1, 0), (11, 5)),
            linear_track("ball/rotation", (1, 0), (11, 90)),
            linear_track("ball/scale.x", (1, 1), (11, 3)),
        ],
    )
    evaluator = SceneEvaluator(doc)
    # at the keys every curve passes through its key values
    start, end = evaluator.evaluate(1).world["ball"], evaluator.evaluate(11).world["ball"]
    np.testing.assert_allclose(start, hand_trs(-4, 0, 0, 1, 1), atol=1e-12)
    np.testing.assert_allclose(end, hand_trs(6, 5, 90, 3, 1), atol=1e-12)
    # halfway, the linear tracks are halfway; the bezier x is symmetric: halfway too
    pose = evaluator.evaluate(6)
    np.testing.assert_allclose(pose.world["ball"], hand_trs(1, 2.5, 45, 2, 1), atol=1e-9)
    assert pose.values["ball/location.y"] == pytest.approx(2.5)


def test_hierarchy_composes_parent_times_child():
    doc = make_doc(
        [
            # child listed before its parent: evaluation still goes parents first
            {"name": "hand", "kind": "circle", "parent": "arm", "location.x": 1, "rotation": 10},
            {"name": "arm", "kind": "empty", "parent": "body", "location.x": 2, "rotation": 90,
             "scale.x": 2},
            {"name": "body", "kind": "empty", "location.y": 3},
        ]
    )
    pose = SceneEvaluator(doc).evaluate(1)
    body = hand_trs(0, 3, 0, 1, 1)
    arm = body @ hand_trs(2, 0, 90, 2, 1)
    hand = arm @ hand_trs(1, 0, 10, 1, 1)
    np.testing.assert_allclose(pose.world["arm"], arm, atol=1e-14)
    np.testing.assert_allclose(pose.world["hand"], hand, atol=1e-14)
    # the hand's origin by hand: body (0,3) + arm (2,0) + R90·S(2,1)·(1,0) = (2, 5)
    np.testing.assert_allclose(pose.world["hand"][:2, 2], [2.0, 5.0], atol=1e-14)


def test_opacity_multiplies_down_the_hierarchy():
    doc = make_doc(
        [
            {"name": "a", "kind": "empty", "opacity": 0.5},
            {"name": "b", "kind": "circle", "parent": "a", "opacity": 0.4},
            {"name": "c", "kind": "circle", "parent": "b"},
        ]
    )
    pose = SceneEvaluator(doc).evaluate(1)
    assert pose.opacity == pytest.approx({"a": 0.5, "b": 0.2, "c": 0.2})


@pytest.mark.parametrize("squash", [0.25, 0.6, 1.0, 1.7, 3.0])
def test_squash_keeps_area_and_scales_local_y(squash):
    doc = make_doc(
        [{"name": "ball", "kind": "circle", "rotation": 25, "scale.x": 1.5, "scale.y": 0.8,
          "squash": squash}]
    )
    m = SceneEvaluator(doc).evaluate(1).world["ball"]
    assert np.linalg.det(m[:2, :2]) == pytest.approx(1.5 * 0.8)
    assert np.linalg.norm(m[:2, 1]) == pytest.approx(0.8 * squash)  # local y by s
    assert np.linalg.norm(m[:2, 0]) == pytest.approx(1.5 / squash)  # local x by 1/s


def test_children_inherit_the_parent_squash():
    doc = make_doc(
        [
            {"name": "rig", "kind": "empty", "squash": 0.5},
            {"name": "ball", "kind": "circle", "parent": "rig", "location.y": 1},
        ]
    )
    m = SceneEvaluator(doc).evaluate(1).world["ball"]
    # the ball sits on the squash pivot: its centre comes down to 0.5
    np.testing.assert_allclose(m, np.diag([2.0, 0.5, 1.0]) @ hand_trs(0, 1, 0, 1, 1))


def test_auto_stretch_along_the_velocity_keeps_area():
    k = 0.5
    doc = make_doc(
        [{"name": "ball", "kind": "circle", "auto_stretch": k, "scale.x": 1.2}],
        tracks=[
            # 0.3 units per frame along x, 0.4 along y: speed 0.5 along (0.6, 0.8)
            linear_track("ball/location.x", (0, 0), (100, 30)),
            linear_track("ball/location.y", (0, 0), (100, 40)),
        ],
    )
    m = SceneEvaluator(doc).evaluate(50).world["ball"]
    np.testing.assert_allclose(m[:2, 2], [15.0, 20.0], atol=1e-12)
    a = 1 + k * 0.5
    d = np.array([0.6, 0.8])
    n = np.array([-0.8, 0.6])
    expected = (a * np.outer(d, d) + np.outer(n, n) / a) @ np.diag([1.2, 1.0])
    # f-curves evaluate in float32 as Blender does, so the sampled velocity carries ~1e-6 error
    np.testing.assert_allclose(m[:2, :2], expected, atol=1e-5)
    assert np.linalg.det(m[:2, :2]) == pytest.approx(1.2)


def test_auto_stretch_at_rest_is_no_stretch():
    doc = make_doc(
        [{"name": "ball", "kind": "circle", "auto_stretch": 2.0, "rotation": 40}],
        tracks=[linear_track("ball/location.x", (1, 0), (10, 5))],
    )
    m = SceneEvaluator(doc).evaluate(30).world["ball"]  # after the last key: still
    np.testing.assert_allclose(m, hand_trs(5, 0, 40, 1, 1), atol=1e-12)


# -- follow path ------------------------------------------------------------------

ARC = {
    "name": "arc",
    "kind": "bezier",
    "points": [[-4, 0], [-3, 4], [3, 4], [4, 0], [5, -3], [8, -2], [9, 1]],
}


def test_follow_path_constant_speed_and_orientation():
    doc = make_doc(
        [{"name": "bird", "kind": "polygon", "points": [[0, 0], [1, 0], [0, 1]],
          "follow_path": {"path": "arc", "orient": True}, "rotation": 15}],
        tracks=[linear_track("bird/path_offset", (0, 0), (40, 1))],
        paths=[ARC],
    )
    evaluator = SceneEvaluator(doc)
    frames = np.arange(0, 41)
    positions = evaluator.evaluate_many(frames)["bird"]
    np.testing.assert_allclose(positions[0], [-4, 0], atol=1e-9)
    np.testing.assert_allclose(positions[-1], [9, 1], atol=1e-9)
    # equal offset steps → equal distances along the curve; chords of a short
    # step approximate them, so compare each step's chord with the mean one
    fine = evaluator.evaluate_many(np.linspace(0, 40, 801))["bird"]
    chords = np.linalg.norm(np.diff(fine, axis=0), axis=1)
    assert chords.std() / chords.mean() < 2e-3
    # total length by chords ≈ the path's arc length
    assert chords.sum() == pytest.approx(doc.paths[0].to_path2d().length, rel=1e-4)
    # orientation: local x along the direction of travel, plus the static rotation
    for frame in (3, 17, 29):
        m = evaluator.evaluate(frame).world["bird"]
        travel = fine[frame * 20 + 1] - fine[frame * 20 - 1]
        heading = math.degrees(math.atan2(travel[1], travel[0]))
        _, rotation, _ = decompose(m)
        assert (rotation - heading - 15 + 180) % 360 - 180 == pytest.approx(0, abs=0.2)


def test_follow_path_clamps_open_and_wraps_closed():
    closed = {"name": "loop", "kind": "catmull_rom", "points": [[0, 0], [4, 0], [4, 4], [0, 4]],
              "closed": True}
    doc = make_doc(
        [
            {"name": "a", "kind": "circle", "follow_path": {"path": "arc"}, "path_offset": 1.5},
            {"name": "b", "kind": "circle", "follow_path": {"path": "arc"}, "path_offset": -0.5},
            {"name": "c", "kind": "circle", "follow_path": {"path": "loop"}, "path_offset": 1.25},
            {"name": "d", "kind": "circle", "follow_path": {"path": "loop"}, "path_offset": 0.25},
        ],
        paths=[ARC, closed],
    )
    pose = SceneEvaluator(doc).evaluate(1)
    np.testing.assert_allclose(pose.world["a"][:2, 2], [9, 1], atol=1e-9)
    np.testing.assert_allclose(pose.world["b"][:2, 2], [-4, 0], atol=1e-9)
    np.testing.assert_allclose(pose.world["c"][:2, 2], pose.world["d"][:2, 2], atol=1e-9)


def test_follow_path_with_a_parent_uses_the_parent_space():
    doc = make_doc(
        [
            {"name": "stage", "kind": "empty", "location.x": 10, "rotation": 90},
            {"name": "bird", "kind": "circle", "parent": "stage",
             "follow_path": {"path": "arc"}, "path_offset": 0.0},
        ],
        paths=[ARC],
    )
    m = SceneEvaluator(doc).evaluate(1).world["bird"]
    # path start (-4, 0) rotated by 90 degrees → (0, -4), then moved by (10, 0)
    np.testing.assert_allclose(m[:2, 2], [10, -4], atol=1e-9)


# -- bones and skins ------------------------------------------------------------------

ARMATURE = {
    "name": "rig",
    "kind": "armature",
    "location.x": 1,
    "location.y": 2,
    "rotation": 90,
    "bones": [
        {"name": "root", "head": [0, 0], "length": 2, "rest_rotation": 0, "rotation": 30},
        {"name": "tip", "parent": "root", "head": [2, 0], "length": 1, "rest_rotation": 45,
         "rotation": -45, "scale.x": 2},
    ],
}


def test_forward_kinematics_against_hand_computation():
    pose = SceneEvaluator(make_doc([ARMATURE])).evaluate(1)
    root = pose.bones[("rig", "root")]
    tip = pose.bones[("rig", "tip")]
    # root: at the armature origin (1, 2), pointing at 90 + 30 = 120 degrees, length 2
    np.testing.assert_allclose(root.head, [1, 2], atol=1e-12)
    a = math.radians(120)
    root_tail = np.array([1 + 2 * math.cos(a), 2 + 2 * math.sin(a)])
    np.testing.assert_allclose(root.tail, root_tail, atol=1e-12)
    # tip: starts at the root's tail, rotation 45 - 45 = 0 relative → also at 120 degrees,
    # its own scale.x 2 doubles its length 1
    np.testing.assert_allclose(tip.head, root_tail, atol=1e-12)
    np.testing.assert_allclose(
        tip.tail, root_tail + 2 * np.array([math.cos(a), math.sin(a)]), atol=1e-12
    )
    np.testing.assert_allclose(tip.matrix[:2, 2], tip.head)


def test_skin_matrices_map_rest_vertices_to_the_posed_bones():
    mesh = {
        "name": "skin",
        "kind": "mesh",
        # the tip's rest head and rest tail (it rests at 45 degrees)
        "vertices": [[0, 0], [2, 0], [2 + math.sqrt(0.5), math.sqrt(0.5)]],
        "triangles": [[0, 1, 2]],
        "skin": {"armature": "rig", "joints": [[0, 0, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0]],
                 "weights": [[1, 0, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0]]},
    }
    evaluator = SceneEvaluator(make_doc([ARMATURE, mesh]))
    pose = evaluator.evaluate(1)
    matrices = pose.skin_matrices["skin"]
    assert matrices.shape == (2, 3, 3)
    tip = pose.bones[("rig", "tip")]
    # rest vertices at the tip bone's rest head and tail land on its posed head and tail
    np.testing.assert_allclose(matrices[1] @ [2, 0, 1], [*tip.head, 1], atol=1e-12)
    rest_tail = [2 + math.sqrt(0.5), math.sqrt(0.5)]
    np.testing.assert_allclose(matrices[1] @ [*rest_tail, 1], [*tip.tail, 1], atol=1e-12)
    np.testing.assert_allclose(evaluator.rest_segments("rig")[1], [[2, 0], rest_tail], atol=1e-12)


def test_skin_matrices_at_rest_are_the_armature_transform():
    rest = {**ARMATURE, "bones": [
        {"name": "root", "head": [0.5, 0], "length": 2, "rest_rotation": 20},
        {"name": "tip", "parent": "root", "head": [2, 0], "length": 1, "rest_rotation": 45},
    ]}
    mesh = {"name": "m", "kind": "mesh", "vertices": [[0, 0], [1, 0], [0, 1]],
            "triangles": [[0, 1, 2]],
            "skin": {"armature": "rig", "joints": [[0, 1, 0, 0]] * 3,
                     "weights": [[0.5, 0.5, 0, 0]] * 3}}
    pose = SceneEvaluator(make_doc([rest, mesh])).evaluate(1)
    armature_world = hand_trs(1, 2, 90, 1, 1)
    for m in pose.skin_matrices["m"]:
        np.testing.assert_allclose(m, armature_world, atol=1e-12)


def test_bone_tracks_animate_rotation():
    doc = make_doc(
        [ARMATURE], tracks=[linear_track("rig/root/rotation", (1, 0), (11, 60))]
    )
    pose = SceneEvaluator(doc).evaluate(6)
    assert pose.values["rig/root/rotation"] == pytest.approx(30)
    a = math.radians(90 + 30)
    np.testing.assert_allclose(
        pose.bones[("rig", "root")].tail, [1 + 2 * math.cos(a), 2 + 2 * math.sin(a)], atol=1e-9
    )


# -- batches and edits -------------------------------------------------------------------


def test_evaluate_many_matches_evaluate():
    doc = make_doc(
        [
            {"name": "p", "kind": "empty", "auto_stretch": 0.3},
            {"name": "c", "kind": "circle", "parent": "p", "location.x": 1, "auto_stretch": 0.2},
        ],
        tracks=[
            bezier_track("p/location.x", (1, 0), (20, 5)),
            bezier_track("p/rotation", (1, 0), (20, 180)),
        ],
    )
    evaluator = SceneEvaluator(doc)
    frames = np.array([1.0, 4.5, 10.0, 19.0, 25.0])
    many = evaluator.world_many(frames)
    positions = evaluator.evaluate_many(frames)
    for i, frame in enumerate(frames):
        pose = evaluator.evaluate(frame)
        for name in ("p", "c"):
            np.testing.assert_allclose(many[name][i], pose.world[name], atol=1e-12)
            np.testing.assert_allclose(positions[name][i], pose.world[name][:2, 2], atol=1e-12)
    assert evaluator.is_moving("c") and evaluator.is_moving("p")


def test_rebuild_sees_document_edits():
    doc = make_doc([{"name": "ball", "kind": "circle", "location.x": 1}])
    evaluator = SceneEvaluator(doc)
    assert not evaluator.is_moving("ball")
    doc.objects[0].props["location.x"] = 4.0
    evaluator.rebuild()
    assert evaluator.evaluate(1).world["ball"][0, 2] == 4.0


def test_every_target_has_a_value():
    doc = make_doc([ARMATURE, {"name": "b", "kind": "circle"}])
    pose = SceneEvaluator(doc).evaluate(1)
    assert set(pose.values) == set(doc.animatable_targets())


def test_poses_of_a_batch_equal_poses_one_frame_at_a_time():
    from pathlib import Path

    from app.document import load

    assets = Path(__file__).resolve().parents[2] / "assets"
    for demo in ("ball", "lamp"):
        evaluator = SceneEvaluator(load(assets / f"{demo}.json"))
        frames = [1.0, 7.5, 30.0, 71.0]
        for pose, frame in zip(evaluator.evaluate_poses(frames), frames, strict=True):
            single = evaluator.evaluate(frame)
            assert pose.frame == frame and pose.values == single.values
            for name, m in single.world.items():
                np.testing.assert_array_equal(pose.world[name], m)
            for key, bone in single.bones.items():
                np.testing.assert_array_equal(pose.bones[key].matrix, bone.matrix)
            for mesh, mats in single.skin_matrices.items():
                np.testing.assert_array_equal(pose.skin_matrices[mesh], mats)
