"""The rig demos: the lamp's IK arm keeps its base planted, the critter's tail is physics
alone, and a render of part of a range equals the same frames of a whole render."""

import math
from pathlib import Path

import numpy as np
import pytest

from app.document import load
from app.scene import SceneEvaluator

ASSETS = Path(__file__).resolve().parents[2] / "assets"


def test_tail_asset_is_what_its_generator_writes():
    import make_tail_demo

    assert (ASSETS / "tail.json").read_text() == make_tail_demo.tail_text(), (
        "assets/tail.json is stale: run python tests/app/make_tail_demo.py")


def _tip_turn(evaluator, poses):
    """The tail tip's direction relative to its rest direction, in the armature's space."""
    rest = evaluator.rest_matrices("tail")[-1]
    rest_angle = math.atan2(rest[1, 0], rest[0, 0])
    out = []
    for pose in poses:
        m = np.linalg.solve(pose.world["tail"], pose.bones[("tail", "tail4")].matrix)
        out.append(math.degrees(math.remainder(math.atan2(m[1, 0], m[0, 0]) - rest_angle,
                                               2 * math.pi)))
    return np.array(out)


def test_the_tail_is_moved_by_physics_alone_and_settles():
    doc = load(ASSETS / "tail.json")
    assert not [t for t in doc.tracks if t.target.startswith("tail/")]  # nothing keyed on it
    assert all(b.physics is not None for b in doc.object("tail").bones)
    evaluator = SceneEvaluator(doc)
    frames = np.arange(doc.frame_start, doc.frame_end + 1)
    turn = _tip_turn(evaluator, evaluator.evaluate_poses(frames))
    first_takeoff = 6
    swing = np.abs(turn[first_takeoff:first_takeoff + 10]).max()
    assert swing > 45.0  # whips in the air
    assert np.abs(turn[: first_takeoff - 1]).max() < 0.1 * swing  # resting: a little droop
    assert np.abs(turn[-5:]).max() < 5.0  # settled after the last landing


def test_the_body_squashes_about_its_bottom_on_the_floor():
    doc = load(ASSETS / "tail.json")
    evaluator = SceneEvaluator(doc)
    squash = doc.track_for("body/squash").fcurve
    contacts = [k.frame for k in squash.keys if k.value < 1.0]
    floor_top = doc.object("floor").props["location.y"] + doc.object("floor").height / 2
    radius = doc.object("body").radius
    angles = np.linspace(0, 2 * math.pi, 720, endpoint=False)
    outline = radius * np.stack([np.cos(angles), np.sin(angles), np.ones_like(angles) / radius],
                                axis=1)
    for frame in contacts:
        m = evaluator.evaluate(frame).world["body"]
        points = outline @ m.T
        assert points[:, 1].min() == pytest.approx(floor_top, abs=1e-9)  # the anchor holds
        width, height = np.ptp(points[:, 0]), np.ptp(points[:, 1])
        assert width > 1.2 * height  # squashed


def test_lamp_arm_reaches_its_ik_target_and_the_base_stays_planted():
    doc = load(ASSETS / "lamp.json")
    assert doc.object("lamp_rig").bone("upper_arm").ik is not None
    assert doc.track_for("lamp_rig/upper_arm/rotation") is None  # the IK poses the arm
    evaluator = SceneEvaluator(doc)
    frames = np.arange(doc.frame_start, doc.frame_end + 0.25, 0.5)
    control = evaluator.evaluate_many(frames)["lamp_ctrl"]
    ground = np.isclose(evaluator.evaluate_many(frames)["lamp_rig"][:, 1], -3.0, atol=1e-9)
    assert ground.sum() > 0.5 * len(frames)
    base = []
    for f, target in zip(frames, control, strict=True):
        pose = evaluator.evaluate(f)
        np.testing.assert_allclose(pose.bones[("lamp_rig", "upper_arm")].tail, target,
                                   atol=1e-9)
        base.append(pose.bones[("lamp_rig", "base")].matrix)
    base = np.array(base)
    # on the ground the base does not slide or tip while the arm crouches and reaches
    for k in np.flatnonzero(ground):
        if frames[k] < 23:  # before the hop: exactly where it started
            np.testing.assert_allclose(base[k][:2, 2], base[0][:2, 2], atol=1e-9)
        np.testing.assert_allclose(base[k][:2, 0], [1.0, 0.0], atol=1e-9)


@pytest.fixture
def _context_back(gl_ctx):
    from app.gl.context import make_current

    yield
    make_current(gl_ctx)


def test_render_of_part_of_a_range_equals_those_frames_of_a_whole_render(tmp_path,
                                                                         _context_back):
    """Physics integrates from frame_start whatever frames a job asks for: a farm job on
    frames 50-60 writes the same bytes as frames 50-60 of a render from the start."""
    from app.cli import main

    whole, part = tmp_path / "whole", tmp_path / "part"
    common = ["--size", "96x54"]
    assert main(["render", str(ASSETS / "tail.json"), "--out", str(whole), "--frames",
                 "1-60", *common]) == 0
    assert main(["render", str(ASSETS / "tail.json"), "--out", str(part), "--frames",
                 "50-60", *common]) == 0
    for frame in range(50, 61):
        name = f"frame_{frame:04d}.png"
        assert (part / name).read_bytes() == (whole / name).read_bytes(), name
