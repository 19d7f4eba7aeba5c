"""Document format version 2: the new fields round trip, version 1 files upgrade
losslessly, and every bad new field is refused with its file, JSON path and reason."""

from __future__ import annotations

import copy
import json
import os
import re
from pathlib import Path

import pytest

from app import vocabulary as scene
from app.document import (
    DocumentError,
    IKConstraint,
    Marker,
    OnionSettings,
    PhysicsSettings,
    Sound,
    TargetRef,
    Track,
    dumps,
    load,
    loads,
    sound_file,
)
from app.safe_io import UnsafePathError
from app.validation import validate_all
from spline import vocabulary as curve
from spline.fcurve import FCurve, Key

ROOT = Path(__file__).resolve().parents[2]
BALL_V1 = ROOT / "tests" / "app" / "data" / "ball_v1.json"

# Every field a version 2 document adds, where it goes.
V2_OBJECT_FIELDS = {"anchor", "physics", "physics_mix"}
V2_BONE_FIELDS = {"ik", "physics", "ik_mix", "physics_mix"}
V2_TOP_FIELDS = {"markers", "sound", "onion"}


def _document(**top) -> dict:
    """A version 2 document using every new field with a value that is not its default."""
    data = {
        "format": "inbetween", "version": 2, "frame_start": 5,
        "objects": [
            {"name": "ball", "kind": "circle", "anchor": [0.25, -0.5], "physics_mix": 0.75,
             "physics": {"inertia": 0.3, "strength": 40, "damping": 0.5, "mass": 2,
                         "gravity": 9.8, "wind": -1.5, "step": 120}},
            {"name": "rig", "kind": "armature", "bones": [
                {"name": "upper", "head": [0, 0], "length": 1},
                {"name": "lower", "parent": "upper", "head": [1, 0], "length": 1,
                 "ik_mix": 0.5, "physics_mix": 0.25,
                 "ik": {"target": {"object": "ball"}, "chain": 2, "bend": -1,
                        "pole": {"bone": "elbow_pole"}, "stretch": True}},
                {"name": "tail", "head": [0, 0], "physics": {"inertia": 1, "damping": 0}},
                {"name": "elbow_pole", "head": [1, 2]},
            ]},
        ],
        "tracks": [
            {"target": "ball/location.x", "keys": [
                {"frame": 1, "value": 0, "type": "breakdown"},
                {"frame": 10, "value": 2, "type": "moving_hold"},
                {"frame": 20, "value": 1}]},
            {"target": "ball/physics_mix", "keys": [{"frame": 1, "value": 1, "type": "jitter"}]},
            {"target": "rig/lower/ik_mix", "keys": [{"frame": 1, "value": 0, "type": "extreme"},
                                                    {"frame": 9, "value": 1}]},
        ],
        "markers": [{"name": "hit", "frame": 12}, {"name": "a/b c", "frame": 3.5},
                    {"name": "hit", "frame": -2}],
        "sound": {"path": "audio/take 1.wav", "offset": -3.5, "volume": 0.25},
        "onion": {"before": 0, "after": 50, "step": 3, "mode": "keyframes",
                  "before_color": [1, 0, 0], "after_color": [0, 0, 1], "opacity": 0.8,
                  "falloff": False},
    }
    data.update(top)
    return data


def _refusal(data: dict | str, source: str = "shot.json") -> str:
    text = data if isinstance(data, str) else json.dumps(data)
    with pytest.raises(DocumentError) as info:
        loads(text, source)
    return str(info.value)


# --- round trips ---------------------------------------------------------------------


