"""The ``inbetween`` command line: new, validate, sample, and the shell around them."""

from __future__ import annotations

import csv
import io
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from app import cli
from app.commands.sample import FrameSpecError, frame_list, frame_range
from app.document import dumps, load, new_document
from spline.fcurve import FCurve

ROOT = Path(__file__).resolve().parents[2]


def run_cli(capsys, *argv) -> tuple[int, str, str]:
    status = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return status, out, err


def linear_doc() -> str:
    """Two linear tracks whose values are easy to compute by hand."""
    return json.dumps({
        "format": "inbetween", "version": 1,
        "objects": [{"name": "ball"}, {"name": "rig", "kind": "armature",
                                       "bones": [{"name": "arm"}]}],
        "tracks": [
            {"target": "ball/location.x",
             "keys": [{"frame": 0, "value": 0, "interpolation": "linear"},
                      {"frame": 10, "value": 5, "interpolation": "linear"}]},
            {"target": "rig/arm/rotation", "extrapolation": "linear",
             "keys": [{"frame": 1, "value": 10, "interpolation": "linear"},
                      {"frame": 3, "value": 30, "interpolation": "linear"}]},
        ],
    })


@pytest.fixture
def linear_file(tmp_path) -> Path:
    path = tmp_path / "linear.json"
    path.write_text(linear_doc())
    return path


@pytest.fixture
def starter_file(tmp_path) -> Path:
    path = tmp_path / "starter.json"
    path.write_text(dumps(new_document()))
    return path


# -- the shell ------------------------------------------------------------------------


def test_help_lists_the_commands(capsys):
    status, out, _ = run_cli(capsys, "--help")
    assert status == 0
    for name in cli.COMMAND_MODULES.values():
        assert f"\n    {name} " in out


@pytest.mark.parametrize("command", list(cli.COMMAND_MODULES))
def test_every_command_has_help(capsys, command):
    name = cli.COMMAND_MODULES[command]
    status, out, _ = run_cli(capsys, name, "--help")
    assert status == 0
    assert out.startswith(f"usage: inbetween {name}")


def test_version(capsys):
    from importlib.metadata import version

    status, out, _ = run_cli(capsys, "--version")
    assert (status, out) == (0, f"inbetween {version('inbetween-studio')}\n")


def test_no_command_is_a_usage_error(capsys):
    status, _, err = run_cli(capsys)
    assert status == 2 and "usage: inbetween" in err


def test_unknown_option_is_a_usage_error(capsys, linear_file):
    status, _, err = run_cli(capsys, "sample", linear_file, "--at", "1", "--bogus")
    assert status == 2 and "inbetween: error: unrecognized arguments: --bogus" in err


# -- new ------------------------------------------------------------------------------


def test_new_writes_a_valid_starter_and_refuses_to_overwrite(capsys, tmp_path):
    path = tmp_path / "scene.json"
    status, out, _ = run_cli(capsys, "new", path)
    assert (status, out) == (0, f"wrote {path}\n")
    assert path.read_text() == dumps(new_document())
    assert len(load(path).tracks) >= 1

    path.write_text("my work")
    status, _, err = run_cli(capsys, "new", path)
    assert status == 2
    assert err == f"inbetween: error: {path} already exists (use --force to overwrite it)\n"
    assert path.read_text() == "my work"

    status, _, _ = run_cli(capsys, "new", path, "--force")
    assert status == 0 and path.read_text() == dumps(new_document())


def test_new_into_a_missing_directory(capsys, tmp_path):
    status, _, err = run_cli(capsys, "new", tmp_path / "no" / "such.json")
    assert status == 2 and "cannot write: No such file or directory" in err


# -- validate -------------------------------------------------------------------------


def test_validate_ok(capsys, starter_file):
    assert run_cli(capsys, "validate", starter_file) == (0, "ok\n", "")


def test_validate_lists_every_problem(capsys, tmp_path):
    data = json.loads(linear_doc())
    data["fps"] = -1
    data["tracks"][0]["keys"][1]["interpolation"] = "wobbly"
    data["tracks"][1]["target"] = "rig/leg/rotation"
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    status, out, err = run_cli(capsys, "validate", path)
    assert status == 2 and out == ""
    assert err.splitlines() == [
        f"{path}: fps: must be > 0 (got -1.0)",
        f"{path}: tracks[0].keys[1].interpolation: must be one of constant, linear, bezier, "
        "sine, quad, cubic, quart, quint, expo, circ, back, bounce, elastic (got 'wobbly')",
        f"{path}: tracks[1].target: armature 'rig' has no bone 'leg'; known: arm",
    ]


