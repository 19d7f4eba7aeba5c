"""glTF export: exact samplers checked with the specification's formulas, resampled
channels within tolerance at sub-frame times, geometry, materials, skins.

The glTF files are read back here with a small reader of our own (not
``app.interchange.gltf_io``) and every sampler is evaluated with the formulas
of the glTF 2.0 specification, Appendix C, written out below. The import
tests reuse these helpers.
"""

from __future__ import annotations

import base64
import json
import math
import struct
from pathlib import Path

import numpy as np
import pytest

from app.document import Document, load
from app.interchange.gltf_export import export_gltf
from app.scene import SceneEvaluator

ASSETS = Path(__file__).resolve().parents[3] / "assets"
DEMOS = ("ball", "lamp", "pendulum")
FPS = 24.0

# -- an independent reader ------------------------------------------------------

_DTYPES = {5120: "<i1", 5121: "<u1", 5122: "<i2", 5123: "<u2", 5125: "<u4", 5126: "<f4"}
_SIZES = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


class Asset:
    """A glTF file's JSON and decoded accessors (tightly packed views only)."""

    def __init__(self, path: Path):
        self.source = Path(path)
        data = Path(path).read_bytes()
        binary = None
        if data[:4] == b"glTF":
            length = struct.unpack_from("<I", data, 8)[0]
            assert length == len(data)
            json_len, json_type = struct.unpack_from("<II", data, 12)
            assert json_type == 0x4E4F534A
            self.json = json.loads(data[20 : 20 + json_len])
            rest = 20 + json_len
            if rest < len(data):
                bin_len, bin_type = struct.unpack_from("<II", data, rest)
                assert bin_type == 0x004E4942
                binary = data[rest + 8 : rest + 8 + bin_len]
        else:
            self.json = json.loads(data)
        self.buffers = []
        for buf in self.json.get("buffers", []):
            uri = buf.get("uri")
            if uri is None:
                self.buffers.append(binary)
            elif uri.startswith("data:"):
                self.buffers.append(base64.b64decode(uri.split(",", 1)[1]))
            else:
                self.buffers.append((Path(path).parent / uri).read_bytes())

    def accessor(self, index: int) -> np.ndarray:
        acc = self.json["accessors"][index]
        view = self.json["bufferViews"][acc["bufferView"]]
        assert "byteStride" not in view
        n = _SIZES[acc["type"]]
        start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
        raw = np.frombuffer(self.buffers[view["buffer"]], dtype=_DTYPES[acc["componentType"]],
                            count=acc["count"] * n, offset=start)
        return raw.reshape(acc["count"], n).astype(np.float64)

    def node_index(self, **extras) -> int:
        for i, node in enumerate(self.json["nodes"]):
            info = node.get("extras", {}).get("inbetween", {})
            if all(info.get(k) == v for k, v in extras.items()):
                return i
        raise KeyError(extras)

    def channels(self) -> dict[tuple[int, str], dict]:
        """(node, path) → {"interpolation", "times", "values", "in", "out"}."""
        out = {}
        for anim in self.json.get("animations", []):
            for ch in anim["channels"]:
                sampler = anim["samplers"][ch["sampler"]]
                times = self.accessor(sampler["input"])[:, 0]
                values = self.accessor(sampler["output"])
                kind = sampler.get("interpolation", "LINEAR")
                entry = {"interpolation": kind, "times": times}
                if kind == "CUBICSPLINE":
                    triples = values.reshape(len(times), 3, -1)
                    entry.update(values=triples[:, 1], **{"in": triples[:, 0],
                                                          "out": triples[:, 2]})
                else:
                    entry["values"] = values
                out[(ch["target"]["node"], ch["target"]["path"])] = entry
        return out


# -- the specification's interpolation (glTF 2.0, Appendix C) --------------------


def spec_sample(ch: dict, t: np.ndarray, rotation: bool = False,
                nlerp: bool = False) -> np.ndarray:
    """Evaluate one sampler at times ``t`` (seconds) as the specification defines it.

    ``nlerp``: LINEAR rotations blended linearly and normalised, as Blender's
    importer plays them, instead of the specification's slerp."""
    times, v = ch["times"], ch["values"]
    t = np.clip(np.asarray(t, dtype=np.float64), times[0], times[-1])
    if len(times) == 1:
        return np.repeat(v[:1], len(t), axis=0)
    k = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2)
    kind = ch["interpolation"]
    if kind == "STEP":  # the value of the last key at or before t
        out = v[np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 1)]
    elif kind == "LINEAR":
        s = ((t - times[k]) / (times[k + 1] - times[k]))[:, None]
        if rotation and not nlerp:  # slerp of unit quaternions, the short way
            a, b = v[k], v[k + 1].copy()
            dot = np.sum(a * b, axis=1)
            b[dot < 0] *= -1
            dot = np.abs(dot)
            omega = np.arccos(np.clip(dot, -1, 1))[:, None]
            so = np.sin(omega)
            safe = so > 1e-9
            wa = np.where(safe, np.sin((1 - s) * omega) / np.where(safe, so, 1), 1 - s)
            wb = np.where(safe, np.sin(s * omega) / np.where(safe, so, 1), s)
            out = wa * a + wb * b
        else:
            out = (1 - s) * v[k] + s * v[k + 1]
    else:
        td = (times[k + 1] - times[k])[:, None]
        s = ((t - times[k]) / (times[k + 1] - times[k]))[:, None]
        s2, s3 = s * s, s * s * s
        out = ((2 * s3 - 3 * s2 + 1) * v[k] + td * (s3 - 2 * s2 + s) * ch["out"][k]
               + (-2 * s3 + 3 * s2) * v[k + 1] + td * (s3 - s2) * ch["in"][k + 1])
    if rotation:
        out = out / np.linalg.norm(out, axis=1, keepdims=True)
    return out