def test_every_new_field_is_read_into_the_dataclasses():
    doc = loads(json.dumps(_document()))
    ball, rig = doc.object("ball"), doc.object("rig")
    assert ball.anchor == (0.25, -0.5)
    assert ball.props["physics_mix"] == 0.75
    assert ball.physics == PhysicsSettings(inertia=0.3, strength=40, damping=0.5, mass=2,
                                           gravity=9.8, wind=-1.5, step=120)
    lower = rig.bone("lower")
    assert lower.ik == IKConstraint(target=TargetRef("object", "ball"), chain=2, bend=-1,
                                    pole=TargetRef("bone", "elbow_pole"), stretch=True)
    assert (lower.props["ik_mix"], lower.props["physics_mix"]) == (0.5, 0.25)
    # a settings dict with fields left out takes the defaults for them
    assert rig.bone("tail").physics == PhysicsSettings(inertia=1, damping=0)
    assert PhysicsSettings() == PhysicsSettings(**scene.DEFAULT_PHYSICS)
    assert rig.bone("upper").ik is None and rig.bone("upper").physics is None
    assert doc.markers == [Marker("hit", 12), Marker("a/b c", 3.5), Marker("hit", -2)]
    assert doc.sound == Sound("audio/take 1.wav", -3.5, 0.25)
    assert doc.onion == OnionSettings(before=0, after=50, step=3, mode="keyframes",
                                      before_color=(1, 0, 0), after_color=(0, 0, 1),
                                      opacity=0.8, falloff=False)
    types = [k.key_type for k in doc.track_for("ball/location.x").fcurve.keys]
    assert types == ["breakdown", "moving_hold", "keyframe"]


def test_every_new_field_survives_save_load_and_copy(tmp_path):
    doc = loads(json.dumps(_document()))
    text = dumps(doc)
    saved = json.loads(text)
    assert saved["version"] == 2
    assert saved["markers"] == _document()["markers"]  # in list order, not sorted
    assert saved["sound"] == _document()["sound"]
    assert saved["onion"] == _document()["onion"]
    assert saved["objects"][1]["bones"][1]["ik"] == _document()["objects"][1]["bones"][1]["ik"]
    assert [k["type"] for k in saved["tracks"][0]["keys"]] == [
        "breakdown", "moving_hold", "keyframe"]
    again = loads(text)
    assert again.to_dict() == doc.to_dict()
    assert dumps(again) == text
    assert dumps(doc.copy()) == text
    copied = doc.copy()
    copied.markers[0].frame = 99  # a deep copy: editing it leaves the original alone
    copied.object("rig").bone("lower").ik.target.name = "rig"
    assert doc.markers[0].frame == 12 and doc.object("rig").bone("lower").ik.target.name == "ball"
    path = tmp_path / "shot.json"
    path.write_text(text, encoding="utf-8")
    assert dumps(load(path)) == text


def test_edits_to_the_new_dataclasses_are_saved():
    doc = loads(json.dumps(_document()))
    doc.markers.append(Marker("end", 40))
    doc.sound = None
    doc.onion.before = 7
    doc.object("ball").anchor = (1.5, 2.0)
    doc.object("ball").physics = None
    doc.object("rig").bone("upper").ik = IKConstraint(TargetRef("bone", "elbow_pole"))
    saved = json.loads(dumps(doc))
    assert saved["markers"][-1] == {"name": "end", "frame": 40}
    assert saved["sound"] is None and saved["onion"]["before"] == 7
    assert saved["objects"][0]["anchor"] == [1.5, 2] and saved["objects"][0]["physics"] is None
    assert saved["objects"][1]["bones"][0]["ik"] == {
        "target": {"bone": "elbow_pole"}, "chain": 1, "bend": 1, "pole": None, "stretch": False}


def test_an_edit_that_breaks_a_rule_is_refused_on_saving():
    doc = loads(json.dumps(_document()))
    doc.object("rig").bone("lower").ik.chain = 3
    with pytest.raises(DocumentError, match=r"bones\[1\]\.ik\.chain: is 3, longer than"):
        dumps(doc)


def test_the_canonical_order_puts_new_fields_after_the_old_ones():
    saved = json.loads(dumps(loads(json.dumps(_document()))))
    assert list(saved)[-3:] == ["markers", "sound", "onion"]
    ball = list(saved["objects"][0])
    assert ball[:6] == ["name", "kind", "parent", "color", "z", "anchor"]
    assert ball[ball.index("path_offset") + 1:ball.index("path_offset") + 5] == [
        "physics_mix", "auto_stretch", "follow_path", "physics"]
    bone = list(saved["objects"][1]["bones"][1])
    assert bone[-4:] == ["ik_mix", "physics_mix", "ik", "physics"]
    assert list(saved["tracks"][0]["keys"][0])[-2:] == ["period", "type"]
    assert list(saved["onion"]) == list(scene.DEFAULT_ONION)
    assert list(saved["objects"][0]["physics"]) == list(scene.DEFAULT_PHYSICS)


