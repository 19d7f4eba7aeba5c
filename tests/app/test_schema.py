"""app/schema.json stays in step with the loader: same valid documents, same refusals."""

from __future__ import annotations

import copy
import json
import re
from pathlib import Path

import jsonschema
import pytest

from app import validation as v
from app.document import dumps, loads, new_document

ROOT = Path(__file__).resolve().parents[2]
# Next to app/validation.py (where the wheel ships it, as package data of ``app``).
SCHEMA = json.loads(Path(v.__file__).with_name("schema.json").read_text(encoding="utf-8"))
VALIDATOR = jsonschema.Draft202012Validator(SCHEMA)


def _example() -> dict:
    text = (ROOT / "docs" / "format.md").read_text(encoding="utf-8")
    match = re.search(r"<!-- example: complete -->\s*```json\n(.*?)```", text, re.S)
    return json.loads(match.group(1))


def _valid_documents() -> dict[str, dict]:
    docs = {"starter": json.loads(dumps(new_document())), "format.md example": _example()}
    for path in sorted((ROOT / "assets").glob("*.json")):
        docs[f"assets/{path.name}"] = json.loads(path.read_text(encoding="utf-8"))
    # The canonical written form (every default and null spelled out) too.
    for name, data in list(docs.items()):
        docs[f"{name}, as saved"] = json.loads(dumps(loads(json.dumps(data))))
    return docs


VALID = _valid_documents()


def test_schema_is_a_valid_draft_2020_12_schema():
    jsonschema.Draft202012Validator.check_schema(SCHEMA)
    assert SCHEMA["$schema"] == "https://json-schema.org/draft/2020-12/schema"


@pytest.mark.parametrize("name", list(VALID))
def test_valid_documents_pass_schema_and_loader(name):
    data = VALID[name]
    errors = [f"{'/'.join(map(str, e.absolute_path))}: {e.message}"
              for e in VALIDATOR.iter_errors(data)]
    assert errors == []
    assert v.validate_all(data, name) == []


def _example_with(mutate):
    data = copy.deepcopy(_example())
    mutate(data)
    return data


def _obj(name):
    return lambda d: next(o for o in d["objects"] if o["name"] == name)


BROKEN = {
    "newer version": lambda d: d.update(version=3),
    "not inbetween": lambda d: d.update(format="other"),
    "unknown top-level field": lambda d: d.update(fsp=24),
    "fps zero": lambda d: d.update(fps=0),
    "background out of range": lambda d: d.update(background=[1, 1, 2]),
    "camera height negative": lambda d: d["camera"].update(height=-1),
    "unknown kind": lambda d: _obj("ball")(d).update(kind="sphere"),
    "field of another kind": lambda d: _obj("ball")(d).update(width=1),
    "name with slash": lambda d: _obj("ball")(d).update(name="a/b"),
    "object without name": lambda d: _obj("ball")(d).pop("name"),
    "opacity above 1": lambda d: _obj("ball")(d).update(opacity=1.01),
    "squash zero": lambda d: _obj("ball")(d).update(squash=0),
    "radius as string": lambda d: _obj("ball")(d).update(radius="1"),
    "polygon of two points": lambda d: _obj("star")(d).update(points=[[0, 0], [1, 0]]),
    "mesh without triangles": lambda d: _obj("lamp_body")(d).pop("triangles"),
    "fractional vertex index": lambda d: _obj("lamp_body")(d)["triangles"].append([0, 1, 2.5]),
    "skin row of three": lambda d: _obj("lamp_body")(d)["skin"]["joints"].__setitem__(0,
                                                                                    [0, 0, 0]),
    "negative weight": lambda d: _obj("lamp_body")(d)["skin"]["weights"].__setitem__(
        0, [1.5, -0.5, 0, 0]),
    "bone with unknown field": lambda d: _obj("lamp")(d)["bones"][0].update(tail=[0, 1]),
    "follow_path without path": lambda d: _obj("ball")(d).update(follow_path={}),
    "hermite without tangents": lambda d: d["paths"][1].pop("tangents"),
    "joint type unknown": lambda d: d["paths"][0].update(joints=["sharp"]),
    "tension on a bezier path": lambda d: d["paths"][0].update(tension=0.5),
    "target without property": lambda d: d["tracks"][0].update(target="ball"),
    "no keys": lambda d: d["tracks"][0].update(keys=[]),
    "key without frame": lambda d: d["tracks"][1]["keys"][0].pop("frame"),
    "interpolation unknown": lambda d: d["tracks"][1]["keys"][0].update(interpolation="cubicc"),
    "free handle missing": lambda d: d["tracks"][0]["keys"][0].pop("handle_left"),
    "aligned handle null": lambda d: d["tracks"][1]["keys"][0].update(
        handle_right_type="aligned", handle_right=None),
    "cycles mode unknown": lambda d: d["tracks"][4]["cycles"].update(after="loop"),
    "key field typo": lambda d: d["tracks"][1]["keys"][0].update(vaule=1),
}


