"""Spine export: the curve mapping against the spline evaluator, and the exported demos
played by the official Spine runtime (spine-core 4.2 under Node) against the scene.

The runtime check needs ``npm ci --prefix tests/app/interchange/spine_runtime``
(installed by ``make test``); without Node or that install those tests fail.
"""

from __future__ import annotations

import functools
import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from app.document import Document
from app.interchange.spine import SpineExportError, build_spine, export_spine
from app.interchange.spine_curves import (
    POLYLINE_PIECES,
    bezier_points,
    polyline_error,
    refine,
    spine_keys,
    split_bezier,
    split_for_playback,
    track_pieces,
)
from app.render import geometry
from app.skinning import skin_vertices
from spline.fcurve import FCurve

ROOT = Path(__file__).resolve().parents[3]
ASSETS = ROOT / "assets"
RUNTIME = Path(__file__).resolve().parent / "spine_runtime"
DEMOS = ["ball", "lamp", "pendulum", "tail"]
# Every bone and vertex within this share of the scene size (the camera height).
POSITION_TOLERANCE = 1e-4
# Opacity within this (plus the 8-bit setup colour, never shown after time 0).
ALPHA_TOLERANCE = 1e-4


def load(name: str) -> Document:
    return Document.from_dict(json.loads((ASSETS / f"{name}.json").read_text()))


# ----------------------------------------------------------------------------
# Spine's own playback of a curve, re-implemented from Animation.ts for the
# curve tests (the runtime tests below use the real thing).
# ----------------------------------------------------------------------------


def spine_play(keys: list[dict], times: np.ndarray) -> np.ndarray:
    """CurveTimeline1.getCurveValue: linear, stepped, or the 10-piece Bézier polyline."""
    out = np.empty(len(times))
    for n, t in enumerate(times):
        k = max(0, int(np.searchsorted([key["time"] for key in keys], t, side="right")) - 1)
        if k >= len(keys) - 1:
            out[n] = keys[-1]["value"]
            continue
        k0, k1 = keys[k], keys[k + 1]
        curve = k0.get("curve")
        if curve == "stepped":
            out[n] = k0["value"]
            continue
        if curve is None:
            xs, ys = [k0["time"], k1["time"]], [k0["value"], k1["value"]]
        else:
            P = np.array([[k0["time"], k0["value"]], curve[:2], curve[2:], [k1["time"],
                                                                          k1["value"]]])
            pts = bezier_points(P, np.linspace(0, 1, POLYLINE_PIECES + 1))
            xs, ys = pts[:, 0], pts[:, 1]
        out[n] = np.interp(t, xs, ys)
    return out


def test_de_casteljau_split_is_the_same_curve():
    P = np.array([[0.0, 0.0], [0.9, 2.0], [0.2, -1.0], [1.0, 1.0]])
    left, right = split_bezier(P, 0.3)
    u = np.linspace(0, 1, 11)
    assert np.allclose(bezier_points(left, u), bezier_points(P, 0.3 * u), atol=1e-14)
    assert np.allclose(bezier_points(right, u), bezier_points(P, 0.3 + 0.7 * u), atol=1e-14)


def test_polyline_error_of_an_ease_and_halving():
    # An ease in/out over one unit: the 10-piece polyline is off by ~0.7 % of the change
    # (the reference's figure); each halving cuts that about four times.
    P = np.array([[0.0, 0.0], [0.4, 0.0], [0.6, 1.0], [1.0, 1.0]])
    err = polyline_error(P)
    assert 0.003 < err < 0.012
    halves = split_bezier(P, 0.5)
    assert max(polyline_error(h) for h in halves) < err / 3
    pieces = split_for_playback(P, 1e-5)
    assert all(polyline_error(p) <= 1e-5 for p in pieces)
    # and the pieces are still exactly the curve
    t = np.linspace(0, 1, 50)
    dense = np.concatenate([bezier_points(p, np.linspace(0, 1, 50)) for p in pieces])
    assert np.allclose(np.interp(t, dense[:, 0], dense[:, 1]),
                       np.interp(t, *bezier_points(P, np.linspace(0, 1, 5000)).T), atol=1e-6)


def curve_from(keys: list[dict], **settings) -> FCurve:
    return FCurve.from_dict({"keys": keys, **settings})


