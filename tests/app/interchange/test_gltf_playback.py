"""Every demo, exported in both sampler modes, played back as importers play it.

The .glb files are read and played by the independent evaluator of
test_gltf_export (the glTF 2.0 specification's formulas; LINEAR rotations as
slerp and, as Blender's importer plays them, as nlerp) and compared with
``inbetween pose`` (:func:`app.commands.pose.pose_report`, what the command
prints) at 8 points a frame, off the key grid: every drawn point — shape
vertices, skinned vertices, bone heads and tails — stays within the world
tolerance of the document. Issue 13 fixes the defaults: 1e-5 of the camera
height for the exact-where-possible export, and (our choice for LINEAR-only
keys, see docs/interchange.md) 1e-4 of it for the linear mode.
"""

from __future__ import annotations

import numpy as np
import pytest
from test_gltf_export import ASSETS, DEMOS, Asset, global_matrices
from test_validator import run_validator

from app.commands.pose import pose_report
from app.document import Document, load
from app.interchange.gltf_export import export_gltf
from app.scene import SceneEvaluator
from app.vocabulary import parse_target

# The demos, and the tail: bones moved by physics (the scene's solve, sampled).
PLAYBACK_DEMOS = (*DEMOS, "tail")
SHARE = {"auto": 1e-5, "linear": 1e-4}  # default world tolerance / camera height
POINTS_PER_FRAME = 8


@pytest.fixture(scope="module")
def played(tmp_path_factory):
    """demo → (document, reference poses, frames, {mode: (asset, result)})."""
    out = {}
    base = tmp_path_factory.mktemp("playback")
    for name in PLAYBACK_DEMOS:
        doc = load(ASSETS / f"{name}.json")
        start, end = float(doc.frame_start), float(doc.frame_end)
        count = int((end - start) * POINTS_PER_FRAME)
        # 8 a frame, a sixteenth of a frame off the keys' grid, and both ends
        frames = np.concatenate([[start], start + (np.arange(count) + 0.5) / POINTS_PER_FRAME,
                                 [end]])
        evaluator = SceneEvaluator(doc)
        poses = [pose_report(evaluator, float(f), vertices=True) for f in frames]
        exports = {}
        for mode in SHARE:
            path = base / f"{name}-{mode}.glb"
            result = export_gltf(doc, path, base_dir=ASSETS, interpolation=mode)
            exports[mode] = (Asset(path), result)
        out[name] = (doc, poses, frames, exports)
    return out


def _homogeneous(points: np.ndarray) -> np.ndarray:
    return np.column_stack([points[:, :2], np.ones(len(points))])


def drawn_point_errors(doc, asset: Asset, poses, frames, nlerp: bool) -> dict[str, float]:
    """Largest distance, per drawn thing, between the glTF playback and the pose."""
    channels = asset.channels()
    t = (frames - float(doc.frame_start)) / float(doc.fps)
    g = global_matrices(asset, channels, t, nlerp=nlerp)
    errors: dict[str, float] = {}
    for index, node in enumerate(asset.json["nodes"]):
        info = node.get("extras", {}).get("inbetween", {})
        if "bone" in info:
            ends = np.array([[0.0, 0.0, 1.0], [info["length"], 0.0, 1.0]])
            got = np.einsum("fij,kj->fki", g[index], ends)[:, :, :2]
            want = np.array([[p["bones"][info["armature"]][info["bone"]]["head"],
                              p["bones"][info["armature"]][info["bone"]]["tail"]]
                             for p in poses])
            errors[f"{info['armature']}/{info['bone']}"] = float(
                np.linalg.norm(got - want, axis=2).max())
        if "mesh" not in node:
            continue
        prim = asset.json["meshes"][node["mesh"]]["primitives"][0]
        positions = _homogeneous(asset.accessor(prim["attributes"]["POSITION"]))
        if "skin" in node:
            name = info["skinned_mesh"]
            skin = asset.json["skins"][node["skin"]]
            ibm = asset.accessor(skin["inverseBindMatrices"]).reshape(-1, 4, 4)
            ibm = ibm.transpose(0, 2, 1)  # column-major in the file
            ibm3 = np.zeros((len(ibm), 3, 3))
            ibm3[:, :2, :2], ibm3[:, :2, 2], ibm3[:, 2, 2] = ibm[:, :2, :2], ibm[:, :2, 3], 1.0
            joints = asset.accessor(prim["attributes"]["JOINTS_0"]).astype(int)
            weights = asset.accessor(prim["attributes"]["WEIGHTS_0"])
            mats = np.stack([g[j] for j in skin["joints"]], axis=1) @ ibm3  # (F, J, 3, 3)
            blended = np.einsum("vk,fvkij->fvij", weights, mats[:, joints])
            got = np.einsum("fvij,vj->fvi", blended, positions)[:, :, :2]
            want = np.array([p["vertices"][name] for p in poses])
        else:
            name = info.get("object") or info.get("stretch_of") or info.get("anchor_of")
            got = np.einsum("fij,vj->fvi", g[index], positions)[:, :, :2]
            world = np.array([p["objects"][name]["matrix"] for p in poses])
            want = np.einsum("fij,vj->fvi", world, positions)[:, :, :2]
        errors[name] = float(np.linalg.norm(got - want, axis=2).max())
    return errors


