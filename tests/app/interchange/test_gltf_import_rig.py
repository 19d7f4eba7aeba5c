"""Rigs come back from glTF: export → import gives the armature, its bones, the skinned
meshes, the camera and the background, and export → import → export plays the same."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from gltf_import_player import Player

from app.cli import main
from app.document import load
from app.interchange.gltf_export import export_gltf
from app.interchange.gltf_import import import_gltf
from app.scene import SceneEvaluator

ASSETS = Path(__file__).resolve().parents[3] / "assets"
DEMOS = ("ball", "lamp", "pendulum")


def error_bound(result, reach: float) -> float:
    """How far a point ``reach`` from the origins of its chain may move when every channel
    of an export is off by its tolerance (rotations turn a lever of ``reach``), plus the
    import's refit of cubic rotations (a tenth of the tolerance) and float32 storage."""
    total = 0.0
    for c in result.channels:
        if c.path == "rotation":
            total += math.radians(c.tolerance) * reach * 1.1
        elif c.path == "scale":
            total += c.tolerance * reach
        else:
            total += c.tolerance
    return total + 2e-6 * reach


@pytest.fixture(scope="module")
def lamp(tmp_path_factory):
    base = tmp_path_factory.mktemp("lamp")
    doc = load(ASSETS / "lamp.json")
    result = export_gltf(doc, base / "lamp.glb", base_dir=ASSETS)
    out = base / "lamp_back.json"
    assert main(["import", str(base / "lamp.glb"), "-o", str(out)]) == 0
    return doc, result, base, out


def test_the_lamp_comes_back_with_its_armature_and_bones(lamp):
    doc, _, _, out = lamp
    back = load(out)
    rig, rig_back = doc.object("lamp_rig"), back.object("lamp_rig")
    assert rig_back.kind == "armature"
    assert [(b.name, b.parent) for b in rig_back.bones] == [(b.name, b.parent) for b in rig.bones]
    for bone, again in zip(rig.bones, rig_back.bones, strict=True):
        np.testing.assert_allclose(again.head, bone.head, atol=1e-6)
        assert again.rest_rotation == pytest.approx(bone.rest_rotation, abs=1e-5)
        assert again.length == pytest.approx(bone.length)  # the exporter's record
    for obj in doc.objects:
        if obj.skin is not None:
            skin = back.object(obj.name).skin
            assert skin is not None and skin.armature == "lamp_rig"
            assert len(skin.joints) == len(obj.vertices)
    assert not any(o.name.endswith(".skinned") for o in back.objects)
    assert {t.target for t in back.tracks} >= {t.target for t in doc.tracks
                                              if t.target.startswith("lamp_rig/")
                                              and not t.target.endswith("scale.x")}
    assert back.camera == doc.camera and back.background == doc.background


def test_pose_vertices_of_the_reimported_lamp_equal_the_original_at_every_frame(lamp, capsys):
    doc, result, _, out = lamp
    reach = doc.camera.height
    bound = error_bound(result, reach)
    assert bound < 1e-3 * reach  # the bound is a real constraint, not a pass for anything
    worst = 0.0
    for frame in range(int(doc.frame_start), int(doc.frame_end) + 1):
        reports = []
        for path in (ASSETS / "lamp.json", out):
            assert main(["pose", str(path), "--frame", str(frame), "--vertices"]) == 0
            reports.append(json.loads(capsys.readouterr().out))
        want, got = reports
        assert set(want["vertices"]) <= set(got["vertices"])  # shapes come back as meshes
        for name, vertices in want["vertices"].items():
            worst = max(worst, float(np.abs(np.asarray(got["vertices"][name])
                                            - np.asarray(vertices)).max()))
        for bone, ends in want["bones"]["lamp_rig"].items():
            for end in ("head", "tail"):
                worst = max(worst, float(np.abs(np.asarray(got["bones"]["lamp_rig"][bone][end])
                                                - ends[end]).max()))
    assert worst <= bound


