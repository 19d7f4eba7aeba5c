"""The demo documents in assets/: they load, evaluate everywhere, and move as intended."""

import math
from pathlib import Path

import numpy as np
import pytest

from app.document import load
from app.scene import SceneEvaluator
from app.skinning import skin_vertices

ASSETS = Path(__file__).resolve().parents[2] / "assets"
DEMOS = ["ball", "lamp", "pendulum"]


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
    y = evaluator.evaluate_many(frames_of(doc, 0.5))["ball"][:, 1]
    speed = np.abs(np.diff(y))
    top = int(np.argmax(y[: 2 * int(contacts[0] - doc.frame_start)]))
    assert speed[top] < 0.25 * speed[2 * int(contacts[0] - doc.frame_start) - 1]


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
    # the arms are blended across joints by the automatic weights
    arms = doc.object("lamp_arms")
    assert (np.count_nonzero(np.asarray(arms.skin.weights) > 0.05, axis=1) >= 2).any()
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
