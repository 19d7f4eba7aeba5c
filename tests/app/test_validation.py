"""The document checker against many malformed documents.

The base document is the complete example of docs/format.md (so the
documentation's example is proven valid too); each case breaks one thing and
states the exact JSON path and reason the message must carry.
"""

from __future__ import annotations

import copy
import json
import re
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from app.document import loads
from app.validation import DocumentError, parse_target, validate_all

FORMAT_MD = Path(__file__).resolve().parents[2] / "docs" / "format.md"


def example() -> dict:
    """The complete example document of docs/format.md, parsed."""
    text = FORMAT_MD.read_text(encoding="utf-8")
    match = re.search(r"<!-- example: complete -->\s*```json\n(.*?)```", text, re.S)
    assert match, "docs/format.md lost its complete example"
    return json.loads(match.group(1))


def _obj(d: dict, name: str) -> dict:
    return next(o for o in d["objects"] if o["name"] == name)


def _track(d: dict, target: str) -> dict:
    return next(t for t in d["tracks"] if t["target"] == target)


def _path(d: dict, name: str) -> dict:
    return next(p for p in d["paths"] if p["name"] == name)


def _index(d: dict, name: str) -> int:
    return [o["name"] for o in d["objects"]].index(name)


def _set(field_path, value):
    """A mutation: set d[...] along ``field_path`` (names look objects/paths/tracks up)."""

    def mutate(d):
        node = d
        for step in field_path[:-1]:
            node = node[step]
        node[field_path[-1]] = value

    return mutate


