"""Hand-made glTF files (not from Blender, not from Inbetween): influences beyond four,
cameras, textures (embedded, data URI, a file beside the glTF) and what is refused."""

from __future__ import annotations

import base64
import io
import json

import numpy as np
import pytest
from PIL import Image
from test_gltf_import import Blob, write

from app.cli import main
from app.document import load
from app.images import decode_image
from app.interchange.gltf_import import import_gltf
from app.scene import SceneEvaluator
from app.skinning import skin_vertices

QUAD = np.array([[0, 0, 0], [2, 0, 0], [2, 1, 0], [0, 1, 0]], dtype=float)
QUAD_TRIANGLES = [0, 1, 2, 0, 2, 3]


def png_bytes(rgba: np.ndarray) -> bytes:
    out = io.BytesIO()
    Image.fromarray(rgba, "RGBA").save(out, "PNG")
    return out.getvalue()


PIXELS = (np.arange(3 * 4 * 4).reshape(3, 4, 4) * 5).astype(np.uint8)


def skinned_file(weights: np.ndarray, joints: np.ndarray):
    """Five joints in a row (each 0.5 along x), one quad skinned with 8 influences."""
    blob = Blob()
    pos = blob.add(QUAD, "VEC3", minmax=True)
    idx = blob.add(QUAD_TRIANGLES, "SCALAR", ctype=5123)
    j0 = blob.add(joints[:, :4], "VEC4", ctype=5123)
    j1 = blob.add(joints[:, 4:], "VEC4", ctype=5123)
    w0 = blob.add(weights[:, :4], "VEC4")
    w1 = blob.add(weights[:, 4:], "VEC4")
    ibm = np.tile(np.eye(4), (5, 1, 1))
    ibm[:, 0, 3] = -0.5 * np.arange(5)  # joint k rests at x = 0.5 k
    ibms = blob.add(ibm.transpose(0, 2, 1).reshape(5, 16), "MAT4")
    inp = blob.add([0.0, 1.0], "SCALAR", minmax=True)
    h = np.radians(30) / 2
    out = blob.add([[0, 0, 0, 1], [0, 0, np.sin(h), np.cos(h)]], "VEC4")
    nodes = [{"name": "rig", "children": [1]}]
    nodes += [{"name": f"j{k}", "translation": [0.5 if k else 0.0, 0, 0],
               **({"children": [k + 2]} if k < 4 else {})} for k in range(5)]
    nodes.append({"name": "skinned", "mesh": 0, "skin": 0})
    return blob.gltf(
        scenes=[{"nodes": [0, 6]}], nodes=nodes,
        meshes=[{"primitives": [{"attributes": {"POSITION": pos, "JOINTS_0": j0,
                                                "JOINTS_1": j1, "WEIGHTS_0": w0,
                                                "WEIGHTS_1": w1}, "indices": idx}]}],
        skins=[{"joints": [1, 2, 3, 4, 5], "inverseBindMatrices": ibms}],
        animations=[{"samplers": [{"input": inp, "output": out}],
                     "channels": [{"sampler": 0, "target": {"node": 3, "path": "rotation"}}]}])


