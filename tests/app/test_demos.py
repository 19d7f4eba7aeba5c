"""The demo documents in assets/: they load, evaluate everywhere, and move as intended."""

import math
from pathlib import Path

import numpy as np
import pytest

from app.document import load
from app.scene import SceneEvaluator
from app.skinning import skin_vertices

ASSETS = Path(__file__).resolve().parents[2] / "assets"
DEMOS = ["ball", "lamp", "pendulum", "tail"]


def frames_of(doc, step=1.0):
    return np.arange(doc.frame_start, doc.frame_end + 0.5 * step, step)


def mesh_world_vertices(obj, pose):
    vertices = np.asarray(obj.vertices)
    if obj.skin is not None:
        return skin_vertices(vertices, obj.skin.joints, obj.skin.weights,
                             pose.skin_matrices[obj.name])
    m = pose.world[obj.name]
    return vertices @ m[:2, :2].T + m[:2, 2]


@pytest.mark.parametrize("name", DEMOS)
def test_demo_loads_and_evaluates_finite_everywhere(name):
    doc = load(ASSETS / f"{name}.json")
    evaluator = SceneEvaluator(doc)
    assert doc.tracks, "a demo is animated"
    for frame in frames_of(doc, 0.5):
        pose = evaluator.evaluate(frame)
        assert all(math.isfinite(v) for v in pose.values.values())
        for matrix in pose.world.values():
            assert np.isfinite(matrix).all()
            assert abs(np.linalg.det(matrix[:2, :2])) > 1e-6  # nothing collapses
        for bone in pose.bones.values():
            assert np.isfinite(bone.matrix).all()
        for matrices in pose.skin_matrices.values():
            assert np.isfinite(matrices).all()
        assert all(0.0 <= o <= 1.0 for o in pose.opacity.values())


def test_lamp_asset_is_what_its_generator_writes():
    import make_lamp_demo

    assert (ASSETS / "lamp.json").read_text() == make_lamp_demo.lamp_text(), (
        "assets/lamp.json is stale: run python tests/app/make_lamp_demo.py"
    )


# -- ball -----------------------------------------------------------------------


def _ball_bottom(doc, pose):
    """Lowest point of the (squashed, stretched) ball outline at this pose."""
    ball = doc.object("ball")
    angles = np.linspace(0, 2 * math.pi, 720, endpoint=False)
    outline = ball.radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    m = pose.world["ball"]
    return (outline @ m[:2, :2].T + m[:2, 2])[:, 1].min()


def test_ball_bounces_on_the_floor_with_squash():
    doc = load(ASSETS / "ball.json")
    evaluator = SceneEvaluator(doc)
    floor = doc.object("floor")
    floor_top = floor.props["location.y"] + floor.height / 2
    squash = doc.track_for("ball_rig/squash").fcurve
    contacts = [k.frame for k in squash.keys if k.value < 1.0]
    assert len(contacts) >= 3
    for frame in frames_of(doc, 0.25):
        # never sinks into the floor (a hair of tolerance for the stretch)
        assert _ball_bottom(doc, evaluator.evaluate(frame)) > floor_top - 0.03
    for frame in contacts:
        pose = evaluator.evaluate(frame)
        assert _ball_bottom(doc, pose) == pytest.approx(floor_top, abs=0.03)
        m = pose.world["ball"]
        # squashed: wider than tall at the contact
        assert np.linalg.norm(m[:2, 0]) > np.linalg.norm(m[:2, 1]) * 1.05
    # slow in / slow out at the top of each arc: the fall starts slower than it ends
    # (measured on the rig, the contact point, which the squash does not move)
    fall = np.arange(doc.frame_start, contacts[0] + 0.25, 0.5)
    y = evaluator.evaluate_many(fall)["ball_rig"][:, 1]
    speed = np.abs(np.diff(y))
    top = int(np.argmax(y))
    assert top == 0 and speed[top] < 0.25 * speed.max()


def _axes(matrix):
    """Major axis angle (degrees, modulo 180, in -90..90) and the major / minor ratio of a
    world matrix's linear part: how a round shape under it is stretched."""
    u, s, _ = np.linalg.svd(matrix[:2, :2])
    angle = math.degrees(math.atan2(u[1, 0], u[0, 0]))
    return (angle + 90.0) % 180.0 - 90.0, s[0] / s[1]


def _axis_gap(a, b):
    """Angle between two undirected axes, degrees (0..90)."""
    return abs((a - b + 90.0) % 180.0 - 90.0)


def test_ball_contact_squash_is_level_with_the_floor():
    """At each contact the pancake lies flat on the floor: the squash and the auto
    stretch (along the sliding contact point's motion) share the floor's axes."""
    doc = load(ASSETS / "ball.json")
    evaluator = SceneEvaluator(doc)
    squash = doc.track_for("ball_rig/squash").fcurve
    contacts = [k.frame for k in squash.keys if k.value < 1.0]
    for frame in contacts:
        tilt, ratio = _axes(evaluator.evaluate(frame).world["ball"])
        assert ratio > 1.1, frame                     # visibly squashed...
        assert abs(tilt) < 0.5, (frame, tilt)         # ...and level


