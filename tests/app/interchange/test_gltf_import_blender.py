"""glTF files made by another tool: Blender 5.0.1's own exporter (fixtures/blender/, written
by fixtures/make_blender_fixtures.py; the suite never needs bpy).

What a 2-D document can hold must play as the file does, checked against an
independent numpy player of the specification (gltf_import_player.py) at 8 points per
frame; what it cannot hold must be reported, one warning line each."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from gltf_import_player import Player

from app.cli import main
from app.document import load
from app.images import decode_image
from app.interchange.gltf_import import import_gltf
from app.scene import SceneEvaluator
from app.skinning import skin_vertices

FIXTURES = Path(__file__).parent / "fixtures" / "blender"


def world_vertices(doc, pose, name: str) -> np.ndarray:
    obj = doc.object(name)
    v = np.asarray(obj.vertices, dtype=np.float64)
    if obj.skin is not None:
        return skin_vertices(v, np.asarray(obj.skin.joints), np.asarray(obj.skin.weights),
                             pose.skin_matrices[name])
    w = pose.world[name]
    return v @ w[:2, :2].T + w[:2, 2]


def played_and_imported(file: str, meshes: list[str]):
    """Worst distance between the player's and the document's vertices (8 points a frame,
    between whole frames so no sample sits on a STEP key), and the scene's size."""
    player = Player(FIXTURES / file)
    doc = import_gltf(FIXTURES / file).document
    frames = np.arange(doc.frame_start - 2, doc.frame_end + 2, 1 / 8) + 1 / 16
    poses = SceneEvaluator(doc).evaluate_poses(frames)
    worst, size = 0.0, 0.0
    for name in meshes:
        node = player.index(name)
        for frame, pose in zip(frames, poses, strict=True):
            want = player.vertices(node, (frame - doc.frame_start) / doc.fps)
            assert np.abs(want[:, 2]).max() < 1e-6  # the 2-D part really is in the plane
            got = world_vertices(doc, pose, name)
            worst = max(worst, float(np.abs(got - want[:, :2]).max()))
            size = max(size, float(np.ptp(want[:, :2], axis=0).max()))
    return worst, size, player, doc


def test_the_skinned_two_bone_arm_comes_back_as_an_armature_that_plays_the_same():
    worst, size, player, doc = played_and_imported("skinned_two_bones.glb", ["Arm"])
    assert set(player.kinds) >= {"LINEAR"}  # Blender bakes bone animation
    rig = doc.object("Rig")
    assert rig.kind == "armature"
    assert [(b.name, b.parent) for b in rig.bones] == [("upper", None), ("lower", "upper")]
    arm = doc.object("Arm")
    assert arm.skin is not None and arm.skin.armature == "Rig"
    # Blender's bones point along their local +y with a 3-D rest rotation; the document's
    # bones point along +x: the lower bone's head is the upper bone's tail (2, 0).
    np.testing.assert_allclose(rig.bone("lower").head, (2.0, 0.0), atol=1e-6)
    assert doc.track_for("Rig/lower/rotation") is not None
    assert worst <= 1e-5 * size


def test_step_linear_and_cubicspline_samplers_under_a_parent_play_the_same():
    worst, size, player, doc = played_and_imported("hierarchy_samplers.gltf", ["Bob", "Flag"])
    assert set(player.kinds) == {"STEP", "LINEAR", "CUBICSPLINE"}
    assert doc.object("Bob").parent == "Carrier" and doc.object("Flag").parent == "Carrier"
    kinds = {t.target: {k.interpolation for k in t.fcurve.keys} for t in doc.tracks}
    assert kinds["Flag/rotation"] == {"constant"}
    assert kinds["Carrier/location.x"] == {"linear"}
    assert kinds["Bob/scale.x"] == {"bezier"}
    assert worst <= 1e-5 * size


