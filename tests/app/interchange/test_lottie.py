"""Lottie export: structure against the format's facts, and the played motion.

The played motion is checked with a small Lottie evaluator written here from
the specification (cubic-bezier easing per key solved by bisection, split
position, parenting as CTM(child) = CTM(parent) · T(p) · R(r) · S(s) · T(−a)),
independent of the exporter's code, against app.scene's world matrices.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from app.document import Document, load
from app.interchange.lottie import LottieError, build_lottie, export_lottie
from app.render.camera import Camera
from app.scene import SceneEvaluator

ASSETS = Path(__file__).resolve().parents[3] / "assets"
DEMOS = ["ball", "lamp", "pendulum", "tail"]
SIZE = (1280, 720)


# ----------------------------------------------------------------------------
# An independent Lottie evaluator
# ----------------------------------------------------------------------------


def _bezier(p1: float, p2: float, u: float) -> float:
    return 3 * (1 - u) ** 2 * u * p1 + 3 * (1 - u) * u * u * p2 + u**3


def _ease(x1, y1, x2, y2, x: float) -> float:
    lo, hi = 0.0, 1.0
    for _ in range(60):  # x(u) is monotone for x1, x2 in [0, 1]
        mid = 0.5 * (lo + hi)
        if _bezier(x1, x2, mid) < x:
            lo = mid
        else:
            hi = mid
    return _bezier(y1, y2, 0.5 * (lo + hi))


def _along(p0, p1, p2, p3, fraction: float) -> np.ndarray:
    """The point at arc-length ``fraction`` of a cubic Bézier (dense polyline)."""
    u = np.linspace(0.0, 1.0, 20001)[:, None]
    pts = ((1 - u) ** 3 * p0 + 3 * (1 - u) ** 2 * u * p1 + 3 * (1 - u) * u * u * p2
           + u**3 * p3)
    length = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
    if length[-1] == 0:
        return np.asarray(p0, dtype=np.float64)
    target = fraction * length[-1]
    return np.array([np.interp(target, length, pts[:, 0]), np.interp(target, length, pts[:, 1])])


def prop_value(prop: dict, t: float) -> np.ndarray:
    k = prop["k"]
    if not (isinstance(k, list) and k and isinstance(k[0], dict)):
        return np.atleast_1d(np.asarray(k, dtype=np.float64))
    if t <= k[0]["t"]:
        return np.asarray(k[0]["s"], dtype=np.float64)
    for a, b in zip(k[:-1], k[1:], strict=True):
        if a["t"] <= t < b["t"]:
            s, e = np.asarray(a["s"], float), np.asarray(b["s"], float)
            if a.get("h") == 1:
                return s
            x = (t - a["t"]) / (b["t"] - a["t"])
            if "to" in a:  # spatial: along s → s+to → e+ti → e at the eased arc fraction
                y = _ease(a["o"]["x"][0], a["o"]["y"][0], a["i"]["x"][0], a["i"]["y"][0], x)
                return _along(s, s + np.asarray(a["to"], float), e + np.asarray(a["ti"], float),
                              e, y)
            out = np.empty_like(s)
            for j in range(len(s)):
                def pick(v, j=j):
                    return v[j] if isinstance(v, list) and j < len(v) else (
                        v[0] if isinstance(v, list) else v)
                y = _ease(pick(a["o"]["x"]), pick(a["o"]["y"]), pick(a["i"]["x"]),
                          pick(a["i"]["y"]), x)
                out[j] = s[j] + (e[j] - s[j]) * y
            return out
    return np.asarray(k[-1]["s"], dtype=np.float64)


def local_matrix(ks: dict, t: float) -> np.ndarray:
    p = ks["p"]
    if p.get("s"):
        pos = [prop_value(p["x"], t)[0], prop_value(p["y"], t)[0]]
    else:
        pos = prop_value(p, t)[:2]
    a = prop_value(ks["a"], t)[:2] if "a" in ks else np.zeros(2)
    s = prop_value(ks["s"], t)[:2] / 100.0 if "s" in ks else np.ones(2)
    r = math.radians(prop_value(ks["r"], t)[0]) if "r" in ks else 0.0
    c, sn = math.cos(r), math.sin(r)
    translate = np.array([[1, 0, pos[0]], [0, 1, pos[1]], [0, 0, 1.0]])
    rotate = np.array([[c, -sn, 0], [sn, c, 0], [0, 0, 1.0]])
    scale = np.diag([s[0], s[1], 1.0])
    anchor = np.array([[1, 0, -a[0]], [0, 1, -a[1]], [0, 0, 1.0]])
    return translate @ rotate @ scale @ anchor


def layer_ctm(layers: dict, ind: int, t: float) -> np.ndarray:
    layer = layers[ind]
    m = local_matrix(layer["ks"], t)
    if "parent" in layer:
        m = layer_ctm(layers, layer["parent"], t) @ m
    return m


def play(animation: dict, frame_start: float, frame: float):
    """{layer name: (CTM (3, 3) in pixels, opacity 0..1)} at a document frame."""
    layers = {la["ind"]: la for la in animation["layers"]}
    t = frame - frame_start
    return {la["nm"]: (layer_ctm(layers, la["ind"], t), prop_value(la["ks"]["o"], t)[0] / 100)
            for la in animation["layers"]}


def drawing_layer_name(played: dict, name: str) -> str:
    return f"{name}.stretch" if f"{name}.stretch" in played else name


# ----------------------------------------------------------------------------
# Helpers
# ----------------------------------------------------------------------------


def demo(name: str) -> Document:
    return load(ASSETS / f"{name}.json")


def doc_with(objects: list[dict], tracks: list[dict], **extra) -> Document:
    base = {"format": "inbetween", "version": 1, "fps": 24, "frame_start": 1,
            "frame_end": 48, "camera": {"center": [0, 0], "height": 10},
            "objects": objects, "tracks": tracks}
    base.update(extra)
    return Document.from_dict(base)


def obj(name: str, kind: str = "circle", **fields) -> dict:
    return {"name": name, "kind": kind, **fields}


def compare_with_scene(doc: Document, animation: dict, frames) -> float:
    """Largest distance (world units) between where the scene and the player put
    each drawn object's origin and unit axes, and the largest opacity difference."""
    evaluator = SceneEvaluator(doc)
    camera = Camera.from_document(doc, SIZE)
    k = camera.pixels_per_unit
    worst = 0.0
    for frame in frames:
        pose = evaluator.evaluate(frame)
        played = play(animation, float(doc.frame_start), frame)
        for o in doc.objects:
            if o.kind in ("empty", "armature") or (o.kind == "mesh" and o.skin is not None):
                continue
            ctm, opacity = played[drawing_layer_name(played, o.name)]
            for local in ([0.0, 0.0], [1.0, 0.0], [0.0, 1.0]):
                world = pose.world[o.name] @ [local[0], local[1], 1.0]
                expected = camera.world_to_pixel(world[:2])
                got = (ctm @ [local[0], -local[1], 1.0])[:2]  # layer space is y-flipped
                worst = max(worst, float(np.max(np.abs(got - expected))) / k)
            assert opacity == pytest.approx(pose.opacity[o.name], abs=1e-4), (o.name, frame)
    return worst


