"""glTF import: samplers become keys (CUBICSPLINE exactly), export → import round
trip within tolerance, malformed files refused with file, JSON path and reason."""

from __future__ import annotations

import base64
import copy
import json
import math
import struct

import numpy as np
import pytest
from test_gltf_export import (
    ASSETS,
    DEMOS,
    Asset,
    angle_diff,
    quat_degrees,
    spec_sample,
)

from app.cli import main
from app.document import load
from app.interchange.gltf_export import export_gltf
from app.interchange.gltf_import import import_gltf
from app.interchange.gltf_io import GltfError
from app.scene import SceneEvaluator

FPS = 24.0

# -- hand-made files ----------------------------------------------------------------


class Blob:
    """Packs float32/uint16 arrays into one buffer with accessors, for hand-made files."""

    def __init__(self):
        self.data = bytearray()
        self.views, self.accessors = [], []

    def add(self, values, kind="VEC3", ctype=5126, minmax=False):
        arr = np.asarray(values, dtype="<f4" if ctype == 5126 else "<u2")
        while len(self.data) % 4:
            self.data.append(0)
        self.views.append({"buffer": 0, "byteOffset": len(self.data),
                           "byteLength": arr.nbytes})
        self.data.extend(arr.tobytes())
        n = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}[kind]
        acc = {"bufferView": len(self.views) - 1, "componentType": ctype,
               "count": arr.size // n, "type": kind}
        if minmax:
            flat = arr.reshape(-1, n)
            acc["min"], acc["max"] = flat.min(0).tolist(), flat.max(0).tolist()
        self.accessors.append(acc)
        return len(self.accessors) - 1

    def gltf(self, **parts):
        out = {"asset": {"version": "2.0"}, "scene": 0,
               "buffers": [{"byteLength": len(self.data), "uri":
                            "data:application/octet-stream;base64,"
                            + base64.b64encode(bytes(self.data)).decode()}],
               "bufferViews": self.views, "accessors": self.accessors}
        out.update(parts)
        return out


def z_quat(deg):
    h = np.radians(np.asarray(deg, dtype=float)) / 2
    return np.stack([0 * h, 0 * h, np.sin(h), np.cos(h)], axis=-1)


def one_channel(path, kind, times, values):
    """A file with node "a" animated by one sampler."""
    blob = Blob()
    inp = blob.add(times, "SCALAR", minmax=True)
    out = blob.add(values, "VEC4" if path == "rotation" else "VEC3")
    return blob.gltf(
        scenes=[{"nodes": [0]}], nodes=[{"name": "a"}],
        animations=[{"samplers": [{"input": inp, "output": out, "interpolation": kind}],
                     "channels": [{"sampler": 0, "target": {"node": 0, "path": path}}]}])


def write(tmp_path, gltf, name="in.gltf"):
    path = tmp_path / name
    path.write_text(json.dumps(gltf))
    return path


def sampler_of(gltf):
    """The file's one channel as the export tests' sampler dict, for spec_sample."""
    anim = gltf["animations"][0]["samplers"][0]
    raw = base64.b64decode(gltf["buffers"][0]["uri"].split(",", 1)[1])

    def acc(i):
        a, v = gltf["accessors"][i], gltf["bufferViews"][gltf["accessors"][i]["bufferView"]]
        n = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}[a["type"]]
        return np.frombuffer(raw, "<f4", a["count"] * n, v["byteOffset"]).reshape(-1, n)

    times, values = acc(anim["input"])[:, 0].astype(float), acc(anim["output"]).astype(float)
    entry = {"interpolation": anim["interpolation"], "times": times}
    if anim["interpolation"] == "CUBICSPLINE":
        tri = values.reshape(len(times), 3, -1)
        entry.update(values=tri[:, 1], **{"in": tri[:, 0], "out": tri[:, 2]})
    else:
        entry["values"] = values
    return entry


# -- samplers → keys ------------------------------------------------------------------