# Each case: id, mutation of the example dict, expected JSON path, expected reason text.
CASES = [
    ("fps-zero", _set(["fps"], 0), "fps", "must be > 0 (got 0.0)"),
    ("fps-negative", _set(["fps"], -24), "fps", "must be > 0"),
    ("fps-string", _set(["fps"], "24"), "fps", "must be a finite number (got string)"),
    ("fps-bool", _set(["fps"], True), "fps", "must be a finite number (got boolean)"),
    ("fps-huge-int", _set(["fps"], 10**400), "fps", "must be a finite number"),
    ("frame-end-before-start", _set(["frame_end"], 0), "frame_end",
     "must be >= frame_start (1.0), got 0.0"),
    ("background-range", _set(["background"], [0.1, 1.5, 0.1]), "background[1]",
     "must be between 0 and 1 (got 1.5)"),
    ("background-size", _set(["background"], [0.1, 0.1]), "background",
     "must be [r, g, b] (an array of 3 numbers, got 2 items)"),
    ("camera-height-zero", _set(["camera", "height"], 0), "camera.height", "must be > 0"),
    ("camera-center-type", _set(["camera", "center"], "middle"), "camera.center",
     "must be an array (got string)"),
    ("camera-unknown", _set(["camera", "zoom"], 2), "camera.zoom",
     "unknown field of the camera (allowed: center, height)"),
    ("unknown-top", _set(["fsp"], 24), "fsp", "unknown field of the document"),
    ("objects-not-array", _set(["objects"], {}), "objects", "must be an array (got object)"),
    ("object-not-object", lambda d: d["objects"].append(3), "objects[6]",
     "must be an object (got number)"),
    ("kind-unknown", lambda d: _obj(d, "ball").update(kind="sphere"), "objects[1].kind",
     "must be one of empty, circle, rectangle, polygon, mesh, armature (got 'sphere')"),
    ("radius-negative", lambda d: _obj(d, "ball").update(radius=-1), "objects[1].radius",
     "must be > 0 (got -1.0)"),
    ("field-of-other-kind", lambda d: _obj(d, "ball").update(width=2), "objects[1].width",
     "unknown field of a circle object"),
    ("name-missing", lambda d: _obj(d, "ball").pop("name"), "objects[1].name", "is required"),
    ("name-slash", lambda d: _obj(d, "ball").update(name="a/b"), "objects[1].name",
     "must not contain '/'"),
    ("name-empty", lambda d: _obj(d, "ball").update(name=" "), "objects[1].name",
     "must be a non-empty name"),
    ("name-duplicate", lambda d: _obj(d, "pivot").update(name="floor"), "objects[3].name",
     "duplicate object name 'floor'"),
    ("parent-missing", lambda d: _obj(d, "star").update(parent="nobody"), "objects[2].parent",
     "names no object ('nobody')"),
    ("parent-cycle", lambda d: _obj(d, "pivot").update(parent="star"), "objects[2].parent",
     "parent cycle: star -> pivot -> star"),
    ("parent-self", lambda d: _obj(d, "pivot").update(parent="pivot"), "objects[3].parent",
     "parent cycle: pivot -> pivot"),
    ("color-range", lambda d: _obj(d, "floor").update(color=[0.3, -0.1, 0.3]),
     "objects[0].color[1]", "must be between 0 and 1 (got -0.1)"),
    ("opacity-range", lambda d: _obj(d, "ball").update(opacity=1.5), "objects[1].opacity",
     "must be between 0 and 1"),
    ("squash-zero", lambda d: _obj(d, "ball").update(squash=0), "objects[1].squash",
     "must be > 0"),
    ("auto-stretch-negative", lambda d: _obj(d, "ball").update(auto_stretch=-0.1),
     "objects[1].auto_stretch", "must be >= 0"),
    ("z-null", lambda d: _obj(d, "floor").update(z=None), "objects[0].z",
     "must be a finite number (got null)"),
    ("follow-path-missing", lambda d: _obj(d, "ball")["follow_path"].update(path="nowhere"),
     "objects[1].follow_path.path", "names no path ('nowhere'); known: arc, loop, wave"),
    ("follow-orient-type", lambda d: _obj(d, "ball")["follow_path"].update(orient="yes"),
     "objects[1].follow_path.orient", "must be true or false (got string)"),
    ("polygon-two-points", lambda d: _obj(d, "star").update(points=[[0, 0], [1, 1]]),
     "objects[2].points", "must have at least 3 items (got 2)"),
    ("polygon-crossing", lambda d: _obj(d, "star").update(points=[[0, 0], [1, 1], [1, 0],
                                                                  [0, 1], [-1, 0.5]]),
     "objects[2].points", "the polygon crosses itself"),
    ("polygon-flat", lambda d: _obj(d, "star").update(points=[[0, 0], [1, 1], [2, 2]]),
     "objects[2].points", "the polygon has no area"),
    ("polygon-point-nan-like", lambda d: _obj(d, "star")["points"].__setitem__(3, [0, "x"]),
     "objects[2].points[3][1]", "must be a finite number (got string)"),
    ("triangle-out-of-range", lambda d: _obj(d, "lamp_body")["triangles"].append([0, 1, 6]),
     "objects[5].triangles[4][2]", "vertex index 6 out of range (the mesh has 6 vertices)"),
    ("triangle-size", lambda d: _obj(d, "lamp_body")["triangles"].append([0, 1]),
     "objects[5].triangles[4]", "must be a triangle [i, j, k] of vertex indices, got 2 items"),
    ("triangle-float-index", lambda d: _obj(d, "lamp_body")["triangles"].append([0, 1, 2.5]),
     "objects[5].triangles[4][2]", "must be a non-negative integer (got number)"),
    ("triangle-negative", lambda d: _obj(d, "lamp_body")["triangles"].append([0, -1, 2]),
     "objects[5].triangles[4][1]", "must be a non-negative integer (got -1)"),
    ("uv-count", lambda d: _obj(d, "lamp_body")["uvs"].pop(), "objects[5].uvs",
     "must have one [u, v] per vertex (6), got 5"),
    ("vertices-missing", lambda d: _obj(d, "lamp_body").pop("vertices"),
     "objects[5].vertices", "is required"),
    ("skin-armature-missing", lambda d: _obj(d, "lamp_body")["skin"].update(armature="rig"),
     "objects[5].skin.armature", "names no object ('rig')"),
    ("skin-armature-kind", lambda d: _obj(d, "lamp_body")["skin"].update(armature="ball"),
     "objects[5].skin.armature", "must name an armature object ('ball')"),
    ("skin-joint-range", lambda d: _obj(d, "lamp_body")["skin"]["joints"].__setitem__(
        2, [0, 2, 0, 0]), "objects[5].skin.joints[2][1]",
     "bone index 2 out of range (armature 'lamp' has 2 bones)"),
    ("skin-weights-sum", lambda d: _obj(d, "lamp_body")["skin"]["weights"].__setitem__(
        2, [0.5, 0.49, 0, 0]), "objects[5].skin.weights[2]", "must sum to 1 (got 0.99)"),
    ("skin-row-count", lambda d: _obj(d, "lamp_body")["skin"]["joints"].pop(),
     "objects[5].skin.joints", "must have one row per vertex (6), got 5"),
    ("skin-row-width", lambda d: _obj(d, "lamp_body")["skin"]["weights"].__setitem__(0, [1]),
     "objects[5].skin.weights[0]", "must be [w0, w1, w2, w3]"),
    ("bone-parent-missing", lambda d: _obj(d, "lamp")["bones"][1].update(parent="hip"),
     "objects[4].bones[1].parent", "names no bone of this armature ('hip')"),
    ("bone-parent-order", lambda d: _obj(d, "lamp")["bones"].reverse(),
     "objects[4].bones[0].parent", "must name a bone listed before this one"),
    ("bone-duplicate", lambda d: _obj(d, "lamp")["bones"][1].update(name="base"),
     "objects[4].bones[1].name", "duplicate bone name 'base'"),
    ("bone-length", lambda d: _obj(d, "lamp")["bones"][0].update(length=0),
     "objects[4].bones[0].length", "must be > 0"),
    ("bone-unknown-field", lambda d: _obj(d, "lamp")["bones"][0].update(tail=[1, 0]),
     "objects[4].bones[0].tail", "unknown field of a bone"),
    ("path-bezier-count", lambda d: _path(d, "arc")["points"].pop(), "paths[0].points",
     "an open bezier path needs 3n+1 control points (4, 7, 10, ...), got 6"),
    ("path-joints-count", lambda d: _path(d, "arc").update(joints=["corner", "smooth"]),
     "paths[0].joints", "must have one entry per joint (1 for 7 points, closed=False), got 2"),
    ("path-joint-enum", lambda d: _path(d, "arc").update(joints=["sharp"]),
     "paths[0].joints[0]", "must be one of corner, aligned, smooth (got 'sharp')"),
    ("path-kind", lambda d: _path(d, "arc").update(kind="nurbs"), "paths[0].kind",
     "must be one of bezier, hermite, catmull_rom (got 'nurbs')"),
    ("path-tangent-count", lambda d: _path(d, "wave")["tangents"].pop(), "paths[1].tangents",
     "must have one tangent per point (3), got 2"),
    ("path-tangents-missing", lambda d: _path(d, "wave").pop("tangents"), "paths[1].tangents",
     "is required"),
    ("path-tension-type", lambda d: _path(d, "loop").update(tension="tight"),
     "paths[2].tension", "must be a finite number (got string)"),
    ("path-field-of-other-kind", lambda d: _path(d, "loop").update(joints=[]),
     "paths[2].joints", "unknown field of a catmull_rom path"),
    ("path-duplicate", lambda d: _path(d, "loop").update(name="arc"), "paths[2].name",
     "duplicate path name 'arc'"),
    ("target-object", lambda d: _track(d, "ball/squash").update(target="bal/squash"),
     "tracks[1].target", "names no object ('bal')"),
    ("target-property", lambda d: _track(d, "ball/squash").update(target="ball/squish"),
     "tracks[1].target", "'squish' is not an animatable object property"),
    ("target-bone", lambda d: _track(d, "lamp/neck/rotation").update(target="lamp/nek/rotation"),
     "tracks[4].target", "armature 'lamp' has no bone 'nek'; known: base, neck"),
    ("target-bone-property", lambda d: _track(d, "lamp/neck/rotation").update(
        target="lamp/neck/opacity"), "tracks[4].target",
     "'opacity' is not an animatable bone property"),
    ("target-bone-of-non-armature", lambda d: _track(d, "ball/squash").update(
        target="ball/neck/rotation"), "tracks[1].target",
     "'ball' is a circle object, not an armature, so it has no bones"),
    ("target-shape", lambda d: _track(d, "ball/squash").update(target="ball"),
     "tracks[1].target", "must be 'OBJECT/PROPERTY' or 'OBJECT/BONE/PROPERTY' (got 'ball')"),
    ("target-duplicate", lambda d: _track(d, "star/opacity").update(target="ball/squash"),
     "tracks[3].target", "duplicate track for 'ball/squash' (also tracks[1])"),
    ("keys-empty", lambda d: _track(d, "ball/squash").update(keys=[]), "tracks[1].keys",
     "must be an array of at least 1 key"),
    ("keys-missing", lambda d: _track(d, "ball/squash").pop("keys"), "tracks[1].keys",
     "is required"),
    ("key-frame-string", lambda d: _track(d, "ball/squash")["keys"][2].update(frame="24"),
     "tracks[1].keys[2].frame", "must be a finite number (got string)"),
    ("key-value-missing", lambda d: _track(d, "ball/squash")["keys"][2].pop("value"),
     "tracks[1].keys[2].value", "is required"),
    ("key-interpolation", lambda d: _track(d, "ball/squash")["keys"][0].update(
        interpolation="cubicc"), "tracks[1].keys[0].interpolation",
     "must be one of constant, linear, bezier, sine, quad, cubic, quart, quint, expo, circ, "
     "back, bounce, elastic (got 'cubicc')"),
    ("key-easing", lambda d: _track(d, "ball/squash")["keys"][0].update(easing="in"),
     "tracks[1].keys[0].easing", "must be one of auto, ease_in, ease_out, ease_in_out"),
    ("key-handle-type", lambda d: _track(d, "ball/squash")["keys"][0].update(
        handle_left_type="smooth"), "tracks[1].keys[0].handle_left_type",
     "must be one of free, aligned, vector, auto, auto_clamped (got 'smooth')"),
    ("key-free-handle-missing", lambda d: _track(d, "ball/path_offset")["keys"][0].pop(
        "handle_right"), "tracks[0].keys[0].handle_right",
     "is required when handle_right_type is 'free'"),
    ("key-aligned-handle-missing", lambda d: _track(d, "ball/squash")["keys"][0].update(
        handle_left_type="aligned"), "tracks[1].keys[0].handle_left",
     "is required when handle_left_type is 'aligned'"),
    ("key-handle-size", lambda d: _track(d, "ball/path_offset")["keys"][0].update(
        handle_left=[1]), "tracks[0].keys[0].handle_left",
     "must be [x, y] (an array of 2 numbers, got 1 items)"),
    ("key-back-type", lambda d: _track(d, "lamp/neck/rotation")["keys"][1].update(back=None),
     "tracks[4].keys[1].back", "must be a finite number (got null)"),
    ("key-unknown-field", lambda d: _track(d, "ball/squash")["keys"][0].update(fram=1),
     "tracks[1].keys[0].fram", "unknown field of a key"),
    ("extrapolation", lambda d: _track(d, "ball/squash").update(extrapolation="cyclic"),
     "tracks[1].extrapolation", "must be one of constant, linear (got 'cyclic')"),
    ("cycles-type", lambda d: _track(d, "ball/squash").update(cycles="repeat"),
     "tracks[1].cycles", "must be an object (got string)"),
    ("cycles-mode", lambda d: _track(d, "lamp/neck/rotation")["cycles"].update(after="loop"),
     "tracks[4].cycles.after", "must be one of none, repeat, repeat_offset, mirror"),
    ("auto-smoothing", lambda d: _track(d, "ball/squash").update(auto_smoothing="smooth"),
     "tracks[1].auto_smoothing", "must be one of none, cont_accel (got 'smooth')"),
]


