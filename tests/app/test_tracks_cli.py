"""``inbetween tracks ...``: the tools on a document's tracks, checked against the
curves before and after (sampled independently), atomic in-place or -o writes, and
one-line refusals that leave the file as it was."""

import json
import math

import numpy as np
import pytest

from app.cli import main
from app.document import load
from app.document_time import change_document_fps, insert_document_time, remove_document_time


def document(n=60):
    rng = np.random.default_rng(9)
    x = np.cumsum(rng.normal(size=n)) * 0.3
    angles = np.mod(np.cumsum(rng.uniform(10, 120, size=n)) + 180, 360) - 180
    return {
        "format": "inbetween", "version": 2, "fps": 24, "frame_start": 1, "frame_end": n,
        "objects": [{"name": "ball", "kind": "circle"}, {"name": "hand.L", "kind": "empty"}],
        "tracks": [
            {"target": "ball/location.x",
             "keys": [{"frame": i + 1, "value": float(v)} for i, v in enumerate(x)]},
            {"target": "ball/rotation",
             "keys": [{"frame": i + 1, "value": float(v)} for i, v in enumerate(angles)]},
            {"target": "hand.L/location.y",
             "keys": [{"frame": 1, "value": 0.0}, {"frame": 10, "value": 0.0},
                      {"frame": 20, "value": 0.0}]},
        ],
        "markers": [{"name": "hit", "frame": 30}],
    }


@pytest.fixture
def doc_file(tmp_path):
    path = tmp_path / "shot.json"
    path.write_text(json.dumps(document()))
    return path


def sampled(doc, target, first, last):
    frames = np.arange(round(first * 10), round(last * 10) + 1) / 10.0
    return doc.track_for(target).fcurve.evaluate(frames)


def run_ok(capsys, *argv):
    assert main(["tracks", *map(str, argv)]) == 0
    return capsys.readouterr().out


def test_decimate_by_error_in_place_stays_within_the_error(doc_file, capsys):
    before = load(doc_file)
    out = run_ok(capsys, "decimate", doc_file, "--error", 0.05, "--target", "ball/location.*",
                 "--exact")
    assert "wrote" in out
    after = load(doc_file)
    assert len(after.track_for("ball/location.x").fcurve.keys) < 60
    diff = sampled(after, "ball/location.x", 1, 60) - sampled(before, "ball/location.x", 1, 60)
    assert np.max(np.abs(diff)) <= 0.05 + 1e-5
    # tracks the glob did not match are as they were
    assert after.track_for("ball/rotation") == before.track_for("ball/rotation")


def test_output_elsewhere_leaves_the_file_alone(doc_file, tmp_path, capsys):
    text = doc_file.read_text()
    target = tmp_path / "smooth.json"
    run_ok(capsys, "smooth", doc_file, "-o", target, "--target", "ball/location.x")
    assert doc_file.read_text() == text
    smoothed = load(target).track_for("ball/location.x").fcurve
    original = load(doc_file).track_for("ball/location.x").fcurve
    assert np.abs(np.diff([k.value for k in smoothed.keys], 2)).mean() < \
        np.abs(np.diff([k.value for k in original.keys], 2)).mean()


def test_scale_arithmetic_on_frames_and_handles(doc_file, capsys):
    before = load(doc_file)
    run_ok(capsys, "scale", doc_file, "--factor", 2.5, "--pivot", 11)
    after = load(doc_file)
    for target in ("ball/location.x", "hand.L/location.y"):
        for old, new in zip(before.track_for(target).fcurve.keys,
                            after.track_for(target).fcurve.keys, strict=True):
            assert new.frame == pytest.approx((old.frame - 11) * 2.5 + 11)
            assert new.value == pytest.approx(old.value, abs=1e-6)


def test_filter_angles_against_numpy_unwrap(doc_file, capsys):
    before = load(doc_file)
    run_ok(capsys, "filter-angles", doc_file)
    values = [k.value for k in before.track_for("ball/rotation").fcurve.keys]
    got = [k.value for k in load(doc_file).track_for("ball/rotation").fcurve.keys]
    np.testing.assert_allclose(got, np.unwrap(values, period=360), atol=1e-4)


def test_clean_removes_a_track_left_at_its_default(doc_file, capsys):
    run_ok(capsys, "clean", doc_file)
    assert load(doc_file).track_for("hand.L/location.y") is None  # all 0 = the default


def test_bake_every_second_frame(doc_file, capsys):
    before = load(doc_file)
    run_ok(capsys, "bake", doc_file, "--frames", "5-15", "--step", 2, "--target",
           "hand.L/*")
    keys = load(doc_file).track_for("hand.L/location.y").fcurve.keys
    assert [k.frame for k in keys] == [1, 5, 7, 9, 11, 13, 15, 20]
    assert {k.key_type for k in keys if 5 <= k.frame <= 15} == {"generated"}
    assert before.track_for("ball/location.x") == load(doc_file).track_for("ball/location.x")