@pytest.mark.parametrize("mode", sorted(SHARE))
@pytest.mark.parametrize("playback", ["slerp", "nlerp"])
@pytest.mark.parametrize("name", PLAYBACK_DEMOS)
def test_every_drawn_point_stays_within_the_world_tolerance(played, name, mode, playback,
                                                             capsys):
    doc, poses, frames, exports = played[name]
    asset, result = exports[mode]
    tolerance = SHARE[mode] * float(doc.camera.height)
    errors = drawn_point_errors(doc, asset, poses, frames, nlerp=playback == "nlerp")
    worst = max(errors, key=errors.get)
    with capsys.disabled():
        print(f"\n{name} {mode} ({playback}): {sum(c.keys for c in result.channels)} keys, "
              f"worst {errors[worst]:.3g} ({worst}) of {tolerance:.3g}")
    assert errors[worst] <= tolerance, (worst, errors[worst], tolerance)
    assert len(errors) >= 3  # the playback did look at the drawn things


@pytest.mark.parametrize("name", PLAYBACK_DEMOS)
def test_linear_mode_writes_only_linear_and_step_samplers(played, name):
    asset, _ = played[name][3]["linear"]
    kinds = {s.get("interpolation", "LINEAR") for a in asset.json.get("animations", [])
             for s in a["samplers"]}
    assert kinds and kinds <= {"LINEAR", "STEP"}
    # Consecutive rotation keys less than 180° apart: slerp and nlerp take the same way.
    for (node, path), ch in asset.channels().items():
        if path == "rotation" and ch["interpolation"] == "LINEAR":
            dots = np.sum(ch["values"][1:] * ch["values"][:-1], axis=1)
            assert np.all(dots > 0), asset.json["nodes"][node]["name"]


def test_squash_channels_need_at_most_a_key_per_frame(played):
    doc, _, _, exports = played["ball"]  # the demo with a contact squash
    _, result = exports["auto"]
    # The scale channel that carries the squash: the object's own, or the inner node's
    # of an auto-stretched object (its outer node's scale is the stretch itself).
    squashed = {parse_target(t.target)[0] for t in doc.tracks
                if parse_target(t.target)[2] == "squash"}
    stretched = {o.name for o in doc.objects if o.auto_stretch > 0}
    carriers = {f"{n}.stretch" if n in stretched else n for n in squashed}
    checked = 0
    for c in result.channels:
        if c.path == "scale" and c.node in carriers:
            assert c.keys <= result.frame_count, f"{c.node}.{c.path}: {c.keys} keys"
            checked += 1
    assert checked == len(carriers) == 1


def test_the_linear_files_pass_the_validator(played):
    files = [played[name][3]["linear"][0].source for name in PLAYBACK_DEMOS]
    report = run_validator(files)
    for entry in report["files"]:
        assert not (entry["errors"] or entry["warnings"] or entry["infos"] or entry["hints"]), \
            entry["messages"][:3]
    assert len(report["files"]) == len(files)


