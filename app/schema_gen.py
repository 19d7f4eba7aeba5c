"""Write ``app/schema.json``, the document's JSON Schema, from the one vocabulary.

``python -m app.schema_gen`` rewrites the file; ``python -m app.schema_gen --check``
exits with status 1 when the committed file is not what this module generates
(a test runs the same comparison). The names, defaults and limits come from
:mod:`spline.vocabulary`, :mod:`app.vocabulary` and :mod:`app.limits`, so the
schema cannot drift from the loader (:mod:`app.validation`), which stays the
authority: what a schema cannot say (bezier point counts, self-crossing
polygons, references between names, parent cycles, index ranges, weight sums)
is checked there only.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from app import vocabulary as scene
from app.limits import MAX_BONES, MAX_MAGNITUDE, MAX_POLYGON_POINTS
from app.validation import _V2_TOP_KEYS, INFLUENCES
from spline import vocabulary as curve

SCHEMA_PATH = Path(__file__).with_name("schema.json")

_REF = "#/$defs/"


def _plain(value: Any) -> Any:
    """JSON values as the schema writes them: integral floats as integers (24, not 24.0)."""
    if isinstance(value, float) and value.is_integer():
        return int(value)
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def _number(low: float = -MAX_MAGNITUDE, high: float = MAX_MAGNITUDE, *,
            exclusive_low: bool = False, default: Any = None) -> dict:
    """A number within [low, high] (every number of a document is within ±MAX_MAGNITUDE)."""
    out: dict[str, Any] = {"type": "number"}
    out["exclusiveMinimum" if exclusive_low else "minimum"] = _plain(low)
    out["maximum"] = _plain(high)
    if default is not None:
        out["default"] = _plain(default)
    return out


def _positive(default: Any = None) -> dict:
    return _number(0, exclusive_low=True, default=default)


def _ref(name: str, **extra: Any) -> dict:
    return {"$ref": _REF + name, **{k: _plain(v) for k, v in extra.items()}}


def _nullable(schema: dict, null_first: bool = True) -> dict:
    options = [{"type": "null"}, schema] if null_first else [schema, {"type": "null"}]
    return {"anyOf": options, "default": None}


def _array(items: dict, **extra: Any) -> dict:
    return {"type": "array", "items": items, **extra}


def _enum(names: tuple[str, ...], default: str | None = None) -> dict:
    out: dict[str, Any] = {"enum": list(names)}
    if default is not None:
        out["default"] = default
    return out


def _when_kind(kind: str, then: dict) -> dict:
    return {"if": {"properties": {"kind": {"const": kind}}, "required": ["kind"]}, "then": then}


# Property checks that are not plain numbers (as app.validation's _PROPERTY_CHECKS).
_PROPERTY_CHECKS = {
    "opacity": lambda default: _number(0, 1, default=default),
    "squash": _positive,
    "physics_mix": lambda default: _number(0, 1, default=default),
    "ik_mix": lambda default: _number(0, 1, default=default),
}


def _properties(defaults) -> dict:
    return {name: _PROPERTY_CHECKS.get(name, lambda d: _number(default=d))(default)
            for name, default in defaults.items()}


def _object() -> dict:
    properties = {
        "name": _ref("name"),
        "kind": _enum(scene.OBJECT_KINDS, "empty"),
        "parent": _nullable(_ref("name"), null_first=False),
        "color": _ref("color", default=scene.DEFAULT_COLOR),
        "z": _number(default=0.0),
        "anchor": _ref("vec2", default=scene.DEFAULT_ANCHOR),
        **_properties(scene.OBJECT_PROPERTIES),
        "auto_stretch": _number(0, default=0.0),
        "follow_path": _nullable({
            "type": "object", "required": ["path"], "additionalProperties": False,
            "properties": {"path": _ref("name"), "orient": {"type": "boolean", "default": False}},
        }),
        "physics": _nullable(_ref("physics")),
    }
    kinds = {
        "circle": {"properties": {"radius": _positive(scene.DEFAULT_RADIUS)}},
        "rectangle": {"properties": {"width": _positive(scene.DEFAULT_SIZE),
                                     "height": _positive(scene.DEFAULT_SIZE)}},
        "polygon": {"properties": {"points": _array(
            _ref("vec2"), minItems=3, maxItems=MAX_POLYGON_POINTS,
            description="A simple polygon (no two edges cross; the loader checks it) of at "
                        f"most {MAX_POLYGON_POINTS:,} points.")},
                    "required": ["points"]},
        "mesh": {"properties": {
            "vertices": _array(_ref("vec2"), minItems=3),
            "triangles": {"type": "array", "minItems": 1,
                          "items": _array(_ref("index"), minItems=3, maxItems=3)},
            "uvs": _nullable(_array(_ref("vec2"))),
            "texture": _nullable({"type": "string", "minLength": 1}),
            "skin": _nullable(_ref("skin")),
        }, "required": ["vertices", "triangles"]},
        "armature": {"properties": {"bones": _array(_ref("bone"), default=[],
                                                    maxItems=MAX_BONES)}},
    }
    missing = set(scene.OBJECT_KINDS) - {"empty"} - set(kinds)
    assert not missing, f"no schema for object kinds {missing}"
    return {"type": "object", "required": ["name"], "properties": properties,
            "allOf": [_when_kind(kind, then) for kind, then in kinds.items()],
            "unevaluatedProperties": False}


def _skin() -> dict:
    influences = INFLUENCES
    return {"type": "object", "required": ["armature", "joints", "weights"],
            "additionalProperties": False, "properties": {
                "armature": _ref("name"),
                "joints": _array(_array(_ref("index"), minItems=influences,
                                        maxItems=influences)),
                "weights": _array(_array(_number(0, 1), minItems=influences,
                                         maxItems=influences)),
            }}


def _bone() -> dict:
    return {"type": "object", "required": ["name"], "additionalProperties": False,
            "properties": {
                "name": _ref("name"),
                "parent": _nullable(_ref("name"), null_first=False),
                "head": _ref("vec2", default=(0.0, 0.0)),
                "length": _positive(scene.DEFAULT_BONE_LENGTH),
                "rest_rotation": _number(default=0.0),
                **_properties(scene.BONE_PROPERTIES),
                "ik": _nullable(_ref("ik")),
                "physics": _nullable(_ref("physics")),
            }}


def _physics() -> dict:
    d = scene.DEFAULT_PHYSICS
    checks = {"inertia": _number(0, 1, default=d["inertia"]),
              "strength": _number(0, default=d["strength"]),
              "damping": _number(0, 1, default=d["damping"]),
              "mass": _positive(d["mass"]),
              "gravity": _number(default=d["gravity"]),
              "wind": _number(default=d["wind"]),
              "step": _number(scene.MIN_PHYSICS_STEP, scene.MAX_PHYSICS_STEP,
                              default=d["step"])}
    assert list(checks) == list(d), "the physics fields are DEFAULT_PHYSICS'"
    return {"type": "object", "additionalProperties": False, "properties": checks}


def _target_ref() -> dict:
    return {"type": "object", "minProperties": 1, "maxProperties": 1,
            "additionalProperties": False,
            "properties": {kind: _ref("name") for kind in scene.TARGET_REF_KINDS}}


def _ik() -> dict:
    d = scene.DEFAULT_IK
    properties = {
        "target": _ref("target_ref"),
        "chain": {"type": "integer", "minimum": 1, "default": d["chain"],
                  "description": "Bones from this one up through its parents (the loader "
                                 "checks it against the ancestry)."},
        "bend": {"enum": list(scene.IK_BENDS), "default": d["bend"]},
        "pole": _nullable(_ref("target_ref")),
        "stretch": {"type": "boolean", "default": d["stretch"]},
    }
    assert list(properties)[1:] == list(d), "the IK fields are DEFAULT_IK's"
    return {"type": "object", "required": ["target"], "additionalProperties": False,
            "properties": properties}


def _onion() -> dict:
    d = scene.DEFAULT_ONION
    ghosts = {"type": "integer", "minimum": 0, "maximum": scene.MAX_ONION_GHOSTS}
    properties = {
        "before": {**ghosts, "default": d["before"]},
        "after": {**ghosts, "default": d["after"]},
        "step": {"type": "integer", "minimum": 1, "default": d["step"]},
        "mode": _enum(scene.ONION_MODES, d["mode"]),
        "before_color": _ref("color", default=d["before_color"]),
        "after_color": _ref("color", default=d["after_color"]),
        "opacity": _number(0, 1, default=d["opacity"]),
        "falloff": {"type": "boolean", "default": d["falloff"]},
    }
    assert list(properties) == list(d), "the onion fields are DEFAULT_ONION's"
    return {"type": "object", "additionalProperties": False, "properties": properties}


def _marker() -> dict:
    return {"type": "object", "required": ["name", "frame"], "additionalProperties": False,
            "properties": {"name": {"type": "string", "pattern": "\\S"},
                           "frame": _number()}}


def _sound() -> dict:
    return {"type": "object", "required": ["path"], "additionalProperties": False,
            "properties": {
                "path": {"type": "string", "minLength": 1,
                         "description": "Relative to the document's folder; absolute paths "
                                        "and paths leading outside it are refused (by the "
                                        "loader)."},
                "offset": {**_number(), "description": "The frame at which the sound's "
                                                       "first sample plays; default: "
                                                       "frame_start."},
                "volume": _number(0, 1, default=scene.DEFAULT_SOUND_VOLUME),
            }}


def _path() -> dict:
    bezier, hermite, catmull_rom = scene.PATH_KINDS
    is_bezier = {"anyOf": [{"properties": {"kind": {"const": bezier}}, "required": ["kind"]},
                           {"not": {"required": ["kind"]}}]}  # the default kind
    return {"type": "object", "required": ["name", "points"], "properties": {
        "name": _ref("name"),
        "kind": _enum(scene.PATH_KINDS, bezier),
        "points": _array(_ref("vec2"), minItems=2),
        "closed": {"type": "boolean", "default": False},
    }, "allOf": [
        {"if": is_bezier, "then": {"properties": {
            "points": {"minItems": 3},
            "joints": _array(_enum(scene.JOINT_TYPES))}}},
        _when_kind(hermite, {"properties": {"tangents": _array(_ref("vec2"))},
                             "required": ["tangents"]}),
        _when_kind(catmull_rom, {"properties": {
            "tension": _number(default=scene.DEFAULT_TENSION)}}),
    ], "unevaluatedProperties": False}


_NAME = "[^/]*[^/\\s][^/]*"  # a name: not blank, no "/"


def _track() -> dict:
    d = curve.TRACK_DEFAULTS
    mode = _enum(curve.CYCLE_MODES, curve.DEFAULT_CYCLE_MODE)
    return {"type": "object", "required": ["target", "keys"], "additionalProperties": False,
            "properties": {
                "target": {"type": "string", "pattern": f"^{_NAME}/({_NAME}/)?{_NAME}$",
                           "description": "OBJECT/PROPERTY or OBJECT/BONE/PROPERTY"},
                "extrapolation": _enum(curve.EXTRAPOLATIONS, d["extrapolation"]),
                "cycles": _nullable({"type": "object", "additionalProperties": False,
                                     "properties": {side: dict(mode)
                                                    for side in curve.CYCLE_SIDES}}),
                "auto_smoothing": _enum(curve.AUTO_SMOOTHING, d["auto_smoothing"]),
                "keys": _array(_ref("key"), minItems=1),
            }}


def _key() -> dict:
    d = curve.KEY_DEFAULTS
    properties: dict[str, Any] = {"frame": _number(), "value": _number()}
    for name in ("interpolation", "easing", "handle_left_type", "handle_right_type"):
        names = {"interpolation": curve.INTERPOLATIONS, "easing": curve.EASINGS}.get(
            name, curve.HANDLE_TYPES)
        properties[name] = _enum(names, d[name])
    for side in ("handle_left", "handle_right"):
        properties[side] = _nullable(_ref("vec2"))
    for name in curve.EASING_PARAMETERS:
        properties[name] = _number(default=d[name])
    properties["type"] = _enum(curve.KEY_TYPES, curve.DEFAULT_KEY_TYPE)
    assert list(properties)[2:] == [*d, "type"], "the key's fields are KEY_DEFAULTS', then type"
    # A stored (free / aligned) side needs its handle; derived sides are computed.
    needs_handle = [{"if": {"properties": {f"{side}_type": _enum(curve.STORED_HANDLE_TYPES)},
                            "required": [f"{side}_type"]},
                     "then": {"required": [side], "properties": {side: _ref("vec2")}}}
                    for side in ("handle_left", "handle_right")]
    return {"type": "object", "required": ["frame", "value"], "additionalProperties": False,
            "properties": properties, "allOf": needs_handle}


def schema() -> dict:
    """The document's JSON Schema (draft 2020-12), as a dict."""
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": f"https://inbetween.invalid/schema/document-{scene.VERSION}.json",
        "title": f"Inbetween document, version {scene.VERSION}",
        "description": "A 2-D keyframe-animation document (docs/format.md). The loader "
                       "app.document is the authority; checks a schema cannot express "
                       "(bezier point counts, self-crossing polygons, lone surrogates in "
                       "strings, references between names, parent cycles, index ranges, "
                       "weight sums, IK chains and cycles, sound paths, and the refusal of "
                       "version 2 fields in a version 1 file) are made there.",
        "type": "object",
        "required": ["format", "version"],
        "additionalProperties": False,
        "properties": {
            "format": {"const": scene.FORMAT},
            "version": {"enum": list(scene.READ_VERSIONS),
                        "description": f"Format version; newer files are refused, and "
                                       f"{scene.VERSION} is written."},
            "fps": _positive(scene.DEFAULT_FPS),
            "frame_start": _number(default=scene.DEFAULT_FRAME_START),
            "frame_end": {**_number(default=scene.DEFAULT_FRAME_END),
                          "description": "Inclusive; must be >= frame_start."},
            "background": _ref("color", default=scene.DEFAULT_BACKGROUND),
            "camera": {"type": "object", "additionalProperties": False, "properties": {
                "center": _ref("vec2", default=scene.DEFAULT_CAMERA_CENTER),
                "height": _positive(scene.DEFAULT_CAMERA_HEIGHT),
            }},
            "objects": _array(_ref("object"), default=[]),
            "paths": _array(_ref("path"), default=[]),
            "tracks": _array(_ref("track"), default=[]),
            "markers": _array(_ref("marker"), default=[]),
            "sound": _nullable(_ref("sound")),
            "onion": _ref("onion"),
        },
        # (the nested version 2 fields of a version 1 file are refused by the loader)
        "if": {"properties": {"version": {"const": 1}}},
        "then": {"properties": dict.fromkeys(_V2_TOP_KEYS, False)},
        "$defs": {
            "vec2": _array(_number(), minItems=2, maxItems=2),
            "color": _array(_number(0, 1), minItems=3, maxItems=3),
            "name": {"type": "string", "pattern": f"^{_NAME}$",
                     "description": "Non-empty, no '/'."},
            "index": {"type": "integer", "minimum": 0},
            "object": _object(),
            "skin": _skin(),
            "bone": _bone(),
            "path": _path(),
            "track": _track(),
            "key": _key(),
            "physics": _physics(),
            "target_ref": _target_ref(),
            "ik": _ik(),
            "marker": _marker(),
            "sound": _sound(),
            "onion": _onion(),
        },
    }


def schema_text() -> str:
    """The text of ``app/schema.json``: :func:`schema`, 2-space indent, final newline."""
    return json.dumps(schema(), indent=2) + "\n"


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    text = schema_text()
    if args == ["--check"]:
        current = SCHEMA_PATH.read_text(encoding="utf-8") if SCHEMA_PATH.exists() else ""
        if current != text:
            print(f"{SCHEMA_PATH} is stale: run python -m app.schema_gen", file=sys.stderr)
            return 1
        return 0
    if args:
        print("usage: python -m app.schema_gen [--check]", file=sys.stderr)
        return 2
    from app.atomic import atomic_write_text

    atomic_write_text(SCHEMA_PATH, text)
    print(f"wrote {SCHEMA_PATH}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
