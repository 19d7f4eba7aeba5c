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
DEMOS = ["ball", "lamp", "pendulum"]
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


def test_texture_is_a_warning_and_strict_an_error(tmp_path):
    doc = load("lamp")
    mesh = next(o for o in doc.objects if o.kind == "mesh" and o.skin is None) \
        if any(o.kind == "mesh" and o.skin is None for o in doc.objects) \
        else next(o for o in doc.objects if o.kind == "mesh")
    mesh.texture = "wood.png"
    mesh.uvs = [(0.0, 0.0)] * len(mesh.vertices)
    result = export_spine(doc, tmp_path / "out.json")
    assert len(result.warnings) == 1 and "wood.png" in result.warnings[0]
    assert "\n" not in result.warnings[0]
    with pytest.raises(SpineExportError, match="wood.png"):
        export_spine(doc, tmp_path / "strict.json", strict=True)
    assert not (tmp_path / "strict.json").exists()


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


def play(path: Path, times: np.ndarray) -> dict:
    proc = subprocess.run(
        [NODE, str(RUNTIME / "play_spine.mjs"), str(path), "animation",
         *(repr(float(t)) for t in times)],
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
            bones.setdefault(obj.name, []).append(pose.world[obj.name][:2, 2])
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


@needs_runtime
@pytest.mark.parametrize("make", [synthetic, collapsed])
def test_runtime_plays_every_kind_of_channel(tmp_path, make):
    doc = Document.from_dict(make())
    out = tmp_path / "synthetic.json"
    result = export_spine(doc, out)
    assert result.warnings == []
    assert result.exact_timelines > 0 and result.resampled_timelines > 0
    frames = np.arange(1.0, 30.01, 0.25)
    frames = frames[np.abs(frames - 10.0) > 1e-9]  # the step itself (either value is right)
    played = play(out, (frames - 1.0) / doc.fps)
    bones, vertices, alpha = scene_reference(doc, frames)
    size = float(doc.camera.height)
    for bone, expected in bones.items():
        assert np.max(np.abs(np.array(played["bones"][bone]) - expected)) <= 1e-4 * size, bone
    for slot, expected in vertices.items():
        got = np.array(played["vertices"][slot]).reshape(expected.shape)
        assert np.max(np.abs(got - expected)) <= 1e-4 * size, slot
        assert np.max(np.abs(np.array(played["alpha"][slot]) - alpha[slot])) <= 1e-4, slot


def test_derived_motion_under_a_collapsed_parent_is_one_line_error():
    data = synthetic()
    data["objects"][0]["scale.x"] = 0.0  # rig: squash (animated) makes box's parent singular
    data["objects"][1]["auto_stretch"] = 0.5  # box: derived, under the collapsed rig
    with pytest.raises(SpineExportError) as err:
        build_spine(data)
    message = str(err.value)
    assert "'box'" in message and "\n" not in message