def test_sound_offset_defaults_to_the_scene_start():
    doc = loads(json.dumps(_document(sound={"path": "a.wav"}, frame_start=-7.5)))
    assert doc.sound == Sound("a.wav", -7.5, scene.DEFAULT_SOUND_VOLUME)
    assert json.loads(dumps(doc))["sound"] == {"path": "a.wav", "offset": -7.5, "volume": 1}


# --- version 1 ---------------------------------------------------------------------


def _minimal(version: int, **top) -> dict:
    return {"format": "inbetween", "version": version,
            "objects": [{"name": "o"}, {"name": "arm", "kind": "armature",
                                        "bones": [{"name": "b"}]}],
            "tracks": [{"target": "o/rotation", "keys": [{"frame": 1, "value": 2}]}], **top}


def test_a_version_1_file_gets_every_new_default():
    doc = loads(json.dumps(_minimal(1)))
    obj, bone = doc.object("o"), doc.object("arm").bone("b")
    assert obj.anchor == scene.DEFAULT_ANCHOR == (0, 0) and obj.physics is None
    assert obj.props["physics_mix"] == scene.OBJECT_PROPERTIES["physics_mix"] == 1.0
    assert bone.ik is None and bone.physics is None
    assert (bone.props["ik_mix"], bone.props["physics_mix"]) == (1.0, 1.0)
    assert doc.markers == [] and doc.sound is None
    assert doc.onion.to_dict() == {k: list(v) if isinstance(v, tuple) else v
                                   for k, v in scene.DEFAULT_ONION.items()}
    assert doc.tracks[0].fcurve.keys[0].key_type == curve.DEFAULT_KEY_TYPE == "keyframe"
    # and it reads the same as the version 2 file that says nothing more
    assert loads(json.dumps(_minimal(2))).to_dict() == doc.to_dict()
    assert json.loads(dumps(doc))["version"] == scene.VERSION == 2


def _strip_v2(saved: dict) -> dict:
    """The saved dict without the fields version 2 added (and as version 1)."""
    out = {k: v for k, v in saved.items() if k not in V2_TOP_FIELDS}
    out["version"] = 1
    out["objects"] = []
    for obj in saved["objects"]:
        obj = {k: v for k, v in obj.items() if k not in V2_OBJECT_FIELDS}
        if "bones" in obj:
            obj["bones"] = [{k: v for k, v in b.items() if k not in V2_BONE_FIELDS}
                            for b in obj["bones"]]
        out["objects"].append(obj)
    out["tracks"] = [dict(t, keys=[{k: v for k, v in key.items() if k != "type"}
                                   for key in t["keys"]]) for t in saved["tracks"]]
    return out


def test_saving_a_version_1_file_only_adds_the_version_and_new_defaults():
    old = BALL_V1.read_text(encoding="utf-8")
    new = dumps(load(BALL_V1))
    saved = json.loads(new)
    assert _strip_v2(saved) == json.loads(old)
    # the new fields hold their defaults
    for obj in saved["objects"]:
        assert (obj["anchor"], obj["physics"], obj["physics_mix"]) == ([0, 0], None, 1)
    assert all(key["type"] == "keyframe" for t in saved["tracks"] for key in t["keys"])
    # and as text: every line of the (canonical) version 1 file is still there, in
    # order, with every number spelled as it was; only whole lines were added, and
    # the keys' lines gained their type at the end
    def lines(text):
        return [line.rstrip(",") for line in text.splitlines()]
    new_lines = [line.replace(', "type": "keyframe"}', "}") for line in lines(new)]
    at = 0
    for line in lines(old):
        if line == '  "version": 1':
            line = '  "version": 2'
        at = new_lines.index(line, at) + 1  # (ValueError: a line changed)
    added = len(new_lines) - len(lines(old))
    n_objects, n_bones = len(saved["objects"]), sum(len(o.get("bones", ()))
                                                    for o in saved["objects"])
    # anchor, physics_mix, physics per object; ik_mix, physics_mix, ik, physics per bone;
    # markers and sound (a line each) and the onion settings (a line per field and two
    # for the braces: they do not fit on one) at the end
    assert added == 3 * n_objects + 4 * n_bones + 2 + len(scene.DEFAULT_ONION) + 2


def test_the_demo_is_its_version_1_file_saved():
    assert dumps(load(BALL_V1)) == (ROOT / "assets" / "ball.json").read_text(encoding="utf-8")


