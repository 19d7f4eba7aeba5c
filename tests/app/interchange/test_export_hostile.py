"""``inbetween export`` against extreme but valid documents and hostile arguments
(issue 8): fast resampling however many channels, degenerate transforms written
as glTF can hold them or refused in one line, and baked JSON that is strict,
bounded and written only where it may be.

The glTF files are checked with the independent reader and the specification's
formulas of ``test_gltf_export`` and with the Khronos validator; the fitter's
batched sweep is checked against fitting one function at a time.
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from test_gltf_export import (
    FPS,
    assert_objects_follow_the_scene,
    export,
    global_matrices,
    make_doc,
    object_node,
    spec_sample,
)
from test_validator import run_validator

from app import cli
from app.interchange import resample
from app.interchange.resample import FitProblem, evaluate_keys, fit_keys, fit_many
from app.limits import MAX_MAGNITUDE
from app.scene import SceneEvaluator

ROOT = Path(__file__).resolve().parents[3]
ADDRESS_SPACE = 2 * 1024**3
FREE = {"interpolation": "bezier", "handle_left_type": "free", "handle_right_type": "free"}


def strict_json(text):
    """``json.loads`` that refuses NaN and the infinities."""
    def refuse(name):
        raise ValueError(f"non-standard JSON constant {name}")

    return json.loads(text, parse_constant=refuse)


def glb_json(path: Path) -> dict:
    data = path.read_bytes()
    length = int.from_bytes(data[12:16], "little")
    return strict_json(data[20:20 + length].decode("utf-8"))


def run(capsys, *argv) -> tuple[int, str, str]:
    status = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return status, out, err


def assert_one_line_error(status, err, *fragments) -> None:
    assert status == 2, err
    assert err.startswith("inbetween: error: ") and err.count("\n") == 1, err
    for fragment in fragments:
        assert fragment in err, err


def run_limited(argv, timeout=60):
    """``inbetween ARGV`` in a fresh interpreter under a 2 GiB address-space limit."""
    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE, ADDRESS_SPACE))

    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "app.cli", *map(str, argv)], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout, preexec_fn=limit,
                          env=env, check=False)
    return proc, time.perf_counter() - start


def write(tmp_path: Path, doc: dict, name: str = "shot.json") -> Path:
    path = tmp_path / name
    path.write_text(json.dumps({"format": "inbetween", "version": 1, "fps": FPS,
                                "frame_start": 1, "frame_end": 48, **doc}))
    return path


def eased(a, b, interpolation="sine"):
    return [{"frame": 1, "value": a, "interpolation": interpolation}, {"frame": 48, "value": b}]


# -- 3. resampling: batched, and few tries per key ---------------------------------------------


def _smooth(t):
    return np.stack([10 * np.sin(t / 7.0), np.cos(t / 3.0) + 0.1 * t], axis=-1)


def _kink(t):
    return np.abs(t - 20.37)[:, None]


def _step(t):
    return np.where(t < 10.3, 0.0, 1.0)[:, None] + 0.01 * t[:, None]


def _angle_error(true, approx):
    a = np.arctan2(true[:, 2], true[:, 3]) - np.arctan2(approx[:, 2], approx[:, 3])
    return np.abs(np.degrees(2 * a))


def _quats(t):
    half = np.radians(30.0 * np.sin(t / 5.0)) / 2
    zero = np.zeros_like(half)
    return np.stack([zero, zero, np.sin(half), np.cos(half)], axis=1)


def test_fitting_many_functions_together_gives_each_its_own_keys():
    cases = []  # (problem, frame of its jump or None)
    for k in range(12):
        scale = 1 + k / 10
        cases += [
            (FitProblem(lambda t, s=scale: _smooth(t * s), 1, 48, 1e-3), None),
            (FitProblem(lambda t, s=scale: _smooth(t * s), 1, 48, 1e-3, tangents="derivative"),
             None),
            (FitProblem(lambda t, s=scale: _smooth(t * s), 1, 30, 1e-2, tangents="linear"), None),
            (FitProblem(lambda t, s=scale: _kink(t * s), 1, 48, 1e-4), None),
            (FitProblem(lambda t, s=scale: _step(t / s), 1, 48, 1e-4), 10.3 * scale),
            (FitProblem(lambda t, s=scale: _quats(t * s), 0, 60, 0.01, error=_angle_error), None),
        ]
    problems = [problem for problem, _ in cases]
    together = fit_many(problems)
    for (problem, jump), keys in zip(cases, together, strict=True):
        alone = fit_keys(problem.f, problem.start, problem.end, problem.tolerance,
                         error=problem.error, tangents=problem.tangents)
        np.testing.assert_array_equal(keys.frames, alone.frames)
        np.testing.assert_allclose(keys.values, alone.values, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(keys.out_tangents, alone.out_tangents, rtol=1e-9, atol=1e-9)
        # ... and each holds its tolerance between the checks too (but on the ramp
        # of min_width that stands for a jump).
        t = np.linspace(problem.start, problem.end, 4001)
        if jump is not None:
            t = t[(t <= jump - problem.min_width) | (t >= jump)]
        approx = evaluate_keys(keys, t, cubic=problem.tangents != "linear")
        err = problem.error(np.asarray(problem.f(t)).reshape(len(t), -1), approx)
        assert err.max() <= problem.tolerance * 1.01


def test_a_key_costs_a_few_tries_whatever_the_length(monkeypatch):
    # The work per key must not grow with the range: count every segment tried and
    # the samples it covered.
    tried = {"rows": 0, "samples": 0}
    real = resample._fit_rows

    def counting(t, y, starts, lengths, *args):
        tried["rows"] += len(starts)
        tried["samples"] += int(np.sum(lengths))
        return real(t, y, starts, lengths, *args)

    monkeypatch.setattr(resample, "_fit_rows", counting)
    for end in (49, 481):
        tried.update(rows=0, samples=0)
        keys = fit_keys(lambda t: 3 * np.sin(t / 9.0)[:, None], 1, end, 1e-4 * 3)
        n_checks = (end - 1) * 32 + 1
        assert tried["rows"] <= 6 * len(keys.frames), (end, tried, len(keys.frames))
        assert tried["samples"] <= 5 * n_checks, (end, tried, n_checks)


def test_many_channels_share_a_handful_of_sweeps(tmp_path, monkeypatch):
    sweeps = []
    real = resample._sweep
    monkeypatch.setattr(resample, "_sweep", lambda fitters: sweeps.append(len(fitters))
                        or real(fitters))
    n = 300
    doc = make_doc([{"name": f"o{i}", "kind": "circle", "radius": 0.1} for i in range(n)],
                   [{"target": f"o{i}/location.x", "keys": eased(0, 1 + i / n)}
                    for i in range(n)])
    asset, result = export(doc, tmp_path)
    assert len(result.channels) == n and not any(c.exact for c in result.channels)
    assert sum(sweeps) == n and len(sweeps) <= 2
    # Shared geometry: three hundred circles of one radius store their vertices once.
    positions = {p["attributes"]["POSITION"] for m in asset.json["meshes"]
                 for p in m["primitives"]}
    assert len(positions) == 1
    # Every channel still follows its own curve.
    t = np.linspace(0, 47 / FPS, 47 * 9 + 1)
    channels = asset.channels()
    for i in (0, n // 2, n - 1):
        ch = channels[(asset.node_index(object=f"o{i}"), "translation")]
        want = doc.track_for(f"o{i}/location.x").fcurve.evaluate(1 + t * FPS)
        assert np.abs(spec_sample(ch, t)[:, 0] - want).max() <= 1e-4 * (1 + i / n) * 1.01


# -- 4. extreme handles ------------------------------------------------------------------------


@pytest.mark.parametrize("handle", [MAX_MAGNITUDE, -MAX_MAGNITUDE])
@pytest.mark.parametrize("extra", [{}, {"auto_stretch": 1.0}])
def test_a_handle_at_the_magnitude_limit_exports_quickly_and_faithfully(tmp_path, handle, extra):
    keys = [{"frame": 1, "value": 0, **FREE, "handle_left": [0, 0], "handle_right": [2, handle]},
            {"frame": 48, "value": 1, **FREE, "handle_left": [47, -handle],
             "handle_right": [49, 1]}]
    doc = make_doc([{"name": "a", "kind": "circle", **extra}],
                   [{"target": "a/location.x", "keys": keys}])
    start = time.perf_counter()
    asset, result = export(doc, tmp_path)
    assert time.perf_counter() - start < 20
    assert_objects_follow_the_scene(doc, asset, result)
    if not extra:
        ch = asset.channels()[(asset.node_index(object="a"), "translation")]
        t = np.linspace(0, 47 / FPS, 47 * 37 + 1)
        want = doc.track_for("a/location.x").fcurve.evaluate(1 + t * FPS)
        report = result.channels[0]
        assert np.abs(spec_sample(ch, t)[:, 0] - want).max() <= report.tolerance


def test_a_rotation_too_fast_for_any_keys_is_refused_in_one_line(tmp_path, capsys):
    doc = write(tmp_path, {"objects": [{"name": "a", "kind": "circle"}],
                           "tracks": [{"target": "a/rotation", "keys": eased(0, 1e8)}]})
    status, _, err = run(capsys, "export", doc, "--gltf", tmp_path / "o.glb")
    assert_one_line_error(status, err, "object 'a': rotation: turns up to",
                          "faster than glTF keys can follow")
    assert not (tmp_path / "o.glb").exists()


def test_a_range_too_long_to_resample_is_refused_before_allocating(tmp_path):
    doc = write(tmp_path, {"frame_start": -1e9, "frame_end": 1e9,
                           "objects": [{"name": "a", "kind": "circle", "auto_stretch": 1}],
                           "tracks": [{"target": "a/location.x", "keys": eased(0, 1)}]})
    proc, seconds = run_limited(["export", doc, "--gltf", tmp_path / "o.glb"])
    assert_one_line_error(proc.returncode, proc.stderr, "object 'a':",
                          "exceed the limit of 1,000,000")
    assert seconds < 20 and not (tmp_path / "o.glb").exists()


# -- 5. degenerate transforms ---------------------------------------------------------------------


PATH = {"name": "p", "kind": "bezier", "points": [[0, 0], [3, 6], [7, 6], [10, 0]]}
LINEAR = [{"frame": 1, "value": -1.0, "interpolation": "linear"}, {"frame": 48, "value": 1.0}]

DEGENERATE = {
    "collapsed and stretched": (
        [{"name": "a", "kind": "circle", "scale.x": 0, "auto_stretch": 1}],
        [{"target": "a/location.x", "keys": eased(0, 5)}]),
    "scale through 0, stretched": (
        [{"name": "a", "kind": "circle", "auto_stretch": 1}],
        [{"target": "a/location.x", "keys": eased(0, 5)},
         {"target": "a/location.y", "keys": eased(0, 2, "quad")},
         {"target": "a/scale.x", "keys": LINEAR}]),
    "collapsed parent, stretched child": (
        [{"name": "q", "kind": "empty", "scale.x": 0, "scale.y": 0},
         {"name": "a", "kind": "circle", "parent": "q", "auto_stretch": 1}],
        [{"target": "a/location.x", "keys": eased(0, 5)}]),
    "collapsed rider": (
        [{"name": "a", "kind": "circle", "scale.x": 0, "follow_path": {"path": "p",
                                                                      "orient": True}}],
        [{"target": "a/path_offset", "keys": eased(0, 1)}]),
    "rider scaled through 0": (
        [{"name": "a", "kind": "rectangle", "follow_path": {"path": "p", "orient": True}}],
        [{"target": "a/path_offset", "keys": eased(0, 1)},
         {"target": "a/scale.y", "keys": LINEAR}]),
    "rider under a collapsed parent": (
        [{"name": "q", "kind": "empty", "scale.x": 0},
         {"name": "a", "kind": "circle", "parent": "q", "follow_path": {"path": "p",
                                                                       "orient": True}}],
        [{"target": "a/path_offset", "keys": eased(0, 1)}]),
    "bone scaled to 0": (
        [{"name": "rig", "kind": "armature", "bones": [{"name": "b", "length": 1}]}],
        [{"target": "rig/b/scale.x", "keys": LINEAR}]),
    "squash through 0": (
        [{"name": "a", "kind": "circle"}], [{"target": "a/squash", "keys": LINEAR}]),
    "at the magnitude limit": (
        [{"name": "a", "kind": "circle", "location.x": 1e9, "radius": 1e9}],
        [{"target": "a/location.y", "keys": eased(-1e9, 1e9)}]),
}


@pytest.fixture(scope="module")
def degenerate_exports(tmp_path_factory):
    out = tmp_path_factory.mktemp("degenerate")
    done = {}
    for k, (name, (objects, tracks)) in enumerate(DEGENERATE.items()):
        doc = make_doc(objects, tracks, paths=[PATH])
        asset, result = export(doc, out, name=f"{k}.glb")
        done[name] = (doc, asset, result, out / f"{k}.glb")
    return done


@pytest.mark.parametrize("name", sorted(DEGENERATE))
def test_degenerate_transforms_are_written_as_glTF_can_hold_them(degenerate_exports, name):
    doc, asset, result, path = degenerate_exports[name]
    glb_json(path)  # strict JSON: no NaN, no Infinity
    # World matrices as a player computes them, 9 samples a frame, against the scene.
    t = np.linspace(0, 47 / FPS, 47 * 9 + 1)
    got = global_matrices(asset, asset.channels(), t)
    want = SceneEvaluator(doc).world_many(1 + t * FPS)
    for obj in doc.objects:
        if obj.kind == "armature":
            continue
        world = got[object_node(asset, obj.name)]
        size = max(1.0, float(np.abs(want[obj.name]).max()))
        np.testing.assert_allclose(world, want[obj.name], atol=5e-3 * size, err_msg=obj.name)
    # The tighter check, of local matrices within the channels' tolerances, needs an
    # invertible parent; and a squash through 0 makes the scale a 1/q pole, steeper
    # between the fit's check samples (1/32 frame) than any tolerance can follow.
    collapsed_parent = any(o.parent and doc.object(o.parent).props["scale.x"] == 0
                           for o in doc.objects)
    if not collapsed_parent and name != "squash through 0":
        assert_objects_follow_the_scene(doc, asset, result)
    if name == "bone scaled to 0":
        bone = asset.node_index(armature="rig", bone="b")
        frames = np.array([1.0, 24.5, 48.0])
        pose = SceneEvaluator(doc).evaluate_poses(frames)
        mats = global_matrices(asset, asset.channels(), (frames - 1) / FPS)[bone]
        for k, p in enumerate(pose):
            np.testing.assert_allclose(mats[k], p.bones[("rig", "b")].matrix, atol=1e-4)


def test_degenerate_exports_pass_the_validator(degenerate_exports):
    report = run_validator([entry[3] for entry in degenerate_exports.values()])
    problems = [(Path(f["file"]).name, f["messages"][:3]) for f in report["files"]
                if f["errors"] or f["warnings"]]
    assert not problems


def test_a_stretch_under_a_collapsed_sheared_parent_is_refused_with_the_reason(tmp_path,
                                                                               capsys):
    doc = write(tmp_path, {"objects": [
        {"name": "q", "kind": "empty", "scale.x": 0, "rotation": 30},
        {"name": "a", "kind": "circle", "parent": "q", "auto_stretch": 1}], "tracks": [
        {"target": "a/location.x", "keys": eased(0, 5)},
        {"target": "q/scale.y", "keys": eased(1, 2)}]})
    status, _, err = run(capsys, "export", doc, "--gltf", tmp_path / "o.glb")
    assert_one_line_error(status, err, "object 'a': auto stretch under 'q', which is scaled "
                                       "to 0 at frame", "cannot be written as glTF nodes")


def test_an_overflowing_hierarchy_is_named_in_one_line(tmp_path, capsys):
    chain = [{"name": f"o{i}", "kind": "circle", "parent": f"o{i - 1}" if i else None,
              "scale.x": 1e9, "scale.y": 1e9} for i in range(40)]
    doc = write(tmp_path, {"objects": chain,
                           "tracks": [{"target": "o39/location.x", "keys": eased(0, 1)}]})
    # Each node's own transform is finite, so glTF (local transforms) holds it ...
    status, _, err = run(capsys, "export", doc, "--gltf", tmp_path / "o.glb")
    assert status == 0, err
    glb_json(tmp_path / "o.glb")
    # ... but baked world matrices overflow from o34 on (1e9 ** 35 > 1.8e308).
    status, _, err = run(capsys, "export", doc, "--baked", tmp_path / "o.json")
    assert_one_line_error(status, err, "object 'o34': is not a finite number at frame 1",
                          "JSON cannot hold it")
    assert not (tmp_path / "o.json").exists()


# -- 6. baked output --------------------------------------------------------------------------


@pytest.fixture
def shot(tmp_path) -> Path:
    return write(tmp_path, {"objects": [{"name": "a", "kind": "circle"}],
                            "tracks": [{"target": "a/location.x", "keys": eased(0, 5)}]})


def test_baked_to_a_device_is_refused_and_the_device_left_alone(shot, capsys):
    status, out, err = run(capsys, "export", shot, "--baked", "/dev/null")
    assert_one_line_error(status, err, "/dev/null: is not a regular file",
                          "use - for standard output")
    assert Path("/dev/null").is_char_device()


def test_baked_through_a_symlink_is_refused_before_any_work(shot, tmp_path, capsys):
    victim = tmp_path / "victim.txt"
    victim.write_text("keep me")
    os.symlink(victim, tmp_path / "link.json")
    status, _, err = run(capsys, "export", shot, "--gltf", tmp_path / "o.glb",
                         "--baked", tmp_path / "link.json")
    assert_one_line_error(status, err, "is a symbolic link")
    assert victim.read_text() == "keep me" and not (tmp_path / "o.glb").exists()


def test_baked_dash_is_strict_json_on_standard_output(shot, capsys):
    status, out, err = run(capsys, "export", shot, "--baked", "-", "--frames", "1-3")
    assert status == 0, err
    data = strict_json(out)
    assert data["format"] == "inbetween-baked" and data["frames"] == [1.0, 2.0, 3.0]
    assert "wrote standard output: 3 frames" in err  # the summary keeps out of the JSON


@pytest.mark.parametrize("argv, message", [
    (["--frames", "1-100000000"], "exceed the limit of 1,000,000"),
    (["--step", "1e-9"], "exceed the limit of 1,000,000"),
    (["--frames", "0-1000000000", "--step", "1e-300"], "exceed the limit of 1,000,000"),
])
def test_huge_baked_ranges_are_refused_before_allocating(shot, tmp_path, argv, message):
    proc, seconds = run_limited(["export", shot, "--baked", tmp_path / "o.json", *argv])
    assert_one_line_error(proc.returncode, proc.stderr, message)
    assert seconds < 20 and not (tmp_path / "o.json").exists()


def test_baked_json_is_strict_and_holds_the_curve(shot, tmp_path, capsys):
    from app.document import load

    status, _, err = run(capsys, "export", shot, "--baked", tmp_path / "o.json")
    assert status == 0, err
    data = strict_json((tmp_path / "o.json").read_text())
    frames = np.array(data["frames"])
    np.testing.assert_array_equal(frames, np.arange(1, 49))
    want = load(shot).track_for("a/location.x").fcurve.evaluate(frames)
    np.testing.assert_array_equal(data["tracks"]["a/location.x"], want)
    np.testing.assert_array_equal(np.array(data["objects"]["a"]["location"])[:, 0], want)
