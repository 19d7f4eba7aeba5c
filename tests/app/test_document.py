"""The document model: round trips, canonical text, atomic saving, the dataclass API."""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import pytest

import app.atomic
from app.document import (
    BONE_PROPERTIES,
    OBJECT_PROPERTIES,
    Document,
    DocumentError,
    MotionPath,
    SceneObject,
    Track,
    dumps,
    load,
    loads,
    new_document,
    parse_target,
    save,
)

FORMAT_MD = Path(__file__).resolve().parents[2] / "docs" / "format.md"


def example_text() -> str:
    text = FORMAT_MD.read_text(encoding="utf-8")
    return re.search(r"<!-- example: complete -->\s*```json\n(.*?)```", text, re.S).group(1)


# -- round trips --------------------------------------------------------------------


@pytest.mark.parametrize("make", [new_document, lambda: loads(example_text())],
                         ids=["starter", "example"])
def test_dumps_is_a_fixed_point(make, tmp_path):
    doc = make()
    text = dumps(doc)
    assert dumps(loads(text)) == text
    path = tmp_path / "scene.json"
    save(doc, path)
    first = path.read_bytes()
    save(load(path), path)
    assert path.read_bytes() == first
    assert load(path).to_dict() == doc.to_dict()


def test_round_trip_keeps_every_value_exactly():
    data = json.loads(example_text())
    ball = next(o for o in data["objects"] if o["name"] == "ball")
    ball["location.x"] = 0.1 + 0.2          # 0.30000000000000004: needs all 17 digits
    ball["rotation"] = -0.0
    ball["z"] = 123456789.12345679
    ball["scale.y"] = 5e-324
    ball["name"] = "bäll ✓"
    for track in data["tracks"]:
        track["target"] = track["target"].replace("ball/", "bäll ✓/")
    doc = loads(json.dumps(data))
    again = loads(dumps(doc))
    obj = again.object("bäll ✓")
    assert obj.props["location.x"] == 0.1 + 0.2
    assert str(obj.props["rotation"]) == "-0.0"
    assert obj.z == 123456789.12345679 and obj.props["scale.y"] == 5e-324
    assert again.to_dict() == doc.to_dict()


def test_defaults_are_filled_in_and_written():
    doc = loads('{"format": "inbetween", "version": 1, "objects": [{"name": "a"}],'
                ' "tracks": [{"target": "a/rotation", "keys": [{"frame": 1, "value": 2}]}]}')
    assert (doc.fps, doc.frame_start, doc.frame_end) == (24, 1, 48)
    assert doc.camera.center == (0, 0) and doc.camera.height == 10
    obj = doc.object("a")
    assert obj.kind == "empty" and obj.parent is None and obj.follow_path is None
    assert obj.props == OBJECT_PROPERTIES
    key = dumps(doc).split('"keys": [')[1]
    # Blender's defaults for a key made in the UI (docs/format.md, section 7).
    for text in ('"interpolation": "bezier"', '"easing": "auto"',
                 '"handle_left_type": "auto_clamped"', '"handle_right_type": "auto_clamped"',
                 '"back": 1.70158', '"amplitude": 0.8', '"period": 4.1'):
        assert text in key
    track = json.loads(dumps(doc))["tracks"][0]
    assert (track["extrapolation"], track["cycles"], track["auto_smoothing"]) == (
        "constant", None, "none")


def test_canonical_text_shape():
    text = dumps(new_document())
    assert text.endswith("}\n") and not text.endswith("\n\n")
    lines = text.splitlines()
    assert lines[1] == '  "format": "inbetween",' and lines[2] == '  "version": 2,'
    assert '  "background": [0.12, 0.12, 0.14],' in lines
    key_lines = [line for line in lines if line.lstrip().startswith('{"frame"')]
    assert len(key_lines) == 5  # one key per line
    assert all(json.loads(line.strip().rstrip(","))["frame"] in (1, 24, 48) for line in key_lines)


def test_newer_version_is_refused_clearly(tmp_path):
    path = tmp_path / "future.json"
    path.write_text('{"format": "inbetween", "version": 3, "hologram": true}')
    with pytest.raises(DocumentError) as info:
        load(path)
    assert str(info.value) == (f"{path}: was written by a newer Inbetween (version 3); "
                               "this one reads version 2")


def test_unreadable_files_give_document_errors(tmp_path):
    with pytest.raises(DocumentError, match=r"missing\.json: cannot read: No such file"):
        load(tmp_path / "missing.json")
    bad = tmp_path / "latin1.json"
    bad.write_bytes(b'{"format": "inbetween", "version": 1, "objects": [{"name": "caf\xe9"}]}')
    with pytest.raises(DocumentError, match=r"latin1\.json: not UTF-8 text \(byte 63\)"):
        load(bad)
    bom = tmp_path / "bom.json"
    bom.write_bytes(b"\xef\xbb\xbf" + dumps(new_document()).encode())
    assert load(bom).to_dict() == new_document().to_dict()


