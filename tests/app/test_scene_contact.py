"""Squash against auto stretch at a contact (assets/ball.json): the keyed squash owns the
shape at the floor, the stretch comes back along the new direction of travel."""

import math
from pathlib import Path

import numpy as np

from app.document import load
from app.scene import SQUASH_FADE, VELOCITY_HALF_STEP, SceneEvaluator, squash_fade

BALL = Path(__file__).resolve().parents[2] / "assets" / "ball.json"


def _major_axis(matrix):
    """Angle (degrees, in -90..90) of the longest axis of a round shape under ``matrix``, and
    the major / minor ratio."""
    u, s, _ = np.linalg.svd(matrix[:2, :2])
    angle = math.degrees(math.atan2(u[1, 0], u[0, 0]))
    return (angle + 90.0) % 180.0 - 90.0, s[0] / s[1]


def _contacts(doc):
    squash = doc.track_for("ball_rig/squash").fcurve
    return squash, [k.frame for k in squash.keys if k.value < 1.0]


def test_the_contact_pancake_lies_flat_through_the_whole_squash():
    """Sampled every 1/20 frame across each contact: wherever the squash visibly flattens the
    ball (major / minor > 1.05), its long axis is level with the floor to 0.5 degree."""
    doc = load(BALL)
    evaluator = SceneEvaluator(doc)
    squash, contacts = _contacts(doc)
    checked = 0
    for contact in contacts:
        frames = np.arange(contact - 1.0, contact + 1.0001, 0.05)
        q = squash.evaluate(frames)
        worlds = evaluator.world_many(frames)["ball"]
        for frame, value, m in zip(frames, q, worlds, strict=True):
            if 1.0 / value ** 2 < 1.05:
                continue
            tilt, _ = _major_axis(m)
            assert abs(tilt) < 0.5, (contact, frame, tilt)
            checked += 1
    assert checked >= 3 * len(contacts)


def test_the_ball_leaves_the_floor_stretched_along_its_take_off():
    """From the end of each squash to a frame later, sampled every 1/20 frame: the ball is
    round to the eye (ratio < 1.02: the velocity window still holds the contact) or stretched
    along its direction of travel (the rig's, by a 1e-3-frame central difference) to 2
    degrees (the ±half-frame window measures a chord of the arc: ~1.5 degrees here); and it
    is stretched again once the window is clear of the squash."""
    doc = load(BALL)
    evaluator = SceneEvaluator(doc)
    squash, contacts = _contacts(doc)
    h = 1e-3
    for contact in contacts[:3]:
        end = contact + 0.5  # the squash keys end half a frame after the contact
        frames = np.arange(end + 0.05, end + 1.0001, 0.05)
        worlds = evaluator.world_many(frames)["ball"]
        # the rig is the contact point the stretch turns about: its motion is the travel
        v = (evaluator.evaluate_many(frames + h)["ball_rig"]
             - evaluator.evaluate_many(frames - h)["ball_rig"])
        for k, frame in enumerate(frames):
            axis, ratio = _major_axis(worlds[k])
            travel = math.degrees(math.atan2(v[k, 1], v[k, 0]))
            gap = abs((axis - travel + 90.0) % 180.0 - 90.0)
            assert ratio < 1.02 or gap < 2.0, (contact, frame, axis, travel, ratio)
            if frame >= end + VELOCITY_HALF_STEP:
                assert ratio > 1.05, (frame, ratio)  # clear of the contact: stretched


def test_squash_fade_is_one_at_rest_and_zero_past_the_fade():
    assert squash_fade(1.0) == 1.0
    assert squash_fade(1.0 - SQUASH_FADE) == 0.0 and squash_fade(1.5) == 0.0
    values = squash_fade(1.0 - np.linspace(0, SQUASH_FADE, 50))
    assert (np.diff(values) <= 0).all()