def quat_degrees(q: np.ndarray) -> np.ndarray:
    """Angle about z of unit quaternions (x, y, z, w), wrapped to (−180, 180]."""
    assert np.abs(q[:, :2]).max() < 1e-6
    return np.degrees(2 * np.arctan2(q[:, 2], q[:, 3]))


def angle_diff(a, b) -> np.ndarray:
    return np.abs((np.asarray(a) - np.asarray(b) + 180.0) % 360.0 - 180.0)


def node_trs(asset: Asset, channels: dict, node: int, t: np.ndarray, nlerp: bool = False):
    """(translation (n, 3), angle degrees (n,), scale (n, 3)) of a node at times t."""
    spec = asset.json["nodes"][node]
    n = len(t)
    tr = np.tile(spec.get("translation", [0.0, 0.0, 0.0]), (n, 1))
    q = np.tile(spec.get("rotation", [0.0, 0.0, 0.0, 1.0]), (n, 1))
    sc = np.tile(spec.get("scale", [1.0, 1.0, 1.0]), (n, 1))
    if (node, "translation") in channels:
        tr = spec_sample(channels[(node, "translation")], t)
    if (node, "rotation") in channels:
        q = spec_sample(channels[(node, "rotation")], t, rotation=True, nlerp=nlerp)
    if (node, "scale") in channels:
        sc = spec_sample(channels[(node, "scale")], t)
    return tr, quat_degrees(q), sc


def node_matrices(asset: Asset, channels: dict, node: int, t: np.ndarray,
                  nlerp: bool = False) -> np.ndarray:
    """Local 3×3 (x-y plane) matrices T·R·S of a node at times t, (n, 3, 3)."""
    tr, deg, sc = node_trs(asset, channels, node, t, nlerp)
    r = np.radians(deg)
    m = np.zeros((len(t), 3, 3))
    m[:, 0, 0], m[:, 0, 1] = np.cos(r) * sc[:, 0], -np.sin(r) * sc[:, 1]
    m[:, 1, 0], m[:, 1, 1] = np.sin(r) * sc[:, 0], np.cos(r) * sc[:, 1]
    m[:, 0, 2], m[:, 1, 2], m[:, 2, 2] = tr[:, 0], tr[:, 1], 1.0
    return m


def global_matrices(asset: Asset, channels: dict, t: np.ndarray,
                    nlerp: bool = False) -> dict[int, np.ndarray]:
    """Every node's global matrix at times t, walking the scene from its roots."""
    out: dict[int, np.ndarray] = {}
    stack = [(r, None) for r in asset.json["scenes"][asset.json.get("scene", 0)]["nodes"]]
    while stack:
        node, parent = stack.pop()
        local = node_matrices(asset, channels, node, t, nlerp)
        out[node] = local if parent is None else out[parent] @ local
        stack += [(c, node) for c in asset.json["nodes"][node].get("children", [])]
    return out


def object_node(asset: Asset, name: str) -> int:
    """The node whose global matrix is the object's world matrix (after any stretch node)."""
    try:
        return asset.node_index(stretch_of=name)
    except KeyError:
        return asset.node_index(object=name)


# -- documents -------------------------------------------------------------------


def make_doc(objects, tracks, frame_start=1, frame_end=48, paths=()):
    return Document.from_dict({
        "format": "inbetween", "version": 1, "fps": FPS,
        "frame_start": frame_start, "frame_end": frame_end,
        "objects": list(objects), "tracks": list(tracks), "paths": list(paths),
    })


def third_keys(points):
    """Bezier keys (frame, value, slope_in, slope_out) with free handles at 1/3 in time."""
    keys = []
    for i, (f, v, s_in, s_out) in enumerate(points):
        left = f - (f - points[i - 1][0]) / 3 if i > 0 else f - 1.0
        right = f + (points[i + 1][0] - f) / 3 if i < len(points) - 1 else f + 1.0
        keys.append({
            "frame": f, "value": v, "interpolation": "bezier",
            "handle_left_type": "free", "handle_right_type": "free",
            "handle_left": [left, v - s_in * (f - left)],
            "handle_right": [right, v + s_out * (right - f)],
        })
    return keys


def export(doc, tmp_path, name="out.glb", **kw):
    out = tmp_path / name
    result = export_gltf(doc, out, **kw)
    return Asset(out), result