@pytest.mark.parametrize("mutate, path, reason", [c[1:] for c in CASES],
                         ids=[c[0] for c in CASES])
def test_malformed_document_names_path_and_reason(mutate, path, reason):
    data = example()
    mutate(data)
    text = json.dumps(data)
    with pytest.raises(DocumentError) as info:
        loads(text, "scene.json")
    message = str(info.value)
    assert message.startswith(f"scene.json: {path}: "), message
    assert reason in message
    assert "\n" not in message
    assert (info.value.source, info.value.path) == ("scene.json", path)
    # The collecting checker finds the same problem (and only problems about it).
    collected = [str(e) for e in validate_all(json.loads(text), "scene.json")]
    assert message in collected


def test_example_is_valid():
    assert validate_all(example(), "example") == []


@pytest.mark.parametrize("text, reason", [
    ('{"format": "inbetween",\n  "version": 1,}', "invalid JSON at line 2, column 16"),
    ('{"format": "inbetween", "version": 1, "fps": NaN}',
     "invalid JSON: NaN is not allowed (numbers must be finite)"),
    ('{"format": "inbetween", "version": 1, "fps": -Infinity}', "-Infinity is not allowed"),
    ('{"format": "inbetween", "version": 1, "fps": 24, "fps": 25}',
     "invalid JSON: duplicate key 'fps' in a JSON object"),
    ("", "invalid JSON at line 1, column 1: Expecting value"),
    ("[1, 2]", "must be a JSON object (got array)"),
    ('{"version": 1}', 'format: is required (must be "inbetween")'),
    ('{"format": "gltf", "version": 1}',
     "format: must be \"inbetween\" (got 'gltf'): this is not an Inbetween document"),
    ('{"format": "inbetween"}', "version: is required"),
    ('{"format": "inbetween", "version": "1"}', "version: must be an integer (got string)"),
    ('{"format": "inbetween", "version": 0}', "version: must be 1 or 2 (got 0)"),
    ('{"format": "inbetween", "version": 3, "surprise": []}',
     "was written by a newer Inbetween (version 3); this one reads version 2"),
    ('{"format": "inbetween", "version": 1, "tracks": [{"target": "a/rotation", '
     '"keys": [{"frame": 1e999, "value": 0}]}]}', "tracks[0].keys[0].frame: must be a finite"),
    ("[" * 100000, "invalid JSON"),
])
def test_file_level_problems(text, reason):
    with pytest.raises(DocumentError) as info:
        loads(text, "x.json")
    assert str(info.value).startswith("x.json: ")
    assert reason in str(info.value)