@pytest.mark.parametrize(("where", "mutate"), [
    ("markers", lambda d: d.update(markers=[])),
    ("sound", lambda d: d.update(sound=None)),
    ("onion", lambda d: d.update(onion={})),
    ("objects[0].anchor", lambda d: d["objects"][0].update(anchor=[0, 0])),
    ("objects[0].physics", lambda d: d["objects"][0].update(physics=None)),
    ("objects[0].physics_mix", lambda d: d["objects"][0].update(physics_mix=1)),
    ("objects[1].bones[0].ik", lambda d: d["objects"][1]["bones"][0].update(ik=None)),
    ("objects[1].bones[0].physics", lambda d: d["objects"][1]["bones"][0].update(physics=None)),
    ("objects[1].bones[0].ik_mix", lambda d: d["objects"][1]["bones"][0].update(ik_mix=1)),
    ("objects[1].bones[0].physics_mix",
     lambda d: d["objects"][1]["bones"][0].update(physics_mix=1)),
    ("tracks[0].keys[0].type", lambda d: d["tracks"][0]["keys"][0].update(type="keyframe")),
])
def test_a_version_1_file_with_a_version_2_field_is_refused(where, mutate):
    data = _minimal(1)
    mutate(data)
    assert _refusal(data) == f'shot.json: {where}: is a version 2 field (this file says ' \
                             f'"version": 1)'
    assert [e.path for e in validate_all(data, "shot.json")] == [where]
    data["version"] = 2
    loads(json.dumps(data))  # (the same field in a version 2 file is fine)


@pytest.mark.parametrize("target", ["o/physics_mix", "arm/b/ik_mix", "arm/b/physics_mix"])
def test_a_version_1_file_cannot_animate_a_version_2_property(target):
    data = _minimal(1)
    data["tracks"][0]["target"] = target
    assert _refusal(data) == (f"shot.json: tracks[0].target: {target.rsplit('/', 1)[1]!r} is "
                              f'a version 2 property (this file says "version": 1)')


@pytest.mark.parametrize(("version", "message"), [
    (3, "shot.json: was written by a newer Inbetween (version 3); this one reads version 2"),
    (0, "shot.json: version: must be 1 or 2 (got 0)"),
])
def test_other_versions_are_refused(version, message):
    assert _refusal(_minimal(version)) == message


# --- refusals of bad new fields ------------------------------------------------------


def _obj(i):
    return lambda d: d["objects"][i]


def _bone(i):
    return lambda d: d["objects"][1]["bones"][i]


def _ik(d):
    return d["objects"][1]["bones"][1]["ik"]


