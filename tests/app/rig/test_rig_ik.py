"""IK solvers against independent references: closed-form angles, random reachable targets."""

import math

import numpy as np
import pytest

from app.rig.ik import bend_from_pole, chain_angles, fabrik, stretch_factor, two_bone, wrap_angle


def _end_of_two(root, l1, l2, a1, a2):
    elbow = root + l1 * np.stack([np.cos(a1), np.sin(a1)], axis=-1)
    return elbow, elbow + l2 * np.stack([np.cos(a1 + a2), np.sin(a1 + a2)], axis=-1)


def test_two_bone_matches_the_closed_form_triangle_angles():
    """Interior angles from the law of cosines, written the textbook way (not the solver's)."""
    rng = np.random.default_rng(1)
    for _ in range(200):
        l1, l2 = rng.uniform(0.3, 2.0, size=2)
        d = rng.uniform(abs(l1 - l2) + 1e-3, l1 + l2 - 1e-3)
        heading = rng.uniform(-math.pi, math.pi)
        root = rng.uniform(-3, 3, size=2)
        target = root + d * np.array([math.cos(heading), math.sin(heading)])
        # angle at the root between root→target and the first bone; at the elbow
        alpha = math.acos((l1 * l1 + d * d - l2 * l2) / (2 * l1 * d))
        gamma = math.acos((l1 * l1 + l2 * l2 - d * d) / (2 * l1 * l2))
        for bend in (1, -1):
            a1, a2 = two_bone(root, l1, l2, target, bend)
            # bend +1: the second bone turns CCW, so the first is clockwise of the target line
            assert float(wrap_angle(a1 - (heading - bend * alpha))) == pytest.approx(0, abs=1e-9)
            assert float(a2) == pytest.approx(bend * (math.pi - gamma), abs=1e-9)
            _, end = _end_of_two(root, l1, l2, a1, a2)
            np.testing.assert_allclose(end, target, atol=1e-9)


def test_two_bone_unreachable_points_straight_and_too_near_folds():
    root = np.array([1.0, -2.0])
    a1, a2 = two_bone(root, 1.0, 0.5, root + [0.0, 5.0], 1)
    assert float(a1) == pytest.approx(math.pi / 2) and float(a2) == 0.0
    a1, a2 = two_bone(root, 1.0, 0.3, root + [0.2, 0.0], -1)
    assert abs(float(a2)) == pytest.approx(math.pi)
    _, end = _end_of_two(root, 1.0, 0.3, a1, a2)
    # folded: the end lies on the root→target line, on the target's side
    assert end[1] == pytest.approx(root[1], abs=1e-12) and end[0] > root[0]


def test_two_bone_is_vectorized_over_frames():
    root = np.zeros((5, 2))
    target = np.stack([np.linspace(0.5, 1.8, 5), np.zeros(5)], axis=1)
    a1, a2 = two_bone(root, 1.0, 1.0, target, 1)
    _, end = _end_of_two(root, 1.0, 1.0, a1, a2)
    np.testing.assert_allclose(end, target, atol=1e-12)


def test_pole_puts_the_elbow_on_its_side():
    root, target = np.array([0.0, 0.0]), np.array([1.5, 0.0])
    for pole_y in (2.0, -2.0):
        bend = bend_from_pole(root, target, [0.7, pole_y])
        a1, a2 = two_bone(root, 1.0, 1.0, target, bend)
        elbow, _ = _end_of_two(root, 1.0, 1.0, a1, a2)
        assert math.copysign(1, elbow[1]) == math.copysign(1, pole_y)


def _random_chain(rng, batch, bones):
    lengths = rng.uniform(0.3, 1.5, size=(batch, bones))
    angles = np.cumsum(rng.uniform(-0.8, 0.8, size=(batch, bones)), axis=1)
    steps = lengths[..., None] * np.stack([np.cos(angles), np.sin(angles)], axis=-1)
    root = rng.uniform(-2, 2, size=(batch, 1, 2))
    return np.concatenate([root, root + np.cumsum(steps, axis=1)], axis=1), lengths