def test_more_than_four_influences_keep_the_four_largest(tmp_path, capsys):
    rng = np.random.default_rng(3)
    weights = rng.random((4, 8))
    weights[0, 4:] = 0  # a vertex with 4 influences only
    weights /= weights.sum(axis=1, keepdims=True)
    joints = np.tile(np.array([0, 1, 2, 3, 4, 0, 1, 2]), (4, 1))
    src = write(tmp_path, skinned_file(weights, joints), "skin.gltf")
    out = tmp_path / "skin.json"
    assert main(["import", str(src), "-o", str(out)]) == 0
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert f"{src}: meshes[0].primitives[0].attributes.JOINTS_1: more than 4 influences" in err
    doc = load(out)
    mesh = doc.object("skinned")
    got = np.asarray(mesh.skin.weights)
    # The four largest of each row, over the joints they name, summing to 1.
    for row, (w, j) in enumerate(zip(weights, joints, strict=True)):
        top = np.argsort(-w, kind="stable")[:4]
        np.testing.assert_allclose(got[row], w[top] / w[top].sum(), atol=1e-6)
        bone_of_joint = {b.name: i for i, b in enumerate(doc.object("rig").bones)}
        assert [int(x) for x in np.asarray(mesh.skin.joints[row])[got[row] > 0]] == [
            bone_of_joint[f"j{j[k]}"] for k in top if w[k] > 0]
    # The 4-influence vertex plays exactly as glTF skins it (joint 2 turns 30°).
    pose = SceneEvaluator(doc).evaluate(doc.frame_start + doc.fps)
    deformed = skin_vertices(np.asarray(mesh.vertices), np.asarray(mesh.skin.joints),
                             got, pose.skin_matrices["skinned"])
    turn = np.radians(30)
    rot = np.array([[np.cos(turn), -np.sin(turn)], [np.sin(turn), np.cos(turn)]])
    worlds = [np.eye(3) for _ in range(5)]
    for k in range(5):
        local = np.eye(3)
        local[0, 2] = 0.5 if k else 0.0
        if k == 2:
            local[:2, :2] = rot
        worlds[k] = local if k == 0 else worlds[k - 1] @ local
    skin_m = [w @ np.array([[1, 0, -0.5 * k], [0, 1, 0], [0, 0, 1]])
              for k, w in enumerate(worlds)]
    want = sum(weights[0, k] * (skin_m[joints[0, k]] @ [*QUAD[0, :2], 1.0])[:2]
               for k in range(4))
    np.testing.assert_allclose(deformed[0], want, atol=1e-6)
    assert main(["import", str(src), "-o", str(out), "--force", "--strict"]) == 2


def camera_file(camera: dict, node: dict):
    blob = Blob()
    pos = blob.add(QUAD, "VEC3", minmax=True)
    return blob.gltf(scenes=[{"nodes": [0, 1]}],
                     nodes=[{"name": "quad", "mesh": 0}, {"name": "view", "camera": 0, **node}],
                     meshes=[{"primitives": [{"attributes": {"POSITION": pos}, "mode": 6}]}],
                     cameras=[camera])


def test_an_orthographic_camera_becomes_the_document_camera(tmp_path):
    cam = {"type": "orthographic", "orthographic": {"xmag": 4, "ymag": 2.5, "znear": 0.1,
                                                    "zfar": 50}}
    result = import_gltf(write(tmp_path, camera_file(cam, {"translation": [3, -1, 10]})))
    assert result.warnings == []
    assert result.document.camera.center == (3, -1) and result.document.camera.height == 5
    # A triangle fan (mode 6) of the quad is its two triangles.
    assert sorted(map(sorted, result.document.object("quad").triangles)) == [[0, 1, 2],
                                                                             [0, 2, 3]]


@pytest.mark.parametrize("camera, node, reason", [
    ({"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1}}, {},
     "cameras[0]: a 'perspective' camera"),
    ({"type": "orthographic", "orthographic": {"xmag": 1, "ymag": 1, "znear": 0.1, "zfar": 9}},
     {"rotation": [0.7071068, 0, 0, 0.7071068]}, "nodes[1].camera: the camera does not look"),
])
def test_cameras_a_document_cannot_hold_are_reported(tmp_path, camera, node, reason):
    result = import_gltf(write(tmp_path, camera_file(camera, node)))
    assert any(w.startswith(reason) for w in result.warnings), result.warnings
    assert result.document.camera.height == 10  # the default view


def textured_file(tmp_path, image: dict, blob: Blob | None = None):
    blob = blob or Blob()
    pos = blob.add(QUAD, "VEC3", minmax=True)
    uv = blob.add([[0, 1], [1, 1], [1, 0], [0, 0]], "VEC2")
    idx = blob.add(QUAD_TRIANGLES, "SCALAR", ctype=5123)
    return blob.gltf(
        scenes=[{"nodes": [0]}], nodes=[{"name": "card", "mesh": 0}],
        meshes=[{"primitives": [{"attributes": {"POSITION": pos, "TEXCOORD_0": uv},
                                 "indices": idx, "material": 0}]}],
        materials=[{"pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.5, 0.5, 0.8],
                                             "baseColorTexture": {"index": 0}}}],
        textures=[{"source": 0}], images=[image])


def embedded(blob: Blob) -> dict:
    data = png_bytes(PIXELS)
    while len(blob.data) % 4:
        blob.data.append(0)
    blob.views.append({"buffer": 0, "byteOffset": len(blob.data), "byteLength": len(data)})
    blob.data.extend(data)
    return {"bufferView": len(blob.views) - 1, "mimeType": "image/png", "name": "paper"}