REFUSALS = [
    # objects
    ("objects[0].anchor", "must be [x, y] (an array of 2 numbers, got 3 items)",
     lambda d: _obj(0)(d).update(anchor=[0, 0, 0])),
    ("objects[0].anchor[1]", "must be a finite number (got string)",
     lambda d: _obj(0)(d).update(anchor=[0, "1"])),
    ("objects[0].physics_mix", "must be between 0 and 1 (got 1.5)",
     lambda d: _obj(0)(d).update(physics_mix=1.5)),
    ("objects[0].physics", "must be an object (got array)",
     lambda d: _obj(0)(d).update(physics=[1])),
    ("objects[0].physics.inertia", "must be between 0 and 1 (got -0.1)",
     lambda d: _obj(0)(d)["physics"].update(inertia=-0.1)),
    ("objects[0].physics.strength", "must be >= 0 (got -1.0)",
     lambda d: _obj(0)(d)["physics"].update(strength=-1)),
    ("objects[0].physics.damping", "must be between 0 and 1 (got 1.01)",
     lambda d: _obj(0)(d)["physics"].update(damping=1.01)),
    ("objects[0].physics.mass", "must be > 0 (got 0.0)",
     lambda d: _obj(0)(d)["physics"].update(mass=0)),
    ("objects[0].physics.gravity", "must be a finite number (got boolean)",
     lambda d: _obj(0)(d)["physics"].update(gravity=True)),
    ("objects[0].physics.wind", "must be a finite number (got null)",
     lambda d: _obj(0)(d)["physics"].update(wind=None)),
    ("objects[0].physics.step", "must be between 1 and 1000 substeps per second (got 0.5)",
     lambda d: _obj(0)(d)["physics"].update(step=0.5)),
    ("objects[0].physics.step", "must be between 1 and 1000 substeps per second (got 1001.0)",
     lambda d: _obj(0)(d)["physics"].update(step=1001)),
    ("objects[0].physics.spring", "unknown field of physics settings",
     lambda d: _obj(0)(d)["physics"].update(spring=1)),
    # bones
    ("objects[1].bones[1].ik_mix", "must be between 0 and 1 (got -0.5)",
     lambda d: _bone(1)(d).update(ik_mix=-0.5)),
    ("objects[1].bones[1].physics_mix", "must be between 0 and 1 (got 2.0)",
     lambda d: _bone(1)(d).update(physics_mix=2)),
    ("objects[1].bones[2].physics.damping", "must be between 0 and 1 (got -1.0)",
     lambda d: _bone(2)(d)["physics"].update(damping=-1)),
    ("objects[1].bones[1].ik", "must be an object (got string)",
     lambda d: _bone(1)(d).update(ik="ball")),
    ("objects[1].bones[1].ik.target", "is required", lambda d: _ik(d).pop("target")),
    ("objects[1].bones[1].ik.target", 'must be {"object": NAME} or {"bone": NAME}: exactly '
                                      "one field (got object, bone)",
     lambda d: _ik(d).update(target={"object": "ball", "bone": "upper"})),
    ("objects[1].bones[1].ik.target", 'must be {"object": NAME} or {"bone": NAME}: exactly '
                                      "one field (got armature)",
     lambda d: _ik(d).update(target={"armature": "rig"})),
    ("objects[1].bones[1].ik.target", 'must be {"object": NAME} or {"bone": NAME} (got string)',
     lambda d: _ik(d).update(target="ball")),
    ("objects[1].bones[1].ik.target.object", "must be a non-empty name",
     lambda d: _ik(d).update(target={"object": " "})),
    ("objects[1].bones[1].ik.chain", "must be an integer >= 1 (got 0)",
     lambda d: _ik(d).update(chain=0)),
    ("objects[1].bones[1].ik.chain", "must be a non-negative integer (got number)",
     lambda d: _ik(d).update(chain=1.5)),
    ("objects[1].bones[1].ik.bend", "must be 1 (counter-clockwise) or -1 (clockwise) (got 0)",
     lambda d: _ik(d).update(bend=0)),
    ("objects[1].bones[1].ik.bend", "must be 1 (counter-clockwise) or -1 (clockwise) "
                                    "(got boolean)",
     lambda d: _ik(d).update(bend=True)),
    ("objects[1].bones[1].ik.stretch", "must be true or false (got number)",
     lambda d: _ik(d).update(stretch=1)),
    ("objects[1].bones[1].ik.weight", "unknown field of an IK constraint",
     lambda d: _ik(d).update(weight=1)),
    ("objects[1].bones[1].ik.chain", "is 3, longer than the bone's ancestry (2 bones: "
                                     "lower -> upper)",
     lambda d: _ik(d).update(chain=3)),
    ("objects[1].bones[1].ik.target.object", "names no object ('hoop'); known: ball, rig",
     lambda d: _ik(d).update(target={"object": "hoop"})),
    ("objects[1].bones[1].ik.target.object", "'rig' is the armature itself (its bones would "
                                             "aim at the point they move); name a bone of it "
                                             "instead",
     lambda d: _ik(d).update(target={"object": "rig"})),
    ("objects[1].bones[1].ik.pole.object", "'rig' is the armature itself",
     lambda d: _ik(d).update(pole={"object": "rig"})),
    ("objects[1].bones[1].ik.target.bone", "names no bone of this armature ('wrist'); "
                                           "known: upper, lower, tail, elbow_pole",
     lambda d: _ik(d).update(target={"bone": "wrist"})),
    ("objects[1].bones[1].ik.pole.bone", "names no bone of this armature ('knee')",
     lambda d: _ik(d).update(pole={"bone": "knee"})),
    ("objects[1].bones[1].ik.target.bone", "'lower' is in the IK chain (upper -> lower), so "
                                           "it moves with the pose it is to steer",
     lambda d: _ik(d).update(target={"bone": "lower"})),
    ("objects[1].bones[1].ik.target.bone", "'upper' is in the IK chain (upper -> lower)",
     lambda d: _ik(d).update(target={"bone": "upper"})),
    ("objects[1].bones[1].ik.pole.bone", "'upper' is in the IK chain",
     lambda d: _ik(d).update(pole={"bone": "upper"})),
    ("objects[1].bones[1].ik.target.bone", "'hand' is below the IK chain's root",
     lambda d: (_obj(1)(d)["bones"].append({"name": "hand", "parent": "lower"}),
                _ik(d).update(target={"bone": "hand"}))),
    ("objects[1].bones[1].ik.target.bone", "'other' is below the IK chain's root (upper -> "
                                           "lower)",  # a branch of the root moves with it too
     lambda d: (_obj(1)(d)["bones"].append({"name": "other", "parent": "upper"}),
                _ik(d).update(target={"bone": "other"}))),
    # document
    ("markers[0].name", "must be a non-empty name",
     lambda d: d["markers"][0].update(name="  ")),
    ("markers[1].frame", "is required", lambda d: d["markers"][1].pop("frame")),
    ("markers[0].frame", "must be a finite number (got string)",
     lambda d: d["markers"][0].update(frame="12")),
    ("markers[2].color", "unknown field of a marker",
     lambda d: d["markers"][2].update(color=[1, 0, 0])),
    ("markers[0]", "must be an object (got string)", lambda d: d.update(markers=["hit"])),
    ("markers", "must be an array (got object)", lambda d: d.update(markers={})),
    ("sound.path", "is required", lambda d: d["sound"].pop("path")),
    ("sound.path", "'/tmp/x.wav' is an absolute path; only paths relative to the file's "
                   "folder are allowed",
     lambda d: d["sound"].update(path="/tmp/x.wav")),
    ("sound.path", "'C:\\x.wav' is an absolute path",
     lambda d: d["sound"].update(path="C:\\x.wav")),
    ("sound.path", "'../x.wav' leads outside the document's folder",
     lambda d: d["sound"].update(path="../x.wav")),
    ("sound.path", "'audio/../../x.wav' leads outside the document's folder",
     lambda d: d["sound"].update(path="audio/../../x.wav")),
    ("sound.path", "contains a NUL character", lambda d: d["sound"].update(path="a\0.wav")),
    ("sound.path", "must be a non-empty file name", lambda d: d["sound"].update(path="")),
    ("sound.volume", "must be between 0 and 1 (got 1.5)",
     lambda d: d["sound"].update(volume=1.5)),
    ("sound.offset", "must be a finite number (got null)",
     lambda d: d["sound"].update(offset=None)),
    ("sound.loop", "unknown field of the sound", lambda d: d["sound"].update(loop=True)),
    ("onion.before", "must be at most 50 ghosts (got 51)",
     lambda d: d["onion"].update(before=51)),
    ("onion.after", "must be a non-negative integer (got -1)",
     lambda d: d["onion"].update(after=-1)),
    ("onion.step", "must be an integer >= 1 (got 0)", lambda d: d["onion"].update(step=0)),
    ("onion.mode", "must be one of frames, keyframes (got 'ghosts')",
     lambda d: d["onion"].update(mode="ghosts")),
    ("onion.before_color[0]", "must be between 0 and 1 (got 2.0)",
     lambda d: d["onion"].update(before_color=[2, 0, 0])),
    ("onion.opacity", "must be between 0 and 1 (got -0.5)",
     lambda d: d["onion"].update(opacity=-0.5)),
    ("onion.falloff", "must be true or false (got string)",
     lambda d: d["onion"].update(falloff="yes")),
    ("onion.size", "unknown field of the onion skins", lambda d: d["onion"].update(size=1)),
    ("onion", "must be an object (got null)", lambda d: d.update(onion=None)),
    # keys
    ("tracks[0].keys[1].type", "must be one of keyframe, breakdown, moving_hold, extreme, "
                               "jitter, generated (got 'hold')",
     lambda d: d["tracks"][0]["keys"][1].update(type="hold")),
    ("tracks[0].keys[0].type", "must be a string, one of keyframe",
     lambda d: d["tracks"][0]["keys"][0].update(type=1)),
]