def test_dumps_refuses_an_invalid_document():
    doc = new_document()
    doc.object("ball").props["opacity"] = 2.0
    with pytest.raises(DocumentError, match=r"objects\[0\]\.opacity: must be between 0 and 1"):
        dumps(doc)


# -- atomic saving ------------------------------------------------------------------


def _leftovers(directory: Path) -> list[str]:
    return sorted(p.name for p in directory.iterdir() if p.name != "scene.json")


def test_a_crash_while_writing_leaves_the_old_file(tmp_path, monkeypatch):
    path = tmp_path / "scene.json"
    save(new_document(), path)
    original = path.read_bytes()

    real_fdopen = os.fdopen

    class HalfWriter:
        """Writes half the data, then fails like a full disk."""

        def __init__(self, f):
            self.f = f

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.f.close()

        def write(self, data):
            self.f.write(data[: len(data) // 2])
            self.f.flush()
            raise OSError(28, "No space left on device")

    monkeypatch.setattr(app.atomic.os, "fdopen", lambda fd, mode: HalfWriter(real_fdopen(fd, mode)))
    doc = loads(example_text())
    with pytest.raises(OSError, match="No space left"):
        save(doc, path)
    assert path.read_bytes() == original
    assert _leftovers(tmp_path) == []


def test_a_failed_rename_leaves_the_old_file(tmp_path, monkeypatch):
    path = tmp_path / "scene.json"
    save(new_document(), path)
    original = path.read_bytes()

    def fail(src, dst):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(app.atomic.os, "replace", fail)
    with pytest.raises(PermissionError):
        save(loads(example_text()), path)
    assert path.read_bytes() == original
    assert _leftovers(tmp_path) == []


def test_save_fsyncs_before_the_rename(tmp_path, monkeypatch):
    events = []
    real_fsync, real_replace = os.fsync, os.replace
    monkeypatch.setattr(app.atomic.os, "fsync", lambda fd: (events.append("fsync"),
                                                            real_fsync(fd)))
    monkeypatch.setattr(app.atomic.os, "replace", lambda a, b: (events.append("replace"),
                                                                real_replace(a, b)))
    save(new_document(), tmp_path / "scene.json")
    assert events == ["fsync", "replace", "fsync"]  # file data, rename, directory


def test_save_keeps_the_file_mode(tmp_path):
    path = tmp_path / "scene.json"
    save(new_document(), path)
    os.chmod(path, 0o640)
    save(new_document(), path)
    assert (path.stat().st_mode & 0o777) == 0o640
    assert _leftovers(tmp_path) == []


# -- the dataclass API --------------------------------------------------------------


def test_lookups_and_targets():
    doc = loads(example_text())
    assert doc.object("lamp").kind == "armature"
    assert doc.object("lamp").bone("neck").parent == "base"
    with pytest.raises(KeyError):
        doc.object("nobody")
    assert doc.track_for("ball/squash").target == "ball/squash"
    assert doc.track_for("ball/rotation") is None
    targets = doc.animatable_targets()
    n_bones = sum(len(o.bones) for o in doc.objects)
    assert len(targets) == len(doc.objects) * len(OBJECT_PROPERTIES) + n_bones * len(
        BONE_PROPERTIES)
    assert len(set(targets)) == len(targets)
    assert "lamp/neck/rotation" in targets and "ball/path_offset" in targets
    assert all(len(parse_target(t)) == 3 for t in targets)
    assert {t.target for t in doc.tracks} <= set(targets)


def test_static_values_and_draw_order():
    doc = loads(example_text())
    assert doc.static_value("star/location.x") == 1.5
    assert doc.static_value("lamp/base/scale.x") == 1.0
    assert [o.name for o in doc.draw_order()] == [
        "floor", "ball", "star", "pivot", "lamp", "lamp_body"]
    doc.object("ball").z = 5
    assert doc.draw_order()[-1].name == "ball"


def test_kind_fields_are_read():
    doc = loads(example_text())
    body = doc.object("lamp_body")
    assert len(body.vertices) == 6 and body.triangles[0] == (0, 1, 2)
    assert body.skin.armature == "lamp" and body.skin.weights[2] == (0.5, 0.5, 0.0, 0.0)
    assert doc.object("ball").follow_path.path == "arc"
    assert doc.object("floor").width == 12 and doc.object("ball").radius == 0.4
    assert doc.path("loop").closed and doc.path("wave").tangents[1] == (4.0, -4.0)


def test_edits_through_dataclasses_are_saved():
    doc = new_document()
    doc.objects.append(SceneObject(name="box", kind="rectangle", width=2, height=3, z=-1))
    doc.paths.append(MotionPath(name="p", kind="catmull_rom", points=[(0, 0), (1, 1)]))
    doc.object("ball").props["rotation"] = 45.0
    doc.tracks.append(Track.from_dict({"target": "box/rotation",
                                       "keys": [{"frame": 1, "value": 0}]}))
    again = loads(dumps(doc))
    assert again.object("box").width == 2 and again.object("box").height == 3
    assert again.object("ball").props["rotation"] == 45.0
    assert again.path("p").tension == 0.5
    assert again.track_for("box/rotation") is not None


def test_track_from_dict_checks_its_input():
    with pytest.raises(DocumentError, match=r"keys\[0\]\.frame: must be a finite number"):
        Track.from_dict({"target": "a/rotation", "keys": [{"frame": "x", "value": 0}]})


def test_copy_is_independent():
    doc = loads(example_text())
    other = doc.copy()
    other.object("ball").props["opacity"] = 0.5
    assert doc.object("ball").props["opacity"] == 1.0
    assert other.to_dict() != doc.to_dict()


def test_motion_path_builds_the_engine_path():
    doc = loads(example_text())
    arc = doc.path("arc").to_path2d()
    assert arc.to_dict()["points"][0] == [-4.0, 0.4]
    assert Document.from_dict(doc.to_dict()).path("loop").to_path2d().closed


# -- tracks and the engine ----------------------------------------------------------


def test_loaded_tracks_carry_fcurves_that_pass_through_their_keys():
    from spline.fcurve import FCurve

    doc = loads(example_text())
    data = json.loads(example_text())
    for track, raw in zip(doc.tracks, data["tracks"], strict=True):
        assert isinstance(track.fcurve, FCurve)
        frames = [k["frame"] for k in raw["keys"]]
        values = [k["value"] for k in raw["keys"]]
        assert track.fcurve.evaluate(frames).tolist() == pytest.approx(values, abs=1e-5)


def test_saving_after_engine_edits_is_a_fixed_point():
    from spline.fcurve import Key

    doc = loads(example_text())
    curve = doc.track_for("ball/squash").fcurve
    curve.keys.append(Key(frame=30.0, value=1.2))
    curve.update()
    text = dumps(doc)
    assert '{"frame": 30, "value": 1.2,' in text
    assert dumps(loads(text)) == text


def test_engine_refusals_become_document_errors(monkeypatch):
    import spline.fcurve

    def refuse(self):
        raise ValueError("keys[0].frame: the engine says no")

    monkeypatch.setattr(spline.fcurve.FCurve, "update", refuse)
    with pytest.raises(DocumentError) as info:
        loads(example_text(), "e.json")
    assert str(info.value) == "e.json: tracks[0].keys[0].frame: the engine says no"
    assert info.value.path == "tracks[0].keys[0].frame"


def test_computed_handles_are_not_saved_but_free_ones_are():
    doc = loads(json.dumps({
        "format": "inbetween", "version": 1, "objects": [{"name": "a"}],
        "tracks": [{"target": "a/rotation", "keys": [
            {"frame": 1, "value": 0, "handle_right_type": "free", "handle_right": [4, 2],
             "handle_left_type": "auto", "handle_left": [0, 7]},
            {"frame": 10, "value": 1, "handle_left_type": "vector", "handle_left": [9, 9]},
        ]}]}))
    keys = json.loads(dumps(doc))["tracks"][0]["keys"]
    assert [(k["handle_left"], k["handle_right"]) for k in keys] == [(None, [4, 2]),
                                                                   (None, None)]
    # The engine still has every handle: the vector handle points a third of
    # the way to the previous key (Blender's rule), whatever the file said.
    handles = doc.tracks[0].fcurve.handles()
    assert handles[1, 0].tolist() == pytest.approx([7.0, 2 / 3])


def test_an_invalid_edit_is_reported_with_its_document_path():
    doc = loads(example_text())
    doc.track_for("star/opacity").fcurve.keys[1].value = float("nan")
    with pytest.raises(DocumentError, match=r"tracks\[3\]\.keys\[1\]\.value: must be a finite"):
        dumps(doc)
    assert doc.track_for("ball/squash") == loads(example_text()).track_for("ball/squash")


def test_saving_onto_a_symlink_is_refused_and_touches_nothing(tmp_path):
    # A planted link must not redirect a save into the file it points to.
    real = tmp_path / "real.json"
    link = tmp_path / "link.json"
    save(new_document(), real)
    before = real.read_bytes()
    link.symlink_to(real)
    doc = new_document()
    doc.fps = 30
    with pytest.raises(OSError, match="symbolic link"):
        save(doc, link)
    assert link.is_symlink() and real.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.json", "real.json"]