def test_cubicspline_becomes_bezier_keys_with_handles_at_a_third(tmp_path):
    times = np.array([0.0, 0.5, 1.25, 2.0])
    a = np.array([[0, 0, 0], [3.0, -1, 0], [0.5, 2, 0], [-1, 0, 0]])  # in-tangents
    v = np.array([[0, 1, 0], [2.0, 0, 0], [1.0, 3, 0], [4, -2, 0]])
    b = np.array([[1.0, 2, 0], [-2.0, 1, 0], [0.0, -3, 0], [0, 0, 0]])  # out-tangents
    gltf = one_channel("translation", "CUBICSPLINE", times, np.stack([a, v, b], 1).reshape(-1, 3))
    doc = import_gltf(write(tmp_path, gltf)).document
    x = doc.track_for("a/location.x").fcurve
    assert [k.interpolation for k in x.keys] == ["bezier"] * 4
    handles = x.handles()
    frames = np.array([k.frame for k in x.keys])
    np.testing.assert_allclose(frames, 1 + times * FPS)
    d = np.diff(frames)
    np.testing.assert_allclose(handles[:-1, 1, 0] - frames[:-1], d / 3, rtol=1e-6)
    np.testing.assert_allclose(frames[1:] - handles[1:, 0, 0], d / 3, rtol=1e-6)
    t = np.linspace(0, 2, 2001)
    want = spec_sample(sampler_of(gltf), t)
    for j, target in enumerate(("a/location.x", "a/location.y")):
        got = doc.track_for(target).fcurve.evaluate(1 + t * FPS)
        np.testing.assert_allclose(got, want[:, j], atol=2e-5)


@pytest.mark.parametrize("kind, interpolation", [("STEP", "constant"), ("LINEAR", "linear")])
def test_step_and_linear_become_constant_and_linear_keys(tmp_path, kind, interpolation):
    times = np.array([0.0, 0.25, 1.0, 1.5])
    values = np.array([[0, 2, 0], [1, 2, 0], [-1, 2, 0], [3, 2, 0]], dtype=float)
    gltf = one_channel("scale", kind, times, values)
    doc = import_gltf(write(tmp_path, gltf)).document
    sx = doc.track_for("a/scale.x").fcurve
    assert [k.interpolation for k in sx.keys] == [interpolation] * 4
    assert doc.track_for("a/scale.y") is None and doc.object("a").props["scale.y"] == 2.0
    t = np.linspace(0, 1.5, 1001)
    frames = 1 + t * FPS
    away = np.min(np.abs(frames[:, None] - (1 + times * FPS)), axis=1) > 1e-3
    np.testing.assert_allclose(sx.evaluate(frames[away]),
                               spec_sample(sampler_of(gltf), t[away])[:, 0], atol=1e-6)


def test_linear_rotation_becomes_continuous_linear_angle_keys(tmp_path):
    angles = [170.0, -170.0, -100.0, 150.0]  # the short way: +20, +70, -110
    gltf = one_channel("rotation", "LINEAR", [0, 0.5, 1.0, 1.5], z_quat(angles))
    doc = import_gltf(write(tmp_path, gltf)).document
    track = doc.track_for("a/rotation").fcurve
    np.testing.assert_allclose([k.value for k in track.keys], [170, 190, 260, 150], atol=1e-4)
    t = np.linspace(0, 1.5, 1501)
    want = quat_degrees(spec_sample(sampler_of(gltf), t, rotation=True))
    assert angle_diff(track.evaluate(1 + t * FPS), want).max() < 1e-3


def test_cubic_rotation_is_resampled_within_tolerance(tmp_path):
    times = np.array([0.0, 1.0, 2.0])
    q = z_quat([0.0, 120.0, 30.0])
    a = np.array([[0, 0, 0, 0], [0, 0, 0.8, -0.4], [0, 0, -0.3, 0.1]])
    b = np.array([[0, 0, 0.9, 0], [0, 0, 0.2, -0.3], [0, 0, 0, 0]])
    gltf = one_channel("rotation", "CUBICSPLINE", times, np.stack([a, q, b], 1).reshape(-1, 4))
    result = import_gltf(write(tmp_path, gltf))
    assert result.resampled == ["a/rotation"]
    track = result.document.track_for("a/rotation").fcurve
    t = np.linspace(0, 2, 4001)
    want = quat_degrees(spec_sample(sampler_of(gltf), t, rotation=True))
    span = np.ptp(np.unwrap(np.radians(want)))
    assert angle_diff(track.evaluate(1 + t * FPS), want).max() <= 1e-4 * math.degrees(span)
    assert len(track.keys) <= 20