@pytest.mark.parametrize(("where", "reason", "mutate"), REFUSALS,
                         ids=[f"{w}:{r[:30]}" for w, r, _ in REFUSALS])
def test_a_bad_new_field_is_refused_at_its_path(where, reason, mutate):
    data = _document()
    mutate(data)
    message = _refusal(data)
    assert message.startswith(f"shot.json: {where}: {reason}"), message
    errors = validate_all(data, "shot.json")  # (inbetween validate): the same problem
    assert errors and errors[0].path == where and errors[0].reason.startswith(reason)


def test_numbers_of_new_fields_must_be_finite():
    text = json.dumps(_document())
    assert _refusal(text.replace('"anchor": [0.25, -0.5]', '"anchor": [NaN, 0]')) == (
        "shot.json: invalid JSON: NaN is not allowed (numbers must be finite)")
    assert _refusal(text.replace('"gravity": 9.8', '"gravity": 1e999')) == (
        "shot.json: objects[0].physics.gravity: must be a finite number")
    assert _refusal(text.replace('"frame": 12', '"frame": -Infinity')).startswith(
        "shot.json: invalid JSON: -Infinity is not allowed")
    assert _refusal(text.replace('"volume": 0.25', '"volume": 1e10')) == (
        "shot.json: sound.volume: must be a finite number within ±1e+09 (got 1e+10)")


