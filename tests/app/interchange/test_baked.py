"""Baked keyframe JSON: per-frame values of every track and world transform."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from app.cli import main
from app.document import load
from app.interchange.baked import bake_document, bake_frames
from app.scene import SceneEvaluator

ASSETS = Path(__file__).resolve().parents[3] / "assets"


@pytest.fixture(scope="module")
def lamp():
    return load(ASSETS / "lamp.json")


def test_every_track_is_sampled_at_every_frame(lamp):
    frames = bake_frames(1, 72, 0.5)
    baked = bake_document(lamp, frames)
    assert baked["format"] == "inbetween-baked" and baked["version"] == 1
    assert baked["frames"] == frames.tolist() and baked["frame_count"] == 143
    np.testing.assert_allclose(baked["times"], (frames - 1) / lamp.fps)
    assert set(baked["tracks"]) == {t.target for t in lamp.tracks}
    for track in lamp.tracks:
        np.testing.assert_array_equal(baked["tracks"][track.target],
                                      track.fcurve.evaluate(frames))


def test_world_transforms_match_the_scene_and_their_decomposition(lamp):
    frames = np.array([1.0, 12.25, 40.0, 72.0])
    baked = bake_document(lamp, frames)
    evaluator = SceneEvaluator(lamp)
    for i, frame in enumerate(frames):
        pose = evaluator.evaluate(frame)
        for obj in lamp.objects:
            entry = baked["objects"][obj.name]
            world = pose.world[obj.name]
            np.testing.assert_allclose(np.reshape(entry["matrix"][i], (2, 3)), world[:2],
                                       atol=1e-12)
            (x, y), deg, (sx, sy) = entry["location"][i], entry["rotation"][i], entry["scale"][i]
            c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
            rebuilt = [[c * sx, -s * sy, x], [s * sx, c * sy, y]]
            np.testing.assert_allclose(rebuilt, world[:2], atol=1e-9)
            assert entry["opacity"][i] == pytest.approx(pose.opacity[obj.name])
        for (arm, bone), bp in pose.bones.items():
            entry = baked["bones"][arm][bone]
            np.testing.assert_allclose(entry["head"][i], bp.head, atol=1e-12)
            np.testing.assert_allclose(entry["tail"][i], bp.tail, atol=1e-12)


def test_rotations_are_unwrapped_across_frames():
    doc = {"format": "inbetween", "version": 1, "frame_start": 1, "frame_end": 10,
           "objects": [{"name": "spin", "kind": "empty"}],
           "tracks": [{"target": "spin/rotation", "keys": [
               {"frame": 1, "value": 0, "interpolation": "linear"},
               {"frame": 10, "value": 900, "interpolation": "linear"}]}]}
    baked = bake_document(doc)
    np.testing.assert_allclose(baked["objects"]["spin"]["rotation"], np.arange(10) * 100.0,
                               atol=1e-9)


def test_frame_grid():
    np.testing.assert_array_equal(bake_frames(1, 3, 0.5), [1, 1.5, 2, 2.5, 3])
    np.testing.assert_array_equal(bake_frames(1, 3.2, 1), [1, 2, 3])
    assert bake_frames(1, 2, 0.1)[3] == 1.3  # rounded, not 1.3000000000000003
    with pytest.raises(ValueError):
        bake_frames(1, 2, 0)


def test_cli_baked_with_range_and_step(tmp_path, capsys):
    out = tmp_path / "ball.json"
    assert main(["export", str(ASSETS / "ball.json"), "--baked", str(out),
                 "--frames", "10-20", "--step", "2.5"]) == 0
    assert "5 frames" in capsys.readouterr().out
    data = json.loads(out.read_text())
    assert data["frames"] == [10.0, 12.5, 15.0, 17.5, 20.0]
    assert data["times"][0] == 0.0 and data["times"][1] == pytest.approx(2.5 / 24)
    assert len(data["objects"]["ball"]["matrix"]) == 5


def test_cli_refuses_a_bad_step(tmp_path, capsys):
    assert main(["export", str(ASSETS / "ball.json"), "--baked", str(tmp_path / "o.json"),
                 "--step", "0"]) == 2
    assert "--step" in capsys.readouterr().err
