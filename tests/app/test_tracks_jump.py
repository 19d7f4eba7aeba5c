"""``inbetween tracks jump``: the ballistic arc tool on a document, against the parabola."""

from __future__ import annotations

import json

import numpy as np
import pytest

from app.cli import main
from app.document import load
from spline.fcurve import evaluate

FPS = 24.0
DOC = {
    "format": "inbetween", "version": 2, "fps": FPS, "frame_start": 1, "frame_end": 60,
    "objects": [{"name": "ball", "kind": "circle"}],
    "tracks": [
        {"target": "ball/location.x", "keys": [
            {"frame": 1, "value": -4}, {"frame": 10, "value": -2},
            {"frame": 15, "value": 0}, {"frame": 40, "value": 5}]},
        {"target": "ball/location.y", "keys": [
            {"frame": 1, "value": 0}, {"frame": 10, "value": 0},
            {"frame": 15, "value": 1}, {"frame": 40, "value": 1}]},
    ],
}


@pytest.fixture
def shot(tmp_path):
    path = tmp_path / "shot.json"
    path.write_text(json.dumps(DOC))
    return path


def _curves(path):
    doc = load(path)
    return {t.target: t.fcurve for t in doc.tracks}


def test_the_jump_is_the_parabola_between_the_contacts(shot):
    assert main(["tracks", "jump", str(shot), "--object", "ball", "--from", "10",
                 "--to", "40", "--gravity", "20"]) == 0
    curves = _curves(shot)
    frames = np.linspace(10, 40, 601)
    t = (frames - 10) / FPS
    duration = 30 / FPS
    y0, y1, x0, x1 = 0.0, 1.0, -2.0, 5.0
    v = (y1 - y0 + 20 * duration**2 / 2) / duration      # lands at y1 at frame 40
    want_y = y0 + v * t - 20 * t**2 / 2
    want_x = x0 + (x1 - x0) * t / duration
    scale = max(abs(want_y).max(), abs(want_x).max())
    # the engine evaluates in float32 as Blender does: exact to its resolution
    assert np.abs(evaluate(curves["ball/location.y"], frames) - want_y).max() <= 2e-6 * scale
    assert np.abs(evaluate(curves["ball/location.x"], frames) - want_x).max() <= 2e-6 * scale
    # keys outside the jump are kept; squash keys mark take-off and landing
    assert evaluate(curves["ball/location.x"], [1.0])[0] == pytest.approx(-4.0)
    squash = evaluate(curves["ball/squash"], [10.0, 40.0])
    assert squash == pytest.approx([0.75, 0.75])


def test_an_apex_gives_that_height(shot):
    assert main(["tracks", "jump", str(shot), "--object", "ball", "--from", "10",
                 "--to", "40", "--apex", "3", "--squash", "0"]) == 0
    curves = _curves(shot)
    ys = evaluate(curves["ball/location.y"], np.linspace(10, 40, 3001))
    assert ys.max() == pytest.approx(3.0, abs=1e-5)
    assert "ball/squash" not in curves


@pytest.mark.parametrize("args, reason", [
    (["--object", "nope", "--from", "10", "--to", "40", "--apex", "3"], "no object 'nope'"),
    (["--object", "ball", "--from", "40", "--to", "10", "--apex", "3"], "must come after"),
    (["--object", "ball", "--from", "10", "--to", "40", "--apex", "3", "--squash", "1.5"],
     "--squash must be within 0..1"),
    (["--object", "ball", "--from", "10", "--to", "40", "--apex", "-1"], ""),
])
def test_bad_input_changes_nothing(shot, capsys, args, reason):
    before = shot.read_bytes()
    assert main(["tracks", "jump", str(shot), *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("inbetween: error: ") and reason in err[0]
    assert shot.read_bytes() == before
