"""Hostile glTF files: nothing is read outside the glTF's folder, nothing costs
gigabytes or minutes, and every problem is one line naming the file and the
JSON path (exit status 2), never a traceback.

Every file is made at test time in tmp_path: a folder ``model/`` holds the glTF
and its buffer, and ``secret.txt`` beside that folder holds a token that must
never show up in anything the importer writes or prints.
"""

from __future__ import annotations

import base64
import copy
import json
import os
import struct
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from app.cli import main
from app.document import dumps, loads
from app.interchange import gltf_import, gltf_io
from app.interchange.gltf_export import export_gltf
from app.interchange.gltf_import import MAX_IMPORTED_ITEMS, import_gltf
from app.interchange.gltf_io import (
    ARRAY_BUFFER,
    FLOAT,
    UNSIGNED_SHORT,
    GltfBuilder,
    GltfError,
)
from app.limits import (
    MAX_FRAMES_PER_COMMAND,
    MAX_GLTF_ELEMENTS,
    MAX_GLTF_ELEMENTS_PER_BYTE,
    MAX_JSON_DEPTH,
)

ROOT = Path(__file__).resolve().parents[3]
TOKEN = "S3CRET-7f3a9c1e-do-not-leak"
# Long enough to fill every accessor of the model, so a buffer read from it
# would import without complaint.
SECRET = (TOKEN + "\n") * 64
SUBPROCESS_TIMEOUT = 60
# The model's buffer: 4 positions, 6 indices (+2 padding), 3 times, 3 moves, 3 turns.
BLOB_BYTES = 48 + 12 + 12 + 36 + 48


# -- a valid model: a quad mesh, a material, three animated channels ------------------


def model_gltf() -> tuple[dict, bytes]:
    """The JSON and the buffer of a small valid glTF (buffer as ``model.bin``)."""
    b = GltfBuilder()
    pos = b.add_accessor(np.array([[0, 0, 0], [2, 0, 0], [0, 1, 0], [2, 1, 0]]), FLOAT,
                         "VEC3", target=ARRAY_BUFFER, bounds=True)
    idx = b.add_accessor(np.array([0, 1, 2, 2, 1, 3]), UNSIGNED_SHORT, "SCALAR")
    times = b.add_accessor(np.array([0.0, 0.5, 1.0]), FLOAT, "SCALAR", bounds=True)
    moves = b.add_accessor(np.array([[0, 0, 0], [1, 2, 0], [3, 1, 0]]), FLOAT, "VEC3")
    h = np.radians([0.0, 60.0, 90.0]) / 2
    turns = b.add_accessor(np.stack([0 * h, 0 * h, np.sin(h), np.cos(h)], 1), FLOAT, "VEC4")
    b.append("materials", {"pbrMetallicRoughness": {"baseColorFactor": [1, 0.5, 0, 1]}})
    b.append("meshes", {"primitives": [{"attributes": {"POSITION": pos}, "indices": idx,
                                        "material": 0}]})
    b.append("nodes", {"name": "root", "children": [1]})
    b.append("nodes", {"name": "quad", "mesh": 0, "translation": [1, 0, 0]})
    b.append("scenes", {"nodes": [0]})
    b.gltf["scene"] = 0
    b.append("animations", {
        "samplers": [{"input": times, "output": moves, "interpolation": "LINEAR"},
                     {"input": times, "output": turns, "interpolation": "STEP"}],
        "channels": [{"sampler": 0, "target": {"node": 1, "path": "translation"}},
                     {"sampler": 1, "target": {"node": 0, "path": "rotation"}}]})
    blob = b.padded_blob()
    assert len(blob) == BLOB_BYTES
    gltf = json.loads(json.dumps(b.gltf))
    gltf["buffers"] = [{"byteLength": len(blob), "uri": "model.bin"}]
    return gltf, blob


@pytest.fixture
def model(tmp_path):
    """``(folder, gltf dict, write)``: ``write(gltf)`` saves it as model/model.gltf."""
    (tmp_path / "secret.txt").write_text(SECRET)
    folder = tmp_path / "model"
    folder.mkdir()
    gltf, blob = model_gltf()
    (folder / "model.bin").write_bytes(blob)

    def write(content, name="model.gltf") -> Path:
        path = folder / name
        path.write_bytes(content if isinstance(content, bytes) else json.dumps(content).encode())
        return path

    return folder, gltf, write