def test_meshes_hierarchy_and_matrices_are_imported(tmp_path):
    blob = Blob()
    pos = blob.add([[0, 0, 0], [2, 0, 0], [0, 1, 0], [2, 1, 0]], "VEC3", minmax=True)
    idx = blob.add([0, 1, 2, 2, 1, 3], "SCALAR", ctype=5123)
    m = np.eye(4)
    m[:2, :2] = [[0, -2], [2, 0]]  # 90° and scale 2
    m[:2, 3] = [5, -1]
    gltf = blob.gltf(
        scenes=[{"nodes": [0]}],
        nodes=[{"name": "parent/x", "children": [1], "matrix": m.T.ravel().tolist()},
               {"name": "quad", "mesh": 0, "translation": [1, 2, 0]}],
        meshes=[{"primitives": [{"attributes": {"POSITION": pos}, "indices": idx,
                                 "material": 0}]}],
        materials=[{"pbrMetallicRoughness": {"baseColorFactor": [0.2140411, 1, 0, 0.25]}}])
    doc = import_gltf(write(tmp_path, gltf)).document
    parent, quad = doc.object("parent.x"), doc.object("quad")  # "/" is not allowed in names
    assert quad.parent == "parent.x" and quad.kind == "mesh"
    assert parent.props["rotation"] == pytest.approx(90.0)
    assert parent.props["scale.x"] == pytest.approx(2.0)
    assert quad.triangles == [(0, 1, 2), (2, 1, 3)]
    assert quad.vertices[3] == (2.0, 1.0)
    np.testing.assert_allclose(quad.color, [0.5, 1.0, 0.0], atol=1e-6)
    assert quad.props["opacity"] == 0.25
    world = SceneEvaluator(doc).evaluate(1).world["quad"]
    np.testing.assert_allclose(world @ [0, 0, 1], [5 - 4, -1 + 2, 1], atol=1e-12)


# -- export → import --------------------------------------------------------------------


def float32_frame_resolution(frames: np.ndarray) -> np.ndarray:
    """How finely a document's float32 curve evaluation resolves each frame (16 float32
    steps: Blender solves each bezier segment's time in float32 arithmetic)."""
    return 16 * np.spacing(np.abs(frames).astype(np.float32)).astype(np.float64)



@pytest.fixture(scope="module")
def round_trips(tmp_path_factory):
    base = tmp_path_factory.mktemp("roundtrip")
    out = {}
    for name in DEMOS:
        doc = load(ASSETS / f"{name}.json")
        suffix = ".gltf" if name == "lamp" else ".glb"
        path = base / f"{name}{suffix}"
        result = export_gltf(doc, path, base_dir=ASSETS)
        imported = import_gltf(path)
        IMPORT_WARNINGS[name] = imported.warnings
        out[name] = (doc, Asset(path), result, imported.document)
    return out


IMPORT_WARNINGS: dict[str, list[str]] = {}  # per demo, what its round trip reported lost