@pytest.mark.parametrize("settings", [
    {"extrapolation": "constant"},
    {"extrapolation": "linear"},
])
def test_track_pieces_play_the_curve_within_tolerance(settings):
    # free handles far from 1/3, an overlong handle (Blender's correction), a step and a line
    keys = [
        {"frame": 1, "value": 0.0, "interpolation": "bezier", "handle_left_type": "free",
         "handle_right_type": "free", "handle_left": [0, 0], "handle_right": [9, 3.0]},
        {"frame": 7, "value": 2.0, "interpolation": "constant", "handle_left_type": "free",
         "handle_right_type": "free", "handle_left": [6.5, 2.5], "handle_right": [8, 2]},
        {"frame": 10, "value": -1.0, "interpolation": "linear"},
        {"frame": 15, "value": 4.0, "interpolation": "bezier"},
        {"frame": 22, "value": 1.0},
    ]
    curve = curve_from(keys, **settings)
    start, end, fps, tol = -2.0, 25.5, 24.0, 1e-5
    pieces = refine(track_pieces(curve, start, end), tol)
    keys_out = spine_keys(pieces, start, fps, a=2.0, b=-1.0)
    assert keys_out[0]["time"] == 0.0
    assert keys_out[-1]["time"] == pytest.approx((end - start) / fps)
    frames = np.linspace(start, end, 4001)
    frames = frames[np.abs(frames - 7.0) > 1e-3]  # the step itself
    played = spine_play(keys_out, (frames - start) / fps)
    expected = 2.0 * curve.evaluate(frames) - 1.0
    assert np.max(np.abs(played - expected)) < 2 * tol + 1e-5


def test_track_pieces_refuse_easings():
    ease = curve_from([{"frame": 1, "value": 0.0, "interpolation": "sine"},
                       {"frame": 9, "value": 1.0}])
    assert track_pieces(ease, 1, 9) is None


@pytest.mark.parametrize("mode", ["repeat", "repeat_offset", "mirror"])
def test_cycles_unroll_exactly(mode):
    keys = [
        {"frame": 3, "value": 0.0, "interpolation": "linear"},
        {"frame": 6, "value": 1.5},
        {"frame": 11, "value": -0.5, "handle_left_type": "free", "handle_right_type": "free",
         "handle_left": [9.0, 1.0], "handle_right": [12.0, -1.0]},
    ]
    curve = curve_from(keys, cycles={"before": mode, "after": mode})
    start, end, fps, tol = -20.0, 40.0, 24.0, 1e-5
    pieces = track_pieces(curve, start, end)
    assert pieces is not None
    keys_out = spine_keys(refine(pieces, tol), start, fps)
    frames = np.linspace(start, end, 6007)
    played = spine_play(keys_out, (frames - start) / fps)
    assert np.max(np.abs(played - curve.evaluate(frames))) < 2 * tol + 1e-5


def test_mirrored_steps_are_resampled():
    curve = curve_from([{"frame": 1, "value": 0.0, "interpolation": "constant"},
                        {"frame": 5, "value": 1.0}],
                       cycles={"before": "mirror", "after": "mirror"})
    assert track_pieces(curve, 1, 20) is None
    assert track_pieces(curve, 1, 5) is not None  # inside the keys nothing is mirrored


# ----------------------------------------------------------------------------
# The file
# ----------------------------------------------------------------------------


def test_skeleton_header_bones_and_draw_order():
    doc = load("lamp")
    data, result = build_spine(doc)
    skel = data["skeleton"]
    assert skel["spine"].startswith("4.2.")
    assert skel["height"] == doc.camera.height and skel["fps"] == doc.fps
    names = [b["name"] for b in data["bones"]]
    for k, bone in enumerate(data["bones"]):
        if "parent" in bone:
            assert names.index(bone["parent"]) < k  # parents first
    arm = next(o for o in doc.objects if o.kind == "armature")
    upper = next(b for b in data["bones"] if b["name"] == f"{arm.name}/{arm.bones[0].name}")
    assert upper["length"] == arm.bones[0].length
    zs = [doc.object(s["name"]).z for s in data["slots"]]
    assert zs == sorted(zs)
    assert result.bones == len(data["bones"]) and result.slots == len(data["slots"])
    assert result.warnings == []


def _with_missing_texture() -> Document:
    doc = load("lamp")
    mesh = next(o for o in doc.objects if o.kind == "mesh" and o.skin is None) \
        if any(o.kind == "mesh" and o.skin is None for o in doc.objects) \
        else next(o for o in doc.objects if o.kind == "mesh")
    mesh.texture = "wood.png"
    mesh.uvs = [(0.0, 0.0)] * len(mesh.vertices)
    return doc