def with_uri(gltf: dict, uri: str) -> dict:
    g = copy.deepcopy(gltf)
    g["buffers"][0]["uri"] = uri
    return g


def run_import(src: Path, out: Path, *extra: str) -> tuple[int, str, str]:
    """The CLI in a fresh interpreter, with a timeout: a read that blocks fails the test."""
    proc = subprocess.run(
        [sys.executable, "-m", "app.cli", "import", str(src), "-o", str(out), *extra],
        capture_output=True, text=True, timeout=SUBPROCESS_TIMEOUT, cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT)})
    return proc.returncode, proc.stdout, proc.stderr


def assert_refused(status: int, out_text: str, err: str, src: Path, json_path: str,
                   reason: str, out: Path) -> None:
    assert status == 2
    assert err.count("\n") == 1, err  # one line, no traceback
    prefix = f"inbetween: error: {src}: " + (f"{json_path}: " if json_path else "")
    assert err.startswith(prefix), err
    assert reason in err, err
    assert TOKEN not in out_text + err
    assert not out.exists()


def refused_in_process(capsys, src: Path, out: Path, json_path: str, reason: str) -> str:
    status = main(["import", str(src), "-o", str(out)])
    captured = capsys.readouterr()
    assert_refused(status, captured.out, captured.err, src, json_path, reason, out)
    with pytest.raises(GltfError):
        import_gltf(src)
    return captured.err


def test_the_model_imports(model, tmp_path, capsys):
    _, gltf, write = model
    out = tmp_path / "out.json"
    assert main(["import", str(write(gltf)), "-o", str(out)]) == 0
    doc = loads(out.read_text())
    assert [o.name for o in doc.objects] == ["root", "quad"]
    assert doc.object("quad").vertices[3] == (2.0, 1.0)
    assert [k.value for k in doc.track_for("quad/location.x").fcurve.keys] == [0.0, 1.0, 3.0]
    np.testing.assert_allclose([k.value for k in doc.track_for("root/rotation").fcurve.keys],
                               [0.0, 60.0, 90.0], atol=1e-4)


# -- 1. URIs lead nowhere outside the folder -------------------------------------------------


@pytest.mark.parametrize("uri, reason", [
    ("../secret.txt", "leads outside the folder"),
    ("%2E%2E/secret.txt", "leads outside the folder"),  # percent-encoded ".."
    ("sub/../../secret.txt", "leads outside the folder"),
    ("x\n/../../secret.txt", "'x\\n/../../secret.txt' leads outside"),  # still one line
    ("/etc/passwd", "is an absolute path"),
    ("/proc/self/environ", "is an absolute path"),
    ("SECRET_PATH", "is an absolute path"),  # the planted secret by its absolute path
    ("file:///etc/passwd", "is not a file beside the glTF"),
    ("http://example.com/model.bin", "is not a file beside the glTF"),
    ("model.bin%00.png", "contains a NUL character"),
])
def test_buffer_uris_outside_the_folder_are_refused(model, tmp_path, capsys, uri, reason):
    _, gltf, write = model
    uri = uri.replace("SECRET_PATH", str(tmp_path / "secret.txt"))
    src = write(with_uri(gltf, uri))
    refused_in_process(capsys, src, tmp_path / "out.json", "buffers[0].uri", reason)


def test_a_symlink_in_the_folder_pointing_outside_is_refused(model, tmp_path, capsys):
    folder, gltf, write = model
    os.symlink(tmp_path / "secret.txt", folder / "link.bin")
    src = write(with_uri(gltf, "link.bin"))
    refused_in_process(capsys, src, tmp_path / "out.json", "buffers[0].uri",
                       "'link.bin' leads outside the folder")


