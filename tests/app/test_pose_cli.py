"""``inbetween pose``: JSON output, vertices, errors, no GL import."""

import argparse
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from app.commands import pose as pose_command

ROOT = Path(__file__).resolve().parents[2]

DOC = {
    "format": "inbetween",
    "version": 1,
    "fps": 24,
    "frame_start": 1,
    "frame_end": 20,
    "objects": [
        {"name": "rig", "kind": "armature", "location.x": 1, "location.y": 1,
         "bones": [
             {"name": "a", "head": [0, 0], "length": 2, "rest_rotation": 0},
             {"name": "b", "parent": "a", "head": [2, 0], "length": 1, "rest_rotation": 90},
         ]},
        {"name": "skin", "kind": "mesh", "vertices": [[0, 0], [2, 0], [2, 1]],
         "triangles": [[0, 1, 2]],
         "skin": {"armature": "rig", "joints": [[0, 0, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0]],
                  "weights": [[1, 0, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0]]}},
        {"name": "tri", "kind": "mesh", "vertices": [[0, 0], [1, 0], [0, 1]],
         "triangles": [[0, 1, 2]], "location.x": 5, "rotation": 90, "scale.x": 2},
        {"name": "ball", "kind": "circle", "parent": "tri", "location.x": 1, "opacity": 0.5},
    ],
    "tracks": [
        {"target": "rig/a/rotation",
         "keys": [{"frame": 1, "value": 0, "interpolation": "linear"},
                  {"frame": 11, "value": 90}]},
    ],
}


def run_pose(argv):
    parser = argparse.ArgumentParser(prog="inbetween")
    pose_command.register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(argv)
    return args.func(args)


@pytest.fixture
def doc_file(tmp_path):
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(DOC))
    return path


def test_pose_prints_transforms_and_bones(doc_file, capsys):
    assert run_pose(["pose", str(doc_file), "--frame", "6"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["frame"] == 6
    assert "vertices" not in out
    tri = out["objects"]["tri"]
    # T(5, 0) · R(90) · S(2, 1), row-major
    np.testing.assert_allclose(tri["matrix"], [[0, -1, 5], [2, 0, 0], [0, 0, 1]], atol=1e-12)
    assert tri["location"] == pytest.approx([5, 0])
    assert tri["rotation"] == pytest.approx(90)
    assert tri["scale"] == pytest.approx([2, 1])
    ball = out["objects"]["ball"]
    assert ball["location"] == pytest.approx([5, 2])  # the child's (1, 0) through the parent
    assert ball["opacity"] == pytest.approx(0.5)
    assert ball["kind"] == "circle"
    # bone a is halfway through its linear 0 → 90 key pair: 45 degrees
    a = out["bones"]["rig"]["a"]
    c = math.cos(math.radians(45))
    assert a["head"] == pytest.approx([1, 1])
    assert a["tail"] == pytest.approx([1 + 2 * c, 1 + 2 * c])
    b = out["bones"]["rig"]["b"]
    assert b["head"] == pytest.approx(a["tail"])
    # b is at 45 + 90 = 135 degrees
    assert b["tail"] == pytest.approx([a["tail"][0] - c, a["tail"][1] + c])


def test_pose_vertices(doc_file, capsys):
    assert run_pose(["pose", str(doc_file), "--frame", "11", "--vertices"]) == 0
    out = json.loads(capsys.readouterr().out)
    # frame 11: bone a turned 90 degrees about the armature origin (1, 1); rigid vertices
    # rotate with it: (0,0) → (1,1), (2,0) → (1,3); (2,1) rides bone b → (0, 3)
    np.testing.assert_allclose(out["vertices"]["skin"], [[1, 1], [1, 3], [0, 3]], atol=1e-9)
    # an unskinned mesh: its world transform applied to the vertices
    np.testing.assert_allclose(out["vertices"]["tri"], [[5, 0], [5, 2], [4, 0]], atol=1e-12)
    assert set(out["vertices"]) == {"skin", "tri"}


def test_missing_file_is_one_line_error(tmp_path, capsys):
    status = run_pose(["pose", str(tmp_path / "nope.json"), "--frame", "1"])
    err = capsys.readouterr().err
    assert status == 2
    assert err.startswith("inbetween: error: ") and err.count("\n") == 1
    assert "nope.json" in err


def test_invalid_document_names_the_problem(tmp_path, capsys):
    bad = dict(DOC, fps=-1)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(bad))
    assert run_pose(["pose", str(path), "--frame", "1"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("inbetween: error: ") and "fps" in err and err.count("\n") == 1


@pytest.mark.parametrize("frame", ["abc", "nan", "inf"])
def test_bad_frame_is_a_usage_error(doc_file, frame, capsys):
    with pytest.raises(SystemExit) as exit_info:
        run_pose(["pose", str(doc_file), "--frame", frame])
    assert exit_info.value.code == 2
    assert "--frame" in capsys.readouterr().err


def test_pose_does_not_import_gl(doc_file):
    code = (
        "import sys, argparse\n"
        "from app.commands import pose\n"
        "p = argparse.ArgumentParser(); pose.register(p.add_subparsers())\n"
        f"a = p.parse_args(['pose', {str(doc_file)!r}, '--frame', '3', '--vertices'])\n"
        "assert a.func(a) == 0\n"
        "heavy = [m for m in ('moderngl', 'glfw', 'imgui_bundle', 'PIL') if m in sys.modules]\n"
        "assert not heavy, heavy\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=False
    )
    assert result.returncode == 0, result.stderr
    json.loads(result.stdout)


def test_location_is_the_world_position_of_the_pivot(tmp_path, capsys):
    # A rectangle with its pivot at its bottom edge, turned a quarter and scaled: the
    # reported location is where `location` put the pivot; the matrix moves the centre.
    from app.cli import main

    doc = {"format": "inbetween", "version": 2, "objects": [
        {"name": "door", "kind": "rectangle", "width": 2, "height": 4, "anchor": [0, -2],
         "location.x": 3, "location.y": 1, "rotation": 90, "scale.x": 2}]}
    path = tmp_path / "door.json"
    path.write_text(json.dumps(doc))
    assert main(["pose", str(path), "--frame", "1"]) == 0
    door = json.loads(capsys.readouterr().out)["objects"]["door"]
    assert door["location"] == pytest.approx([3.0, 1.0], abs=1e-12)
    # the centre is the pivot plus R . S . (0, 2): a quarter turn sends (0, 2) to (-2, 0)
    assert np.array(door["matrix"])[:2, 2] == pytest.approx([1.0, 1.0], abs=1e-12)