@pytest.mark.parametrize("name", list(BROKEN))
def test_broken_documents_fail_schema_and_loader(name):
    data = _example_with(BROKEN[name])
    assert not VALIDATOR.is_valid(data)
    assert v.validate_all(data, name) != []


# The vocabulary is written twice (schema for tools, validation for the loader): compare.


def _enum(*path):
    node = SCHEMA["$defs"]
    for step in path:
        node = node[step]
    return tuple(node["enum"])


def test_enums_match_the_loader():
    assert _enum("object", "properties", "kind") == v.OBJECT_KINDS
    assert _enum("path", "properties", "kind") == v.PATH_KINDS
    assert _enum("key", "properties", "interpolation") == v.INTERPOLATIONS
    assert _enum("key", "properties", "easing") == v.EASINGS
    assert _enum("key", "properties", "handle_left_type") == v.HANDLE_TYPES
    assert _enum("key", "properties", "handle_right_type") == v.HANDLE_TYPES
    assert _enum("track", "properties", "extrapolation") == v.EXTRAPOLATIONS
    assert _enum("track", "properties", "auto_smoothing") == v.AUTO_SMOOTHING
    cycles = SCHEMA["$defs"]["track"]["properties"]["cycles"]["anyOf"][1]["properties"]
    assert tuple(cycles["after"]["enum"]) == v.CYCLE_MODES


def test_defaults_match_the_loader():
    obj = SCHEMA["$defs"]["object"]["properties"]
    assert {p: obj[p]["default"] for p in v.OBJECT_PROPERTIES} == v.OBJECT_PROPERTIES
    bone = SCHEMA["$defs"]["bone"]["properties"]
    assert {p: bone[p]["default"] for p in v.BONE_PROPERTIES} == v.BONE_PROPERTIES
    key = SCHEMA["$defs"]["key"]["properties"]
    assert {p: key[p]["default"] for p in v.KEY_DEFAULTS} == v.KEY_DEFAULTS
    top = SCHEMA["properties"]
    assert tuple(top["background"]["default"]) == v.DEFAULT_BACKGROUND
    assert (top["fps"]["default"], top["frame_start"]["default"],
            top["frame_end"]["default"]) == (v.DEFAULT_FPS, v.DEFAULT_FRAME_START,
                                             v.DEFAULT_FRAME_END)
    assert set(SCHEMA["properties"]) == set(v._TOP_KEYS)


# The schema is generated from the vocabulary (app.schema_gen): the committed file is current.


def test_the_committed_schema_is_the_generated_one():
    from app import schema_gen

    assert (ROOT / "app" / "schema.json").read_text(encoding="utf-8") == schema_gen.schema_text(), (
        "app/schema.json is stale: run python -m app.schema_gen")
    assert schema_gen.main(["--check"]) == 0


def test_the_check_notices_a_stale_schema(tmp_path, monkeypatch, capsys):
    from app import schema_gen

    stale = tmp_path / "schema.json"
    stale.write_text(schema_gen.schema_text().replace('"cont_accel"', '"cont_accel", "x"'))
    monkeypatch.setattr(schema_gen, "SCHEMA_PATH", stale)
    assert schema_gen.main(["--check"]) == 1
    assert "is stale" in capsys.readouterr().err
    assert schema_gen.main([]) == 0  # rewrites it
    assert stale.read_text(encoding="utf-8") == schema_gen.schema_text()
    assert schema_gen.main(["--bogus"]) == 2


def test_a_new_name_in_the_vocabulary_reaches_the_schema(monkeypatch):
    # generated, not copied: the enums follow the vocabulary objects themselves
    from app import schema_gen, vocabulary

    monkeypatch.setattr(vocabulary, "JOINT_TYPES", (*vocabulary.JOINT_TYPES, "cusp"))
    generated = schema_gen.schema()
    joints = generated["$defs"]["path"]["allOf"][0]["then"]["properties"]["joints"]
    assert joints["items"]["enum"][-1] == "cusp"