def frames_to_seconds(frames, start=1.0):
    return (np.asarray(frames, dtype=np.float64) - start) / FPS


# -- exact samplers ----------------------------------------------------------------


def test_third_handles_are_written_exactly_as_cubicspline(tmp_path):
    # x and y keyed at different frames, with broken (in ≠ out) tangents: the channel
    # gets keys at the union of the frames, and still matches exactly.
    x = third_keys([(1, 0.0, 0, 2.0), (10, 5.0, -1.0, 0.5), (25, -3.0, 0.0, 0.0),
                    (40, 2.0, 1.5, 0)])
    y = third_keys([(1, 1.0, 0, -0.7), (18, 4.0, 0.3, 0.3), (40, 0.0, -2.0, 0)])
    doc = make_doc([{"name": "a", "kind": "empty"}],
                   [{"target": "a/location.x", "keys": x}, {"target": "a/location.y", "keys": y}])
    asset, result = export(doc, tmp_path)
    node = asset.node_index(object="a")
    ch = asset.channels()[(node, "translation")]
    assert ch["interpolation"] == "CUBICSPLINE"
    np.testing.assert_allclose(ch["times"], frames_to_seconds([1, 10, 18, 25, 40]), rtol=1e-6)
    assert [c.exact for c in result.channels] == [True]
    t = np.linspace(-0.1, 41 / FPS, 3001)
    got = spec_sample(ch, t)
    frames = 1 + np.clip(t, 0, 39 / FPS) * FPS
    for j, target in enumerate(("a/location.x", "a/location.y")):
        want = doc.track_for(target).fcurve.evaluate(frames)
        np.testing.assert_allclose(got[:, j], want, atol=2e-5)
    np.testing.assert_array_equal(got[:, 2], 0.0)


def test_linear_keys_are_written_as_linear_and_constant_as_step(tmp_path):
    lin = [{"frame": f, "value": v, "interpolation": "linear"}
           for f, v in [(1, 0), (12, 3), (30, -1), (48, 2)]]
    const = [{"frame": f, "value": v, "interpolation": "constant"}
             for f, v in [(1, 1), (20.5, 2), (33, 0.5)]]
    doc = make_doc([{"name": "a", "kind": "empty"}],
                   [{"target": "a/location.x", "keys": lin},
                    {"target": "a/scale.y", "keys": const}])
    asset, result = export(doc, tmp_path)
    channels = asset.channels()
    node = asset.node_index(object="a")
    tr, sc = channels[(node, "translation")], channels[(node, "scale")]
    assert tr["interpolation"] == "LINEAR"
    assert sc["interpolation"] == "STEP"
    assert all(c.exact for c in result.channels)
    t = np.linspace(0, 47 / FPS, 2000)
    frames = 1 + t * FPS
    np.testing.assert_allclose(spec_sample(tr, t)[:, 0],
                               doc.track_for("a/location.x").fcurve.evaluate(frames), atol=1e-5)
    # STEP: compare away from the jumps (float32 seconds blur the exact instant)
    away = np.min(np.abs(frames[:, None] - np.array([20.5, 33.0])), axis=1) > 1e-3
    np.testing.assert_allclose(spec_sample(sc, t)[away, 1],
                               doc.track_for("a/scale.y").fcurve.evaluate(frames[away]),
                               atol=1e-6)


def test_linear_rotation_is_exact_slerp_with_long_turns_split(tmp_path):
    keys = [{"frame": f, "value": v, "interpolation": "linear"}
            for f, v in [(1, 0.0), (20, 270.0), (40, 100.0)]]
    doc = make_doc([{"name": "a", "kind": "empty"}], [{"target": "a/rotation", "keys": keys}])
    asset, _ = export(doc, tmp_path)
    ch = asset.channels()[(asset.node_index(object="a"), "rotation")]
    assert ch["interpolation"] == "LINEAR"
    # Every segment turns less than 180°, so slerp takes the intended way round.
    steps = angle_diff(quat_degrees(ch["values"][1:]), quat_degrees(ch["values"][:-1]))
    assert np.all(steps < 180.0)
    assert len(ch["times"]) > 3  # the 270° turn had to be split
    t = np.linspace(0, 47 / FPS, 3000)
    got = quat_degrees(spec_sample(ch, t, rotation=True))
    want = doc.track_for("a/rotation").fcurve.evaluate(1 + t * FPS)
    assert angle_diff(got, want).max() < 1e-4


def test_keys_outside_the_range_are_cut_at_its_ends(tmp_path):
    x = third_keys([(-10, 0.0, 0, 1.0), (20, 5.0, 0.2, -0.4), (70, 1.0, 0.3, 0)])
    doc = make_doc([{"name": "a", "kind": "empty"}], [{"target": "a/location.x", "keys": x}])
    asset, result = export(doc, tmp_path, frames=(5, 40))
    ch = asset.channels()[(asset.node_index(object="a"), "translation")]
    assert result.channels[0].exact and ch["interpolation"] == "CUBICSPLINE"
    np.testing.assert_allclose(ch["times"], frames_to_seconds([5, 20, 40], start=5), rtol=1e-6)
    t = np.linspace(0, 35 / FPS, 1500)
    want = doc.track_for("a/location.x").fcurve.evaluate(5 + t * FPS)
    np.testing.assert_allclose(spec_sample(ch, t)[:, 0], want, atol=2e-5)