def all_keyframed(animation: dict):
    """Every animated property dict of every layer (transforms and shape items)."""
    def walk(node):
        if isinstance(node, dict):
            k = node.get("k")
            if isinstance(k, list) and k and isinstance(k[0], dict) and "t" in k[0]:
                yield node
            for value in node.values():
                yield from walk(value)
        elif isinstance(node, list):
            for value in node:
                yield from walk(value)
    yield from walk(animation["layers"])


# ----------------------------------------------------------------------------
# Structure (formats-lottie-spine.md, section A)
# ----------------------------------------------------------------------------


@pytest.mark.parametrize("name", DEMOS)
def test_structure_follows_the_format(name):
    doc = demo(name)
    anim = build_lottie(doc).animation
    assert isinstance(anim["w"], int) and isinstance(anim["h"], int)
    assert (anim["w"], anim["h"]) == SIZE
    assert anim["fr"] == doc.fps
    assert anim["ip"] == 0 and anim["op"] == doc.frame_end - doc.frame_start + 1
    assert isinstance(anim["v"], str)
    inds = [la["ind"] for la in anim["layers"]]
    assert len(set(inds)) == len(inds)
    for layer in anim["layers"]:
        assert isinstance(layer["st"], (int, float)) and layer["sr"] == 1
        assert layer["ip"] == anim["ip"] and layer["op"] == anim["op"]
        assert "ks" in layer
        if "parent" in layer:
            assert layer["parent"] in inds and layer["parent"] != layer["ind"]
        if layer["ty"] == 4:
            for group in layer["shapes"]:
                assert group["ty"] == "gr" and group["it"][-1]["ty"] == "tr"
                fills = [i for i in group["it"] if i["ty"] == "fl"]
                assert fills and all(0 <= c <= 1 for c in fills[0]["c"]["k"])
    for prop in all_keyframed(anim):
        keys = prop["k"]
        assert len(keys) >= 2  # a single keyframe breaks lottie-web: static instead
        times = [key["t"] for key in keys]
        assert times == sorted(times) and len(set(times)) == len(times)
        for key in keys[:-1]:
            assert "n" not in key
            assert isinstance(key["s"], list)
            if key.get("h") != 1:
                for handle in (key["o"], key["i"]):
                    assert all(0.0 <= x <= 1.0 for x in handle["x"])
    # children are drawn in the scene's z order: layers[0] on top
    drawn = [la["nm"].removesuffix(".stretch").removesuffix(".skinned")
             for la in anim["layers"] if la["ty"] in (2, 4)]
    z = {o.name: o.z for o in doc.objects}
    order = {o.name: i for i, o in enumerate(doc.draw_order())}
    assert [order[n] for n in drawn] == sorted((order[n] for n in drawn), reverse=True)
    assert all(z[a] >= z[b] for a, b in zip(drawn[:-1], drawn[1:], strict=True))


def test_schema_of_the_lottie_specification(tmp_path):
    import jsonschema
    import lottie_specs as specs
    validator = jsonschema.Draft202012Validator(specs.load_specs())
    sprite, _ = _textured(tmp_path, [[0, 0], [0.5, 0], [0.5, 0.5], [0, 0.5]],
                          [[-2, -1], [2, -1], [2, 1], [-2, 1]])
    cases = {name: demo(name) for name in DEMOS} | {"sprite": sprite, "path": path_doc(),
                                                    "anchored": anchored_doc()}
    for name, doc in cases.items():
        errors = list(validator.iter_errors(build_lottie(doc, base_dir=tmp_path).animation))
        assert not errors, (name, [e.message for e in errors[:3]])
    # and the validator does check: an easing x outside 0..1 fails
    bad = build_lottie(demo("ball")).animation
    next(p for layer in bad["layers"] for p in [layer["ks"]["p"].get("x", {})]
         if p.get("a") == 1)["k"][0]["o"]["x"] = [1.5]
    assert list(validator.iter_errors(bad))