def test_retime_keeps_seconds(doc_file, capsys):
    before = load(doc_file)
    run_ok(capsys, "retime", doc_file, "--fps", 30)
    after = load(doc_file)
    assert after.fps == 30
    for old, new in zip(before.track_for("ball/location.x").fcurve.keys,
                        after.track_for("ball/location.x").fcurve.keys, strict=True):
        assert (new.frame - 1) / 30 == pytest.approx((old.frame - 1) / 24, abs=1e-6)
    assert after.markers[0].frame == pytest.approx(1 + 29 * 30 / 24)
    assert after.frame_end == pytest.approx(1 + 59 * 30 / 24)


def test_insert_and_remove_time(doc_file, capsys):
    before = load(doc_file)
    run_ok(capsys, "insert-time", doc_file, "--frame", 10, "--amount", 6)
    mid = load(doc_file)
    assert mid.markers[0].frame == 36 and mid.frame_end == 66
    frames = [k.frame for k in mid.track_for("hand.L/location.y").fcurve.keys]
    assert frames == [1, 16, 26]
    run_ok(capsys, "insert-time", doc_file, "--frame", 10, "--amount", -6)
    assert load(doc_file).track_for("ball/location.x") == before.track_for("ball/location.x")


@pytest.mark.parametrize("argv,reason", [
    (["scale", "--factor", "0"], "scale factor must be greater than 0"),
    (["scale", "--factor", "-2"], "scale factor must be greater than 0"),
    (["decimate", "--ratio", "1.5"], "ratio must be within 0..1"),
    (["decimate", "--ratio", "-0.5"], "ratio must be within 0..1"),
    (["clean", "--threshold", "-1"], "threshold must be 0 or more"),
    (["smooth", "--method", "butterworth", "--cutoff", "20"], "cutoff must be below"),
    (["smooth", "--target", "nothing/*"], "no track matches"),
    (["insert-time", "--frame", "3", "--amount", "0"], "must not be 0"),
    (["bake", "--frames", "1-900000", "--step", "0.5"], "keys"),
])
def test_bad_input_is_one_line_exit_2_and_nothing_changes(doc_file, capsys, argv, reason):
    text = doc_file.read_text()
    op, *rest = argv
    assert main(["tracks", op, str(doc_file), *rest]) == 2
    err = capsys.readouterr().err
    assert err.startswith("inbetween: error: ") and err.count("\n") == 1
    assert reason in err
    assert doc_file.read_text() == text
    assert [p.name for p in doc_file.parent.iterdir()] == ["shot.json"]  # no temporaries


def test_a_broken_document_is_refused_with_its_path(tmp_path, capsys):
    path = tmp_path / "bad.json"
    data = document()
    data["tracks"][0]["keys"][3]["frame"] = "x"
    path.write_text(json.dumps(data))
    assert main(["tracks", "smooth", str(path)]) == 2
    err = capsys.readouterr().err
    assert "bad.json" in err and "tracks[0].keys[3].frame" in err and err.count("\n") == 1


def test_document_time_functions_check_before_changing(doc_file):
    doc = load(doc_file)
    before = doc.track_for("ball/location.x").fcurve.keys[5].frame
    for call in (lambda: change_document_fps(doc, 0), lambda: change_document_fps(doc, math.nan),
                 lambda: insert_document_time(doc, 5, -1),
                 lambda: remove_document_time(doc, 5, 0)):
        with pytest.raises(ValueError):
            call()
    assert doc.fps == 24 and doc.track_for("ball/location.x").fcurve.keys[5].frame == before
    remove_document_time(doc, 1, 100)  # everything goes: empty tracks are dropped
    assert doc.tracks == [] and doc.markers == [] and doc.frame_end == doc.frame_start


def test_a_track_the_tool_refuses_is_named_by_its_json_path(tmp_path, capsys):
    data = document()
    data["tracks"][2]["keys"].append({"frame": 900_000_000, "value": 1.0})
    path = tmp_path / "far.json"
    path.write_text(json.dumps(data))
    text = path.read_text()
    assert main(["tracks", "smooth", str(path)]) == 2
    err = capsys.readouterr().err
    assert "far.json" in err and "tracks[2] (hand.L/location.y)" in err
    assert "span too many frames" in err and err.count("\n") == 1
    assert path.read_text() == text  # the tracks before it were not written either


def test_tracks_does_not_import_gl_or_ui(doc_file):
    import subprocess
    import sys
    from pathlib import Path

    code = (
        "import sys\n"
        "from app.cli import main\n"
        f"assert main(['tracks', 'decimate', {str(doc_file)!r}, '--ratio', '0.3']) == 0\n"
        "heavy = [m for m in ('moderngl', 'glfw', 'imgui_bundle', 'PIL') if m in sys.modules]\n"
        "assert not heavy, heavy\n"
    )
    root = Path(__file__).resolve().parents[2]
    result = subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True,
                            text=True, check=False)
    assert result.returncode == 0, result.stderr