@pytest.mark.parametrize("where", ["buffer_view", "data_uri", "file"])
def test_textures_come_back_as_png_files_beside_the_document(tmp_path, capsys, where):
    src_dir, out_dir = tmp_path / "in", tmp_path / "out"
    src_dir.mkdir()
    out_dir.mkdir()
    blob = Blob()
    if where == "buffer_view":
        image = embedded(blob)
    elif where == "data_uri":
        image = {"uri": "data:image/png;base64," + base64.b64encode(png_bytes(PIXELS)).decode()}
    else:
        (src_dir / "tex.png").write_bytes(png_bytes(PIXELS))
        image = {"uri": "tex.png"}
    src = write(src_dir, textured_file(tmp_path, image, blob), "card.gltf")
    out = out_dir / "shot.json"
    assert main(["import", str(src), "-o", str(out)]) == 0
    assert "warning" not in capsys.readouterr().err
    doc = load(out)
    card = doc.object("card")
    written = out_dir / card.texture
    assert written.parent == out_dir and written.name.startswith("shot.")
    np.testing.assert_array_equal(decode_image(written, "t"), PIXELS)
    # glTF's v = 0 is the image's top, the document's its bottom.
    np.testing.assert_allclose(card.uvs, [[0, 0], [1, 0], [1, 1], [0, 1]])
    assert card.props["opacity"] == pytest.approx(0.8)
    # Refused without --force the second time: the texture file exists.
    out.unlink()
    assert main(["import", str(src), "-o", str(out)]) == 2
    assert "already exists" in capsys.readouterr().err


def test_a_texture_to_standard_output_is_a_loss(tmp_path, capsys):
    blob = Blob()
    src = write(tmp_path, textured_file(tmp_path, embedded(blob), blob), "card.gltf")
    assert main(["import", str(src), "-o", "-"]) == 0
    captured = capsys.readouterr()
    assert f"inbetween: warning: {src}: textures[0]: the document goes to standard output" \
        in captured.err
    assert json.loads(captured.out)["objects"][0]["texture"] is None


@pytest.mark.parametrize("uri, reason", [
    ("../outside.png", "images[0].uri: image file '../outside.png'"),
    ("https://example.com/a.png", "images[0].uri: 'https://example.com/a.png' is not a file"),
    ("missing.png", "images[0].uri: image file 'missing.png' not found"),
])
def test_images_outside_the_folder_or_missing_are_lost_not_read(tmp_path, capsys, uri, reason):
    inner = tmp_path / "in"
    inner.mkdir()
    (tmp_path / "outside.png").write_bytes(png_bytes(PIXELS))
    src = write(inner, textured_file(tmp_path, {"uri": uri}), "card.gltf")
    out = tmp_path / "o.json"
    assert main(["import", str(src), "-o", str(out)]) == 0
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"inbetween: warning: {src}: {reason}" in err
    assert "drawn without its texture" in err
    assert load(out).object("card").texture is None and not list(tmp_path.glob("o.*.png"))
    out.unlink()
    assert main(["import", str(src), "-o", str(out), "--strict"]) == 2
    assert not out.exists()


def test_a_broken_image_is_lost_with_its_path(tmp_path, capsys):
    src = write(tmp_path, textured_file(tmp_path, {
        "uri": "data:image/png;base64," + base64.b64encode(b"\x89PNG\r\n\x1a\nbroken").decode()}),
        "card.gltf")
    assert main(["import", str(src), "-o", str(tmp_path / "o.json")]) == 0
    assert f"{src}: images[0]: " in capsys.readouterr().err


# -- keys a document cannot hold as they are -------------------------------------------


def hermite_played(times, values, a_tan, b_tan, t):
    """glTF's CUBICSPLINE (Appendix C) at times ``t``, for one component."""
    k = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2)
    td = times[k + 1] - times[k]
    s = (t - times[k]) / td
    return ((2 * s**3 - 3 * s**2 + 1) * values[k] + td * (s**3 - 2 * s**2 + s) * b_tan[k]
            + (-2 * s**3 + 3 * s**2) * values[k + 1] + td * (s**3 - s**2) * a_tan[k + 1])