# ----------------------------------------------------------------------------
# Played motion against the scene
# ----------------------------------------------------------------------------


@pytest.mark.parametrize("name", DEMOS)
def test_played_motion_matches_the_scene(name):
    doc = demo(name)
    anim = build_lottie(doc).animation
    frames = np.linspace(doc.frame_start, doc.frame_end, 10) + [0, .37, .5, .1, 0, .9, .25,
                                                                 .6, .05, 0]
    frames = np.minimum(frames, doc.frame_end)
    worst = compare_with_scene(doc, anim, frames)
    # the scene's size: the composition's width in world units (the default
    # tolerance is 1e-4 of each channel's range, and no object moves further)
    assert worst <= 1e-4 * doc.camera.height * SIZE[0] / SIZE[1]


def _bezier_doc(handles, interpolation="bezier", cycles=None, extrapolation="constant"):
    keys = [{"frame": 1, "value": 0.0, "interpolation": interpolation, "handle_left_type": "free",
             "handle_right_type": "free", "handle_left": [0, 0], "handle_right": handles[0]},
            {"frame": 25, "value": 2.0, "interpolation": interpolation,
             "handle_left_type": "free", "handle_right_type": "free",
             "handle_left": handles[1], "handle_right": [30, 2.0]},
            {"frame": 40, "value": 2.0, "interpolation": "bezier", "handle_left_type": "free",
             "handle_right_type": "free", "handle_left": [30, 3.5], "handle_right": [45, 1.0]}]
    return doc_with([obj("dot")], [{"target": "dot/location.x", "keys": keys,
                                    "cycles": cycles, "extrapolation": extrapolation}])


def test_bezier_segments_are_exact_with_overshoot_and_bump():
    # Segment 1: handles overshooting above 2 (y > 1); segment 2: a bump between
    # equal values, which one easing cannot hold: it is split exactly.
    doc = _bezier_doc([[9, 4.0], [20, 3.0]])
    result = build_lottie(doc)
    assert result.resampled == 0 and result.exact == 1
    x = next(la for la in result.animation["layers"] if la["nm"] == "dot")["ks"]["p"]["x"]["k"]
    assert [k["t"] for k in x][:2] == [0.0, 24.0] and len(x) == 4  # the bump split once
    key = x[0]
    assert key["o"]["x"][0] == pytest.approx(8 / 24) and key["o"]["y"][0] == pytest.approx(2.0)
    assert key["i"]["x"][0] == pytest.approx(19 / 24) and key["i"]["y"][0] == pytest.approx(1.5)
    frames = np.linspace(1, 48, 95)
    assert compare_with_scene(doc, result.animation, frames) <= 1e-6 * 10


def test_long_handles_get_blenders_fix():
    # the right handle reaches past the next key: Blender scales it about its key
    # (both reaching past would make the curve vertical in the middle, where the
    # float32 evaluation itself is off)
    doc = _bezier_doc([[49, 1.0], [20, 1.5]])
    result = build_lottie(doc)
    layer = next(la for la in result.animation["layers"] if la["nm"] == "dot")
    key = layer["ks"]["p"]["x"]["k"][0]
    assert key["o"]["x"][0] == pytest.approx(1.0) and key["o"]["y"][0] == pytest.approx(0.25)
    assert key["i"]["x"][0] == pytest.approx(19 / 24)
    assert compare_with_scene(doc, result.animation, np.linspace(1, 48, 95)) <= 1e-6 * 10


@pytest.mark.parametrize("kw", [{"interpolation": "elastic"},
                                {"cycles": {"before": "repeat", "after": "repeat"}}])
def test_easings_and_cycle_jumps_are_resampled_within_tolerance(kw):
    doc = _bezier_doc([[9, 4.0], [20, 3.0]], **kw)
    doc.frame_start, doc.frame_end = -30, 100
    result = build_lottie(doc)
    assert result.resampled == 1
    # tolerance 1e-4 of the range (the elastic overshoots its 0..2 a little);
    # the repeat's jump from 2 back to 0 becomes a 1/64-frame ramp: not sampled
    frames = np.linspace(-30, 100, 521)
    frames = frames[np.min(np.abs(frames[:, None] - np.arange(-38, 101, 39)), axis=1) > 0.05]
    worst = compare_with_scene(doc, result.animation, frames)
    assert worst <= 1.2e-4 * 3.0


@pytest.mark.parametrize("modes", [("mirror", "mirror"), ("repeat_offset", "mirror"),
                                   ("mirror", "repeat_offset"), ("none", "mirror")])
def test_cycles_are_unrolled_exactly(modes):
    doc = _bezier_doc([[9, 4.0], [20, 3.0]],
                      cycles={"before": modes[0], "after": modes[1]})
    doc.frame_start, doc.frame_end = -60, 130
    result = build_lottie(doc)
    assert result.resampled == 0 and result.exact == 1
    assert compare_with_scene(doc, result.animation, np.linspace(-60, 130, 761)) <= 1e-6 * 10