def test_validate_syntax_error_and_missing_file(capsys, tmp_path):
    path = tmp_path / "broken.json"
    path.write_text('{"format": "inbetween",\n "version": 1\n "fps": 24}')
    status, _, err = run_cli(capsys, "validate", path)
    assert status == 2
    assert err == (f"{path}: invalid JSON at line 3, column 2: "
                   "Expecting ',' delimiter\n")
    status, _, err = run_cli(capsys, "validate", tmp_path / "nope.json")
    assert status == 2 and "nope.json: cannot read: No such file or directory" in err


# -- sample ---------------------------------------------------------------------------


def test_sample_linear_tracks_match_plain_math(capsys, linear_file):
    status, out, err = run_cli(capsys, "sample", linear_file, "--frames", "-2:12:0.5")
    assert status == 0 and err == ""
    tracks = json.loads(out)["tracks"]
    assert list(tracks) == ["ball/location.x", "rig/arm/rotation"]
    frames = [-2 + 0.5 * i for i in range(29)]
    x = tracks["ball/location.x"]["samples"]
    assert [f for f, _ in x] == frames
    # constant extrapolation holds the end values; inside, value = frame / 2
    assert [v for _, v in x] == pytest.approx([min(max(f, 0), 10) / 2 for f in frames],
                                              abs=1e-12)
    rot = tracks["rig/arm/rotation"]["samples"]
    # linear extrapolation continues the slope of 10 per frame
    assert [v for _, v in rot] == pytest.approx([10 * f for f in frames], abs=1e-9)
    assert "handles" not in tracks["ball/location.x"]


def test_sample_bezier_matches_fcurve_evaluate_exactly(capsys, starter_file):
    frames = "1, 2.25 7\n13.5,\t30 48 60"
    at_file = starter_file.with_name("frames.txt")
    at_file.write_text(frames)
    status, out, _ = run_cli(capsys, "sample", starter_file, "--at-file", at_file,
                             "--with-handles")
    assert status == 0
    result = json.loads(out)["tracks"]
    doc_data = json.loads(starter_file.read_text())
    wanted = np.array([1, 2.25, 7, 13.5, 30, 48, 60], dtype=float)
    for track in doc_data["tracks"]:
        curve = FCurve.from_dict(track)
        got = result[track["target"]]
        assert [f for f, _ in got["samples"]] == wanted.tolist()
        assert [v for _, v in got["samples"]] == curve.evaluate(wanted).tolist()
        assert got["handles"] == curve.handles().tolist()
        assert len(got["handles"]) == len(track["keys"])


def test_sample_selected_tracks_csv(capsys, linear_file):
    status, out, _ = run_cli(capsys, "sample", linear_file, "--at", "2.5,5",
                             "--track", "rig/arm/rotation", "--track", "ball/location.y",
                             "--track", "rig/arm/rotation", "--format", "csv")
    assert status == 0
    rows = list(csv.reader(io.StringIO(out)))
    assert rows == [["target", "frame", "value"],
                    ["rig/arm/rotation", "2.5", repr(25.0)],
                    ["rig/arm/rotation", "5.0", repr(50.0)],
                    ["ball/location.y", "2.5", "0.0"],  # no track: its static value
                    ["ball/location.y", "5.0", "0.0"]]


def test_sample_prints_full_precision(capsys, linear_file):
    status, out, _ = run_cli(capsys, "sample", linear_file, "--at", "0.3",
                             "--track", "ball/location.x")
    [[frame, value]] = json.loads(out)["tracks"]["ball/location.x"]["samples"]
    # The engine rounds frames to float32 as Blender does; the text keeps every digit.
    assert value == float(np.float32(0.3)) / 2
    assert repr(value) in out


def test_sample_without_tracks_prints_an_empty_object(capsys, tmp_path):
    path = tmp_path / "empty.json"
    path.write_text('{"format": "inbetween", "version": 1}')
    status, out, _ = run_cli(capsys, "sample", path, "--at", "1")
    assert status == 0 and json.loads(out) == {"tracks": {}}