def test_texture_without_an_atlas_is_a_warning_and_strict_an_error():
    # (standard output has no place for an atlas: the texture is only named)
    doc = _with_missing_texture()
    _, result = build_spine(doc)
    assert len(result.warnings) == 1 and "wood.png" in result.warnings[0]
    assert "\n" not in result.warnings[0]
    with pytest.raises(SpineExportError, match="wood.png"):
        build_spine(doc, strict=True)


def test_a_missing_texture_is_a_one_line_error_and_nothing_is_written(tmp_path):
    with pytest.raises(SpineExportError, match="wood.png") as err:
        export_spine(_with_missing_texture(), tmp_path / "out.json", base_dir=tmp_path)
    assert "\n" not in str(err.value)
    assert list(tmp_path.iterdir()) == []


# ----------------------------------------------------------------------------
# Played by the official runtime
# ----------------------------------------------------------------------------

NODE = shutil.which("node")
INSTALLED = (RUNTIME / "node_modules" / "@esotericsoftware" / "spine-core").is_dir()
INSTALL = "npm ci --prefix tests/app/interchange/spine_runtime (make test does it)"


def needs_runtime(test):
    """The runtime tests fail, not skip, without the runtime: `make test` installs it."""

    def wrapper(*args, **kwargs):
        if NODE is None:
            pytest.fail(f"node is not installed: the Spine runtime runs on Node.js; then {INSTALL}")
        if not INSTALLED:
            pytest.fail(f"the Spine runtime (spine-core) is not installed: run {INSTALL}")
        return test(*args, **kwargs)

    return functools.wraps(test)(wrapper)