def test_linear_extrapolation_adds_end_keys():
    doc = _bezier_doc([[9, 4.0], [20, 3.0]], extrapolation="linear")
    doc.frame_start, doc.frame_end = -5, 60
    result = build_lottie(doc)
    assert result.resampled == 0
    assert compare_with_scene(doc, result.animation, np.linspace(-5, 60, 131)) <= 1e-6 * 10


def test_parenting_rotation_scale_squash_and_opacity():
    objects = [obj("root", "empty", **{"rotation": 30, "scale.x": 2, "opacity": 0.5}),
               obj("box", "rectangle", parent="root", width=1, height=2,
                   **{"location.x": 1, "squash": 1.5}),
               obj("tri", "polygon", parent="box", points=[[0, 0], [1, 0], [0, 1]])]

    def track(target, v0, v1, interp="bezier"):
        return {"target": target, "keys": [
            {"frame": 1, "value": v0, "interpolation": interp},
            {"frame": 48, "value": v1, "interpolation": interp}]}

    doc = doc_with(objects, [track("root/rotation", 30, 200), track("box/scale.y", 1, -0.5),
                             track("tri/opacity", 1, 0.2, "linear"),
                             track("box/location.y", 0, 3, "constant")])
    result = build_lottie(doc)
    assert result.resampled == 0
    assert compare_with_scene(doc, result.animation, np.linspace(1, 48, 47)) <= 1e-6 * 10


def test_animated_squash_is_resampled():
    doc = doc_with([obj("ball")], [{"target": "ball/squash", "keys": [
        {"frame": 1, "value": 1.0}, {"frame": 20, "value": 0.5}, {"frame": 48, "value": 1.2}]}])
    result = build_lottie(doc)
    assert result.resampled == 1
    assert compare_with_scene(doc, result.animation, np.linspace(1, 48, 200)) <= 1e-4 * 10


# ----------------------------------------------------------------------------
# What cannot be represented, textures, files
# ----------------------------------------------------------------------------


def shape_vertices(path_prop: dict, t: float) -> np.ndarray:
    """Vertices of an ``sh`` path at Lottie time ``t`` (keyframed: eased per key)."""
    k = path_prop["k"]
    if isinstance(k, dict):
        return np.asarray(k["v"], dtype=np.float64)
    if t <= k[0]["t"]:
        return np.asarray(k[0]["s"][0]["v"], dtype=np.float64)
    for a, b in zip(k[:-1], k[1:], strict=True):
        if a["t"] <= t < b["t"]:
            y = _ease(a["o"]["x"][0], a["o"]["y"][0], a["i"]["x"][0], a["i"]["y"][0],
                      (t - a["t"]) / (b["t"] - a["t"]))
            s, e = np.asarray(a["s"][0]["v"]), np.asarray(b["s"][0]["v"])
            return s + (e - s) * y
    return np.asarray(k[-1]["s"][0]["v"], dtype=np.float64)


def test_skinned_meshes_are_baked_per_frame_with_a_warning_and_strict_refuses():
    from app.skinning import skin_vertices

    doc = demo("lamp")
    result = build_lottie(doc, size=SIZE)
    skinned = [o for o in doc.objects if o.kind == "mesh" and o.skin is not None]
    for o in skinned:
        assert any(repr(o.name) in w and "per-frame path shapes" in w for w in result.warnings)
    assert all("\n" not in w for w in result.warnings)
    evaluator = SceneEvaluator(doc)
    camera = Camera.from_document(doc, SIZE)
    worst = 0.0
    for frame in (1.0, 17.0, 30.0, 55.0, 72.0):  # the keys sit on whole frames
        pose = evaluator.evaluate(frame)
        played = play(result.animation, 1.0, frame)
        for o in skinned:
            layer = next(la for la in result.animation["layers"]
                         if la["nm"] == f"{o.name}.skinned")
            ctm = played[layer["nm"]][0]
            assert played[layer["nm"]][1] == pytest.approx(pose.opacity[o.name], abs=1e-6)
            world = skin_vertices(np.asarray(o.vertices), np.asarray(o.skin.joints),
                                  np.asarray(o.skin.weights), pose.skin_matrices[o.name])
            paths = [i for i in layer["shapes"][0]["it"] if i["ty"] == "sh"]
            assert 1 <= len(paths) <= len(o.triangles)  # outline loops (or triangles)
            expected = camera.world_to_pixel(world)
            for path in paths:
                v = shape_vertices(path["ks"], frame - 1.0)
                got = (ctm[:2, :2] @ v.T).T + ctm[:2, 2]
                # every path vertex is a skinned vertex, where the scene puts it
                nearest = np.min(np.abs(got[:, None, :] - expected[None]).max(axis=2), axis=1)
                worst = max(worst, float(nearest.max()) / camera.pixels_per_unit)
    assert worst <= 1e-9 * doc.camera.height
    with pytest.raises(LottieError) as info:
        build_lottie(doc, strict=True)
    assert "per-frame path shapes" in str(info.value) and "\n" not in str(info.value)
    assert "more)" in str(info.value)
    build_lottie(demo("ball"), strict=True)  # nothing lost there