def test_the_background_and_camera_come_back_from_the_scene_record(lamp, tmp_path):
    doc, _, base, _ = lamp
    src = tmp_path / "lamp.gltf"
    export_gltf(doc, src, base_dir=ASSETS)
    gltf = json.loads(src.read_text())
    gltf["scenes"][0]["extras"] = {"inbetween": {
        "camera": {"center": [1.5, -2.0], "height": 6.5}, "background": [0.2, 0.3, 0.4],
        "fps": 24, "frame_start": 5, "frame_end": 80}}
    src.write_text(json.dumps(gltf))
    back = import_gltf(src).document
    assert back.camera.center == (1.5, -2.0) and back.camera.height == 6.5
    assert back.background == (0.2, 0.3, 0.4)
    assert (back.fps, back.frame_start, back.frame_end) == (24, 5, 80)


def node_worlds(player: Player, t: float) -> dict[str, np.ndarray]:
    return {n["name"]: player.world(i, t) for i, n in enumerate(player.nodes)
            if "camera" not in n}


@pytest.mark.parametrize("name", DEMOS)
def test_export_import_export_plays_the_same(name, tmp_path):
    doc = load(ASSETS / f"{name}.json")
    first = export_gltf(doc, tmp_path / "first.glb", base_dir=ASSETS)
    back = import_gltf(tmp_path / "first.glb").document
    second = export_gltf(back, tmp_path / "second.glb")
    one, two = Player(tmp_path / "first.glb"), Player(tmp_path / "second.glb")
    reach = doc.camera.height
    bound = error_bound(first, reach) + error_bound(second, reach)
    times = np.arange(0, (doc.frame_end - doc.frame_start) * 8 + 1) / 8 / doc.fps
    skinned = [n["name"] for n in one.nodes if "skin" in n]
    worst = 0.0
    for t in times[:: 3 if name == "pendulum" else 1]:
        a, b = node_worlds(one, t), node_worlds(two, t)
        for node, m in a.items():
            if node.endswith(".stretch") or node in skinned:
                continue  # auto stretch splits differently once it is two objects
            worst = max(worst, float(np.abs(b[node][:2, 3] - m[:2, 3]).max()))
        for node in skinned:
            got = two.vertices(two.index(node), t)
            want = one.vertices(one.index(node), t)
            worst = max(worst, float(np.abs(got - want).max()))
    assert worst <= bound


def test_pivots_come_back_as_anchors(tmp_path):
    # The exporter writes an object's anchor as a child node NAME.anchor (T(−anchor))
    # that holds its shape, children and bones: it folds back into "anchor".
    doc = load(ASSETS / "lamp.json")
    doc.object("shadow").anchor = (0.5, -0.2)
    doc.object("lamp_rig").anchor = (0.3, 0.1)
    result = export_gltf(doc, tmp_path / "pivots.glb", base_dir=ASSETS)
    imported = import_gltf(tmp_path / "pivots.glb")
    back = imported.document
    assert imported.warnings == []
    assert back.object("shadow").anchor == pytest.approx((0.5, -0.2))
    assert back.object("lamp_rig").anchor == pytest.approx((0.3, 0.1))
    assert not any(o.name.endswith(".anchor") for o in back.objects)
    frames = np.arange(doc.frame_start, doc.frame_end + 0.5, 0.5)
    bound = error_bound(result, doc.camera.height)
    for pose, again in zip(SceneEvaluator(doc).evaluate_poses(frames),
                           SceneEvaluator(back).evaluate_poses(frames), strict=True):
        for name in ("shadow", "lamp_rig"):
            assert np.abs(again.world[name][:2] - pose.world[name][:2]).max() <= bound
        for bone, bone_pose in pose.bones.items():
            assert np.abs(again.bones[bone].head - bone_pose.head).max() <= bound