def test_fabrik_reaches_random_reachable_targets_to_1e_9_of_the_chain():
    rng = np.random.default_rng(7)
    for bones in (3, 4, 6):
        joints, lengths = _random_chain(rng, 64, bones)
        reach = lengths.sum(axis=1)
        # targets reachable by construction: the end of another random pose of the same chain
        other_angles = np.cumsum(rng.uniform(-1.2, 1.2, size=lengths.shape), axis=1)
        steps = lengths[..., None] * np.stack([np.cos(other_angles), np.sin(other_angles)], -1)
        target = joints[:, 0] + steps.sum(axis=1)
        solved = fabrik(joints, target)
        np.testing.assert_allclose(solved[:, 0], joints[:, 0], atol=0)  # root stays
        np.testing.assert_allclose(np.linalg.norm(np.diff(solved, axis=1), axis=2), lengths,
                                   rtol=1e-12)
        error = np.linalg.norm(solved[:, -1] - target, axis=1)
        assert (error <= 1e-9 * reach).all(), error.max() / reach


def test_fabrik_solves_a_target_placed_exactly_on_a_joint():
    """The first forward step then puts the end on the joint before it (a joint on its
    anchor, no direction): the careful step must keep every bone's length and the pose
    finite, and the chain must still reach the target."""
    rng = np.random.default_rng(11)
    joints, lengths = _random_chain(rng, 16, 4)
    target = joints[:, -2].copy()  # the end bone's head
    solved = fabrik(joints, target)
    assert np.isfinite(solved).all()
    np.testing.assert_array_equal(solved[:, 0], joints[:, 0])
    np.testing.assert_allclose(np.linalg.norm(np.diff(solved, axis=1), axis=2), lengths,
                               rtol=1e-12)
    error = np.linalg.norm(solved[:, -1] - target, axis=1)
    assert (error <= 1e-9 * lengths.sum(axis=1)).all()


def test_fabrik_points_straight_at_unreachable_targets():
    rng = np.random.default_rng(3)
    joints, lengths = _random_chain(rng, 32, 5)
    direction = rng.normal(size=(32, 2))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    target = joints[:, 0] + direction * (lengths.sum(axis=1) * 1.5)[:, None]
    solved = fabrik(joints, target)
    angles = chain_angles(solved)
    expected = np.arctan2(direction[:, 1], direction[:, 0])
    np.testing.assert_allclose(wrap_angle(angles - expected[:, None]), 0.0, atol=1e-12)


def test_stretch_factor_reaches_and_mixes():
    assert float(stretch_factor(2.0, 3.0)) == pytest.approx(1.5)
    assert float(stretch_factor(2.0, 1.0)) == 1.0
    assert float(stretch_factor(2.0, 3.0, 0.5)) == pytest.approx(1.25)


def test_fabrik_finishing_stays_with_plain_fabrik_along_a_smooth_target_path(monkeypatch):
    """The exact finish of the last two bones must not change which pose FABRIK finds:
    along a smooth target path the poses stay within 1e-4 of the chain's length of plain
    FABRIK's (run to the same tolerance with the finish off)."""
    import app.rig.ik as ik

    lengths = np.array([0.8, 0.8, 0.8, 0.8])
    angles = np.cumsum([0.5, -0.35, -0.35, -0.3])
    steps = lengths[:, None] * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    start = np.concatenate([[[0.0, 0.0]], np.cumsum(steps, axis=0)])
    t = np.linspace(0, 1, 801)
    targets = np.stack([1.0 + 1.2 * t, 0.3 + 1.5 * np.sin(3 * t)], axis=1)
    chains = np.repeat(start[None], len(t), axis=0)
    finished = fabrik(chains, targets)
    monkeypatch.setattr(ik, "FINISH_FRACTION", 0.0)
    plain = fabrik(chains, targets)
    assert np.abs(finished - plain).max() < 1e-4 * lengths.sum()