def test_blender_files_import_without_warnings(tmp_path, capsys):
    for name in ("skinned_two_bones.glb", "hierarchy_samplers.gltf"):
        assert main(["import", str(FIXTURES / name), "-o", str(tmp_path / "out.json"),
                     "--force", "--strict"]) == 0
        captured = capsys.readouterr()
        assert "warning" not in captured.err
        load(tmp_path / "out.json")


def test_what_3d_holds_is_reported_and_the_plane_motion_is_kept(tmp_path, capsys):
    src = FIXTURES / "rotations_3d.glb"
    player = Player(src)
    gltf = player.gltf
    tumbler = player.index("Tumbler")
    sheet_mesh = gltf["nodes"][player.index("Sheet")]["mesh"]
    cube_mesh = gltf["nodes"][tumbler]["mesh"]
    rotation_sampler = next(
        (a, ch["sampler"]) for a, anim in enumerate(gltf["animations"])
        for ch in anim["channels"] if ch["target"] == {"node": tumbler, "path": "rotation"})
    weights_channel = next(
        (a, c) for a, anim in enumerate(gltf["animations"])
        for c, ch in enumerate(anim["channels"]) if ch["target"]["path"] == "weights")
    out = tmp_path / "r.json"
    assert main(["import", str(src), "-o", str(out)]) == 0
    lines = capsys.readouterr().err.strip().splitlines()
    expected = {
        f"animations[{rotation_sampler[0]}].samplers[{rotation_sampler[1]}].output":
            "rotates about an axis other than z",
        f"animations[{weights_channel[0]}].channels[{weights_channel[1]}].target.path":
            "morph target weights",
        f"meshes[{sheet_mesh}].primitives[0].targets": "morph targets",
        f"meshes[{cube_mesh}]": "off the z = 0 plane",
        "cameras[0]": "perspective",
    }
    assert len(lines) == len(expected)
    for path, reason in expected.items():
        assert any(line.startswith(f"inbetween: warning: {src}: {path}: ") and reason in line
                   for line in lines), (path, lines)
    worst, size, _, _ = played_and_imported("rotations_3d.glb", ["Slider"])
    assert worst <= 1e-5 * size
    # The rotation's turn about z is what is kept of it.
    doc = load(out)
    assert doc.track_for("Tumbler/rotation") is not None


def test_strict_refuses_a_lossy_blender_file(tmp_path, capsys):
    out = tmp_path / "r.json"
    assert main(["import", str(FIXTURES / "rotations_3d.glb"), "-o", str(out), "--strict"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--strict" in err
    assert not out.exists()


@pytest.mark.parametrize("name", sorted(p.name for p in FIXTURES.iterdir()))
def test_fixtures_stay_small(name):
    assert (FIXTURES / name).stat().st_size < 200_000


# The pixels make_blender_fixtures.py gave the card's image (CARD_PIXELS), top row first.
CARD_PIXELS = [[(255, 0, 0, 255), (0, 255, 0, 255), (0, 0, 255, 255), (255, 255, 0, 255)],
               [(0, 255, 255, 255), (255, 0, 255, 255), (255, 255, 255, 255), (0, 0, 0, 128)]]


def test_blenders_packed_texture_comes_back_beside_the_document(tmp_path, capsys):
    out = tmp_path / "card.json"
    assert main(["import", str(FIXTURES / "textured_card.glb"), "-o", str(out)]) == 0
    assert "warning" not in capsys.readouterr().err
    card = load(out).object("Card")
    np.testing.assert_array_equal(decode_image(tmp_path / card.texture, "t"), CARD_PIXELS)
    # Blender's uv v = 0 is the image's bottom, and so is the document's (glTF's is the
    # top): each vertex's uv is where it sits on the card, u along x, v up.
    vertices, uvs = np.asarray(card.vertices), np.asarray(card.uvs)
    np.testing.assert_allclose(uvs, np.column_stack([vertices[:, 0] / 2, vertices[:, 1] + 0.5]),
                               atol=1e-6)
    worst, size, _, _ = played_and_imported("textured_card.glb", ["Card"])
    assert worst <= 1e-5 * size