@pytest.mark.parametrize("name", DEMOS)
def test_export_then_import_reproduces_every_sample_within_tolerance(round_trips, name):
    doc, asset, result, back = round_trips[name]
    tol = {(c.node, c.path): c.tolerance for c in result.channels}
    assert back.fps == doc.fps and back.frame_start == doc.frame_start
    assert back.frame_end == doc.frame_end
    frames = np.linspace(doc.frame_start, doc.frame_end, int(doc.frame_end - doc.frame_start) * 9
                         + 1)
    original = SceneEvaluator(doc)
    imported = SceneEvaluator(back)
    worlds, worlds_back = original.world_many(frames), imported.world_many(frames)
    # Documents evaluate curves in Blender's float32, which resolves a frame to a few
    # float32 steps: beside a steep stretch (the export's 1/64-frame ramps at jumps)
    # that alone moves a value by what it changes over that many steps.
    eps = float32_frame_resolution(frames)
    nearby = [imported.world_many(frames + sign * eps) for sign in (-1, 1)]
    for obj in doc.objects:
        want = worlds[obj.name]
        if obj.parent:
            want = np.linalg.inv(worlds[obj.parent]) @ want
        outer = back.object(obj.name)
        names = [obj.name]
        got = worlds_back[outer.name]
        inner = f"{obj.name}.stretch"
        if any(o.name == inner for o in back.objects):
            got = worlds_back[inner]
            names.append(inner)
        shifted = [w[names[-1]] for w in nearby]
        if outer.parent:
            got = np.linalg.inv(worlds_back[outer.parent]) @ got
            shifted = [np.linalg.inv(w[outer.parent]) @ m for w, m in zip(nearby, shifted,
                                                                           strict=True)]
        floor = np.max([np.abs(m - got) for m in shifted], axis=0)  # (F, 3, 3)
        t_tol = tol.get((obj.name, "translation"), 0.0) + 1e-5 + floor[:, :2, 2].max(axis=1)
        k = float(np.abs(want[:, :2, :2]).max())
        lin_tol = (sum(math.radians(tol.get((n, "rotation"), 0.0)) for n in names) * k
                   + tol.get((obj.name, "scale"), 0.0) * 2 + 1e-5
                   + floor[:, :2, :2].max(axis=(1, 2)))
        for err, bound in ((np.abs(got[:, :2, 2] - want[:, :2, 2]).max(axis=1), t_tol),
                           (np.abs(got[:, :2, :2] - want[:, :2, :2]).max(axis=(1, 2)), lin_tol)):
            k = int(np.argmax(err - bound))
            assert err[k] <= bound[k], (obj.name, frames[k], err[k], bound[k])


def test_round_trip_matches_the_exported_samplers_closely(round_trips):
    # Translation and scale samplers come back exactly (up to float32); only cubic
    # rotations are refitted, at a tenth of the tolerance.
    doc, asset, result, back = round_trips["ball"]
    channels = asset.channels()
    t = np.linspace(0, (doc.frame_end - doc.frame_start) / doc.fps, 2000)
    frames = doc.frame_start + t * doc.fps
    lost = {w.split(": ")[0] for w in IMPORT_WARNINGS["ball"]}
    for c in result.channels:
        node = next(i for i, n in enumerate(asset.json["nodes"]) if n["name"] == c.node)
        ch = channels[(node, c.path)]
        sampler = next(x["sampler"] for x in asset.json["animations"][0]["channels"]
                       if x["target"] == {"node": node, "path": c.path})
        if f"animations[0].samplers[{sampler}].input" in lost:
            continue  # keys too close for a document: refitted, and reported as a loss
        if c.path == "rotation":
            curve = back.track_for(f"{c.node}/rotation").fcurve
            got = curve.evaluate(frames)
            want = quat_degrees(spec_sample(ch, t, rotation=True))
            eps = float32_frame_resolution(frames)  # as in the test above
            floor = np.max([np.abs(curve.evaluate(frames + s * eps) - got) for s in (-1, 1)],
                           axis=0)
            err, bound = angle_diff(got, want), 0.1 * c.tolerance + 1e-4 + floor
            k = int(np.argmax(err - bound))
            assert err[k] <= bound[k], (c.node, frames[k], err[k], bound[k])
        else:
            props = ("location.x", "location.y") if c.path == "translation" else ("scale.x",
                                                                                   "scale.y")
            want = spec_sample(ch, t)
            for j, prop in enumerate(props):
                track = back.track_for(f"{c.node}/{prop}")
                got = track.fcurve.evaluate(frames) if track else np.full(len(t),
                                                                          back.object(
                                                                              c.node).props[prop])
                np.testing.assert_allclose(got, want[:, j], atol=2e-5)


def test_imported_meshes_keep_their_vertices(round_trips):
    doc, _, _, back = round_trips["ball"]
    for obj in doc.objects:
        if obj.kind in ("circle", "rectangle", "polygon"):
            mesh = back.object(obj.name)
            assert mesh.kind == "mesh" and len(mesh.triangles) > 0
            local = np.asarray(mesh.vertices)
            if obj.kind == "circle":
                radii = np.hypot(local[:, 0], local[:, 1])
                np.testing.assert_allclose(radii[radii > 0], obj.radius, rtol=1e-6)


# -- the command line --------------------------------------------------------------------