def test_skinned_textured_mesh_is_not_representable(tmp_path):
    doc = demo("lamp")
    mesh = next(o for o in doc.objects if o.name == "lamp_shade")
    mesh.texture, mesh.uvs = "missing.png", [(0.0, 0.0)] * len(mesh.vertices)
    result = build_lottie(doc)
    assert any("'lamp_shade'" in w and "not representable" in w for w in result.warnings)
    assert not any(la["nm"] == "lamp_shade.skinned" for la in result.animation["layers"])


def _textured(tmp_path: Path, uvs, vertices):
    from PIL import Image

    pixels = np.zeros((4, 8, 4), dtype=np.uint8)
    pixels[..., 0] = np.arange(8) * 30
    pixels[..., 3] = 255
    Image.fromarray(pixels, "RGBA").save(tmp_path / "tex.png")
    doc = doc_with([obj("sprite", "mesh", vertices=vertices, triangles=[[0, 1, 2], [0, 2, 3]],
                        uvs=uvs, texture="tex.png", color=[1, 0.5, 1], rotation=20)], [])
    return doc, pixels


def test_textured_mesh_is_an_embedded_image(tmp_path):
    import base64
    import io

    from PIL import Image

    quad = [[-2, -1], [2, -1], [2, 1], [-2, 1]]
    doc, pixels = _textured(tmp_path, [[0, 0], [1, 0], [1, 1], [0, 1]], quad)
    result = build_lottie(doc, base_dir=tmp_path)
    assert not result.warnings
    (asset,) = result.animation["assets"]
    assert asset["e"] == 1 and (asset["w"], asset["h"]) == (8, 4)
    assert asset["p"].startswith("data:image/png;base64,")
    decoded = np.asarray(Image.open(io.BytesIO(base64.b64decode(asset["p"].split(",")[1]))))
    assert np.array_equal(decoded[..., 0], pixels[..., 0])  # red × 1
    assert np.array_equal(decoded[..., 1], pixels[..., 1])  # tinted green: 0 stays 0
    image = next(la for la in result.animation["layers"] if la["ty"] == 2)
    assert image["refId"] == asset["id"] and "masksProperties" not in image
    played = play(result.animation, 1.0, 1.0)
    ctm = played["sprite.image"][0]
    camera = Camera.from_document(doc, SIZE)
    pose = SceneEvaluator(doc).evaluate(1.0)
    # the image's corners land on the mesh's corners: pixel (0, 0) is uv (0, 1)
    for (px, py), corner in (((0, 0), quad[3]), ((8, 4), quad[1]), ((8, 0), quad[2])):
        world = pose.world["sprite"] @ [*corner, 1.0]
        assert np.allclose(ctm @ [px, py, 1.0], [*camera.world_to_pixel(world[:2]), 1.0])


def test_sheared_texture_warns(tmp_path):
    doc, _ = _textured(tmp_path, [[0, 0], [1, 0], [1, 1], [0, 1]],
                       [[-2, -1], [2, -1], [3, 1], [-1, 1]])
    result = build_lottie(doc, base_dir=tmp_path)
    assert any("sprite" in w and "Lottie cannot draw" in w for w in result.warnings)
    with pytest.raises(LottieError):
        build_lottie(doc, base_dir=tmp_path, strict=True)


def test_export_writes_json_atomically(tmp_path):
    out = tmp_path / "ball.json"
    result = export_lottie(demo("ball"), out)
    assert json.loads(out.read_text()) == result.animation
    link = tmp_path / "link.json"
    link.symlink_to(tmp_path / "elsewhere.json")
    with pytest.raises(OSError):
        export_lottie(demo("ball"), link)
    assert not (tmp_path / "elsewhere.json").exists()


# ----------------------------------------------------------------------------
# A real player: rlottie (rlottie-python) against `inbetween render`
# ----------------------------------------------------------------------------

PLAYER_SIZE = (512, 288)


def _isolated(doc: Document, animation: dict, name: str):
    """The document and its animation with ``name`` white and everything else black
    (background black too): what is left is that object's coverage, occlusion kept."""
    import copy

    doc = doc.copy()
    doc.background = (0.0, 0.0, 0.0)
    for o in doc.objects:
        o.color = (1.0, 1.0, 1.0) if o.name == name else (0.0, 0.0, 0.0)
    animation = copy.deepcopy(animation)
    for layer in animation["layers"]:
        white = layer["nm"].removesuffix(".stretch").removesuffix(".skinned") == name
        for group in layer.get("shapes", []):
            for item in group["it"]:
                if item["ty"] == "fl":
                    item["c"]["k"] = [1.0, 1.0, 1.0, 1.0] if white else [0.0, 0.0, 0.0, 1.0]
    return doc, animation


def _weights_centroid(gray: np.ndarray) -> tuple[float, np.ndarray]:
    rows, cols = np.indices(gray.shape)
    total = float(gray.sum())
    if total == 0:
        return 0.0, np.zeros(2)
    return total, np.array([((cols + 0.5) * gray).sum(), ((rows + 0.5) * gray).sum()]) / total


@pytest.mark.parametrize("name", DEMOS)
def test_rlottie_plays_what_inbetween_renders(name, gl_ctx):
    rlottie_matches_render(demo(name), gl_ctx)