def cubic_file(times, values, slopes):
    v = np.zeros((len(times), 3, 3))
    v[:, 0, 0], v[:, 1, 0], v[:, 2, 0] = slopes, values, slopes
    v[:, :, 1] = 0.0
    v[:, 1, 2] = 1.0
    from test_gltf_import import one_channel
    return one_channel("scale", "CUBICSPLINE", times, v.reshape(-1, 3))


def test_keys_closer_than_a_document_keeps_are_refitted_or_reported(tmp_path):
    # Smooth: keys 1/200 frame apart on a gentle curve are refitted silently.
    frames = np.concatenate([[1.0], 10 + np.arange(4) / 200, [30.0]])
    times = (frames - 1) / 24
    values = 1 + 0.3 * np.sin(times)
    slopes = 0.3 * np.cos(times)
    src = write(tmp_path, cubic_file(times, values, slopes), "smooth.gltf")
    result = import_gltf(src)
    keys = [k.frame for k in result.document.track_for("a/scale.x").fcurve.keys]
    assert min(np.diff(keys)) >= 1 / 64 and result.warnings == []
    t = np.linspace(times[0], times[-1], 3001)
    got = result.document.track_for("a/scale.x").fcurve.evaluate(1 + t * 24)
    assert np.abs(got - hermite_played(times, values, slopes, slopes, t)).max() <= 1e-5 * 0.3
    # A jump over 1/200 frame cannot be held: refitted, and reported with the error.
    values = np.array([1.0, 1.0, 2.0, 2.0, 2.0, 2.0])
    slopes = np.zeros(6)
    src = write(tmp_path, cubic_file(times, values, slopes), "jump.gltf")
    result = import_gltf(src)
    assert len(result.warnings) == 1
    assert result.warnings[0].startswith("animations[0].samplers[0].input: keys 0.005 frames "
                                         "apart") and "a/scale.x refitted" in result.warnings[0]


def test_a_mesh_under_a_bone_is_bound_to_that_bone(tmp_path):
    # A document object cannot follow a bone: the node becomes a bone and its mesh a mesh
    # skinned to it alone, so it moves as glTF moves it (here under a turning joint, with a
    # 3-D rest rotation of its own: its quad lies in its x–z plane, turned into the picture).
    from gltf_import_player import Player

    gltf = skinned_file(np.tile([1.0, 0, 0, 0, 0, 0, 0, 0], (4, 1)),
                        np.zeros((4, 8), dtype=int))
    data = base64.b64decode(gltf["buffers"][0]["uri"].split(",", 1)[1])
    xz = np.array([[0, 0, 0], [2, 0, 0], [2, 0, -1], [0, 0, -1]], dtype="<f4")
    gltf["bufferViews"].append({"buffer": 0, "byteOffset": len(data), "byteLength": 48})
    data += xz.tobytes()
    gltf["buffers"][0] = {"byteLength": len(data), "uri": "data:application/octet-stream;"
                          "base64," + base64.b64encode(data).decode()}
    gltf["accessors"].append({"bufferView": len(gltf["bufferViews"]) - 1,
                              "componentType": 5126, "count": 4, "type": "VEC3",
                              "min": [0, 0, -1], "max": [2, 0, 0]})
    gltf["meshes"].append({"primitives": [{"attributes": {"POSITION": len(gltf["accessors"])
                                                          - 1}, "indices": 1}]})
    half = np.sqrt(0.5)
    gltf["nodes"].append({"name": "badge", "mesh": 1, "translation": [0.2, 0.3, 0],
                          "rotation": [half, 0, 0, half]})
    gltf["nodes"][3].setdefault("children", []).append(len(gltf["nodes"]) - 1)
    src = write(tmp_path, gltf, "badge.gltf")
    result = import_gltf(src)
    assert result.warnings == []
    doc = result.document
    badge = doc.object("badge")
    assert badge.skin is not None and badge.parent == "rig"
    assert {b.name for b in doc.object("rig").bones} >= {"j2", "badge"}
    player = Player(src)
    frames = np.linspace(doc.frame_start, doc.frame_end, 33)
    for frame, pose in zip(frames, SceneEvaluator(doc).evaluate_poses(frames), strict=True):
        got = skin_vertices(np.asarray(badge.vertices), np.asarray(badge.skin.joints),
                            np.asarray(badge.skin.weights), pose.skin_matrices["badge"])
        want = player.vertices(player.index("badge"), (frame - doc.frame_start) / doc.fps)
        assert np.abs(want[:, 2]).max() < 1e-6  # it does lie in the picture
        np.testing.assert_allclose(got, want[:, :2], atol=1e-6)