def test_validate_all_collects_every_problem_in_document_order():
    data = example()
    data["fps"] = 0
    _obj(data, "ball")["radius"] = "big"
    _track(data, "ball/squash")["keys"][1]["frame"] = None
    _track(data, "star/opacity")["target"] = "nobody/opacity"
    errors = [str(e) for e in validate_all(data, "s.json")]
    assert errors == [
        "s.json: fps: must be > 0 (got 0.0)",
        "s.json: objects[1].radius: must be a finite number (got string)",
        "s.json: tracks[1].keys[1].frame: must be a finite number (got null)",
        "s.json: tracks[3].target: names no object ('nobody'); known: ball, floor, lamp, "
        "lamp_body, pivot, star",
    ]


def test_strict_loading_stops_at_the_first_problem():
    data = example()
    data["fps"] = 0
    data["frame_end"] = -5
    with pytest.raises(DocumentError, match=r"^s\.json: fps: must be > 0"):
        loads(json.dumps(data), "s.json")


def test_missing_optional_fields_take_defaults():
    minimal = {"format": "inbetween", "version": 1,
               "objects": [{"name": "a"}],
               "tracks": [{"target": "a/rotation", "keys": [{"frame": 1, "value": 2}]}]}
    assert validate_all(minimal) == []


@pytest.mark.parametrize("target, expected", [
    ("ball/location.x", ("ball", None, "location.x")),
    ("lamp/neck/rotation", ("lamp", "neck", "rotation")),
])
def test_parse_target(target, expected):
    assert parse_target(target) == expected