def rlottie_matches_render(doc: Document, gl_ctx) -> None:
    """rlottie's frames of the export against `inbetween render`'s, object by object."""
    import rlottie_python as rlottie

    from app.gl.context import make_current
    from app.render import Renderer

    sys_path = str(Path(__file__).resolve().parents[1])
    import sys
    if sys_path not in sys.path:
        sys.path.insert(0, sys_path)
    from image_compare import read_rgb

    make_current(gl_ctx)
    animation = build_lottie(doc, size=PLAYER_SIZE).animation
    frames = np.unique(np.linspace(doc.frame_start, doc.frame_end, 10).round())
    drawn = [o.name for o in doc.objects if o.kind not in ("empty", "armature")]
    checked = 0
    for obj_name in drawn:
        solo_doc, solo_anim = _isolated(doc, animation, obj_name)
        player = rlottie.LottieAnimation.from_data(json.dumps(solo_anim))
        framebuffer = gl_ctx.simple_framebuffer(PLAYER_SIZE)
        renderer = Renderer(gl_ctx, solo_doc, samples=4)
        try:
            for frame in frames:
                renderer.render(float(frame), framebuffer, PLAYER_SIZE, ())
                ours = read_rgb(framebuffer, PLAYER_SIZE)[..., 0].astype(np.float64) / 255
                image = player.render_pillow_frame(frame_num=int(frame - doc.frame_start),
                                                   width=PLAYER_SIZE[0], height=PLAYER_SIZE[1])
                # rlottie's pixels are premultiplied: red over black is the coverage
                theirs = np.asarray(image, dtype=np.float64)[..., 0] / 255
                area_ours, c_ours = _weights_centroid(ours)
                area_theirs, c_theirs = _weights_centroid(theirs)
                if area_ours < 4:  # off screen or hidden in both
                    assert area_theirs < 4 + 0.02 * area_ours, (obj_name, frame)
                    continue
                # 2 % of the area, or for thin shapes (the floor's 2-pixel edge) what
                # the two rasterisers' edge anti-aliasing may differ by: 0.06 px
                # along the outline (its length ≈ the partly covered pixels)
                outline = int(np.count_nonzero((ours > 0.02) & (ours < 0.98)))
                allowed = max(0.02 * area_ours, 0.06 * outline) + 2
                assert abs(area_theirs - area_ours) <= allowed, (obj_name, frame)
                # a centroid says where a shape is only when the frame does not cut it:
                # a strip cut at both sides (the floor) has the screen's centre, and
                # 0.4 % of anti-aliasing asymmetry along 512 px moves it by a pixel
                cut = max(ours[0].max(), ours[-1].max(), ours[:, 0].max(), ours[:, -1].max())
                if cut < 0.02:
                    assert np.all(np.abs(c_theirs - c_ours) <= 1.0), (obj_name, frame)
                checked += 1
        finally:
            renderer.release()
            framebuffer.release()
    assert checked >= len(frames)


def test_texture_cut_to_the_mesh_is_masked_by_its_outline(tmp_path):
    quad = [[-2, -1], [2, -1], [2, 1], [-2, 1]]
    doc, _ = _textured(tmp_path, [[0, 0], [0.5, 0], [0.5, 0.5], [0, 0.5]], quad)
    result = build_lottie(doc, base_dir=tmp_path)
    assert not result.warnings
    image = next(la for la in result.animation["layers"] if la["ty"] == 2)
    (mask,) = image["masksProperties"]  # one outline, not one mask per triangle
    assert mask["mode"] == "a"
    # the mask is in image pixels: uv (0..0.5, 0..0.5) is the image's lower-left quarter
    assert sorted(map(tuple, mask["pt"]["k"]["v"])) == [(0, 2), (0, 4), (4, 2), (4, 4)]
    import rlottie_python as rlottie
    size = (512, 288)
    anim = build_lottie(doc, base_dir=tmp_path, size=size).animation
    frame = rlottie.LottieAnimation.from_data(json.dumps(anim)).render_pillow_frame(
        frame_num=0, width=size[0], height=size[1])
    covered = float(np.asarray(frame, dtype=np.float64)[..., 3].sum()) / 255
    k = size[1] / 10
    assert covered == pytest.approx(4 * 2 * k * k, rel=0.02)  # the mesh's area, not the image's


def test_outline_loops_find_holes():
    from app.interchange.lottie_layers import outline_loops

    # a 3×3 grid of unit squares without the middle one: one outer loop, one hole
    points = np.array([[x, y] for y in range(4) for x in range(4)], dtype=np.float64)
    tris = []
    for y in range(3):
        for x in range(3):
            if (x, y) == (1, 1):
                continue
            a = y * 4 + x
            tris += [[a, a + 1, a + 5], [a, a + 5, a + 4]]
    loops = outline_loops(points, np.array(tris))
    assert sorted((len(loop), outer) for loop, outer in loops) == [(4, False), (12, True)]
    # two squares touching at one corner: not simple loops
    touching = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [2, 1], [2, 2], [1, 2]], float)
    assert outline_loops(touching, np.array([[0, 1, 2], [0, 2, 3], [2, 4, 5], [2, 5, 6]])) is None


def test_missing_texture_is_a_one_line_error(tmp_path):
    doc, _ = _textured(tmp_path, [[0, 0], [1, 0], [1, 1], [0, 1]],
                       [[-2, -1], [2, -1], [2, 1], [-2, 1]])
    (tmp_path / "tex.png").unlink()
    with pytest.raises(LottieError) as info:
        build_lottie(doc, base_dir=tmp_path)
    assert "'sprite'" in str(info.value) and "\n" not in str(info.value)