def test_bone_channels_are_exact_with_head_and_rest_rotation_added(tmp_path):
    arm = {"name": "rig", "kind": "armature", "bones": [
        {"name": "root", "head": [1.0, 2.0], "length": 2.0, "rest_rotation": 30.0},
        {"name": "tip", "parent": "root", "head": [2.0, 0.0], "length": 1.0}]}
    loc = third_keys([(1, 0.0, 0, 0.5), (20, 3.0, -0.2, 0.1), (48, 1.0, 0.0, 0)])
    rot = [{"frame": 1, "value": 0.0, "interpolation": "linear"},
           {"frame": 48, "value": 90.0, "interpolation": "linear"}]
    doc = make_doc([arm], [{"target": "rig/root/location.x", "keys": loc},
                           {"target": "rig/tip/rotation", "keys": rot}])
    asset, result = export(doc, tmp_path)
    assert all(c.exact for c in result.channels) and len(result.channels) == 2
    channels = asset.channels()
    root = asset.node_index(armature="rig", bone="root")
    tip = asset.node_index(armature="rig", bone="tip")
    assert asset.json["nodes"][root]["children"] == [tip]
    t = np.linspace(0, 47 / FPS, 1500)
    frames = 1 + t * FPS
    tr = spec_sample(channels[(root, "translation")], t)
    np.testing.assert_allclose(tr[:, 0], 1.0 + doc.track_for("rig/root/location.x").fcurve
                               .evaluate(frames), atol=2e-5)
    np.testing.assert_allclose(tr[:, 1], 2.0)
    deg = quat_degrees(spec_sample(channels[(tip, "rotation")], t, rotation=True))
    assert angle_diff(deg, (frames - 1) * 90 / 47).max() < 1e-4
    # The bone chain's global matrices are the scene's bone matrices.
    g = global_matrices(asset, channels, t[::100])
    pose = SceneEvaluator(doc).evaluate(frames[::100][3])
    np.testing.assert_allclose(g[tip][3], pose.bones[("rig", "tip")].matrix, atol=1e-5)


# -- resampled channels ---------------------------------------------------------------


def _eased(interpolation, **extra):
    return [{"frame": 1, "value": 0.0, "interpolation": interpolation, **extra},
            {"frame": 20, "value": 4.0, "interpolation": interpolation, **extra},
            {"frame": 48, "value": -1.0}]


RESAMPLED_CASES = {
    "auto_clamped_bezier": ([{"frame": f, "value": v} for f, v in
                             [(1, 0), (9, 3), (17, -1), (30, 2.5), (48, 0)]], None, 0.4),
    "sine": (_eased("sine"), None, 0.4),
    "back": (_eased("back", easing="ease_out"), None, 0.4),
    "elastic": (_eased("elastic", easing="ease_out"), None, 0.9),
    "bounce": (_eased("bounce", easing="ease_out"), None, 0.8),
    "cycles": ([{"frame": 1, "value": 0.0}, {"frame": 7, "value": 1.0},
                {"frame": 13, "value": 0.0}], {"before": "repeat", "after": "repeat"}, 0.75),
}


@pytest.mark.parametrize("case", sorted(RESAMPLED_CASES))
def test_resampled_translation_holds_tolerance_between_frames(tmp_path, case):
    keys, cycles, key_share = RESAMPLED_CASES[case]
    doc = make_doc([{"name": "a", "kind": "empty"}],
                   [{"target": "a/location.x", "keys": keys, "cycles": cycles}])
    value_range = np.ptp(doc.track_for("a/location.x").fcurve.evaluate(np.linspace(1, 48, 4000)))
    # A world distance of √2 · 1e-4 of the range: 1e-4 of it in x and in y (a root
    # node's translation error moves its points by at most √2 times its largest part).
    world = math.sqrt(2) * 1e-4 * value_range
    asset, result = export(doc, tmp_path, tolerance=world)
    ch = asset.channels()[(asset.node_index(object="a"), "translation")]
    report = result.channels[0]
    assert not report.exact and ch["interpolation"] == "CUBICSPLINE"
    t = np.linspace(0, 47 / FPS, 47 * 37 + 1)  # 37 samples per frame, off any key grid
    want = doc.track_for("a/location.x").fcurve.evaluate(1 + t * FPS)
    err = np.abs(spec_sample(ch, t)[:, 0] - want)
    assert err.max() <= 1e-4 * value_range
    assert report.tolerance == pytest.approx(1e-4 * value_range, rel=1e-2)
    assert len(ch["times"]) <= key_share * 48, f"{case}: {len(ch['times'])} keys for 48 frames"