def test_cli_import_writes_a_loadable_document(tmp_path, capsys):
    src = tmp_path / "lamp.glb"
    export_gltf(load(ASSETS / "lamp.json"), src)
    out = tmp_path / "lamp_back.json"
    assert main(["import", str(src), "-o", str(out)]) == 0
    assert "lamp_back.json" in capsys.readouterr().out
    back = load(out)
    assert back.track_for("lamp_rig/head/rotation") is not None  # a bone track again
    assert main(["import", str(src), "-o", str(out)]) == 2  # no silent overwrite
    assert "already exists" in capsys.readouterr().err
    assert main(["import", str(src), "-o", str(out), "--force", "--fps", "30"]) == 0
    assert load(out).fps == 30


# -- malformed files ---------------------------------------------------------------------


def _base():
    return one_channel("translation", "CUBICSPLINE", [0.0, 0.5, 1.0, 1.5],
                       np.zeros((12, 3)))


def _mutate(fn):
    gltf = copy.deepcopy(_base())
    fn(gltf)
    return gltf


def _glb(header_version=2, truncate=False):
    text = json.dumps(_base()).encode()
    text += b" " * (-len(text) % 4)
    body = struct.pack("<II", len(text), 0x4E4F534A) + text
    data = struct.pack("<III", 0x46546C67, header_version, 12 + len(body)) + body
    return data[:-7] if truncate else data


def _set(path, value):
    def apply(g):
        target = g
        for key in path[:-1]:
            target = target[key]
        target[path[-1]] = value

    return apply


MALFORMED = {
    "bad_json": (b'{"asset": {"version": "2.0"},', "", "invalid JSON"),
    "not_gltf_2": (_mutate(_set(["asset", "version"], "1.0")), "asset.version", "2.x"),
    "missing_buffer_file": (_mutate(_set(["buffers", 0, "uri"], "nowhere.bin")),
                            "buffers[0].uri", "'nowhere.bin' not found"),
    "short_buffer": (_mutate(_set(["buffers", 0, "byteLength"], 100000)), "buffers[0]",
                     "only"),
    "accessor_out_of_range": (_mutate(_set(["accessors", 1, "count"], 400)), "accessors[1]",
                              "elements need"),
    "missing_accessor": (_mutate(_set(["animations", 0, "samplers", 0, "output"], 9)),
                         "animations[0].samplers[0].output", "accessors index 9 does not exist"),
    "wrong_cubic_count": (_mutate(_set(["accessors", 1, "count"], 9)),
                          "animations[0].samplers[0].output",
                          "accessor 1 has 9 elements, expected 3 × 4 for CUBICSPLINE"),
    "wrong_linear_count": (_mutate(_set(["animations", 0, "samplers", 0, "interpolation"],
                                        "LINEAR")),
                           "animations[0].samplers[0].output", "expected 4 (one per input time)"),
    "unknown_interpolation": (_mutate(_set(["animations", 0, "samplers", 0, "interpolation"],
                                           "SMOOTH")),
                              "animations[0].samplers[0].interpolation", "unknown"),
    "bad_node": (_mutate(_set(["animations", 0, "channels", 0, "target", "node"], 5)),
                 "animations[0].channels[0].target.node", "nodes index 5 does not exist"),
    "bad_sampler": (_mutate(_set(["animations", 0, "channels", 0, "sampler"], 3)),
                    "animations[0].channels[0].sampler", "sampler 3 does not exist"),
    "sparse": (_mutate(_set(["accessors", 0, "sparse"], {"count": 1})), "accessors[0].sparse",
               "not supported"),
    "node_cycle": (_mutate(_set(["nodes", 0, "children"], [0])), "nodes[0]", "reached twice"),
    "glb_version": (_glb(header_version=1), "", "GLB container version 1"),
    "glb_truncated": (_glb(truncate=True), "", "GLB header says"),
}


def _times_not_increasing():
    blob = Blob()
    inp = blob.add([0.0, 0.5, 0.5], "SCALAR", minmax=True)
    out = blob.add(np.zeros((3, 3)), "VEC3")
    return blob.gltf(scenes=[{"nodes": [0]}], nodes=[{"name": "a"}],
                     animations=[{"samplers": [{"input": inp, "output": out}],
                                  "channels": [{"sampler": 0, "target": {"node": 0,
                                                                         "path": "scale"}}]}])


