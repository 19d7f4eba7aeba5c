"""Generator of ``assets/lamp.json``: a Luxo-style desk lamp that hops.

The lamp is an armature (base, lower arm, upper arm, head) with skinned
meshes: every part rides one bone rigidly (the base, the two rods, the joint
discs, the shade), so the rods stay straight as real metal rods do. The arm
is an IK chain: the upper arm's tail (the head joint) reaches for the empty
``lamp_ctrl``, so the crouch, launch, tuck and landing are keyed as where the
head goes, and the base stays planted on the floor while the arm folds. The
target's keys are the head joint's positions of the original forward-kinematics
performance at its key frames. The hop itself is keyed on the armature
(location, tilt); the head's own tilt is keyed on the head bone.

Run ``python tests/app/make_lamp_demo.py`` to rewrite the asset; the demo
tests check that the committed file is what this script produces.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

ASSET = Path(__file__).resolve().parents[2] / "assets" / "lamp.json"

FLOOR = -3.0
ARMATURE = "lamp_rig"
# name, parent, head (in the parent bone's frame), length, rest rotation (relative)
BONES = [
    ("base", None, (-0.9, 0.0), 1.8, 0.0),
    ("lower_arm", "base", (0.9, 0.42), 1.9, 100.0),
    ("upper_arm", "lower_arm", (1.9, 0.0), 1.8, -65.0),
    ("head", "upper_arm", (1.8, 0.0), 1.0, -85.0),
]
ARM_WIDTH = 0.16
JOINT_RADIUS = 0.15
#: The IK target: an empty under the armature, at the upper arm's tail.
CONTROL = "lamp_ctrl"
#: The two-bone chain (lower and upper arm) that reaches for it; the elbow bends clockwise.
IK = {"target": {"object": CONTROL}, "chain": 2, "bend": -1, "pole": None, "stretch": False}


def _r(value: float) -> float:
    return round(float(value), 5)


def _points(array) -> list[list[float]]:
    return [[_r(x), _r(y)] for x, y in np.asarray(array)]


# --------------------------------------------------------------------------
# Geometry (built in each bone's rest frame, moved to armature space)
# --------------------------------------------------------------------------


def _rig() -> tuple[dict, dict[str, np.ndarray], np.ndarray]:
    """The armature object, each bone's rest matrix and the bones' rest segments."""
    from app.document import Document
    from app.scene import SceneEvaluator

    armature = {
        "name": ARMATURE, "kind": "armature", "location.x": -4.2, "location.y": FLOOR,
        "bones": [
            {"name": name, "parent": parent, "head": list(head), "length": length,
             "rest_rotation": rotation}
            for name, parent, head, length, rotation in BONES
        ],
    }
    rig_only = Document.from_dict({"format": "inbetween", "version": 2, "objects": [armature]})
    evaluator = SceneEvaluator(rig_only)
    rest = dict(zip(evaluator.bone_names(ARMATURE), evaluator.rest_matrices(ARMATURE),
                    strict=True))
    return armature, rest, evaluator.rest_segments(ARMATURE)


def _to_armature(matrix: np.ndarray, points) -> np.ndarray:
    points = np.asarray(points, dtype=np.float64)
    return points @ matrix[:2, :2].T + matrix[:2, 2]


def _fan(outline: np.ndarray) -> tuple[np.ndarray, list[list[int]]]:
    """Centre vertex plus outline, triangulated as a fan (star-shaped outlines)."""
    centre = outline.mean(axis=0)
    vertices = np.vstack([centre, outline])
    n = len(outline)
    triangles = [[0, 1 + i, 1 + (i + 1) % n] for i in range(n)]
    return vertices, triangles


def _disc(centre, radius: float, segments: int = 16) -> np.ndarray:
    angles = np.linspace(0.0, 2.0 * math.pi, segments, endpoint=False)
    return np.asarray(centre) + radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)


def _strip(length: float, width: float, overhang: float, segments: int):
    """A rectangle along +x from -overhang to length+overhang, split into quads."""
    xs = np.linspace(-overhang, length + overhang, segments + 1)
    bottom = np.stack([xs, np.full_like(xs, -width / 2)], axis=1)
    top = np.stack([xs, np.full_like(xs, width / 2)], axis=1)
    vertices = np.vstack([bottom, top])
    n = segments + 1
    triangles = []
    for i in range(segments):
        triangles += [[i, i + 1, n + i + 1], [i, n + i + 1, n + i]]
    return vertices, triangles


class _MeshBuilder:
    def __init__(self):
        self.vertices: list[np.ndarray] = []
        self.triangles: list[list[int]] = []
        self.joints: list[list[int]] = []
        self.weights: list[list[float]] = []
        self.count = 0

    def add(self, vertices: np.ndarray, triangles, joints=None, weights=None):
        self.vertices.append(vertices)
        self.triangles += [[self.count + i for i in t] for t in triangles]
        n = len(vertices)
        self.joints += joints if joints is not None else [None] * n
        self.weights += weights if weights is not None else [None] * n
        self.count += n

    def rigid(self, vertices: np.ndarray, triangles, bone: int):
        self.add(vertices, triangles, [[bone, 0, 0, 0]] * len(vertices),
                 [[1.0, 0.0, 0.0, 0.0]] * len(vertices))

    def finish(self, name: str, color, z: float, auto_segments: np.ndarray | None = None):
        from app.skinning import auto_weights

        vertices = np.vstack(self.vertices)
        joints, weights = list(self.joints), list(self.weights)
        unbound = [i for i, j in enumerate(joints) if j is None]
        if unbound:
            auto_j, auto_w = auto_weights(vertices[unbound], auto_segments)
            for row, i in enumerate(unbound):
                joints[i] = [int(j) for j in auto_j[row]]
                weights[i] = [float(w) for w in auto_w[row]]
        # Rounded weights are renormalised on the first so each row sums to 1.
        rounded = []
        for w in weights:
            r = [_r(v) for v in w]
            r[0] = _r(1.0 - sum(r[1:]))
            rounded.append(r)
        return {
            "name": name, "kind": "mesh", "color": color, "z": z,
            "vertices": _points(vertices),
            "triangles": self.triangles,
            "skin": {"armature": ARMATURE, "joints": joints, "weights": rounded},
        }


def build_meshes(rest: dict[str, np.ndarray], segments: np.ndarray) -> list[dict]:
    index = {name: i for i, (name, *_rest) in enumerate(BONES)}

    base = _MeshBuilder()
    outline = np.array(
        [[-1.15, 0.0], [1.15, 0.0], [1.05, 0.16], [0.55, 0.3], [0.25, 0.46],
         [-0.25, 0.46], [-0.55, 0.3], [-1.05, 0.16]]
    )
    base.rigid(*_fan(outline), index["base"])

    arms = _MeshBuilder()
    # Each rod rides its own bone rigidly: it turns at the joints without bending.
    for bone in ("lower_arm", "upper_arm"):
        _, _, _, length, _ = BONES[index[bone]]
        strip, tris = _strip(length, ARM_WIDTH, overhang=0.08, segments=12)
        arms.rigid(_to_armature(rest[bone], strip), tris, index[bone])
    # A second, thinner bar beside each arm, as on the real lamp (springs side).
    for bone, offset in (("lower_arm", 0.17), ("upper_arm", -0.17)):
        _, _, _, length, _ = BONES[index[bone]]
        strip, tris = _strip(length * 0.8, 0.06, overhang=0.0, segments=10)
        strip = strip + [length * 0.1, offset]
        arms.rigid(_to_armature(rest[bone], strip), tris, index[bone])
    for bone in ("lower_arm", "upper_arm", "head"):
        centre = rest[bone][:2, 2]
        arms.rigid(*_fan(_disc(centre, JOINT_RADIUS)), index[bone])

    shade = _MeshBuilder()
    shade_outline = np.array(
        [[-0.2, -0.16], [0.3, -0.22], [0.72, -0.42], [1.05, -0.66], [1.05, 0.66],
         [0.72, 0.42], [0.3, 0.22], [-0.2, 0.16]]
    )
    shade.rigid(*_fan(_to_armature(rest["head"], shade_outline)), index["head"])

    bulb = _MeshBuilder()
    bulb_outline = np.array(
        [[1.02, 0.0] + 0.42 * np.array([math.cos(a), math.sin(a)])
         for a in np.linspace(-math.pi / 2, math.pi / 2, 13)]
        + [[1.02, 0.0]]
    )
    bulb.rigid(*_fan(_to_armature(rest["head"], bulb_outline)), index["head"])

    beam = _MeshBuilder()
    beam_outline = np.array([[1.05, -0.6], [4.2, -1.9], [4.2, 1.9], [1.05, 0.6]])
    beam.rigid(*_fan(_to_armature(rest["head"], beam_outline)), index["head"])

    return [
        {**beam.finish("light_beam", [1.0, 0.93, 0.62], -3.0), "opacity": 0.16},
        base.finish("lamp_base", [0.3, 0.34, 0.42], 3.0),
        arms.finish("lamp_arms", [0.78, 0.8, 0.86], 2.0, segments),
        bulb.finish("bulb", [1.0, 0.95, 0.72], 3.5),
        shade.finish("lamp_shade", [0.93, 0.9, 0.84], 4.0),
    ]


# --------------------------------------------------------------------------
# Animation
# --------------------------------------------------------------------------


def _key(frame, value, **fields):
    return {"frame": frame, "value": value, **fields}


def _track(target, *keys):
    return {"target": target, "keys": list(keys)}


def _jump_keys(takeoff: float, landing: float, ground: float, height: float) -> list[dict]:
    """The hop's height: an exact parabola in time (constant gravity), from the ballistic
    arc tool, after resting on the ground from frame 1."""
    from spline.ballistic import arc_from_apex, arc_keys

    arc = arc_from_apex((takeoff, 0.0, ground), (landing, 0.0, ground), ground + height)
    return [_key(1, ground), *arc_keys(arc)["y"]]


def _fk_arm_tracks() -> list[dict]:
    """The original forward-kinematics performance of the two arm bones."""
    return [
        # Lower arm: leans back in the crouch, throws forward on the launch.
        _track(f"{ARMATURE}/lower_arm/rotation",
               _key(1, 0.0), _key(8, 0.0), _key(19, 22.0), _key(23, -18.0),
               _key(30, 14.0), _key(36, -6.0), _key(39, 10.0), _key(43, 22.0),
               _key(50, -6.0), _key(56, 2.0), _key(62, 0.0)),
        # Upper arm folds down (crouch), opens on the launch, tucks in the air,
        # reaches for the floor and absorbs the landing.
        _track(f"{ARMATURE}/upper_arm/rotation",
               _key(1, 0.0), _key(8, 2.0), _key(19, -38.0), _key(23, 26.0),
               _key(30, -34.0), _key(36, 14.0), _key(39, -16.0), _key(43, -38.0),
               _key(50, 8.0), _key(56, -3.0), _key(62, 0.0)),
    ]


def _control_tracks(armature: dict, base_tracks: list[dict]) -> list[dict]:
    """Keys for the IK target: where the FK performance put the head joint (the upper arm's
    tail, in the armature's space) at each of its key frames."""
    from app.document import Document
    from app.scene import SceneEvaluator

    fk = _fk_arm_tracks()
    doc = Document.from_dict({"format": "inbetween", "version": 2, "objects": [armature],
                              "tracks": fk + base_tracks})
    frames = sorted({k["frame"] for t in fk for k in t["keys"]})
    evaluator = SceneEvaluator(doc)
    points = []
    for pose in evaluator.evaluate_poses(frames):
        tail = np.append(pose.bones[(ARMATURE, "upper_arm")].tail, 1.0)
        points.append(np.linalg.solve(pose.world[ARMATURE], tail)[:2])
    return [_track(f"{CONTROL}/location.{axis}",
                   *(_key(f, _r(p[k])) for f, p in zip(frames, points, strict=True)))
            for k, axis in enumerate("xy")]


def build_tracks(armature: dict) -> list[dict]:
    takeoff, landing = 23, 39
    x_start, x_end = -4.2, 0.6
    # The base stays planted until take-off, travels at a constant speed in the
    # air (free handles aimed along the flight), skids a little on landing.
    skid = 0.2
    # all four control points of the flight segment on one line: exactly linear
    speed = (x_end - skid - x_start) / (landing - takeoff)
    # The base squeezes a little in the crouch and at the landing.
    base_squeeze = _track(f"{ARMATURE}/base/scale.y",
                          _key(12, 1.0), _key(19, 0.82), _key(takeoff, 1.0), _key(landing, 1.0),
                          _key(42, 0.8), _key(47, 1.0))
    travel = [
        _key(takeoff, x_start, handle_left_type="free", handle_right_type="free",
             handle_left=[takeoff - 2, x_start], handle_right=[takeoff + 3, x_start + 3 * speed]),
        _key(landing, x_end - skid, handle_left_type="free", handle_right_type="free",
             handle_left=[landing - 3, x_end - skid - 3 * speed],
             handle_right=[landing + 1.5, x_end - skid + 0.75 * speed]),
        _key(landing + 6, x_end),
    ]
    return [
        _track(f"{ARMATURE}/location.x", *travel),
        _track(f"{ARMATURE}/location.y", *_jump_keys(takeoff, landing, FLOOR, 2.3)),
        # Whole-body tilt, in the air only (on the ground it would sink an edge
        # into the floor): rocks back after take-off, noses down to land.
        _track(f"{ARMATURE}/rotation",
               _key(takeoff, 0.0), _key(27, 8.0), _key(35, -9.0), _key(landing, 0.0)),
        # The arm (crouch, launch, tuck, landing, settle): the IK target's keys.
        *_control_tracks(armature, [base_squeeze]),
        # Head: a look toward the jump, counter-rotates to keep its aim, drags
        # behind on the launch and overshoots on the landing, then a curious tilt.
        _track(f"{ARMATURE}/head/rotation",
               _key(1, 0.0), _key(5, 10.0), _key(10, 6.0), _key(19, 20.0),
               _key(takeoff, -18.0), _key(30, 12.0), _key(landing, 18.0), _key(43, 30.0),
               _key(50, -10.0), _key(56, 4.0), _key(60, 0.0), _key(64, 18.0),
               _key(72, 14.0)),
        base_squeeze,
        # Shadow: under the lamp along the floor, shrinks and fades as it rises.
        _track("shadow/location.x", *travel),
        _track("shadow/scale.x",
               _key(takeoff, 1.0), _key((takeoff + landing) / 2, 0.72), _key(landing, 1.0)),
        _track("shadow/opacity",
               _key(takeoff, 0.45), _key((takeoff + landing) / 2, 0.2), _key(landing, 0.45)),
    ]


def build_lamp() -> dict:
    """The lamp document as plain JSON values."""
    armature, rest, segments = _rig()
    tracks = build_tracks(armature)
    for bone in armature["bones"]:
        if bone["name"] == "upper_arm":
            bone["ik"] = dict(IK)
    rest_tail = rest["upper_arm"] @ np.array([BONES[2][3], 0.0, 1.0])
    control = {"name": CONTROL, "kind": "empty", "parent": ARMATURE,
               "location.x": _r(rest_tail[0]), "location.y": _r(rest_tail[1])}
    objects = [
        {"name": "floor", "kind": "rectangle", "width": 40, "height": 3,
         "location.y": FLOOR - 1.5, "color": [0.16, 0.15, 0.2], "z": -2},
        {"name": "floor_edge", "kind": "rectangle", "width": 40, "height": 0.08,
         "location.y": FLOOR - 0.04, "color": [0.3, 0.28, 0.38], "z": -2},
        {"name": "shadow", "kind": "circle", "radius": 1.3, "location.y": FLOOR,
         "scale.y": 0.12, "color": [0.02, 0.02, 0.03], "opacity": 0.45, "z": -1},
        armature,
        control,
        *build_meshes(rest, segments),
    ]
    return {
        "format": "inbetween", "version": 2, "fps": 24, "frame_start": 1, "frame_end": 72,
        "background": [0.09, 0.1, 0.14],
        "camera": {"center": [-0.9, 0.4], "height": 8},
        "objects": objects, "paths": [], "tracks": tracks,
    }


def lamp_text() -> str:
    """The canonical JSON text of the lamp document."""
    from app.document import Document, dumps

    return dumps(Document.from_dict(build_lamp(), "lamp demo"))


if __name__ == "__main__":
    sys.path.insert(0, str(ASSET.parents[1]))
    ASSET.write_text(lamp_text())
    print(f"wrote {ASSET}")