@pytest.mark.parametrize("args, message", [
    (["--track", "ball/size"], "--track 'ball/size': 'size' is not an animatable object "
                               "property"),
    (["--track", "nobody/rotation"], "--track 'nobody/rotation': names no object ('nobody')"),
    (["--track", "rig/leg/rotation"], "armature 'rig' has no bone 'leg'"),
    (["--track", "ball"], "--track: must be 'OBJECT/PROPERTY' or 'OBJECT/BONE/PROPERTY'"),
])
def test_sample_unknown_target(capsys, linear_file, args, message):
    status, out, err = run_cli(capsys, "sample", linear_file, "--at", "1", *args)
    assert status == 2 and out == ""
    assert err.startswith("inbetween: error: ") and message in err
    assert err.count("\n") == 1


@pytest.mark.parametrize("args, message", [
    (["--frames", "1:x"], "--frames STOP: not a number: 'x'"),
    (["--frames", "5:1"], "--frames: range ends before it starts (5 > 1)"),
    (["--frames", "1:5:0"], "--frames: step must be a finite number > 0"),
    (["--frames", "1"], "--frames: expected START:STOP or START:STOP:STEP"),
    (["--frames", "0:1e9:0.0001"], "exceed the limit of 1,000,000 frames per command"),
    (["--at", "1,nan"], "--at: must be a finite number: 'nan'"),
    (["--at", ","], "--at: no frames given"),
    (["--at-file", "/no/such/file"], "cannot read: No such file or directory"),
    (["--at", "1", "--with-handles", "--format", "csv"], "--with-handles needs --format json"),
])
def test_sample_bad_frames(capsys, linear_file, args, message):
    status, out, err = run_cli(capsys, "sample", linear_file, *args)
    assert status == 2 and out == ""
    assert message in err


def test_sample_accepts_negative_frames(capsys, linear_file):
    status, out, _ = run_cli(capsys, "sample", linear_file, "--at", "-5,-1e1",
                             "--track", "rig/arm/rotation")
    assert status == 0
    assert json.loads(out)["tracks"]["rig/arm/rotation"]["samples"] == [[-5, -50], [-10, -100]]


def test_sample_needs_exactly_one_frame_source(capsys, linear_file):
    status, _, err = run_cli(capsys, "sample", linear_file)
    assert status == 2 and "one of the arguments --frames --at --at-file is required" in err
    status, _, err = run_cli(capsys, "sample", linear_file, "--at", "1", "--frames", "1:2")
    assert status == 2 and "not allowed with argument" in err


def test_sample_invalid_document(capsys, tmp_path):
    path = tmp_path / "bad.json"
    path.write_text('{"format": "inbetween", "version": 1, "fps": "fast"}')
    status, _, err = run_cli(capsys, "sample", path, "--at", "1")
    assert status == 2
    assert err == f"inbetween: error: {path}: fps: must be a finite number (got string)\n"


def test_frame_range_is_inclusive_and_exact():
    assert frame_range("1:5") == [1, 2, 3, 4, 5]
    assert frame_range("1:4:2") == [1, 3]
    assert frame_range("0:1:0.1") == [round(0.1 * i, 10) for i in range(11)]
    assert frame_range("2:2") == [2]
    assert frame_list("1 2,3\n4", "x") == [1, 2, 3, 4]
    with pytest.raises(FrameSpecError):
        frame_range("1:2:-1")


# -- start-up cost ----------------------------------------------------------------------


def test_sample_imports_no_gl_or_ui(starter_file):
    code = (
        "import sys\n"
        "from app import cli\n"
        f"status = cli.main(['sample', {str(starter_file)!r}, '--frames', '1:48'])\n"
        "heavy = sorted(m for m in ('moderngl', 'glfw', 'imgui_bundle', 'imgui', 'PIL',"
        " 'jsonschema', 'scipy') if m in sys.modules)\n"
        "print('HEAVY', heavy, status, file=sys.stderr)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                          text=True, check=False)
    assert "HEAVY [] 0" in proc.stderr, proc.stderr


def test_console_script_runs(starter_file):
    script = Path(sys.executable).with_name("inbetween")
    proc = subprocess.run([str(script), "validate", str(starter_file)], capture_output=True,
                          text=True, check=False)
    assert (proc.returncode, proc.stdout) == (0, "ok\n")
    proc = subprocess.run([str(script), "sample", str(starter_file), "--at", "x"],
                          capture_output=True, text=True, check=False)
    assert proc.returncode == 2
    assert proc.stderr == "inbetween: error: --at: not a number: 'x'\n"
