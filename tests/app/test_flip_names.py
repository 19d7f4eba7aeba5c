"""Left/right names as Blender's BLI_string_flip_side_name, and flipped poses."""

import pytest

from app.flip_names import flip_pose, flip_side_name, flip_target

# (name, flipped): the rules of the reference (animator-tools.md §8), one by one
TABLE = [
    # shorter than 3 characters: unchanged
    ("L", "L"), (".L", ".L"), ("rL", "rL"),
    # (1) separator + side letter at the end, case kept, any of . space - _
    ("arm.L", "arm.R"), ("arm.R", "arm.L"), ("arm_l", "arm_r"), ("arm-r", "arm-l"),
    ("arm L", "arm R"),
    # a trailing .digits number is set aside and put back
    ("arm.L.001", "arm.R.001"), ("hand_r.12", "hand_l.12"),
    # (2) side letter + separator at the start
    ("L_hand", "R_hand"), ("r.foot", "l.foot"), ("R-leg.003", "L-leg.003"),
    # (1) wins over (2)
    ("L_arm.R", "L_arm.L"),
    # (3) left / right at the very start or end of names longer than 5, case by rule
    ("HandLeft", "HandRight"), ("handleft", "handright"), ("HANDLEFT", "HANDRIGHT"),
    ("rightArm", "leftArm"), ("RightArm", "LeftArm"), ("RIGHTARM", "LEFTARM"),
    ("LeftFoot", "RightFoot"), ("foot_right", "foot_left"), ("Foot.Right.002", "Foot.Left.002"),
    # middle words never flip; short names do not get rule (3)
    ("upperleftarm", "upperleftarm"), ("myrightside", "myrightside"), ("left", "left"),
    ("right", "right"),
    # nothing to flip
    ("spine", "spine"), ("head.001", "head.001"), ("arm.x", "arm.x"),
]


@pytest.mark.parametrize("name,flipped", TABLE)
def test_flip_side_name(name, flipped):
    assert flip_side_name(name) == flipped


@pytest.mark.parametrize("name,flipped", [pair for pair in TABLE if pair[0] != pair[1]])
def test_flipping_twice_gives_the_name_back(name, flipped):
    assert flip_side_name(flipped) == name


def test_flip_target_flips_bones_within_the_armature_and_objects():
    assert flip_target("rig/arm.L/rotation") == "rig/arm.R/rotation"
    assert flip_target("rig.L/arm.L/rotation") == "rig.L/arm.R/rotation"
    assert flip_target("hand_l/location.x") == "hand_r/location.x"
    with pytest.raises(ValueError):
        flip_target("nonsense")


def test_flip_pose_swaps_sides_and_mirrors_x_and_rotation():
    pose = {"rig/arm.L/rotation": 30.0, "rig/arm.R/rotation": -10.0,
            "rig/arm.L/location.x": 1.5, "rig/arm.L/location.y": 2.0,
            "rig/arm.L/scale.x": 1.2, "rig/spine/rotation": 5.0}
    flipped = flip_pose(pose)
    assert flipped == {"rig/arm.R/rotation": -30.0, "rig/arm.L/rotation": 10.0,
                       "rig/arm.R/location.x": -1.5, "rig/arm.R/location.y": 2.0,
                       "rig/arm.R/scale.x": 1.2, "rig/spine/rotation": -5.0}
    assert flip_pose(flipped) == pose