def test_textured_mesh_opacity_is_on_the_image_layer(tmp_path):
    doc, _ = _textured(tmp_path, [[0, 0], [1, 0], [1, 1], [0, 1]],
                       [[-2, -1], [2, -1], [2, 1], [-2, 1]])
    doc.tracks = [Document.from_dict({
        "format": "inbetween", "version": 1, "objects": [obj("sprite")],
        "tracks": [{"target": "sprite/opacity", "keys": [
            {"frame": 1, "value": 1.0, "interpolation": "linear"},
            {"frame": 48, "value": 0.25}]}]}).tracks[0]]
    result = build_lottie(doc, base_dir=tmp_path)
    evaluator = SceneEvaluator(doc)
    for frame in (1.0, 10.5, 30.0, 48.0):
        played = play(result.animation, 1.0, frame)
        assert played["sprite.image"][1] == pytest.approx(evaluator.evaluate(frame).opacity[
            "sprite"], abs=1e-6)
        assert played["sprite"][1] == 1.0  # not twice (players do not inherit it anyway)


# ----------------------------------------------------------------------------
# Pivots (format 2 "anchor"): the layer anchor ``a``
# ----------------------------------------------------------------------------


def anchored_doc() -> Document:
    def key(frame, value):
        return {"frame": frame, "value": value}

    objects = [
        obj("rig", "empty", anchor=[1.0, -0.5], **{"location.x": -1.0}),
        obj("door", "rectangle", parent="rig", width=2.0, height=3.0, anchor=[-1.0, 0.0],
            **{"location.y": 0.5}),
        obj("knob", "polygon", parent="door", anchor=[0.25, 0.25], z=1,
            points=[[0.0, 0.0], [0.5, 0.0], [0.5, 0.5], [0.0, 0.5]], **{"location.x": 0.6}),
        obj("ball", "circle", radius=0.6, anchor=[0.0, -0.6], auto_stretch=0.3, z=2),
    ]
    tracks = [
        {"target": "rig/rotation", "keys": [key(1, 0.0), key(48, 30.0)]},
        {"target": "door/rotation", "keys": [key(1, 0.0), key(30, -75.0)]},
        {"target": "door/scale.y", "keys": [key(1, 1.0), key(40, 0.7)]},
        {"target": "knob/rotation", "keys": [key(1, 0.0), key(48, 180.0)]},
        {"target": "ball/location.x", "keys": [key(1, -3.0), key(48, 3.0)]},
        {"target": "ball/location.y", "keys": [key(1, 2.0), key(24, -2.0), key(48, 2.0)]},
    ]
    return doc_with(objects, tracks, version=2)


def test_anchors_are_layer_anchors_and_play_as_the_scene():
    doc = anchored_doc()
    anim = build_lottie(doc).animation
    layers = {la["nm"]: la for la in anim["layers"]}
    assert layers["door"]["ks"]["a"]["k"] == [-1.0, 0.0]  # y flipped into layer space
    assert layers["knob"]["ks"]["a"]["k"] == [0.25, -0.25]
    frames = np.linspace(1, 48, 40)
    assert compare_with_scene(doc, anim, frames) <= 1e-4 * doc.camera.height * SIZE[0] / SIZE[1]


def test_rlottie_plays_anchored_objects_as_inbetween_renders(gl_ctx):
    rlottie_matches_render(anchored_doc(), gl_ctx)


# ----------------------------------------------------------------------------
# Follow path: position keys with spatial tangents
# ----------------------------------------------------------------------------


def path_doc(orient: bool = False, offset_keys=None) -> Document:
    """A dart riding a three-segment Bézier path, its offset eased 0 → 1 → 0.4."""
    def key(frame, value, **extra):
        return {"frame": frame, "value": value, **extra}

    offset_keys = offset_keys or [key(1, 0.0), key(30, 1.0), key(48, 0.4)]
    objects = [obj("dart", "polygon", points=[[0.4, 0.0], [-0.3, 0.25], [-0.3, -0.25]],
                   follow_path={"path": "swoop", "orient": orient})]
    paths = [{"name": "swoop", "kind": "bezier", "closed": False,
              "points": [[-6, -2], [-4, 3], [-1, 3], [0, 0], [1, -3], [3, -3], [4, 0],
                         [4.5, 1.5], [5.5, 2], [6, 1]]}]
    tracks = [{"target": "dart/path_offset", "keys": offset_keys}]
    return doc_with(objects, tracks, paths=paths)