def _cyclic_rig() -> dict:
    # two arms off one root, each arm's end aims at the tip of the other arm: each
    # chain moves the bone the other aims at
    bones = [{"name": "root"},
             {"name": "a1", "parent": "root"}, {"name": "a2", "parent": "a1"},
             {"name": "a_tip", "parent": "a2"},
             {"name": "b1", "parent": "root"}, {"name": "b2", "parent": "b1"},
             {"name": "b_tip", "parent": "b2"}]
    bones[2]["ik"] = {"target": {"bone": "b_tip"}, "chain": 2}
    bones[5]["ik"] = {"target": {"bone": "a_tip"}, "chain": 2}
    return {"format": "inbetween", "version": 2,
            "objects": [{"name": "rig", "kind": "armature", "bones": bones}]}


def test_a_cycle_between_ik_constraints_is_refused():
    assert _refusal(_cyclic_rig()) == (
        "shot.json: objects[0].bones[2].ik.target: IK cycle: a2 -> b2 -> a2 (each chain aims "
        "at a bone the next one moves)")


def test_a_pole_closes_a_cycle_too():
    data = _cyclic_rig()
    data["objects"][0]["bones"][5]["ik"] = {"target": {"bone": "root"}, "chain": 2,
                                            "pole": {"bone": "a_tip"}}
    assert "IK cycle: a2 -> b2 -> a2" in _refusal(data)


def test_ik_constraints_that_only_depend_one_way_are_fine():
    data = _cyclic_rig()
    data["objects"][0]["bones"][5]["ik"]["target"] = {"bone": "root"}  # b aims at the root
    doc = loads(json.dumps(data))  # a aims at b's tip (b first, then a): no cycle
    assert doc.object("rig").bone("a2").ik.target == TargetRef("bone", "b_tip")
    # a longer chain (its root a1) aiming at a bone of the other branch
    data["objects"][0]["bones"][2]["ik"] = {"target": {"bone": "b1"}, "chain": 2}
    loads(json.dumps(data))


def test_the_largest_armature_of_ik_constraints_loads():
    # half of a 512-bone armature carry a constraint as long as their ancestry, all
    # aiming at the tip of the other half's chain
    bones = [{"name": "t0"}] + [{"name": f"t{i}", "parent": f"t{i - 1}"} for i in range(1, 256)]
    bones += [{"name": "s0"}] + [{"name": f"s{i}", "parent": f"s{i - 1}"} for i in range(1, 256)]
    for i in range(256, 512):
        bones[i]["ik"] = {"target": {"bone": "t255"}, "chain": i - 255}
    data = {"format": "inbetween", "version": 2,
            "objects": [{"name": "rig", "kind": "armature", "bones": bones}]}
    rig = loads(json.dumps(data)).object("rig")
    assert rig.bone("s255").ik == IKConstraint(TargetRef("bone", "t255"), chain=256)


# --- key types through the engine ----------------------------------------------------