@pytest.mark.parametrize("target", ["ball", "a/b/c/d", "/x", "ball/", ""])
def test_parse_target_refuses_bad_shapes(target):
    with pytest.raises(ValueError, match="OBJECT/PROPERTY"):
        parse_target(target)


# -- never a traceback: arbitrary damage gives a DocumentError or a document ----------

_json_values = st.recursive(
    st.none() | st.booleans() | st.integers(-10**6, 10**6) | st.floats(allow_nan=False)
    | st.text(max_size=6),
    lambda children: st.lists(children, max_size=4)
    | st.dictionaries(st.text(max_size=6), children, max_size=4),
    max_leaves=10,
)


def _nodes(value, trail=()):
    yield trail
    if isinstance(value, dict):
        for key, child in value.items():
            yield from _nodes(child, (*trail, key))
    elif isinstance(value, list):
        for i, child in enumerate(value):
            yield from _nodes(child, (*trail, i))


_EXAMPLE = example()
_EXAMPLE_NODES = [t for t in _nodes(_EXAMPLE) if t]


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(_EXAMPLE_NODES), _json_values), min_size=1,
                max_size=3))
def test_damaged_documents_never_raise_anything_but_document_error(damage):
    data = copy.deepcopy(_EXAMPLE)
    for trail, value in damage:
        node = data
        try:
            for step in trail[:-1]:
                node = node[step]
            node[trail[-1]] = value
        except (KeyError, IndexError, TypeError):
            continue  # an earlier damage removed this place
    try:
        loads(json.dumps(data), "fuzz.json")
    except DocumentError as err:
        assert str(err).startswith("fuzz.json: ")
    for err in validate_all(data, "fuzz.json"):
        assert isinstance(err, DocumentError)