def _airborne(doc, evaluator, frames):
    """Frames whose whole auto-stretch velocity window (±half a frame) has the ball's
    rig, its contact point, above the floor."""
    from app.scene import VELOCITY_HALF_STEP

    floor_top = doc.object("floor").props["location.y"] + doc.object("floor").height / 2
    offsets = np.linspace(-VELOCITY_HALF_STEP, VELOCITY_HALF_STEP, 9)
    rig = evaluator.evaluate_many((frames[:, None] + offsets).ravel())["ball_rig"]
    return (rig[:, 1].reshape(len(frames), -1) > floor_top + 1e-9).all(axis=1)


def test_ball_squash_channel_rests_while_the_ball_is_in_the_air():
    """The squash key only acts on the floor; in the air the auto stretch alone shapes
    the ball, so the two never fight over its axes."""
    doc = load(ASSETS / "ball.json")
    evaluator = SceneEvaluator(doc)
    frames = frames_of(doc, 0.25)
    airborne = _airborne(doc, evaluator, frames)
    assert airborne.mean() > 0.6
    squash = doc.track_for("ball_rig/squash").fcurve.evaluate(frames)
    np.testing.assert_allclose(squash[airborne], 1.0, atol=1e-9)


def test_ball_stretches_along_its_direction_of_travel_off_the_floor():
    doc = load(ASSETS / "ball.json")
    evaluator = SceneEvaluator(doc)
    frames = frames_of(doc, 0.25)
    airborne = _airborne(doc, evaluator, frames)
    h = 1e-3
    world = evaluator.world_many(frames)["ball"]
    centre = {d: evaluator.evaluate_many(frames + d)["ball"] for d in (-h, h)}
    velocity = (centre[h] - centre[-h]) / (2 * h)
    checked = 0
    for k in np.flatnonzero(airborne):
        axis, ratio = _axes(world[k])
        if ratio < 1.02:
            continue  # round to the eye (the top of an arc): no axis to judge
        travel = math.degrees(math.atan2(velocity[k, 1], velocity[k, 0]))
        assert _axis_gap(axis, travel) < 4.0, (frames[k], axis, travel)
        checked += 1
    assert checked > 0.5 * len(frames)


def test_ball_travels_an_arc_across_the_frame():
    doc = load(ASSETS / "ball.json")
    positions = SceneEvaluator(doc).evaluate_many(frames_of(doc))["ball"]
    x = positions[:, 0]
    assert (np.diff(x) >= -1e-9).all() and x[-1] - x[0] > 8  # moves left to right
    half_width = doc.camera.height * 16 / 9 / 2
    assert (np.abs(x - doc.camera.center[0]) < half_width).all()  # stays in a 16:9 frame


# -- lamp ------------------------------------------------------------------------------


def test_lamp_skin_is_normalised_and_hops():
    doc = load(ASSETS / "lamp.json")
    evaluator = SceneEvaluator(doc)
    meshes = [o for o in doc.objects if o.kind == "mesh"]
    assert meshes and all(o.skin is not None for o in meshes)
    for obj in meshes:
        np.testing.assert_allclose(np.sum(obj.skin.weights, axis=1), 1.0, atol=1e-6)
    # the rods are metal: every vertex rides one bone rigidly, so they never bend
    arms = doc.object("lamp_arms")
    np.testing.assert_array_equal(np.asarray(arms.skin.weights)[:, 0], 1.0)
    floor_top = doc.object("floor").props["location.y"] + doc.object("floor").height / 2
    base = doc.object("lamp_base")
    lowest = []
    for frame in frames_of(doc, 0.5):
        pose = evaluator.evaluate(frame)
        lowest.append(mesh_world_vertices(base, pose)[:, 1].min())
    lowest = np.array(lowest)
    # the base rests on the floor before and after the hop, never sinks, leaves it in between
    assert (lowest > floor_top - 0.05).all()
    assert abs(lowest[0] - floor_top) < 1e-6 and abs(lowest[-1] - floor_top) < 0.05
    assert lowest.max() > floor_top + 1.5


# -- pendulum -----------------------------------------------------------------------------


def test_pendulum_loops_seamlessly():
    doc = load(ASSETS / "pendulum.json")
    evaluator = SceneEvaluator(doc)
    assert all(t.fcurve.cycles for t in doc.tracks)
    first = evaluator.evaluate(doc.frame_start)
    after_last = evaluator.evaluate(doc.frame_end + 1)
    for name in first.world:
        np.testing.assert_allclose(after_last.world[name], first.world[name], atol=1e-9)
    # it really swings: the bob goes from one side to the other
    x = evaluator.evaluate_many(frames_of(doc))["bob"][:, 0]
    assert x.min() < -2 and x.max() > 2


def test_pendulum_bob_keeps_its_shape_through_the_swing():
    """A rigid weight on a rod: it swings without stretching, and stays on the rod's end."""
    doc = load(ASSETS / "pendulum.json")
    worlds = SceneEvaluator(doc).world_many(frames_of(doc, 0.25))
    stretch = np.linalg.svd(worlds["bob"][:, :2, :2], compute_uv=False)
    np.testing.assert_allclose(stretch, 1.0, atol=1e-9)
    reach = np.hypot(*(worlds["bob"][:, :2, 2] - worlds["pivot"][:, :2, 2]).T)
    rod = doc.object("rod")
    np.testing.assert_allclose(reach, rod.height, atol=1e-9)