def _off_axis():
    q = [[0.0, 0.0, 0.0, 1.0], [0.5, 0.0, 0.0, math.sqrt(0.75)]]
    return one_channel("rotation", "LINEAR", [0.0, 1.0], q)


MALFORMED["times_not_increasing"] = (_times_not_increasing(), "animations[0].samplers[0].input",
                                     "strictly increasing (element 2: 0.5 after 0.5)")
# Valid files holding what a 2-D document cannot: a warning line each, exit 0;
# --strict makes it an error.
LOSSES = {
    "rotation_off_z": (_off_axis(), "animations[0].samplers[0].output",
                       "element 1 rotates about an axis other than z"),
    "node_rotation_off_z": (_mutate(_set(["nodes", 0, "rotation"], [0, 1, 0, 0])),
                            "nodes[0].rotation", "axis other than z"),
    "weights_channel": (_mutate(_set(["animations", 0, "channels", 0, "target", "path"],
                                     "weights")),
                        "animations[0].channels[0].target.path", "morph target weights"),
}


@pytest.mark.parametrize("case", sorted(LOSSES))
def test_losses_are_one_warning_line_each_and_strict_refuses_them(tmp_path, capsys, case):
    content, json_path, reason = LOSSES[case]
    src = write(tmp_path, content, "anim.gltf")
    out = tmp_path / "out.json"
    assert main(["import", str(src), "-o", str(out)]) == 0
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert err.startswith(f"inbetween: warning: {src}: {json_path}: ") and reason in err
    load(out)
    out.unlink()
    assert main(["import", str(src), "-o", str(out), "--strict"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"inbetween: error: {src}: {json_path}: ")
    assert not out.exists()


@pytest.mark.parametrize("case", sorted(MALFORMED))
def test_malformed_files_are_refused_with_file_path_and_reason(tmp_path, capsys, case):
    content, json_path, reason = MALFORMED[case]
    name = "anim.glb" if case.startswith("glb") else "anim.gltf"
    src = tmp_path / name
    src.write_bytes(content if isinstance(content, bytes) else json.dumps(content).encode())
    out = tmp_path / "out.json"
    assert main(["import", str(src), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"inbetween: error: {src}: ")
    if json_path:
        assert f": {json_path}: " in err
    assert reason in err
    assert not out.exists()
    with pytest.raises(GltfError):
        import_gltf(src)


def test_an_unreadable_file_is_a_clean_error(tmp_path, capsys):
    assert main(["import", str(tmp_path / "none.gltf"), "-o", str(tmp_path / "o.json")]) == 2
    assert "none.gltf: cannot read file" in capsys.readouterr().err


def test_strided_and_normalized_accessors_are_decoded(tmp_path):
    from app.interchange.gltf_io import read_accessor, read_gltf

    # Two VEC3 float positions interleaved with 4 bytes of padding (stride 16), then
    # normalised unsigned bytes.
    rows = [struct.pack("<3f4x", *p) for p in ([1, 2, 3], [4, 5, 6])]
    data = b"".join(rows) + bytes([0, 51, 255, 0])
    gltf = {
        "asset": {"version": "2.0"},
        "buffers": [{"byteLength": len(data), "uri": "data:application/octet-stream;base64,"
                     + base64.b64encode(data).decode()}],
        "bufferViews": [{"buffer": 0, "byteLength": 32, "byteStride": 16},
                        {"buffer": 0, "byteOffset": 32, "byteLength": 4}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 2, "type": "VEC3"},
                      {"bufferView": 1, "componentType": 5121, "count": 1, "type": "VEC4",
                       "normalized": True}],
    }
    asset = read_gltf(write(tmp_path, gltf, "strided.gltf"))
    np.testing.assert_array_equal(read_accessor(asset, 0, "x"), [[1, 2, 3], [4, 5, 6]])
    np.testing.assert_allclose(read_accessor(asset, 1, "x"), [[0, 0.2, 1, 0]])
    gltf["bufferViews"][0]["byteStride"] = 8  # shorter than an element
    with pytest.raises(GltfError, match=r"bufferViews\[0\]\.byteStride"):
        read_accessor(read_gltf(write(tmp_path, gltf, "bad.gltf")), 0, "x")