def test_a_looser_tolerance_gives_fewer_keys(tmp_path):
    keys, _, _ = RESAMPLED_CASES["auto_clamped_bezier"]
    doc = make_doc([{"name": "a", "kind": "empty"}], [{"target": "a/location.x", "keys": keys}])
    counts = [export(doc, tmp_path, tolerance=tol)[1].channels[0].keys
              for tol in (1e-4, 1e-3, 1e-2)]
    assert counts[0] > counts[1] > counts[2] >= 2


def test_bezier_rotation_is_resampled_within_the_world_tolerance(tmp_path):
    # A 4 × 2 rectangle turning about its centre: its corners are √5 from the pivot,
    # so a world tolerance of 1e-3 allows 1e-3 / √5 radians of angle.
    keys = [{"frame": f, "value": v} for f, v in [(1, 0), (15, 200), (30, -45), (48, 10)]]
    doc = make_doc([{"name": "a", "kind": "rectangle", "width": 4.0, "height": 2.0}],
                   [{"target": "a/rotation", "keys": keys}])
    asset, result = export(doc, tmp_path, tolerance=1e-3)
    ch = asset.channels()[(asset.node_index(object="a"), "rotation")]
    values = ch["values"]
    np.testing.assert_allclose(np.linalg.norm(values, axis=1), 1.0, atol=1e-6)
    t = np.linspace(0, 47 / FPS, 47 * 29 + 1)
    got = quat_degrees(spec_sample(ch, t, rotation=True))
    want = doc.track_for("a/rotation").fcurve.evaluate(1 + t * FPS)
    err = np.radians(angle_diff(got, want)) * math.sqrt(5.0)  # the corners' distance off
    assert err.max() <= 1e-3
    assert err.max() >= 0.2e-3  # and the tolerance was used, not wasted on keys
    assert len(ch["times"]) <= 0.6 * 48


def test_squash_becomes_scale(tmp_path):
    squash = [{"frame": 1, "value": 1.0}, {"frame": 10, "value": 0.5}, {"frame": 20, "value": 1.2}]
    doc = make_doc([{"name": "a", "kind": "circle", "scale.x": 2.0}],
                   [{"target": "a/squash", "keys": squash}])
    asset, _ = export(doc, tmp_path)
    ch = asset.channels()[(asset.node_index(object="a"), "scale")]
    t = np.linspace(0, 47 / FPS, 1500)
    q = doc.track_for("a/squash").fcurve.evaluate(1 + t * FPS)
    got = spec_sample(ch, t)
    tol = 1e-4 * (2 / 0.5 - 2 / 1.2)  # the channel's range: scale.x / squash
    np.testing.assert_allclose(got[:, 0], 2.0 / q, atol=tol)
    np.testing.assert_allclose(got[:, 1], q, atol=tol)


def test_follow_path_with_orient_is_resampled_from_the_scene(tmp_path):
    path = {"name": "arc", "kind": "bezier", "points": [[0, 0], [3, 6], [7, 6], [10, 0]]}
    doc = make_doc([{"name": "a", "kind": "rectangle", "follow_path": {"path": "arc",
                                                                      "orient": True}}],
                   [{"target": "a/path_offset", "keys": [{"frame": 1, "value": 0.0},
                                                         {"frame": 48, "value": 1.0}]}],
                   paths=[path])
    asset, _ = export(doc, tmp_path)
    t = np.linspace(0, 47 / FPS, 1000)
    world = global_matrices(asset, asset.channels(), t)[asset.node_index(object="a")]
    want = SceneEvaluator(doc).world_many(1 + t * FPS)["a"]
    np.testing.assert_allclose(world[:, :2, 2], want[:, :2, 2], atol=1e-4 * 10)
    np.testing.assert_allclose(world[:, :2, :2], want[:, :2, :2], atol=math.radians(0.02))


# -- the demos, whole --------------------------------------------------------------------


@pytest.fixture(scope="module")
def demo_exports(tmp_path_factory):
    out = {}
    base = tmp_path_factory.mktemp("demos")
    for name in DEMOS:
        doc = load(ASSETS / f"{name}.json")
        result = export_gltf(doc, base / f"{name}.glb", base_dir=ASSETS)
        out[name] = (doc, Asset(base / f"{name}.glb"), result)
    return out


def _local_matrices(evaluator: SceneEvaluator, doc, frames):
    worlds = evaluator.world_many(frames)
    local = {}
    for obj in doc.objects:
        w = worlds[obj.name]
        local[obj.name] = w if not obj.parent else np.linalg.inv(worlds[obj.parent]) @ w
    return local


def assert_objects_follow_the_scene(doc, asset: Asset, result) -> None:
    """Each object's glTF local matrix (outer · stretch node where there is one) stays
    within the sum of its channels' tolerances of the scene's, 9 samples per frame."""
    channels = asset.channels()
    tol = {(c.node, c.path): c.tolerance for c in result.channels}
    start, end = result.frame_start, result.frame_end
    t = np.linspace(0, (end - start) / doc.fps, int((end - start) * 9) + 1)
    local = _local_matrices(SceneEvaluator(doc), doc, start + t * doc.fps)
    for obj in doc.objects:
        outer = asset.node_index(object=obj.name)
        got = node_matrices(asset, channels, outer, t)
        names = [obj.name]
        inner = object_node(asset, obj.name)
        if inner != outer:
            got = got @ node_matrices(asset, channels, inner, t)
            names.append(f"{obj.name}.stretch")
        want = local[obj.name]
        t_tol = tol.get((obj.name, "translation"), 0.0) + 1e-5
        k = float(np.abs(want[:, :2, :2]).max())
        lin_tol = (sum(math.radians(tol.get((n, "rotation"), 0.0)) for n in names) * k
                   + sum(tol.get((n, "scale"), 0.0) for n in names) * 2 + 1e-5)
        assert np.abs(got[:, :2, 2] - want[:, :2, 2]).max() <= t_tol, obj.name
        assert np.abs(got[:, :2, :2] - want[:, :2, :2]).max() <= lin_tol, obj.name