def test_key_type_through_key_and_fcurve_conversion():
    key = Key.from_dict({"frame": 1, "value": 2, "type": "extreme"})
    assert key.key_type == "extreme" and key.to_dict()["type"] == "extreme"
    assert Key.from_dict({"frame": 1, "value": 2}).key_type == curve.DEFAULT_KEY_TYPE
    assert Key(0, 0).to_dict()["type"] == "keyframe"
    with pytest.raises(ValueError, match=r"keys\[0\]\.type"):
        FCurve.from_dict({"keys": [{"frame": 0, "value": 0, "type": "golden"}]})
    fc = FCurve.from_dict({"keys": [
        {"frame": 10, "value": 1, "type": "jitter"},
        {"frame": 0, "value": 0, "type": "generated"},
        {"frame": 10.005, "value": 3, "type": "breakdown"}]})  # merged into frame 10's key
    fc.update()
    assert [(k.frame, k.key_type) for k in fc.keys] == [(0, "generated"), (10, "breakdown")]
    assert [k["type"] for k in FCurve.from_dict(fc.to_dict()).to_dict()["keys"]] == [
        "generated", "breakdown"]


def test_key_types_do_not_change_evaluation():
    keys = [{"frame": 0, "value": 0}, {"frame": 8, "value": 3}, {"frame": 20, "value": -1}]
    plain = FCurve.from_dict({"keys": keys})
    typed = FCurve.from_dict({"keys": [dict(k, type=t) for k, t in
                                       zip(keys, ["breakdown", "extreme", "jitter"],
                                           strict=True)]})
    frames = [x * 0.37 for x in range(-10, 80)]
    assert plain.evaluate(frames).tolist() == typed.evaluate(frames).tolist()


def test_key_types_through_tracks_and_documents():
    # a track made by a program, a track from a dict, and one loaded: types are saved
    fcurve = FCurve([Key(1.0, 0.0, key_type="moving_hold"), Key(5.0, 1.0)])
    fcurve.update()
    doc = loads(json.dumps(_document()))
    doc.tracks.append(Track("ball/rotation", fcurve))
    doc.tracks.append(Track.from_dict({"target": "ball/opacity", "keys": [
        {"frame": 1, "value": 1, "type": "extreme"}]}))
    saved = json.loads(dumps(doc))
    assert [k["type"] for k in saved["tracks"][-2]["keys"]] == ["moving_hold", "keyframe"]
    assert [k["type"] for k in saved["tracks"][-1]["keys"]] == ["extreme"]
    again = loads(json.dumps(saved))
    assert again.track_for("ball/opacity").fcurve.keys[0].key_type == "extreme"
    assert Track.from_dict(saved["tracks"][-1]).to_dict()["keys"][0]["type"] == "extreme"
    # an edit to a key's type is one field of the saved text
    again.track_for("ball/location.x").fcurve.keys[2].key_type = "breakdown"
    assert '"period": 4.1, "type": "breakdown"}' in dumps(again)


# --- the sound file is looked up inside the document's folder -----------------------


def test_sound_file_resolves_inside_the_folder(tmp_path):
    (tmp_path / "audio").mkdir()
    assert sound_file("audio/a.wav", tmp_path) == (tmp_path / "audio" / "a.wav").resolve()
    outside = tmp_path.parent / f"{tmp_path.name}-outside"
    outside.mkdir()
    os.symlink(outside, tmp_path / "link")
    with pytest.raises(UnsafePathError, match="leads outside"):
        sound_file("link/a.wav", tmp_path)  # (the loader cannot see symlinks: this does)
    with pytest.raises(UnsafePathError, match="absolute"):
        sound_file("/etc/passwd", tmp_path)


def test_a_missing_sound_file_does_not_stop_loading(tmp_path):
    path = tmp_path / "shot.json"
    path.write_text(json.dumps(_document()), encoding="utf-8")
    doc = load(path)
    assert not sound_file(doc.sound.path, path.parent).exists()


# --- the schema knows the new fields -------------------------------------------------


def test_the_schema_accepts_version_2_documents_and_refuses_bad_new_fields():
    import jsonschema

    schema = json.loads((ROOT / "app" / "schema.json").read_text(encoding="utf-8"))
    validator = jsonschema.Draft202012Validator(schema)
    data = _document()
    assert list(validator.iter_errors(data)) == []
    assert list(validator.iter_errors(json.loads(dumps(loads(json.dumps(data)))))) == []
    for where, reason, mutate in REFUSALS:
        if re.search("names no|armature itself|IK chain|longer than|outside|absolute|NUL",
                     reason):
            continue  # (references, the armature's shape and paths: the loader's checks)
        broken = copy.deepcopy(data)
        mutate(broken)
        assert not validator.is_valid(broken), (where, reason)
    assert not validator.is_valid(_minimal(1, markers=[]))  # a v2 field in a v1 file