def test_an_anchored_object_and_its_child_follow_the_pose(tmp_path):
    # The anchor is a shape offset: the object node keeps location / rotation / scale,
    # an extra node carries T(−anchor), the shape and the children.
    turn = [{"frame": 1, "value": 0.0}, {"frame": 24, "value": 150.0, "interpolation": "sine"},
            {"frame": 48, "value": 30.0}]
    doc = Document.from_dict({
        "format": "inbetween", "version": 2, "fps": 24, "frame_start": 1, "frame_end": 48,
        "camera": {"center": [0.5, 1.0], "height": 8.0}, "background": [0.2, 0.3, 0.4],
        "objects": [
            {"name": "door", "kind": "rectangle", "width": 2.0, "height": 3.0,
             "anchor": [-1.0, 1.5], "location.x": 2.0, "scale.x": 1.5},
            {"name": "knob", "kind": "circle", "radius": 0.2, "parent": "door",
             "location.x": 0.6, "anchor": [0.1, 0.0]},
        ],
        "tracks": [{"target": "door/rotation", "keys": turn},
                   {"target": "knob/location.y", "keys": [{"frame": 1, "value": 0.0},
                                                          {"frame": 48, "value": -1.0}]}],
    })
    path = tmp_path / "door.glb"
    export_gltf(doc, path)
    asset = Asset(path)
    door = asset.node_index(object="door")
    node = asset.json["nodes"][door]
    np.testing.assert_allclose(node["translation"][:2], [2.0, 0.0])  # the location itself
    anchor = asset.json["nodes"][asset.node_index(anchor_of="door")]
    np.testing.assert_allclose(anchor["translation"][:2], [1.0, -1.5])
    assert "mesh" in anchor and asset.node_index(object="knob") in anchor["children"]
    frames = np.linspace(1, 48, 47 * 8 + 1)
    evaluator = SceneEvaluator(doc)
    poses = [pose_report(evaluator, float(f), vertices=True) for f in frames]
    for playback in (False, True):
        errors = drawn_point_errors(doc, asset, poses, frames, nlerp=playback)
        assert set(errors) == {"door", "knob"}
        assert max(errors.values()) <= 1e-5 * 8.0, errors
    extras = asset.json["scenes"][0]["extras"]["inbetween"]
    assert extras == {"camera": {"center": [0.5, 1.0], "height": 8.0},
                      "background": [0.2, 0.3, 0.4], "fps": 24.0, "frame_start": 1.0,
                      "frame_end": 48.0}
    report = run_validator([path])
    assert not report["files"][0]["messages"], report["files"][0]["messages"][:3]


def test_an_object_with_physics_plays_its_simulated_lag(tmp_path):
    # Object physics (format v2) moves the anchor away from its keyed and parented
    # motion: the node's translation must be the simulated location, not the keys.
    swing = [{"frame": 1, "value": 0.0}, {"frame": 12, "value": 60.0, "interpolation": "sine"},
             {"frame": 30, "value": -40.0}]
    physics = {"inertia": 0.5, "strength": 60.0, "damping": 0.8, "mass": 1.0,
               "gravity": 2.0, "wind": 0.0, "step": 60.0}

    def document(with_physics: bool) -> Document:
        return Document.from_dict({
            "format": "inbetween", "version": 2, "fps": 24, "frame_start": 1, "frame_end": 30,
            "camera": {"center": [0.0, 0.0], "height": 8.0},
            "objects": [
                {"name": "arm", "kind": "rectangle", "width": 3.0, "height": 0.2},
                {"name": "weight", "kind": "circle", "radius": 0.3, "parent": "arm",
                 "location.x": 2.5, "anchor": [0.1, 0.0],
                 "physics": physics if with_physics else None},
                {"name": "tag", "kind": "rectangle", "width": 0.2, "height": 0.2,
                 "parent": "weight", "location.y": -0.5},
            ],
            "tracks": [{"target": "arm/rotation", "keys": swing},
                       {"target": "arm/location.x", "keys": [{"frame": 1, "value": 0.0},
                                                             {"frame": 30, "value": 1.0}]}],
        })

    doc = document(True)
    path = tmp_path / "lag.glb"
    export_gltf(doc, path)
    asset = Asset(path)
    frames = np.linspace(1, 30, 29 * 8 + 1) + 1 / 16
    frames = frames[frames <= 30]
    poses = [pose_report(SceneEvaluator(doc), float(f), vertices=True) for f in frames]
    keyed = [pose_report(SceneEvaluator(document(False)), float(f)) for f in frames]
    lag = max(np.linalg.norm(np.array(p["objects"]["weight"]["matrix"])[:2, 2]
                             - np.array(k["objects"]["weight"]["matrix"])[:2, 2])
              for p, k in zip(poses, keyed, strict=True))
    tolerance = 1e-5 * 8.0
    assert lag > 1000 * tolerance  # the simulation does move it away from the keys
    for playback in (False, True):
        errors = drawn_point_errors(doc, asset, poses, frames, nlerp=playback)
        assert set(errors) == {"arm", "weight", "tag"}
        assert max(errors.values()) <= tolerance, errors