@pytest.mark.parametrize("name", DEMOS)
def test_demo_objects_follow_the_scene_within_channel_tolerances(demo_exports, name):
    doc, asset, result = demo_exports[name]
    assert_objects_follow_the_scene(doc, asset, result)


def test_auto_stretch_under_a_squashed_parent(tmp_path):
    # The parent's non-uniform scale shears the stretch: the general two-node split.
    ease = [{"frame": 1, "value": 1.0, "interpolation": "bounce"}, {"frame": 20, "value": 0.5}]
    doc = make_doc(
        [{"name": "squashed", "kind": "empty", "scale.x": 2.0, "rotation": 30},
         {"name": "stretchy", "kind": "circle", "parent": "squashed", "auto_stretch": 0.5,
          "rotation": 10}],
        [{"target": "squashed/squash", "keys": ease},
         {"target": "stretchy/location.y", "keys": ease},
         {"target": "stretchy/location.x", "keys": [{"frame": 1, "value": 0},
                                                    {"frame": 48, "value": 5}]}])
    asset, result = export(doc, tmp_path)
    assert asset.node_index(stretch_of="stretchy") != asset.node_index(object="stretchy")
    assert_objects_follow_the_scene(doc, asset, result)


@pytest.mark.parametrize("name", DEMOS)
def test_demo_key_counts_stay_well_below_one_per_frame(demo_exports, name, capsys):
    doc, asset, result = demo_exports[name]
    frames = result.frame_count
    lines = [f"{name}: {frames} frames"]
    for c in result.channels:
        lines.append(f"  {c.node}.{c.path}: {c.interpolation} {c.keys} keys "
                     f"({c.keys / frames:.0%} of frames){' exact' if c.exact else ''}")
        # At 1e-5 of the camera height, plain tracks stay under 100 % of the frames,
        # rotations (IK solutions included) under 180 %. Squash-and-stretch channels
        # hold 1-frame impacts between frames too, which takes a cluster of keys per
        # impact (see docs/interchange.md).
        fast = (c.node in {o.name for o in doc.objects if o.auto_stretch > 0}
                or c.node.endswith(".stretch")
                or (c.path == "scale" and doc.track_for(f"{c.node}/squash") is not None))
        bound = 2.5 if fast else 1.8 if c.path == "rotation" else 1.0
        assert c.keys <= bound * frames, lines[-1]
    total = sum(c.keys for c in result.channels)
    lines.append(f"  total {total} keys, {total / (frames * len(result.channels)):.0%} of "
                 "frames × channels")
    with capsys.disabled():
        print("\n" + "\n".join(lines))


def test_lamp_skin_matches_the_numpy_skinning_reference(demo_exports):
    from app.skinning import skin_vertices

    doc, asset, _ = demo_exports["lamp"]
    channels = asset.channels()
    frames = np.array([1.0, 17.5, 33.25, 60.0])
    t = (frames - doc.frame_start) / doc.fps
    globals_ = global_matrices(asset, channels, t)
    evaluator = SceneEvaluator(doc)
    for skin_index, skin in enumerate(asset.json["skins"]):
        mesh_node = next(i for i, n in enumerate(asset.json["nodes"]) if n.get("skin") ==
                         skin_index)
        name = asset.json["nodes"][mesh_node]["extras"]["inbetween"]["skinned_mesh"]
        obj = doc.object(name)
        assert "translation" not in asset.json["nodes"][mesh_node]
        assert mesh_node in asset.json["scenes"][0]["nodes"]  # skinned meshes sit at the root
        ibm = asset.accessor(skin["inverseBindMatrices"]).reshape(-1, 4, 4).transpose(0, 2, 1)
        prim = asset.json["meshes"][asset.json["nodes"][mesh_node]["mesh"]]["primitives"][0]
        positions = asset.accessor(prim["attributes"]["POSITION"])
        joints = asset.accessor(prim["attributes"]["JOINTS_0"]).astype(int)
        weights = asset.accessor(prim["attributes"]["WEIGHTS_0"])
        np.testing.assert_allclose(weights.sum(axis=1), 1.0, atol=1e-6)
        for i, frame in enumerate(frames):
            joint_mats = []
            for j, node in enumerate(skin["joints"]):
                g = globals_[node][i]
                m4 = np.eye(4)
                m4[:2, :2], m4[:2, 3] = g[:2, :2], g[:2, 2]
                joint_mats.append(m4 @ ibm[j])
            joint_mats = np.array(joint_mats)
            blended = np.einsum("nk,nkij->nij", weights, joint_mats[joints])
            homog = np.column_stack([positions, np.ones(len(positions))])
            got = np.einsum("nij,nj->ni", blended, homog)[:, :2]
            pose = evaluator.evaluate(frame)
            want = skin_vertices(np.asarray(obj.vertices), np.asarray(obj.skin.joints),
                                 np.asarray(obj.skin.weights), pose.skin_matrices[name])
            np.testing.assert_allclose(got, want, atol=5e-3)