def test_a_symlink_within_the_folder_is_followed(model, tmp_path, capsys):
    folder, gltf, write = model
    os.symlink("model.bin", folder / "alias.bin")
    out = tmp_path / "out.json"
    assert main(["import", str(write(with_uri(gltf, "alias.bin"))), "-o", str(out)]) == 0
    assert loads(out.read_text()).object("quad").vertices[1] == (2.0, 0.0)


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/urandom"])
def test_device_uris_are_refused_without_reading(model, tmp_path, device):
    folder, gltf, write = model
    out = tmp_path / "out.json"
    src = write(with_uri(gltf, device))
    assert_refused(*run_import(src, out), src, "buffers[0].uri", "is an absolute path", out)
    # ... and through a symlink in the folder, which leads outside it.
    os.symlink(device, folder / "dev.bin")
    src = write(with_uri(gltf, "dev.bin"))
    assert_refused(*run_import(src, out), src, "buffers[0].uri", "leads outside the folder",
                   out)


def test_a_fifo_buffer_does_not_hang(model, tmp_path):
    folder, gltf, write = model
    os.mkfifo(folder / "pipe.bin")  # nobody ever writes to it: a blocking open would hang
    out = tmp_path / "out.json"
    src = write(with_uri(gltf, "pipe.bin"))
    assert_refused(*run_import(src, out), src, "buffers[0].uri",
                   "'pipe.bin' (byteLength 156) is not a regular file", out)


def test_a_fifo_as_the_gltf_itself_does_not_hang(tmp_path):
    src = tmp_path / "pipe.gltf"
    os.mkfifo(src)
    out = tmp_path / "out.json"
    assert_refused(*run_import(src, out), src, "", "is not a regular glTF file", out)


def test_a_buffer_file_far_larger_than_its_byte_length_is_not_read(model, tmp_path):
    folder, gltf, write = model
    huge = folder / "huge.bin"
    with open(huge, "wb") as f:
        f.write((folder / "model.bin").read_bytes())
    os.truncate(huge, 1 << 33)  # 8 GiB, sparse: reading it whole would exhaust memory
    out = tmp_path / "out.json"
    src = write(with_uri(gltf, "huge.bin"))
    assert_refused(*run_import(src, out), src, "buffers[0].uri",
                   f"(byteLength 156) is {1 << 33:,} bytes, more than the limit of 159", out)


def test_a_data_uri_larger_than_its_byte_length_is_refused_before_decoding(model, tmp_path,
                                                                           capsys):
    _, gltf, write = model
    payload = base64.b64encode(bytes(30_000)).decode()
    src = write(with_uri(gltf, "data:application/octet-stream;base64," + payload))
    refused_in_process(capsys, src, tmp_path / "out.json", "buffers[0].uri",
                       "holds at least 29,998 bytes but byteLength is 156")