def play(path: Path, times: np.ndarray, atlas: Path | None = None) -> dict:
    proc = subprocess.run(
        [NODE, str(RUNTIME / "play_spine.mjs"), *(["--atlas", str(atlas)] if atlas else []),
         str(path), "animation", *(repr(float(t)) for t in times)],
        capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def local_shape(obj) -> np.ndarray | None:
    """The object's vertices in its own space, in the order Spine holds them."""
    if obj.kind == "circle":
        v, _ = geometry.circle(float(obj.radius))
        return np.vstack([v[1:], v[:1]])  # hull first: the ring, then the centre
    if obj.kind == "rectangle":
        return geometry.rectangle(float(obj.width), float(obj.height))[0]
    if obj.kind in ("polygon", "mesh"):
        return np.asarray(obj.points if obj.kind == "polygon" else obj.vertices,
                          dtype=np.float64).reshape(-1, 2)
    return None


def scene_reference(doc: Document, frames: np.ndarray):
    """World bone positions, mesh vertices and opacities from the scene evaluator."""
    from app.scene import SceneEvaluator

    evaluator = SceneEvaluator(doc)
    poses = evaluator.evaluate_poses(frames)
    bones: dict[str, list] = {}
    vertices: dict[str, list] = {}
    alpha: dict[str, list] = {}
    for pose in poses:
        for obj in doc.objects:
            # an object's bone sits on its anchor (the point its location places)
            bones.setdefault(obj.name, []).append(
                (pose.world[obj.name] @ [*obj.anchor, 1.0])[:2])
            alpha.setdefault(obj.name, []).append(pose.opacity[obj.name])
            for bone in obj.bones:
                bones.setdefault(f"{obj.name}/{bone.name}", []).append(
                    pose.bones[(obj.name, bone.name)].head)
            local = local_shape(obj)
            if local is None:
                continue
            if obj.kind == "mesh" and obj.skin is not None:
                world = skin_vertices(local, obj.skin.joints, obj.skin.weights,
                                      pose.skin_matrices[obj.name])
            else:
                m = pose.world[obj.name]
                world = local @ m[:2, :2].T + m[:2, 2]
            vertices.setdefault(obj.name, []).append(world)
    return ({k: np.array(v) for k, v in bones.items()},
            {k: np.array(v) for k, v in vertices.items()},
            {k: np.array(v) for k, v in alpha.items()})


def runtime_errors(name: str, tmp_path: Path) -> dict:
    doc = load(name)
    out = tmp_path / f"{name}.json"
    export_spine(doc, out, base_dir=ASSETS)
    # every frame, and the half frames between them (players run between frames too)
    frames = np.arange(doc.frame_start, doc.frame_end + 0.25, 0.5)
    played = play(out, (frames - doc.frame_start) / doc.fps)
    bones, vertices, alpha = scene_reference(doc, frames)
    size = float(doc.camera.height)
    worst = {"bone": 0.0, "vertex": 0.0, "alpha": 0.0}
    for bone, expected in bones.items():
        got = np.array(played["bones"][bone])
        worst["bone"] = max(worst["bone"], float(np.max(np.abs(got - expected))) / size)
    for slot, expected in vertices.items():
        got = np.array(played["vertices"][slot]).reshape(expected.shape)
        worst["vertex"] = max(worst["vertex"], float(np.max(np.abs(got - expected))) / size)
        worst["alpha"] = max(worst["alpha"], float(np.max(np.abs(
            np.array(played["alpha"][slot]) - alpha[slot]))))
    assert set(played["vertices"]) == set(vertices)  # every shape has its slot
    return worst


@needs_runtime
@pytest.mark.parametrize("name", DEMOS)
def test_runtime_plays_the_scene(name, tmp_path):
    worst = runtime_errors(name, tmp_path)
    print(f"{name}: worst bone {worst['bone']:.2e}, vertex {worst['vertex']:.2e} of the "
          f"scene size, alpha {worst['alpha']:.2e}")
    assert worst["bone"] <= POSITION_TOLERANCE
    assert worst["vertex"] <= POSITION_TOLERANCE
    assert worst["alpha"] <= ALPHA_TOLERANCE


def synthetic() -> dict:
    """Every kind of channel the demos lack: steps, lines, an easing, animated squash
    on a parent, opacity under a fading parent, a mirrored scale, polygons, a
    rectangle and a bone chain with animated bone scale."""
    def key(frame, value, interpolation="bezier", **extra):
        return {"frame": frame, "value": value, "interpolation": interpolation, **extra}

    objects = [
        {"name": "rig", "kind": "empty", "location.x": 1.0, "rotation": 10.0, "z": 0},
        {"name": "box", "kind": "rectangle", "parent": "rig", "width": 2.0, "height": 1.0,
         "location.y": 1.5, "scale.y": -1.0, "z": 2},
        {"name": "kite", "kind": "polygon", "parent": "box", "z": 1, "opacity": 0.7,
         "points": [[0.5, 0.0], [0.0, 0.4], [-0.6, 0.0], [0.0, -0.3]]},
        {"name": "arm", "kind": "armature", "location.x": -3.0, "z": 3,
         "bones": [{"name": "a", "head": [0.0, 0.0], "length": 1.5, "rest_rotation": 30},
                   {"name": "b", "parent": "a", "head": [1.5, 0.0], "length": 1.0,
                    "rest_rotation": -45, "scale.x": 1.2}]},
    ]
    tracks = [
        {"target": "rig/location.y", "keys": [key(1, 0.0, "constant"), key(10, 2.0, "linear"),
                                              key(20, -1.0), key(30, 1.0)]},
        {"target": "rig/squash", "keys": [key(1, 1.0), key(15, 0.6), key(30, 1.1)]},
        {"target": "rig/opacity", "keys": [key(1, 1.0), key(30, 0.2)]},
        {"target": "box/rotation", "keys": [key(1, 0.0, "sine", easing="ease_in_out"),
                                            key(30, 200.0)]},
        {"target": "kite/scale.x", "keys": [key(5, 1.0), key(25, 2.0)],
         "extrapolation": "linear"},
        {"target": "kite/location.x", "keys": [key(1, 0.0, "constant"), key(10, 0.5, "linear"),
                                               key(20, 0.2), key(28, -0.3)]},
        {"target": "arm/a/rotation", "keys": [key(1, 0.0), key(30, 60.0)]},
        {"target": "arm/b/scale.y", "keys": [key(1, 1.0), key(30, 0.5)]},
        {"target": "arm/b/location.x", "keys": [key(1, 0.0, "linear"), key(30, 0.4)]},
    ]
    return {"format": "inbetween", "version": 1, "fps": 24, "frame_start": 1,
            "frame_end": 30, "camera": {"center": [0, 0], "height": 10},
            "objects": objects, "tracks": tracks}


def collapsed() -> dict:
    """:func:`synthetic` with scales of 0: static (a shape, a bone) and animated from 0."""
    data = synthetic()
    data["objects"][2]["scale.y"] = 0.0
    data["objects"][3]["bones"][1]["scale.x"] = 0.0
    data["tracks"].append({"target": "box/scale.x", "keys": [{"frame": 1, "value": 0.0},
                                                             {"frame": 20, "value": 1.0}]})
    return data


def assert_runtime_plays_like_the_scene(out: Path, doc: Document, alpha: bool = False) -> None:
    """The runtime plays ``out`` (``doc`` exported, frames 1 to 30) at every quarter frame
    as the scene evaluator poses ``doc``: bones and vertices within 1e-4 of the scene's
    size (and, with ``alpha``, opacities within 1e-4)."""
    frames = np.arange(1.0, 30.01, 0.25)
    frames = frames[np.abs(frames - 10.0) > 1e-9]  # the step itself (either value is right)
    played = play(out, (frames - 1.0) / doc.fps)
    bones, vertices, opacity = scene_reference(doc, frames)
    size = float(doc.camera.height)
    for bone, expected in bones.items():
        assert np.max(np.abs(np.array(played["bones"][bone]) - expected)) <= 1e-4 * size, bone
    for slot, expected in vertices.items():
        got = np.array(played["vertices"][slot]).reshape(expected.shape)
        assert np.max(np.abs(got - expected)) <= 1e-4 * size, slot
        if alpha:
            assert np.max(np.abs(np.array(played["alpha"][slot]) - opacity[slot])) <= 1e-4, slot


@needs_runtime
@pytest.mark.parametrize("make", [synthetic, collapsed])
def test_runtime_plays_every_kind_of_channel(tmp_path, make):
    doc = Document.from_dict(make())
    out = tmp_path / "synthetic.json"
    result = export_spine(doc, out)
    assert result.warnings == []
    assert result.exact_timelines > 0 and result.resampled_timelines > 0
    assert_runtime_plays_like_the_scene(out, doc, alpha=True)


def anchored() -> dict:
    """:func:`synthetic` in format 2 with pivots: on a parent (rig), a plain child (box),
    a grandchild with auto stretch (kite, derived), and the armature."""
    data = synthetic()
    data["version"] = 2
    anchors = {"rig": [0.5, -0.25], "box": [-0.75, 0.3], "kite": [0.2, 0.1], "arm": [1.0, 0.5]}
    for o in data["objects"]:
        o["anchor"] = anchors[o["name"]]
    data["objects"][2]["auto_stretch"] = 0.3
    data["tracks"].append({"target": "box/scale.x", "keys": [
        {"frame": 1, "value": 1.0}, {"frame": 30, "value": 1.6}]})
    return data


@needs_runtime
def test_runtime_plays_object_anchors(tmp_path):
    doc = Document.from_dict(anchored())
    assert any(o.anchor != (0.0, 0.0) for o in doc.objects)
    out = tmp_path / "anchored.json"
    data, _ = build_spine(doc)
    bones = {b["name"]: b for b in data["bones"]}
    # the box's bone stands on its anchor: its setup place is its location less the
    # parent's anchor, and its attachment is shifted by its own anchor
    box = next(o for o in doc.objects if o.name == "box")
    assert bones["box"]["x"] == pytest.approx(box.props["location.x"] - 0.5)
    assert bones["box"]["y"] == pytest.approx(box.props["location.y"] + 0.25)
    export_spine(doc, out)
    assert_runtime_plays_like_the_scene(out, doc)


def test_derived_motion_under_a_collapsed_parent_is_one_line_error():
    data = synthetic()
    data["objects"][0]["scale.x"] = 0.0  # rig: squash (animated) makes box's parent singular
    data["objects"][1]["auto_stretch"] = 0.5  # box: derived, under the collapsed rig
    with pytest.raises(SpineExportError) as err:
        build_spine(data)
    message = str(err.value)
    assert "'box'" in message and "\n" not in message


# ----------------------------------------------------------------------------
# Textures: an atlas beside the skeleton, loaded by the runtime's atlas loader
# ----------------------------------------------------------------------------


def _textured_doc(tmp_path: Path) -> tuple[Document, dict[str, np.ndarray]]:
    """Three textured meshes over two images (one shared), vertices on pixel centres."""
    from PIL import Image

    rng = np.random.default_rng(7)
    images = {"wood.png": rng.integers(0, 256, (4, 8, 4), dtype=np.uint8),
              "sub/stone.png": rng.integers(0, 256, (6, 3, 4), dtype=np.uint8)}
    (tmp_path / "sub").mkdir()
    for name, pixels in images.items():
        pixels[..., 3] = 255
        Image.fromarray(pixels, "RGBA").save(tmp_path / name)

    def mesh(name, texture, cells, **extra):
        h, w = images[texture].shape[:2]
        uvs = [[(i + 0.5) / w, (j + 0.5) / h] for i, j in cells]
        return {"name": name, "kind": "mesh", "texture": texture, "uvs": uvs,
                "vertices": [[u * 4 - 2, v * 2 - 1] for u, v in uvs],
                "triangles": [[0, 1, 2], [0, 2, 3]], **extra}

    objects = [mesh("plank", "wood.png", [(0, 0), (7, 0), (7, 3), (0, 3)], rotation=15),
               mesh("chip", "wood.png", [(2, 1), (5, 1), (5, 2), (2, 2)], z=1),
               mesh("rock", "sub/stone.png", [(0, 0), (2, 0), (2, 5), (0, 5)], z=2,
                    color=[1.0, 0.5, 0.25])]
    tracks = [{"target": "rock/rotation", "keys": [{"frame": 1, "value": 0.0},
                                                   {"frame": 24, "value": 90.0}]}]
    doc = Document.from_dict({"format": "inbetween", "version": 1, "fps": 24, "frame_start": 1,
                              "frame_end": 24, "camera": {"center": [0, 0], "height": 10},
                              "objects": objects, "tracks": tracks})
    return doc, images


@needs_runtime
def test_textures_are_packed_into_an_atlas_the_runtime_loads(tmp_path):
    from PIL import Image

    doc, images = _textured_doc(tmp_path)
    out = tmp_path / "skel.json"
    result = export_spine(doc, out, base_dir=tmp_path)
    assert result.warnings == []
    assert sorted(p.name for p in result.files) == ["skel.atlas", "skel.json", "skel.png"]
    page = np.asarray(Image.open(tmp_path / "skel.png").convert("RGBA"))
    frames = np.array([1.0, 12.5, 24.0])
    played = play(out, (frames - 1.0) / doc.fps, atlas=tmp_path / "skel.atlas")
    assert set(played["regions"]) == {"plank", "chip", "rock"}
    # two images, two regions: the meshes sharing one share its region
    assert played["regions"]["plank"]["name"] == played["regions"]["chip"]["name"]
    assert played["regions"]["rock"]["name"] != played["regions"]["plank"]["name"]
    for o in doc.objects:
        region = played["regions"][o.name]
        assert region["page"] == "skel.png"
        assert region["pageSize"] == [page.shape[1], page.shape[0]]
        source = images[o.texture]
        h, w = source.shape[:2]
        assert region["bounds"][2:] == [w, h]
        # every vertex reads, through the runtime's page uvs, the texel it names
        on_page = np.array(region["uvs"]).reshape(-1, 2) * [page.shape[1], page.shape[0]]
        for (u, v), (pu, pv) in zip(o.uvs, on_page, strict=True):
            expected = source[int((1.0 - v) * h), int(u * w)]
            assert np.array_equal(page[int(pv), int(pu)], expected), (o.name, u, v)
    # and the motion is what the scene shows, loaded through the atlas
    _, vertices, _ = scene_reference(doc, frames)
    for slot, expected in vertices.items():
        got = np.array(played["vertices"][slot]).reshape(expected.shape)
        assert np.max(np.abs(got - expected)) <= 1e-4 * float(doc.camera.height), slot


def test_the_atlas_is_not_written_when_the_skeleton_cannot_be(tmp_path):
    doc, _ = _textured_doc(tmp_path)
    (tmp_path / "skel.atlas").symlink_to(tmp_path / "elsewhere")
    with pytest.raises(OSError):
        export_spine(doc, tmp_path / "skel.json", base_dir=tmp_path)
    assert not (tmp_path / "skel.png").exists() and not (tmp_path / "skel.json").exists()


# ----------------------------------------------------------------------------
# IK constraints: played by the runtime's IkConstraint against the scene's IK
# ----------------------------------------------------------------------------


def rigged() -> dict:
    """An arm (two-bone IK to a moving object, bend clockwise, ik_mix animated 1 → 0.3)
    and a tail (one-bone IK to a bone of the arm, with stretch), under an anchored,
    turning armature."""
    def key(frame, value):
        return {"frame": frame, "value": value}

    bones = [
        {"name": "upper", "head": [0.0, 0.0], "length": 2.0, "rest_rotation": 20},
        {"name": "lower", "parent": "upper", "head": [2.0, 0.0], "length": 1.5,
         "rest_rotation": -30,
         "ik": {"target": {"object": "hand_target"}, "chain": 2, "bend": -1, "pole": None,
                "stretch": False}},
        {"name": "tail", "head": [-0.5, 0.0], "length": 1.0, "rest_rotation": 180,
         "ik": {"target": {"bone": "lower"}, "chain": 1, "bend": 1, "pole": None,
                "stretch": True}},
    ]
    objects = [
        {"name": "arm", "kind": "armature", "anchor": [0.5, 0.0], "bones": bones},
        {"name": "hand_target", "kind": "empty", "anchor": [0.2, -0.1]},
        {"name": "forearm", "kind": "mesh", "z": 1,
         "vertices": [[2.0, -0.2], [3.5, -0.2], [3.5, 0.2], [2.0, 0.2]],
         "triangles": [[0, 1, 2], [0, 2, 3]],
         "skin": {"armature": "arm", "joints": [[1, 0, 0, 0]] * 4,
                  "weights": [[1.0, 0.0, 0.0, 0.0]] * 4}},
    ]
    tracks = [
        {"target": "hand_target/location.x", "keys": [key(1, 2.5), key(30, -1.0)]},
        {"target": "hand_target/location.y", "keys": [key(1, 1.0), key(15, 2.5), key(30, 0.5)]},
        {"target": "arm/rotation", "keys": [key(1, 0.0), key(30, 25.0)]},
        {"target": "arm/lower/ik_mix", "keys": [key(1, 1.0), key(20, 1.0), key(30, 0.3)]},
        {"target": "arm/upper/rotation", "keys": [key(1, 0.0), key(30, 40.0)]},
    ]
    return {"format": "inbetween", "version": 2, "fps": 24, "frame_start": 1,
            "frame_end": 30, "camera": {"center": [0, 0], "height": 10},
            "objects": objects, "tracks": tracks}


@needs_runtime
def test_runtime_plays_ik_constraints(tmp_path):
    from app.scene import SceneEvaluator

    doc = Document.from_dict(rigged())
    out = tmp_path / "rigged.json"
    result = export_spine(doc, out)
    assert result.warnings == []
    data = json.loads(out.read_text())
    arm_ik = {c["name"]: c for c in data["ik"]}
    assert arm_ik["arm/lower"]["bones"] == ["arm/upper", "arm/lower"]
    assert arm_ik["arm/lower"]["target"] == "hand_target"
    assert arm_ik["arm/lower"]["bendPositive"] is False
    assert arm_ik["arm/tail"]["target"] == "arm/lower" and arm_ik["arm/tail"]["stretch"]
    assert [k["mix"] for k in data["animations"]["animation"]["ik"]["arm/lower"]][-1] == \
        pytest.approx(0.3)
    frames = np.arange(1.0, 30.01, 0.5)
    played = play(out, (frames - 1.0) / doc.fps)
    poses = SceneEvaluator(doc).evaluate_poses(frames)
    size = float(doc.camera.height)
    arm = next(o for o in doc.objects if o.name == "arm")
    for bone in arm.bones:
        name = f"arm/{bone.name}"
        heads = np.array([p.bones[("arm", bone.name)].head for p in poses])
        tails = np.array([(p.bones[("arm", bone.name)].matrix @ [bone.length, 0.0, 1.0])[:2]
                          for p in poses])
        assert np.max(np.abs(np.array(played["bones"][name]) - heads)) <= 1e-4 * size, name
        assert np.max(np.abs(np.array(played["tails"][name]) - tails)) <= 1e-4 * size, name
    # and the constraints do the work: without them the runtime's pose is far off
    fk = tmp_path / "fk.json"
    without = {k: v for k, v in data.items() if k != "ik"}
    without["animations"] = {"animation": {k: v for k, v in
                                           data["animations"]["animation"].items() if k != "ik"}}
    fk.write_text(json.dumps(without))
    tip = np.array([(p.bones[("arm", "lower")].matrix @ [1.5, 0.0, 1.0])[:2] for p in poses])
    assert np.max(np.abs(np.array(play(fk, (frames - 1.0) / doc.fps)["tails"]["arm/lower"])
                         - tip)) > 0.1 * size
    _, vertices, _ = scene_reference(doc, frames)
    got = np.array(played["vertices"]["forearm"]).reshape(vertices["forearm"].shape)
    assert np.max(np.abs(got - vertices["forearm"])) <= 1e-4 * size


def test_ik_that_spine_cannot_hold_is_named():
    data = rigged()
    data["objects"][0]["bones"][1]["ik"]["pole"] = {"object": "hand_target"}
    data["objects"][0]["bones"] += [
        {"name": "a", "head": [0.0, -1.0], "length": 0.5},
        {"name": "b", "parent": "a", "head": [0.5, -1.0], "length": 0.5},
        {"name": "finger", "parent": "b", "head": [1.0, -1.0], "length": 0.5,
         "ik": {"target": {"object": "hand_target"}, "chain": 3, "bend": 1, "pole": None,
                "stretch": False}}]
    _, result = build_spine(Document.from_dict(data))
    assert len(result.warnings) == 2
    assert any("pole" in w for w in result.warnings)
    assert any("3 bones" in w and "'finger'" in w for w in result.warnings)
    with pytest.raises(SpineExportError):
        build_spine(Document.from_dict(data), strict=True)


@needs_runtime
def test_runtime_plays_object_physics(tmp_path):
    data = synthetic()
    data["version"] = 2
    data["objects"][2]["physics"] = {"inertia": 0.5, "strength": 80.0, "damping": 0.8,
                                     "mass": 1.0, "gravity": 2.0, "wind": 0.0, "step": 60.0}
    doc = Document.from_dict(data)
    out = tmp_path / "physics.json"
    assert export_spine(doc, out).warnings == []
    assert_runtime_plays_like_the_scene(out, doc)


@needs_runtime
def test_markers_and_the_sound_are_events_the_runtime_fires(tmp_path):
    data = synthetic()
    data.update(version=2, markers=[{"name": "contact", "frame": 7.5},
                                    {"name": "contact", "frame": 20},
                                    {"name": "late", "frame": 40}],
                sound={"path": "audio/hit.wav", "offset": 4, "volume": 0.5})
    doc = Document.from_dict(data)
    out = tmp_path / "events.json"
    assert export_spine(doc, out).warnings == []
    played = play(out, np.array([0.0]))
    fired = [(e["time"] * doc.fps + 1.0, e["name"]) for e in played["events"]]
    # every marker inside the range at its frame (frame 40 is past the end), the sound
    # where its first sample plays
    assert [name for _, name in fired] == ["sound", "contact", "contact"]
    assert np.allclose([frame for frame, _ in fired], [4.0, 7.5, 20.0])
    sound = next(e for e in played["events"] if e["name"] == "sound")
    assert sound["audio"] == "audio/hit.wav" and sound["volume"] == pytest.approx(0.5)


def test_atlas_packing_keeps_images_apart_and_whole():
    from app.interchange.spine_atlas import PADDING, atlas_text, pack, region_name

    rng = np.random.default_rng(3)
    images = [(f"r{k}", rng.integers(0, 256, (int(h), int(w), 4), dtype=np.uint8))
              for k, (h, w) in enumerate(rng.integers(1, 900, (12, 2)))]
    page, regions = pack(images)
    boxes = []
    for (name, img), r in zip(images, regions, strict=True):
        assert r.name == name and (r.height, r.width) == img.shape[:2]
        assert np.array_equal(page[r.y:r.y + r.height, r.x:r.x + r.width], img)
        boxes.append((r.x - PADDING, r.y - PADDING, r.x + r.width + PADDING,
                      r.y + r.height + PADDING))
        assert boxes[-1][0] >= 0 and boxes[-1][1] >= 0
        assert r.x + r.width <= page.shape[1] and r.y + r.height <= page.shape[0]
    for i, a in enumerate(boxes):  # padded boxes never overlap
        for b in boxes[i + 1:]:
            assert a[2] <= b[0] or b[2] <= a[0] or a[3] <= b[1] or b[3] <= a[1]
    text = atlas_text("p.png", page, regions)
    assert text.startswith(f"p.png\nsize: {page.shape[1]}, {page.shape[0]}\n")
    assert text.count("bounds:") == len(images)
    # region names: the file's stem, safe characters only, unique
    taken = {"wood"}
    assert region_name("sub dir/wood.png", taken) == "wood_2"
    assert region_name("a\\b/c d:e.PNG", set()) == "c_d_e"