# -- geometry and materials ---------------------------------------------------------------


def _triangle_area(asset, node):
    prim = asset.json["meshes"][asset.json["nodes"][node]["mesh"]]["primitives"][0]
    p = asset.accessor(prim["attributes"]["POSITION"])
    tri = asset.accessor(prim["indices"]).astype(int).reshape(-1, 3)
    a, b, c = p[tri[:, 0]], p[tri[:, 1]], p[tri[:, 2]]
    cross = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    return 0.5 * np.abs(cross).sum(), p, prim


def test_shapes_become_flat_meshes_with_their_colour(tmp_path):
    objects = [
        {"name": "c", "kind": "circle", "radius": 2.0, "color": [1.0, 0.5, 0.0], "opacity": 0.5},
        {"name": "r", "kind": "rectangle", "width": 3.0, "height": 1.5},
        {"name": "p", "kind": "polygon", "points": [[0, 0], [4, 0], [4, 3], [2, 1], [0, 3]]},
        {"name": "m", "kind": "mesh", "vertices": [[0, 0], [1, 0], [0, 1]],
         "triangles": [[0, 1, 2]]},
    ]
    asset, _ = export(make_doc(objects, []), tmp_path, name="shapes.gltf")
    area_c, pos_c, prim_c = _triangle_area(asset, asset.node_index(object="c"))
    assert area_c == pytest.approx(math.pi * 4, rel=1e-3)  # a fine polygon of the circle
    np.testing.assert_array_equal(pos_c[:, 2], 0.0)
    acc = asset.json["accessors"][prim_c["attributes"]["POSITION"]]
    np.testing.assert_allclose(acc["min"], pos_c.min(axis=0))
    np.testing.assert_allclose(acc["max"], pos_c.max(axis=0))
    assert _triangle_area(asset, asset.node_index(object="r"))[0] == pytest.approx(4.5)
    pts = np.array(objects[2]["points"], dtype=float)
    nxt = np.roll(pts, -1, axis=0)
    shoelace = 0.5 * abs(np.sum(pts[:, 0] * nxt[:, 1] - nxt[:, 0] * pts[:, 1]))
    assert _triangle_area(asset, asset.node_index(object="p"))[0] == pytest.approx(shoelace)
    assert _triangle_area(asset, asset.node_index(object="m"))[0] == pytest.approx(0.5)
    material = asset.json["materials"][prim_c["material"]]
    factor = material["pbrMetallicRoughness"]["baseColorFactor"]
    # sRGB 0.5 is linear 0.214 (IEC 61966-2-1)
    np.testing.assert_allclose(factor, [1.0, 0.21404114, 0.0, 0.5], atol=1e-6)
    assert material["alphaMode"] == "BLEND"
    assert "KHR_materials_unlit" in material["extensions"]


def test_hierarchy_and_static_transforms(tmp_path):
    objects = [
        {"name": "root", "kind": "empty", "location.x": 2.0, "rotation": 90.0},
        {"name": "kid", "kind": "circle", "parent": "root", "location.y": 1.0, "scale.x": 3.0},
    ]
    doc = make_doc(objects, [])
    asset, _ = export(doc, tmp_path)
    root, kid = asset.node_index(object="root"), asset.node_index(object="kid")
    assert asset.json["nodes"][root]["children"] == [kid]
    assert root in asset.json["scenes"][0]["nodes"] and kid not in asset.json["scenes"][0]["nodes"]
    g = global_matrices(asset, {}, np.zeros(1))
    want = SceneEvaluator(doc).evaluate(1).world["kid"]
    np.testing.assert_allclose(g[kid][0], want, atol=1e-6)


def test_time_zero_is_the_first_exported_frame(tmp_path):
    keys = [{"frame": 1, "value": 0.0, "interpolation": "linear"},
            {"frame": 48, "value": 47.0, "interpolation": "linear"}]
    doc = make_doc([{"name": "a", "kind": "empty"}], [{"target": "a/location.x", "keys": keys}])
    asset, result = export(doc, tmp_path, frames=(10, 30))
    ch = asset.channels()[(asset.node_index(object="a"), "translation")]
    np.testing.assert_allclose(ch["times"], [0.0, 20 / FPS], rtol=1e-6)
    np.testing.assert_allclose(ch["values"][:, 0], [9.0, 29.0], rtol=1e-6)
    assert asset.json["asset"]["extras"]["inbetween"] == {"fps": 24.0, "frame_start": 10.0,
                                                          "frame_end": 30.0}


