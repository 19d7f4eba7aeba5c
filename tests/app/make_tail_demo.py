"""Generator of ``assets/tail.json``: a critter hops three times; its tail is physics.

Secondary motion on a spring chain: the critter's body is keyed (three ballistic
hops from :mod:`spline.ballistic`, exact parabolas, with squash keys at every
contact about the body's bottom, its anchor), and nothing on the tail is keyed
at all: five bones with physics settings lag on each take-off, whip over at the
apex, flick on each landing and settle when the critter rests. The tail's mesh
is skinned to the chain with automatic weights (fur bends smoothly).

Run ``python tests/app/make_tail_demo.py`` to rewrite the asset; the demo tests
check that the committed file is what this script produces.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ASSET = Path(__file__).resolve().parents[2] / "assets" / "tail.json"

FLOOR = -2.5
RADIUS = 0.55
#: Contacts (frame, x) of the three hops: take-off and landing each.
HOPS = [((6, -5.0), (22, -2.2)), ((28, -2.2), (44, 0.8)), ((50, 0.8), (64, 3.2))]
GRAVITY = 30.0  # world units per second squared
FPS = 24
TAIL_BONES = 5
#: The tail's springs: a light, lively chain that gravity pulls down a little.
TAIL_PHYSICS = {"inertia": 0.35, "strength": 110.0, "damping": 0.8, "mass": 1.0,
                "gravity": 3.0, "wind": 0.0, "step": 120.0}


def _r(value: float) -> float:
    return round(float(value), 6)


def _tail_bones() -> list[dict]:
    lengths = np.linspace(0.34, 0.22, TAIL_BONES)
    bones = []
    for i, length in enumerate(lengths):
        bones.append({
            "name": f"tail{i}", "parent": f"tail{i - 1}" if i else None,
            "head": [_r(lengths[i - 1]) if i else 0.0, 0.0], "length": _r(length),
            # back from the rump, curling up a little more at each bone
            "rest_rotation": 160.0 if i == 0 else -16.0,
            "physics": dict(TAIL_PHYSICS),
        })
    return bones


def _tail_mesh(rest: np.ndarray, segments: np.ndarray) -> dict:
    """A tapered strip along the rest chain, bound by automatic weights."""
    from app.skinning import auto_weights

    heads = rest[:, :2, 2]
    tail_tip = segments[-1, 1]
    spine = np.vstack([heads, tail_tip])
    # points along the spine, widths tapering from 0.2 to a point
    dense = []
    for a, b in zip(spine[:-1], spine[1:], strict=True):
        for t in np.linspace(0.0, 1.0, 4, endpoint=False):
            dense.append(a + (b - a) * t)
    dense.append(spine[-1])
    dense = np.array(dense)
    widths = np.linspace(0.2, 0.02, len(dense))
    tangents = np.gradient(dense, axis=0)
    normals = np.stack([-tangents[:, 1], tangents[:, 0]], axis=1)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    left, right = dense + normals * widths[:, None], dense - normals * widths[:, None]
    vertices = np.vstack([left, right])
    n = len(dense)
    triangles = []
    for i in range(n - 1):
        triangles += [[i, i + 1, n + i + 1], [i, n + i + 1, n + i]]
    joints, weights = auto_weights(vertices, segments)
    rounded = []
    for w in weights:
        r = [_r(v) for v in w]
        r[0] = _r(1.0 - sum(r[1:]))
        rounded.append(r)
    return {"name": "tail_fur", "kind": "mesh", "color": [0.93, 0.55, 0.25], "z": 1.0,
            "vertices": [[_r(x), _r(y)] for x, y in vertices], "triangles": triangles,
            "skin": {"armature": "tail", "joints": [[int(j) for j in row] for row in joints],
                     "weights": rounded}}


def _rest_of(armature: dict):
    from app.document import Document
    from app.scene import SceneEvaluator

    doc = Document.from_dict({"format": "inbetween", "version": 2, "objects": [armature]})
    evaluator = SceneEvaluator(doc)
    return evaluator.rest_matrices("tail"), evaluator.rest_segments("tail")


def build_tracks() -> list[dict]:
    from spline.ballistic import ballistic_keys

    x_keys, y_keys, squash = [], [], [{"frame": 1, "value": 1.0}]
    for (f0, x0), (f1, x1) in HOPS:
        keys = ballistic_keys((f0, x0, FLOOR), (f1, x1, FLOOR), gravity=GRAVITY, fps=FPS,
                              squash=0.28)
        x_keys += keys["x"]
        y_keys += keys["y"]
        squash += keys["squash"]
    # resting between the hops: held at the landing (the next take-off key holds it)
    x_keys.insert(0, {"frame": 1, "value": HOPS[0][0][1], "interpolation": "linear"})
    y_keys.insert(0, {"frame": 1, "value": FLOOR})
    return [
        {"target": "critter/location.x", "keys": x_keys},
        {"target": "critter/location.y", "keys": y_keys},
        {"target": "body/squash", "keys": squash},
        {"target": "shadow/location.x", "keys": x_keys},
    ]


def build_tail() -> dict:
    """The tail document as plain JSON values."""
    armature = {"name": "tail", "kind": "armature", "parent": "critter",
                "location.x": -0.42, "location.y": 0.5, "bones": _tail_bones()}
    rest, segments = _rest_of({**armature, "parent": None})
    objects = [
        {"name": "floor", "kind": "rectangle", "width": 40, "height": 3,
         "location.y": FLOOR - 1.5, "color": [0.17, 0.2, 0.17], "z": -2},
        {"name": "floor_edge", "kind": "rectangle", "width": 40, "height": 0.08,
         "location.y": FLOOR - 0.04, "color": [0.3, 0.36, 0.28], "z": -2},
        {"name": "shadow", "kind": "circle", "radius": 0.7, "location.y": FLOOR,
         "scale.y": 0.12, "color": [0.02, 0.03, 0.02], "opacity": 0.4, "z": -1},
        # the critter's rig: its contact point with the floor, where the hops are keyed
        {"name": "critter", "kind": "empty", "location.x": HOPS[0][0][1],
         "location.y": FLOOR},
        # the body squashes about its bottom (its anchor sits on the rig's origin)
        {"name": "body", "kind": "circle", "parent": "critter", "radius": RADIUS,
         "anchor": [0.0, -RADIUS], "color": [0.96, 0.62, 0.3], "z": 2},
        {"name": "belly", "kind": "circle", "parent": "body", "radius": 0.3,
         "location.x": 0.12, "location.y": -0.16, "color": [1.0, 0.86, 0.66], "z": 2.5},
        {"name": "eye", "kind": "circle", "parent": "body", "radius": 0.08,
         "location.x": 0.3, "location.y": 0.18, "color": [0.1, 0.08, 0.08], "z": 3},
        {"name": "ear", "kind": "polygon", "parent": "body",
         "points": [[0.0, 0.45], [0.3, 0.42], [0.12, 0.85]], "color": [0.9, 0.5, 0.22],
         "z": 1.5},
        armature,
        _tail_mesh(rest, segments),
    ]
    return {
        "format": "inbetween", "version": 2, "fps": FPS, "frame_start": 1, "frame_end": 84,
        "background": [0.55, 0.72, 0.85],
        "camera": {"center": [-0.9, 0.0], "height": 6},
        "objects": objects, "paths": [], "tracks": build_tracks(),
    }


def tail_text() -> str:
    """The canonical JSON text of the tail document."""
    from app.document import Document, dumps

    return dumps(Document.from_dict(build_tail(), "tail demo"))


if __name__ == "__main__":
    sys.path.insert(0, str(ASSET.parents[1]))
    ASSET.write_text(tail_text())
    print(f"wrote {ASSET}")