def test_image_uris_are_never_read(model, tmp_path, capsys):
    # The importer reads no images: an image naming the secret changes nothing.
    _, gltf, write = model
    g = copy.deepcopy(gltf)
    g["images"] = [{"uri": "../secret.txt"}, {"uri": "/dev/zero"}]
    g["textures"] = [{"source": 0}]
    g["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = {"index": 0}
    out = tmp_path / "out.json"
    assert main(["import", str(write(g)), "-o", str(out)]) == 0
    assert TOKEN not in out.read_text() + "".join(capsys.readouterr())


# -- 2. resource limits ------------------------------------------------------------------------


def test_the_gltf_file_is_bounded_before_it_is_read(model, tmp_path, capsys, monkeypatch):
    _, gltf, write = model
    src = write(gltf)
    size = src.stat().st_size
    monkeypatch.setattr(gltf_io, "MAX_GLTF_BYTES", size - 1)
    refused_in_process(capsys, src, tmp_path / "out.json", "",
                       f"is {size:,} bytes, more than the limit of {size - 1:,} for a glTF file")


def zero_accessor_model(count: int, meshes: int = 1) -> dict:
    """``meshes`` nodes whose meshes all use one POSITION accessor without a buffer view."""
    return {"asset": {"version": "2.0"},
            "accessors": [{"componentType": FLOAT, "count": count, "type": "VEC3"}],
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
            "nodes": [{"mesh": 0} for _ in range(meshes)]}


def test_a_huge_accessor_without_buffer_view_is_refused(model, tmp_path, capsys):
    _, _, write = model
    src = write(zero_accessor_model(10**12))
    size = src.stat().st_size
    limit = MAX_GLTF_ELEMENTS_PER_BYTE * size
    t0 = time.perf_counter()
    refused_in_process(capsys, src, tmp_path / "out.json", "accessors[0].count",
                       f"1,000,000,000,000 elements of 3 values exceed the limit of {limit:,}")
    assert time.perf_counter() - t0 < 10  # nothing was allocated
    # The ceiling holds however large the file: 16 values a byte of a 1 GB file
    # would be 16e9, the ceiling is MAX_GLTF_ELEMENTS.
    asset = gltf_io.GltfAsset(zero_accessor_model(10**9), [], "big.gltf", tmp_path,
                              total_bytes=10**9)
    with pytest.raises(GltfError, match=f"exceed the limit of {MAX_GLTF_ELEMENTS:,} values"):
        gltf_io.read_accessor(asset, 0, "x")


def test_many_references_to_one_large_accessor_share_one_budget(model, tmp_path, capsys):
    _, _, write = model
    # Each reference alone is within the budget; 400 of them are not.
    gltf = zero_accessor_model(1, meshes=400)
    size = len(json.dumps(gltf)) + 100
    count = MAX_GLTF_ELEMENTS_PER_BYTE * size // 3 // 200 // 3 * 3  # whole triangles
    gltf["accessors"][0]["count"] = count
    src = write(gltf)
    refused_in_process(capsys, src, tmp_path / "out.json", "accessors[0]",
                       "reading it would bring the values read from this file to")


def rotation_sampler_model(folder: Path, n: int, kind: str = "LINEAR", seconds=None) -> dict:
    """A glTF whose node turns about z through ``n`` keys (buffer in ``turn.bin``)."""
    times = np.linspace(0, seconds or n / 24, n).astype("<f4")
    h = np.radians(np.arange(n) * 7.0) / 2  # continuous: the cubic needs no hemisphere flip
    quats = np.stack([0 * h, 0 * h, np.sin(h), np.cos(h)], 1)
    if kind == "CUBICSPLINE":
        quats = np.stack([np.zeros_like(quats), quats, np.zeros_like(quats)], 1).reshape(-1, 4)
    data = times.tobytes() + quats.astype("<f4").tobytes()
    (folder / "turn.bin").write_bytes(data)
    return {"asset": {"version": "2.0"}, "nodes": [{"name": "a"}],
            "buffers": [{"byteLength": len(data), "uri": "turn.bin"}],
            "bufferViews": [{"buffer": 0, "byteLength": times.nbytes},
                            {"buffer": 0, "byteOffset": times.nbytes,
                             "byteLength": len(data) - times.nbytes}],
            "accessors": [{"bufferView": 0, "componentType": FLOAT, "count": n,
                           "type": "SCALAR"},
                          {"bufferView": 1, "componentType": FLOAT, "count": len(quats),
                           "type": "VEC4"}],
            "animations": [{"samplers": [{"input": 0, "output": 1, "interpolation": kind}],
                            "channels": [{"sampler": 0,
                                          "target": {"node": 0, "path": "rotation"}}]}]}


def test_a_million_rotation_keys_are_refused_quickly(model, tmp_path, capsys):
    folder, _, write = model
    src = write(rotation_sampler_model(folder, 10**6))
    t0 = time.perf_counter()
    refused_in_process(capsys, src, tmp_path / "out.json", "animations[0].samplers[0].input",
                       f"more than the limit of {MAX_IMPORTED_ITEMS:,}")
    assert time.perf_counter() - t0 < 30  # the keys are counted before any is made


def test_a_cubic_rotation_over_a_huge_span_is_refitted_within_bounded_samples(model,
                                                                                monkeypatch):
    # Two keys a day apart (2 million frames): the refit's grid widens so it
    # samples at most MAX_FRAMES_PER_COMMAND times, instead of 66 million.
    folder, _, write = model
    sampled = []
    real_fit = gltf_import.fit_keys

    def counting_fit(f, *args, **kwargs):
        def counted(frames):
            sampled.append(len(frames))
            return f(frames)
        return real_fit(counted, *args, **kwargs)

    monkeypatch.setattr(gltf_import, "fit_keys", counting_fit)
    doc = import_gltf(write(rotation_sampler_model(folder, 2, "CUBICSPLINE",
                                                   seconds=86400.0))).document
    assert max(sampled) <= MAX_FRAMES_PER_COMMAND
    track = doc.track_for("a/rotation").fcurve
    np.testing.assert_allclose(track.evaluate([1.0, 1 + 86400 * 24]), [0.0, 7.0], atol=1e-6)


def test_times_beyond_the_frame_range_are_refused(model, tmp_path, capsys):
    folder, _, write = model
    src = write(rotation_sampler_model(folder, 2, "LINEAR", seconds=1e8))
    refused_in_process(capsys, src, tmp_path / "out.json", "animations[0].samplers[0].input",
                       "time 1e+08 s (element 1) is frame 2.4e+09, beyond ±1e+09")


def test_a_cubic_rotation_with_many_keys_stays_exact_at_its_keys(model, tmp_path):
    folder, _, write = model
    n = 2000
    result = import_gltf(write(rotation_sampler_model(folder, n, "CUBICSPLINE")))
    track = result.document.track_for("a/rotation").fcurve
    frames = 1 + np.linspace(0, n / 24, n).astype("<f4").astype(float) * 24
    # The angle advances 7° a key: unwrapped, key k is at 7k degrees, within the
    # refit's tolerance (a tenth of 1e-4 of the angle range).
    tolerance = 0.1 * 1e-4 * 7.0 * (n - 1)
    assert np.abs(track.evaluate(frames) - np.arange(n) * 7.0).max() <= tolerance


def deep(depth: int) -> bytes:
    return (b'{"asset": {"version": "2.0", "extras": ' + b"[" * depth + b"]" * depth + b"}}")


@pytest.mark.parametrize("depth", [MAX_JSON_DEPTH + 1, 900, 100_000])
def test_deep_json_is_a_clean_error(model, tmp_path, capsys, depth):
    _, _, write = model
    refused_in_process(capsys, write(deep(depth)), tmp_path / "out.json", "",
                       f"invalid JSON: nested deeper than {MAX_JSON_DEPTH} levels")


def test_json_at_the_depth_limit_is_read(model, tmp_path):
    _, _, write = model
    # The asset object and its extras take 2 levels.
    import_gltf(write(deep(MAX_JSON_DEPTH - 2)))


@pytest.mark.parametrize("literal, reason", [
    ("1" * 5000, "an integer has 5,000 digits, more than the limit of 64"),
    ("-" + "9" * 65, "an integer has 65 digits"),
    ("NaN", "NaN is not allowed"),
    ("-Infinity", "-Infinity is not allowed"),
    ("1e999", "'1e999' is too large for a double"),
])
def test_hostile_number_literals_are_refused(model, tmp_path, capsys, literal, reason):
    _, _, write = model
    src = write(b'{"asset": {"version": "2.0"}, "scene": ' + literal.encode() + b"}")
    refused_in_process(capsys, src, tmp_path / "out.json", "", reason)


def test_duplicate_keys_are_refused(model, tmp_path, capsys):
    _, _, write = model
    src = write(b'{"asset": {"version": "2.0"}, "nodes": [], "nodes": [{"name": "x"}]}')
    refused_in_process(capsys, src, tmp_path / "out.json", "", "duplicate key 'nodes'")


def test_a_glb_of_many_empty_chunks_is_read_quickly(tmp_path):
    text = json.dumps({"asset": {"version": "2.0"}, "nodes": [{"name": "a"}]}).encode()
    text += b" " * (-len(text) % 4)
    chunks = struct.pack("<II", len(text), 0x4E4F534A) + text
    chunks += struct.pack("<II", 0, 0x12345678) * 4_000_000  # 32 MB of empty chunks
    src = tmp_path / "many.glb"
    src.write_bytes(struct.pack("<III", 0x46546C67, 2, 12 + len(chunks)) + chunks)
    t0 = time.perf_counter()
    assert [o.name for o in import_gltf(src).document.objects] == ["a"]
    assert time.perf_counter() - t0 < 5


# -- 3. wrong types anywhere: one line, the JSON path ---------------------------------------


def _set(path, value):
    def apply(g):
        target = g
        for key in path[:-1]:
            target = target[key]
        target[path[-1]] = value
    return apply


def _drop(path):
    def apply(g):
        target = g
        for key in path[:-1]:
            target = target[key]
        del target[path[-1]]
    return apply


WRONG_TYPES = {
    "children_not_a_list_without_scenes": (
        [_drop(["scenes"]), _drop(["scene"]), _set(["nodes", 0, "children"], 5)],
        "nodes[0].children", "must be an array"),
    "children_a_string_without_scenes": (
        [_drop(["scenes"]), _drop(["scene"]), _set(["nodes", 0, "children"], "1")],
        "nodes[0].children", "must be an array"),
    "children_holding_a_list_without_scenes": (
        [_drop(["scenes"]), _set(["nodes", 0, "children"], [[1]])],
        "nodes[0].children[0]", "nodes index [1] does not exist"),
    "children_not_a_list": ([_set(["nodes", 0, "children"], {"a": 1})],
                            "nodes[0].children", "must be an array"),
    "scenes_not_a_list": ([_set(["scenes"], "all")], "scenes", "must be an array"),
    "scene_index_a_float": ([_set(["scene"], 0.5)], "scene", "does not exist"),
    "node_not_an_object": ([_set(["nodes", 1], [1])], "nodes[1]", "must be an object"),
    "translation_strings": ([_set(["nodes", 1, "translation"], ["1", "2", "3"])],
                            "nodes[1].translation", "must be an array of 3 numbers"),
    "translation_huge": ([_set(["nodes", 1, "translation"], [1e300, 0, 0])],
                         "nodes[1].translation", "within ±1e+09"),
    "matrix_of_bools": ([_set(["nodes", 1, "matrix"], [True] * 16)],
                        "nodes[1].matrix", "must be an array of 16 numbers"),
    "string_base_color_factor": (
        [_set(["materials", 0, "pbrMetallicRoughness", "baseColorFactor"], "red")],
        "materials[0].pbrMetallicRoughness.baseColorFactor", "must be an array of 4 numbers"),
    "base_color_factor_of_strings": (
        [_set(["materials", 0, "pbrMetallicRoughness", "baseColorFactor"], ["1"] * 4)],
        "materials[0].pbrMetallicRoughness.baseColorFactor", "must be an array of 4 numbers"),
    "pbr_not_an_object": ([_set(["materials", 0, "pbrMetallicRoughness"], [1, 2])],
                          "materials[0].pbrMetallicRoughness", "must be an object"),
    "material_index_a_string": (
        [_set(["meshes", 0, "primitives", 0, "material"], "0")],
        "meshes[0].primitives[0].material", "materials index '0' does not exist"),
    "mode_a_list": ([_set(["meshes", 0, "primitives", 0, "mode"], [4])],
                    "meshes[0].primitives[0].mode", "mode [4] is not supported"),
    "primitives_an_object": ([_set(["meshes", 0, "primitives"], {})],
                             "meshes[0].primitives", "must be a non-empty array"),
    "attributes_a_list": ([_set(["meshes", 0, "primitives", 0, "attributes"], ["POSITION"])],
                          "meshes[0].primitives[0].attributes", "has no POSITION"),
    "indices_vec3": ([_set(["accessors", 1, "type"], "VEC3"), _set(["accessors", 1, "count"], 2)],
                     "meshes[0].primitives[0].indices", "must be SCALAR"),
    "accessor_type_a_list": ([_set(["accessors", 0, "type"], ["VEC3"])],
                             "accessors[0].type", "unknown accessor type ['VEC3']"),
    "component_type_an_object": ([_set(["accessors", 0, "componentType"], {"x": 1})],
                                 "accessors[0].componentType", "unknown component type"),
    "component_type_a_float": ([_set(["accessors", 0, "componentType"], 5126.0)],
                               "accessors[0].componentType", "unknown component type 5126.0"),
    "count_a_string": ([_set(["accessors", 0, "count"], "4")],
                       "accessors[0].count", "must be a non-negative integer"),
    "normalized_a_string": ([_set(["accessors", 1, "normalized"], "yes")],
                            "accessors[1].normalized", "must be true or false"),
    "buffer_view_a_list": ([_set(["accessors", 0, "bufferView"], [0])],
                           "accessors[0].bufferView", "bufferViews index [0] does not exist"),
    "view_buffer_true": ([_set(["bufferViews", 0, "buffer"], True)],
                         "bufferViews[0].buffer", "buffer True does not exist"),
    "byte_stride_true": ([_set(["bufferViews", 0, "byteStride"], True)],
                         "bufferViews[0].byteStride", "must be an integer"),
    "byte_length_a_float": ([_set(["buffers", 0, "byteLength"], 156.0)],
                            "buffers[0].byteLength", "must be a positive integer"),
    "uri_a_number": ([_set(["buffers", 0, "uri"], 7)], "buffers[0].uri", "must be a string"),
    "buffers_an_object": ([_set(["buffers"], {})], "buffers", "must be an array"),
    "version_a_number": ([_set(["asset", "version"], 2.0)], "asset.version", "2.x"),
    "animations_an_object": ([_set(["animations"], {})], "animations", "must be an array"),
    "samplers_missing": ([_drop(["animations", 0, "samplers"])], "animations[0]",
                         "needs arrays 'samplers' and 'channels'"),
    "sampler_not_an_object": ([_set(["animations", 0, "samplers", 0], "LINEAR")],
                              "animations[0].samplers[0]", "must be an object"),
    "interpolation_a_list": ([_set(["animations", 0, "samplers", 0, "interpolation"], ["STEP"])],
                             "animations[0].samplers[0].interpolation",
                             "unknown interpolation ['STEP']"),
    "sampler_input_a_dict": ([_set(["animations", 0, "samplers", 0, "input"], {})],
                             "animations[0].samplers[0].input", "accessors index {}"),
    "channel_not_an_object": ([_set(["animations", 0, "channels", 0], 3)],
                              "animations[0].channels[0]", "must be an object with a 'target'"),
    "channel_sampler_a_string": ([_set(["animations", 0, "channels", 0, "sampler"], "0")],
                                 "animations[0].channels[0].sampler", "sampler '0' does not"),
    "target_path_a_dict": ([_set(["animations", 0, "channels", 0, "target", "path"], {"a": 1})],
                           "animations[0].channels[0].target.path",
                           "{'a': 1} channels are not supported"),
    "target_node_a_list": ([_set(["animations", 0, "channels", 0, "target", "node"], [1])],
                           "animations[0].channels[0].target.node", "nodes index [1]"),
    "huge_index_is_shown_short": ([_set(["animations", 0, "channels", 0, "sampler"],
                                        list(range(100_000)))],
                                  "animations[0].channels[0].sampler", "characters) does not"),
}


@pytest.mark.parametrize("case", sorted(WRONG_TYPES))
def test_wrong_types_are_refused_with_their_json_path(model, tmp_path, capsys, case):
    _, gltf, write = model
    changes, json_path, reason = WRONG_TYPES[case]
    g = copy.deepcopy(gltf)
    for change in changes:
        change(g)
    refused_in_process(capsys, write(g), tmp_path / "out.json", json_path, reason)


def test_odd_names_fall_back_and_duplicates_get_suffixes(model, tmp_path):
    _, gltf, write = model
    g = copy.deepcopy(gltf)
    g["nodes"][0]["name"] = 42
    g["nodes"][1]["name"] = "bad\ud800name"  # a lone surrogate could not be saved
    g["nodes"] += [{"name": "node1"}, {"name": "node1"}]
    g["scenes"][0]["nodes"] += [2, 3]
    doc = import_gltf(write(g)).document
    assert [o.name for o in doc.objects] == ["node0", "node1", "node1.2", "node1.3"]


# -- 4. the output ---------------------------------------------------------------------------


def test_output_through_a_symlink_or_to_a_device_is_refused(model, tmp_path, capsys):
    _, gltf, write = model
    src = write(gltf)
    victim = tmp_path / "victim.txt"
    victim.write_text("keep me")
    link = tmp_path / "out.json"
    os.symlink(victim, link)
    assert main(["import", str(src), "-o", str(link), "--force"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "is a symbolic link" in err
    assert victim.read_text() == "keep me" and link.is_symlink()
    assert main(["import", str(src), "-o", "/dev/null", "--force"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "is not a regular file" in err


def test_output_dash_writes_the_document_to_standard_output(model, tmp_path):
    _, gltf, write = model
    src = write(gltf)
    proc = subprocess.run([sys.executable, "-m", "app.cli", "import", str(src), "-o", "-"],
                          capture_output=True, text=True, timeout=SUBPROCESS_TIMEOUT,
                          cwd=tmp_path, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0, proc.stderr
    doc = loads(proc.stdout)
    assert [o.name for o in doc.objects] == ["root", "quad"]
    assert proc.stderr.startswith("wrote standard output: 2 objects, 3 tracks")
    assert not (tmp_path / "-").exists()


# -- fuzzing: mutations of a real export raise GltfError or import ---------------------------

_json_scalars = (st.none() | st.booleans() | st.integers(-10**20, 10**20)
                 | st.floats(allow_nan=False, allow_infinity=False) | st.text(max_size=8))
_json_values = st.recursive(_json_scalars, lambda inner: st.lists(inner, max_size=4)
                            | st.dictionaries(st.text(max_size=6), inner, max_size=4),
                            max_leaves=10)
_hostile = st.sampled_from([
    10**60, -(10**60), 2**31, -1, 0, 1e308, -1e-308, 1.5, "", "../secret.txt", "/dev/zero",
    "/etc/passwd", "data:,", "data:application/octet-stream;base64,AAAA", "%2e%2e/x",
    "http://x/y", [], {}, [0] * 17, [[[]]],
])


def _slots(value, path=()):
    """Every (container path, key) of a JSON value, containers before their contents."""
    items = value.items() if isinstance(value, dict) else (
        enumerate(value) if isinstance(value, list) else ())
    for key, child in items:
        yield path, key
        yield from _slots(child, (*path, key))


@pytest.fixture(scope="module")
def exported_ball(tmp_path_factory):
    """The ball demo (frames 1-12) exported with a separate .bin, as JSON, and its folder."""
    from app.document import load

    base = tmp_path_factory.mktemp("fuzz")
    (base / "secret.txt").write_text(SECRET)
    folder = base / "model"
    folder.mkdir()
    export_gltf(load(ROOT / "assets" / "ball.json"), folder / "ball.gltf",
                base_dir=ROOT / "assets", frames=(1, 12), separate_bin=True)
    gltf = json.loads((folder / "ball.gltf").read_text())
    return folder, gltf, list(_slots(gltf))


@settings(max_examples=150, deadline=None, derandomize=True,
          suppress_health_check=list(HealthCheck))
@given(data=st.data())
def test_mutated_exports_import_or_raise_gltf_error(exported_ball, data):
    folder, original, slots = exported_ball
    gltf = copy.deepcopy(original)
    for _ in range(data.draw(st.integers(1, 3), label="mutations")):
        path, key = data.draw(st.sampled_from(slots), label="slot")
        parent = gltf
        try:
            for step in path:
                parent = parent[step]
            parent[key]
        except (KeyError, IndexError, TypeError):
            continue  # an earlier mutation removed or replaced this part
        action = data.draw(st.sampled_from(["replace", "hostile", "drop"]), label="action")
        if action == "drop":
            if isinstance(parent, dict):
                del parent[key]
            else:
                parent.pop(key)
        else:
            parent[key] = data.draw(_json_values if action == "replace" else _hostile,
                                    label="value")
    src = folder / "mutant.gltf"
    src.write_text(json.dumps(gltf))
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # a numpy overflow: a missing check
        try:
            result = import_gltf(src)
        except GltfError as err:
            assert "\n" not in str(err) and str(err).startswith(f"{src}: ")
            assert TOKEN not in str(err)
            return
    # What imports can be saved, as the command does next.
    assert TOKEN not in dumps(result.document)