def test_texture_is_embedded_with_flipped_v(tmp_path):
    from PIL import Image

    Image.new("RGBA", (4, 2), (255, 0, 0, 255)).save(tmp_path / "red.png")
    obj = {"name": "m", "kind": "mesh", "vertices": [[0, 0], [1, 0], [0, 1]],
           "triangles": [[0, 1, 2]], "uvs": [[0, 0], [1, 0], [0, 1]], "texture": "red.png"}
    asset, _ = export(make_doc([obj], []), tmp_path, base_dir=tmp_path)
    prim = asset.json["meshes"][0]["primitives"][0]
    uv = asset.accessor(prim["attributes"]["TEXCOORD_0"])
    np.testing.assert_allclose(uv, [[0, 1], [1, 1], [0, 0]])
    image = asset.json["images"][0]
    assert image["mimeType"] == "image/png"
    view = asset.json["bufferViews"][image["bufferView"]]
    data = asset.buffers[0][view["byteOffset"]: view["byteOffset"] + view["byteLength"]]
    assert data == (tmp_path / "red.png").read_bytes()


def test_separate_bin_and_embedded_buffers_hold_the_same_data(tmp_path):
    doc = load(ASSETS / "lamp.json")
    a = export(doc, tmp_path, name="embedded.gltf")[0]
    b = export(doc, tmp_path, name="split.gltf", separate_bin=True)[0]
    assert (tmp_path / "split.bin").is_file()
    assert b.json["buffers"][0]["uri"] == "split.bin"
    assert a.buffers[0] == b.buffers[0]


# -- the command line -------------------------------------------------------------------------


def test_cli_export_writes_both_formats(tmp_path, capsys):
    from app.cli import main

    rc = main(["export", str(ASSETS / "ball.json"), "--gltf", str(tmp_path / "b.glb"),
               "--baked", str(tmp_path / "b.json"), "--frames", "1-24"])
    assert rc == 0
    out = capsys.readouterr().out
    assert "b.glb" in out and "b.json" in out
    assert Asset(tmp_path / "b.glb").json["asset"]["extras"]["inbetween"]["frame_end"] == 24.0
    assert json.loads((tmp_path / "b.json").read_text())["frame_count"] == 24


@pytest.mark.parametrize("argv, message", [
    (["--gltf", "out.txt"], "must end in .gltf or .glb"),
    ([], "give --gltf"),
    (["--gltf", "x.glb", "--separate-bin"], "--separate-bin applies to .gltf"),
])
def test_cli_export_refuses_bad_requests(tmp_path, capsys, argv, message):
    from app.cli import main

    argv = [a if not a.startswith(("out", "x.")) else str(tmp_path / a) for a in argv]
    assert main(["export", str(ASSETS / "ball.json"), *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("inbetween: error: ") and message in err and err.count("\n") == 1


def test_cli_export_reports_a_bad_document_in_one_line(tmp_path, capsys):
    from app.cli import main

    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "inbetween", "version": 1, "fps": -1}')
    assert main(["export", str(bad), "--gltf", str(tmp_path / "o.glb")]) == 2
    err = capsys.readouterr().err
    assert "bad.json: fps: must be > 0" in err and err.count("\n") == 1
    assert not (tmp_path / "o.glb").exists()


def test_export_and_import_never_load_gl(tmp_path):
    # The command line contract: export and import run on machines without OpenGL.
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from app.cli import main\n"
        f"assert main(['export', {str(ASSETS / 'lamp.json')!r}, '--gltf', "
        f"{str(tmp_path / 'l.glb')!r}, '--baked', {str(tmp_path / 'l.json')!r}]) == 0\n"
        f"assert main(['import', {str(tmp_path / 'l.glb')!r}, '-o', "
        f"{str(tmp_path / 'back.json')!r}]) == 0\n"
        "loaded = [m for m in ('moderngl', 'glfw', 'imgui_bundle', 'PIL') if m in sys.modules]\n"
        "assert not loaded, loaded\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=Path(__file__).resolve().parents[3], timeout=120)
    assert proc.returncode == 0, proc.stderr


def test_cli_linear_mode_reports_every_channel_with_its_worst_error(tmp_path, capsys):
    from app.cli import main

    out = tmp_path / "l.glb"
    rc = main(["export", str(ASSETS / "pendulum.json"), "--gltf", str(out), "--interpolation",
               "linear", "--verbose", "--frames", "1-24"])
    assert rc == 0
    lines = capsys.readouterr().out.splitlines()
    asset = Asset(out)
    samplers = asset.json["animations"][0]["samplers"]
    assert {s["interpolation"] for s in samplers} <= {"LINEAR", "STEP"}
    channel_lines = [line for line in lines if line.startswith("  ")]
    assert len(channel_lines) == len(samplers)
    for line in channel_lines:
        # "  NODE PATH: LINEAR, N keys, tolerance T, worst error W": W within T
        tol = float(line.split("tolerance ")[1].split(",")[0].rstrip("°"))
        worst = float(line.split("worst error ")[1].rstrip("°"))
        assert 0 < worst <= tol, line