def test_follow_path_is_spatial_position_keys_played_as_the_scene():
    doc = path_doc()
    result = build_lottie(doc)
    layer = next(la for la in result.animation["layers"] if la["nm"] == "dart")
    p = layer["ks"]["p"]
    assert not p.get("s") and all("to" in k for k in p["k"][:-1])
    # a key where the offset turns back (frame 30) and on every segment end it crosses:
    # 0 → 1 passes the inner ends (0, 0) and (4, 0), 1 → 0.4 passes both again
    assert [k["t"] for k in p["k"]][0] == 0 and 29.0 in [k["t"] for k in p["k"]]
    starts = [tuple(np.round(k["s"], 9)) for k in p["k"]]
    assert starts.count((0.0, 0.0)) == 2 and starts.count((4.0, 0.0)) == 2
    # and every key's curve is a piece of the path (its middle on the path)
    path = doc.paths[0].to_path2d()
    dense = path.point(np.linspace(0, path.n_segments, 400001))  # spacing < 1e-4
    for a, b in zip(p["k"][:-1], p["k"][1:], strict=True):
        s, e = np.array(a["s"]), np.array(b["s"])
        mid = 0.125 * (s + 3 * (s + a["to"]) + 3 * (e + a["ti"]) + e) * [1, -1]
        assert np.min(np.hypot(*(dense - mid).T)) < 1e-4
    assert result.resampled == 0
    frames = np.linspace(1, 48, 60)
    # exact but for the arc-length arithmetic of the evaluator (a 20000-piece polyline)
    assert compare_with_scene(doc, result.animation, frames) <= 1e-5 * doc.camera.height


def test_follow_path_with_orient_keeps_the_rotation_resampled():
    doc = path_doc(orient=True)
    result = build_lottie(doc)
    layer = next(la for la in result.animation["layers"] if la["nm"] == "dart")
    assert "to" in layer["ks"]["p"]["k"][0] and layer["ks"]["r"]["a"] == 1
    assert layer.get("ao", 0) == 0  # rlottie's auto-orient is 0° at the end keys
    frames = np.linspace(1, 48, 60)
    assert compare_with_scene(doc, result.animation, frames) <= 1e-4 * doc.camera.height


def test_follow_path_offsets_outside_the_path_are_resampled():
    def key(frame, value):
        return {"frame": frame, "value": value}

    doc = path_doc(offset_keys=[key(1, -0.2), key(40, 1.3)])  # clamped by the scene
    result = build_lottie(doc)
    layer = next(la for la in result.animation["layers"] if la["nm"] == "dart")
    assert layer["ks"]["p"].get("s") is True  # split x / y, resampled
    assert compare_with_scene(doc, result.animation, np.linspace(1, 48, 60)) <= \
        1e-4 * doc.camera.height * SIZE[0] / SIZE[1]


@pytest.mark.parametrize("orient", [False, True])
def test_rlottie_plays_follow_paths_as_inbetween_renders(orient, gl_ctx):
    rlottie_matches_render(path_doc(orient), gl_ctx)


def test_follow_path_offset_turning_inside_a_segment_is_split_there():
    # free handles overshoot 0.7 up to ~0.85 before settling: the dart turns back
    # inside the first track segment, on the path's second segment
    offset = [{"frame": 1, "value": 0.1, "interpolation": "bezier",
               "handle_left_type": "free", "handle_right_type": "free",
               "handle_left": [0, 0.1], "handle_right": [15, 1.0]},
              {"frame": 40, "value": 0.7, "handle_left_type": "free",
               "handle_right_type": "free", "handle_left": [25, 0.95], "handle_right": [45, 0.7]}]
    doc = path_doc(offset_keys=offset)
    result = build_lottie(doc)
    layer = next(la for la in result.animation["layers"] if la["nm"] == "dart")
    values = doc.tracks[0].fcurve.evaluate(np.linspace(1, 40, 2000))
    turn = 1 + 39 * np.argmax(values) / 1999
    times = [k["t"] + 1 for k in layer["ks"]["p"]["k"]]
    assert min(abs(t - turn) for t in times) < 0.05  # a key where it turns
    assert compare_with_scene(doc, result.animation, np.linspace(1, 48, 80)) <= \
        1e-5 * doc.camera.height


def test_object_physics_is_resampled_from_the_scene():
    # the bob has no track of its own: only the simulation moves it relative to its rig
    def key(frame, value):
        return {"frame": frame, "value": value}

    physics = {"inertia": 0.5, "strength": 100.0, "damping": 0.85, "mass": 1.0,
               "gravity": 0.0, "wind": 0.0, "step": 60.0}
    doc = doc_with([obj("rig", "empty"), obj("bob", "circle", parent="rig", radius=0.5,
                                             anchor=[0.0, 0.5], physics=physics)],
                   [{"target": "rig/location.x", "keys": [key(1, -3.0), key(12, 3.0),
                                                          key(24, -3.0)]}], version=2)
    result = build_lottie(doc)
    assert result.resampled == 1 and not result.warnings
    frames = np.linspace(1, 48, 200)
    assert compare_with_scene(doc, result.animation, frames) <= \
        1e-4 * doc.camera.height * SIZE[0] / SIZE[1]


def test_markers_are_lottie_markers_and_the_sound_a_warning():
    doc = demo("ball")
    doc_dict = doc.to_dict()
    doc_dict.update(markers=[{"name": "contact", "frame": 13}, {"name": "past", "frame": 99}],
                    sound={"path": "hit.wav", "offset": 1, "volume": 1.0})
    doc = Document.from_dict(doc_dict)
    result = build_lottie(doc)
    assert result.animation["markers"] == [{"tm": 12, "cm": "contact", "dr": 0}]
    (warning,) = result.warnings
    assert "'hit.wav'" in warning and "\n" not in warning
    with pytest.raises(LottieError, match="hit.wav"):
        build_lottie(doc, strict=True)
    import jsonschema
    import lottie_specs as specs
    assert not list(jsonschema.Draft202012Validator(specs.load_specs()).iter_errors(
        result.animation))