def _skin_case(change):
    gltf = skinned_file(np.full((4, 8), 1 / 8), np.tile([0, 1, 2, 3, 4, 0, 1, 2], (4, 1)))
    change(gltf)
    return gltf


def _singular_ibm(gltf):
    data = bytearray(base64.b64decode(gltf["buffers"][0]["uri"].split(",", 1)[1]))
    view = gltf["bufferViews"][gltf["accessors"][gltf["skins"][0]["inverseBindMatrices"]]
                               ["bufferView"]]
    # Joint 0's matrix: affine (last row 0, 0, 0, 1) with a zero linear part.
    data[view["byteOffset"]:view["byteOffset"] + 64] = np.diag([0, 0, 0, 1.0]).astype(
        "<f4").tobytes()
    gltf["buffers"][0]["uri"] = ("data:application/octet-stream;base64,"
                                 + base64.b64encode(bytes(data)).decode())


SKIN_REFUSALS = {
    "joints_not_an_array": (lambda g: g["skins"][0].update(joints=3), "skins[0].joints",
                            "must be a non-empty array"),
    "joint_twice": (lambda g: g["skins"][0].update(joints=[1, 1, 2, 3, 4]), "skins[0].joints",
                    "names a node twice"),
    "dangling_joint": (lambda g: g["skins"][0]["joints"].__setitem__(0, 99),
                       "skins[0].joints[0]", "nodes index 99 does not exist"),
    "joint_index_past_the_skin": (lambda g: g["skins"][0].update(joints=[1, 2]),
                                  "meshes[0].primitives[0].attributes.JOINTS_0",
                                  "a joint is outside 0..1"),
    "singular_bind_matrix": (_singular_ibm, "skins[0].inverseBindMatrices",
                             "matrix 0 cannot be inverted"),
    "no_weights": (lambda g: g["meshes"][0]["primitives"][0]["attributes"].pop("WEIGHTS_0"),
                   "meshes[0].primitives[0].attributes", "needs JOINTS_0 and WEIGHTS_0"),
}


@pytest.mark.parametrize("case", sorted(SKIN_REFUSALS))
def test_malformed_skins_are_refused_with_their_json_path(tmp_path, capsys, case):
    change, json_path, reason = SKIN_REFUSALS[case]
    src = write(tmp_path, _skin_case(change), "skin.gltf")
    out = tmp_path / "out.json"
    assert main(["import", str(src), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"inbetween: error: {src}: {json_path}: ")
    assert reason in err and not out.exists()


def test_a_textured_document_round_trips_its_texture_and_uvs(tmp_path, capsys):
    from app.document import loads
    from app.interchange.gltf_export import export_gltf

    src_dir, out_dir = tmp_path / "doc", tmp_path / "out"
    src_dir.mkdir()
    out_dir.mkdir()
    (src_dir / "paper.png").write_bytes(png_bytes(PIXELS))
    doc = loads(json.dumps({
        "format": "inbetween", "version": 2, "fps": 24, "frame_start": 1, "frame_end": 10,
        "objects": [{"name": "card", "kind": "mesh", "color": [1, 0.5, 0.25],
                     "vertices": [[0, 0], [2, 0], [2, 1], [0, 1]],
                     "triangles": [[0, 1, 2], [0, 2, 3]],
                     "uvs": [[0, 0], [1, 0], [1, 1], [0, 1]], "texture": "paper.png"}],
        "tracks": [{"target": "card/location.x",
                    "keys": [{"frame": 1, "value": 0}, {"frame": 10, "value": 3}]}]}))
    export_gltf(doc, src_dir / "card.glb", base_dir=src_dir)
    out = out_dir / "card.json"
    assert main(["import", str(src_dir / "card.glb"), "-o", str(out)]) == 0
    assert "warning" not in capsys.readouterr().err
    card = load(out).object("card")
    np.testing.assert_array_equal(decode_image(out_dir / card.texture, "t"), PIXELS)
    np.testing.assert_allclose(card.uvs, doc.object("card").uvs, atol=1e-6)
    np.testing.assert_allclose(card.color, (1, 0.5, 0.25), atol=1e-6)
