"""Checking an Inbetween document: JSON values in, canonical checked values out.

This is the one boundary where user data is distrusted. :func:`check_document`
walks the parsed JSON once, converts every number to a finite float (or an int
where the format wants an index), fills in defaults, and returns a *canonical*
plain dict (fixed key order, every optional field present). Everything behind
it (the dataclasses in :mod:`app.document`, the engine, the renderer) trusts
its input.

Errors name the file, the JSON path and the reason, in one line::

    ball.json: tracks[3].keys[7].frame: must be a finite number

In strict mode the first problem raises :class:`DocumentError`; in collecting
mode (``inbetween validate``) problems are gathered field by field and the walk
goes on with the default in place of a bad optional field, or without the item
(object, key, track...) whose required field was bad.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from typing import Any

FORMAT = "inbetween"
VERSION = 1

# ---------------------------------------------------------------------------
# Vocabulary of the format (the single source of truth for names and defaults)
# ---------------------------------------------------------------------------

#: Animatable properties of every object, with their static defaults.
OBJECT_PROPERTIES: dict[str, float] = {
    "location.x": 0.0,
    "location.y": 0.0,
    "rotation": 0.0,
    "scale.x": 1.0,
    "scale.y": 1.0,
    "opacity": 1.0,
    "squash": 1.0,
    "path_offset": 0.0,
}
#: Animatable properties of every bone, with their static defaults.
BONE_PROPERTIES: dict[str, float] = {
    "location.x": 0.0,
    "location.y": 0.0,
    "rotation": 0.0,
    "scale.x": 1.0,
    "scale.y": 1.0,
}

OBJECT_KINDS = ("empty", "circle", "rectangle", "polygon", "mesh", "armature")
PATH_KINDS = ("bezier", "hermite", "catmull_rom")
JOINT_TYPES = ("corner", "aligned", "smooth")
INTERPOLATIONS = (
    "constant", "linear", "bezier", "sine", "quad", "cubic", "quart", "quint",
    "expo", "circ", "back", "bounce", "elastic",
)
EASINGS = ("auto", "ease_in", "ease_out", "ease_in_out")
HANDLE_TYPES = ("free", "aligned", "vector", "auto", "auto_clamped")
#: Handle types whose positions are computed from the keys (given positions are ignored).
DERIVED_HANDLE_TYPES = ("vector", "auto", "auto_clamped")
EXTRAPOLATIONS = ("constant", "linear")
CYCLE_MODES = ("none", "repeat", "repeat_offset", "mirror")
AUTO_SMOOTHING = ("none", "cont_accel")

DEFAULT_BACKGROUND = (0.12, 0.12, 0.14)
DEFAULT_COLOR = (0.8, 0.8, 0.8)
DEFAULT_CAMERA_HEIGHT = 10.0
DEFAULT_FPS = 24.0
DEFAULT_FRAME_START = 1.0
DEFAULT_FRAME_END = 48.0
DEFAULT_RADIUS = 0.5
DEFAULT_SIZE = 1.0
DEFAULT_BONE_LENGTH = 1.0
DEFAULT_TENSION = 0.5

#: Blender's defaults for a key inserted from the UI (see the f-curve reference).
KEY_DEFAULTS: dict[str, Any] = {
    "interpolation": "bezier",
    "easing": "auto",
    "handle_left_type": "auto_clamped",
    "handle_right_type": "auto_clamped",
    "handle_left": None,
    "handle_right": None,
    "back": 1.70158,
    "amplitude": 0.8,
    "period": 4.1,
}
TRACK_DEFAULTS: dict[str, Any] = {
    "extrapolation": "constant",
    "cycles": None,
    "auto_smoothing": "none",
}
#: A cycles dict's missing side takes Blender's Cycles-modifier default.
DEFAULT_CYCLE_MODE = "repeat"

#: Skin weights of a vertex must sum to 1 within this (float32 exporters round).
WEIGHT_SUM_TOLERANCE = 1e-3
#: Joint influences per skinned vertex (as glTF's JOINTS_0 / WEIGHTS_0).
INFLUENCES = 4

_TOP_KEYS = (
    "format", "version", "fps", "frame_start", "frame_end", "background",
    "camera", "objects", "paths", "tracks",
)
_COMMON_OBJECT_KEYS = (
    "name", "kind", "parent", "color", "z", *OBJECT_PROPERTIES,
    "auto_stretch", "follow_path",
)
_KIND_KEYS: dict[str, tuple[str, ...]] = {
    "empty": (),
    "circle": ("radius",),
    "rectangle": ("width", "height"),
    "polygon": ("points",),
    "mesh": ("vertices", "triangles", "uvs", "texture", "skin"),
    "armature": ("bones",),
}
_BONE_KEYS = ("name", "parent", "head", "length", "rest_rotation", *BONE_PROPERTIES)
_PATH_KEYS: dict[str, tuple[str, ...]] = {
    "bezier": ("name", "kind", "points", "joints", "closed"),
    "hermite": ("name", "kind", "points", "tangents", "closed"),
    "catmull_rom": ("name", "kind", "points", "tension", "closed"),
}
_TRACK_KEYS = ("target", "extrapolation", "cycles", "auto_smoothing", "keys")
_KEY_KEYS = ("frame", "value", *KEY_DEFAULTS)


# ---------------------------------------------------------------------------
# Errors
# ---------------------------------------------------------------------------


class DocumentError(ValueError):
    """A document that cannot be read, with the file, JSON path and reason.

    ``str(error)`` is the one-line message ``"SOURCE: PATH: REASON"`` (the path
    is left out for problems of the whole file, such as a JSON syntax error).
    """

    def __init__(self, source: str, path: str, reason: str):
        self.source = source
        self.path = path
        self.reason = reason
        parts = [p for p in (source, path, reason) if p]
        super().__init__(": ".join(parts))


class _Bad(Exception):
    """A value failed a check (internal: turned into a DocumentError)."""

    def __init__(self, path: str, reason: str):
        super().__init__(path, reason)
        self.path = path
        self.reason = reason


class _SkipItem(Exception):
    """Collecting mode: the enclosing item cannot be built; leave it out."""


_REQUIRED = object()


def _json_type(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "boolean"
    if isinstance(value, (int, float)):
        return "number"
    if isinstance(value, str):
        return "string"
    if isinstance(value, list):
        return "array"
    if isinstance(value, dict):
        return "object"
    return type(value).__name__


def _join(path: str, key: str | int) -> str:
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else key


# ---------------------------------------------------------------------------
# Value converters: (value, path) -> checked value, or raise _Bad
# ---------------------------------------------------------------------------


def _number(value: Any, path: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _Bad(path, f"must be a finite number (got {_json_type(value)})")
    try:
        result = float(value)
    except OverflowError:  # a huge JSON integer
        raise _Bad(path, "must be a finite number") from None
    if not math.isfinite(result):
        raise _Bad(path, "must be a finite number")
    return result


def _positive(value: Any, path: str) -> float:
    result = _number(value, path)
    if result <= 0:
        raise _Bad(path, f"must be > 0 (got {result!r})")
    return result


def _non_negative(value: Any, path: str) -> float:
    result = _number(value, path)
    if result < 0:
        raise _Bad(path, f"must be >= 0 (got {result!r})")
    return result


def _unit(value: Any, path: str) -> float:
    result = _number(value, path)
    if not 0.0 <= result <= 1.0:
        raise _Bad(path, f"must be between 0 and 1 (got {result!r})")
    return result


def _index(value: Any, path: str) -> int:
    # 3.0 is accepted as 3: writers that keep numbers as doubles (JavaScript,
    # numpy) cannot tell them apart, and JSON Schema counts 3.0 as an integer.
    if isinstance(value, float) and value.is_integer():
        value = int(value)
    if isinstance(value, bool) or not isinstance(value, int):
        raise _Bad(path, f"must be a non-negative integer (got {_json_type(value)})")
    if value < 0:
        raise _Bad(path, f"must be a non-negative integer (got {value})")
    return value


def _boolean(value: Any, path: str) -> bool:
    if not isinstance(value, bool):
        raise _Bad(path, f"must be true or false (got {_json_type(value)})")
    return value


def _string(value: Any, path: str) -> str:
    if not isinstance(value, str):
        raise _Bad(path, f"must be a string (got {_json_type(value)})")
    return value


def _name(value: Any, path: str) -> str:
    text = _string(value, path)
    if not text.strip():
        raise _Bad(path, "must be a non-empty name")
    if "/" in text:
        raise _Bad(path, f"must not contain '/' (got {text!r})")
    return text


def _optional(convert: Callable[[Any, str], Any]) -> Callable[[Any, str], Any]:
    def convert_or_none(value: Any, path: str) -> Any:
        return None if value is None else convert(value, path)

    return convert_or_none


def _enum(allowed: tuple[str, ...]) -> Callable[[Any, str], str]:
    def convert(value: Any, path: str) -> str:
        if not isinstance(value, str):
            raise _Bad(path, f"must be a string, one of {', '.join(allowed)} "
                             f"(got {_json_type(value)})")
        if value not in allowed:
            raise _Bad(path, f"must be one of {', '.join(allowed)} (got {value!r})")
        return value

    return convert


def _array(value: Any, path: str, min_items: int = 0) -> list:
    if not isinstance(value, list):
        raise _Bad(path, f"must be an array (got {_json_type(value)})")
    if len(value) < min_items:
        raise _Bad(path, f"must have at least {min_items} item{'s' * (min_items != 1)} "
                         f"(got {len(value)})")
    return value


def _fixed(convert: Callable[[Any, str], Any], size: int, what: str):
    def convert_fixed(value: Any, path: str) -> list:
        items = _array(value, path)
        if len(items) != size:
            raise _Bad(path, f"must be {what} (an array of {size} numbers, got {len(items)} items)")
        return [convert(item, _join(path, i)) for i, item in enumerate(items)]

    return convert_fixed


_vec2 = _fixed(_number, 2, "[x, y]")
_color = _fixed(_unit, 3, "[r, g, b]")


def _list_of(convert: Callable[[Any, str], Any], min_items: int = 0):
    def convert_list(value: Any, path: str) -> list:
        items = _array(value, path, min_items)
        return [convert(item, _join(path, i)) for i, item in enumerate(items)]

    return convert_list


# ---------------------------------------------------------------------------
# The walk
# ---------------------------------------------------------------------------


class _Checker:
    """One pass over a parsed document; strict (raise) or collecting."""

    def __init__(self, source: str, collect: bool):
        self.source = source
        self.collect = collect
        self.errors: list[DocumentError] = []
        # JSON path of each checked item (skipped bad items shift list indices)
        self.where: dict[int, str] = {}

    # -- reporting ---------------------------------------------------------

    def report(self, path: str, reason: str) -> None:
        error = DocumentError(self.source, path, reason)
        if not self.collect:
            raise error
        self.errors.append(error)

    def field(self, obj: dict, key: str, path: str, convert, default: Any = _REQUIRED) -> Any:
        """Read ``obj[key]`` through ``convert``; missing optional fields give ``default``."""
        where = _join(path, key)
        if key not in obj:
            if default is _REQUIRED:
                self.report(where, "is required")
                raise _SkipItem
            return default
        try:
            return convert(obj[key], where)
        except _Bad as bad:
            self.report(bad.path, bad.reason)
            if default is _REQUIRED:
                raise _SkipItem from None
            return default

    def mapping(self, value: Any, path: str, allowed: tuple[str, ...], what: str) -> dict:
        """Check that ``value`` is an object holding only ``allowed`` keys."""
        if not isinstance(value, dict):
            self.report(path, f"must be an object (got {_json_type(value)})")
            raise _SkipItem
        for key in value:
            if key not in allowed:
                self.report(_join(path, key), f"unknown field of {what} "
                                              f"(allowed: {', '.join(allowed)})")
        return value

    def items(self, obj: dict, key: str, path: str, check_item) -> list:
        """Check every element of the optional array ``obj[key]``, skipping bad ones."""
        where = _join(path, key)
        value = obj.get(key, [])
        if not isinstance(value, list):
            self.report(where, f"must be an array (got {_json_type(value)})")
            return []
        result = []
        for i, item in enumerate(value):
            try:
                checked = check_item(item, _join(where, i))
            except _SkipItem:
                continue
            self.where[id(checked)] = _join(where, i)
            result.append(checked)
        return result

    # -- document ------------------------------------------------------------

    def document(self, data: Any) -> dict:
        if not isinstance(data, dict):
            self.report("", f"must be a JSON object (got {_json_type(data)})")
            raise _SkipItem
        fmt = data.get("format")
        if fmt != FORMAT:
            if "format" not in data:
                self.report("format", f'is required (must be "{FORMAT}")')
            else:
                self.report("format", f'must be "{FORMAT}" (got {fmt!r}): '
                                      "this is not an Inbetween document")
            raise _SkipItem
        version = data.get("version")
        if "version" not in data:
            self.report("version", "is required")
            raise _SkipItem
        if isinstance(version, bool) or not isinstance(version, int):
            self.report("version", f"must be an integer (got {_json_type(version)})")
            raise _SkipItem
        if version > VERSION:
            self.report("", f"was written by a newer Inbetween (version {version}); "
                            f"this one reads version {VERSION}")
            raise _SkipItem
        if version < 1:
            self.report("version", f"must be {VERSION} (got {version})")
            raise _SkipItem
        self.mapping(data, "", _TOP_KEYS, "the document")

        out: dict[str, Any] = {"format": FORMAT, "version": VERSION}
        out["fps"] = self.field(data, "fps", "", _positive, DEFAULT_FPS)
        start = self.field(data, "frame_start", "", _number, DEFAULT_FRAME_START)
        end = self.field(data, "frame_end", "", _number, max(DEFAULT_FRAME_END, start))
        if end < start:
            self.report("frame_end", f"must be >= frame_start ({start!r}), got {end!r}")
            end = start
        out["frame_start"], out["frame_end"] = start, end
        out["background"] = self.field(data, "background", "", _color, list(DEFAULT_BACKGROUND))
        out["camera"] = self.camera(data)
        out["objects"] = self.items(data, "objects", "", self.object)
        out["paths"] = self.items(data, "paths", "", self.path)
        out["tracks"] = self.items(data, "tracks", "", self.track)
        self.cross_check(out)
        return out

    def camera(self, data: dict) -> dict:
        default = {"center": [0.0, 0.0], "height": DEFAULT_CAMERA_HEIGHT}
        if "camera" not in data:
            return default
        try:
            cam = self.mapping(data["camera"], "camera", ("center", "height"), "the camera")
        except _SkipItem:
            return default
        return {
            "center": self.field(cam, "center", "camera", _vec2, [0.0, 0.0]),
            "height": self.field(cam, "height", "camera", _positive, DEFAULT_CAMERA_HEIGHT),
        }

    # -- objects ---------------------------------------------------------------

    def object(self, value: Any, path: str) -> dict:
        if not isinstance(value, dict):
            self.report(path, f"must be an object (got {_json_type(value)})")
            raise _SkipItem
        name = self.field(value, "name", path, _name)
        # A bad kind leaves the object out (its other fields cannot be judged).
        kind = self.field(value, "kind", path, _enum(OBJECT_KINDS)) if "kind" in value else "empty"
        allowed = _COMMON_OBJECT_KEYS + _KIND_KEYS[kind]
        self.mapping(value, path, allowed, f"a {kind} object")

        out: dict[str, Any] = {"name": name, "kind": kind}
        out["parent"] = self.field(value, "parent", path, _optional(_name), None)
        out["color"] = self.field(value, "color", path, _color, list(DEFAULT_COLOR))
        out["z"] = self.field(value, "z", path, _number, 0.0)
        checks = {"opacity": _unit, "squash": _positive}
        for prop, default in OBJECT_PROPERTIES.items():
            out[prop] = self.field(value, prop, path, checks.get(prop, _number), default)
        out["auto_stretch"] = self.field(value, "auto_stretch", path, _non_negative, 0.0)
        out["follow_path"] = self.field(value, "follow_path", path, self.follow_path, None)
        getattr(self, f"kind_{kind}")(value, path, out)
        return out

    def follow_path(self, value: Any, path: str) -> dict | None:
        if value is None:
            return None
        try:
            self.mapping(value, path, ("path", "orient"), "follow_path")
            return {
                "path": self.field(value, "path", path, _name),
                "orient": self.field(value, "orient", path, _boolean, False),
            }
        except _SkipItem:
            return None

    def kind_empty(self, value: dict, path: str, out: dict) -> None:
        pass

    def kind_circle(self, value: dict, path: str, out: dict) -> None:
        out["radius"] = self.field(value, "radius", path, _positive, DEFAULT_RADIUS)

    def kind_rectangle(self, value: dict, path: str, out: dict) -> None:
        out["width"] = self.field(value, "width", path, _positive, DEFAULT_SIZE)
        out["height"] = self.field(value, "height", path, _positive, DEFAULT_SIZE)

    def kind_polygon(self, value: dict, path: str, out: dict) -> None:
        points = self.field(value, "points", path, _list_of(_vec2, 3))
        where = _join(path, "points")
        problem = _polygon_problem(points)
        if problem:
            self.report(where, problem)
        out["points"] = points

    def kind_mesh(self, value: dict, path: str, out: dict) -> None:
        vertices = self.field(value, "vertices", path, _list_of(_vec2, 3))
        triangles = self.field(value, "triangles", path, _list_of(_triangle, 1))
        n = len(vertices)
        for i, tri in enumerate(triangles):
            for j, vertex in enumerate(tri):
                if vertex >= n:
                    self.report(f"{path}.triangles[{i}][{j}]",
                                f"vertex index {vertex} out of range (the mesh has {n} vertices)")
        uvs = self.field(value, "uvs", path, _optional(_list_of(_vec2)), None)
        if uvs is not None and len(uvs) != n:
            self.report(f"{path}.uvs", f"must have one [u, v] per vertex ({n}), got {len(uvs)}")
        out["vertices"], out["triangles"], out["uvs"] = vertices, triangles, uvs
        out["texture"] = self.field(value, "texture", path, _optional(_name_or_file), None)
        out["skin"] = self.field(value, "skin", path, self.skin(n), None)

    def skin(self, n_vertices: int):
        def convert(value: Any, path: str) -> dict | None:
            if value is None:
                return None
            try:
                self.mapping(value, path, ("armature", "joints", "weights"), "a skin")
                out = {
                    "armature": self.field(value, "armature", path, _name),
                    "joints": self.field(value, "joints", path,
                                         _list_of(_fixed(_index, INFLUENCES, "[b0, b1, b2, b3]"))),
                    "weights": self.field(value, "weights", path,
                                          _list_of(_fixed(_unit, INFLUENCES, "[w0, w1, w2, w3]"))),
                }
            except _SkipItem:
                return None
            for key in ("joints", "weights"):
                if len(out[key]) != n_vertices:
                    self.report(f"{path}.{key}", f"must have one row per vertex ({n_vertices}), "
                                                 f"got {len(out[key])}")
            for i, row in enumerate(out["weights"]):
                total = math.fsum(row)
                if abs(total - 1.0) > WEIGHT_SUM_TOLERANCE:
                    self.report(f"{path}.weights[{i}]", f"must sum to 1 (got {total!r})")
            return out

        return convert

    def kind_armature(self, value: dict, path: str, out: dict) -> None:
        bones = self.items(value, "bones", path, self.bone)
        where = _join(path, "bones")
        seen: set[str] = set()
        for i, bone in enumerate(bones):
            if bone["name"] in seen:
                self.report(f"{where}[{i}].name", f"duplicate bone name {bone['name']!r}")
            parent = bone["parent"]
            if parent is not None and parent not in seen:
                reason = ("is the bone itself" if parent == bone["name"] else
                          "must name a bone listed before this one (bones are in "
                          "parent-before-child order)" if any(b["name"] == parent for b in bones)
                          else "names no bone of this armature")
                self.report(f"{where}[{i}].parent", f"{reason} ({parent!r})")
            seen.add(bone["name"])
        out["bones"] = bones

    def bone(self, value: Any, path: str) -> dict:
        if not isinstance(value, dict):
            self.report(path, f"must be an object (got {_json_type(value)})")
            raise _SkipItem
        self.mapping(value, path, _BONE_KEYS, "a bone")
        out = {
            "name": self.field(value, "name", path, _name),
            "parent": self.field(value, "parent", path, _optional(_name), None),
            "head": self.field(value, "head", path, _vec2, [0.0, 0.0]),
            "length": self.field(value, "length", path, _positive, DEFAULT_BONE_LENGTH),
            "rest_rotation": self.field(value, "rest_rotation", path, _number, 0.0),
        }
        for prop, default in BONE_PROPERTIES.items():
            out[prop] = self.field(value, prop, path, _number, default)
        return out

    # -- paths -------------------------------------------------------------------

    def path(self, value: Any, path: str) -> dict:
        if not isinstance(value, dict):
            self.report(path, f"must be an object (got {_json_type(value)})")
            raise _SkipItem
        name = self.field(value, "name", path, _name)
        kind = self.field(value, "kind", path, _enum(PATH_KINDS)) if "kind" in value else "bezier"
        self.mapping(value, path, _PATH_KEYS[kind], f"a {kind} path")
        out: dict[str, Any] = {"name": name, "kind": kind}
        points = self.field(value, "points", path, _list_of(_vec2, 2))
        closed = self.field(value, "closed", path, _boolean, False)
        out["points"] = points
        if kind == "bezier":
            if closed and len(points) % 3:
                self.report(f"{path}.points", "a closed bezier path needs 3n control points "
                                              f"(3, 6, 9, ...), got {len(points)}")
                raise _SkipItem
            if not closed and (len(points) < 4 or (len(points) - 1) % 3):
                self.report(f"{path}.points", "an open bezier path needs 3n+1 control points "
                                              f"(4, 7, 10, ...), got {len(points)}")
                raise _SkipItem
            n_joints = bezier_joint_count(len(points), closed)
            joints = self.field(value, "joints", path, _list_of(_enum(JOINT_TYPES)),
                                ["smooth"] * n_joints)
            if len(joints) != n_joints:
                self.report(f"{path}.joints", f"must have one entry per joint ({n_joints} for "
                                              f"{len(points)} points, closed={closed}), "
                                              f"got {len(joints)}")
                joints = ["smooth"] * n_joints
            out["joints"] = joints
        elif kind == "hermite":
            tangents = self.field(value, "tangents", path, _list_of(_vec2))
            if len(tangents) != len(points):
                self.report(f"{path}.tangents", f"must have one tangent per point "
                                                f"({len(points)}), got {len(tangents)}")
            out["tangents"] = tangents
        else:
            out["tension"] = self.field(value, "tension", path, _number, DEFAULT_TENSION)
        out["closed"] = closed
        return out

    # -- tracks and keys ---------------------------------------------------------

    def track(self, value: Any, path: str) -> dict:
        if not isinstance(value, dict):
            self.report(path, f"must be an object (got {_json_type(value)})")
            raise _SkipItem
        self.mapping(value, path, _TRACK_KEYS, "a track")
        target = self.field(value, "target", path, _target)
        out: dict[str, Any] = {"target": target}
        out["extrapolation"] = self.field(value, "extrapolation", path, _enum(EXTRAPOLATIONS),
                                          TRACK_DEFAULTS["extrapolation"])
        out["cycles"] = self.field(value, "cycles", path, self.cycles, None)
        out["auto_smoothing"] = self.field(value, "auto_smoothing", path,
                                           _enum(AUTO_SMOOTHING),
                                           TRACK_DEFAULTS["auto_smoothing"])
        where = _join(path, "keys")
        if "keys" not in value:
            self.report(where, "is required (a track has at least 1 key)")
            raise _SkipItem
        if not isinstance(value["keys"], list) or not value["keys"]:
            self.report(where, "must be an array of at least 1 key")
            raise _SkipItem
        keys = self.items(value, "keys", path, self.key)
        if not keys:
            raise _SkipItem
        out["keys"] = keys
        return out

    def cycles(self, value: Any, path: str) -> dict | None:
        if value is None:
            return None
        try:
            self.mapping(value, path, ("before", "after"), "cycles")
        except _SkipItem:
            return None
        mode = _enum(CYCLE_MODES)
        return {
            "before": self.field(value, "before", path, mode, DEFAULT_CYCLE_MODE),
            "after": self.field(value, "after", path, mode, DEFAULT_CYCLE_MODE),
        }

    def key(self, value: Any, path: str) -> dict:
        if not isinstance(value, dict):
            self.report(path, f"must be an object (got {_json_type(value)})")
            raise _SkipItem
        self.mapping(value, path, _KEY_KEYS, "a key")
        out: dict[str, Any] = {
            "frame": self.field(value, "frame", path, _number),
            "value": self.field(value, "value", path, _number),
        }
        d = KEY_DEFAULTS
        out["interpolation"] = self.field(value, "interpolation", path, _enum(INTERPOLATIONS),
                                          d["interpolation"])
        out["easing"] = self.field(value, "easing", path, _enum(EASINGS), d["easing"])
        for side in ("left", "right"):
            out[f"handle_{side}_type"] = self.field(value, f"handle_{side}_type", path,
                                                    _enum(HANDLE_TYPES),
                                                    d[f"handle_{side}_type"])
        for side in ("left", "right"):
            handle = self.field(value, f"handle_{side}", path, _optional(_vec2), None)
            kind = out[f"handle_{side}_type"]
            if handle is None and kind not in DERIVED_HANDLE_TYPES:
                self.report(_join(path, f"handle_{side}"),
                            f"is required when handle_{side}_type is {kind!r} "
                            "(an absolute [frame, value] point)")
            # Derived data is not kept: these handles are recomputed from the keys.
            out[f"handle_{side}"] = None if kind in DERIVED_HANDLE_TYPES else handle
        for param in ("back", "amplitude", "period"):
            out[param] = self.field(value, param, path, _number, d[param])
        return out

    # -- references between parts ------------------------------------------------

    def cross_check(self, out: dict) -> None:
        objects = out["objects"]
        by_name: dict[str, dict] = {}
        for obj in objects:
            if obj["name"] in by_name:
                self.report(f"{self.where[id(obj)]}.name",
                            f"duplicate object name {obj['name']!r}")
            else:
                by_name[obj["name"]] = obj
        path_names: set[str] = set()
        for path_dict in out["paths"]:
            if path_dict["name"] in path_names:
                self.report(f"{self.where[id(path_dict)]}.name",
                            f"duplicate path name {path_dict['name']!r}")
            path_names.add(path_dict["name"])

        for obj in objects:
            where = self.where[id(obj)]
            parent = obj["parent"]
            if parent is not None and parent not in by_name:
                self.report(f"{where}.parent", f"names no object ({parent!r})")
            follow = obj["follow_path"]
            if follow is not None and follow["path"] not in path_names:
                self.report(f"{where}.follow_path.path", f"names no path ({follow['path']!r})"
                                                         + _known(sorted(path_names)))
            skin = obj.get("skin")
            if skin is not None:
                self.check_skin(skin, f"{where}.skin", by_name)
        self.check_parent_cycles(objects, by_name)

        seen_targets: dict[str, str] = {}
        for track in out["tracks"]:
            where = f"{self.where[id(track)]}.target"
            reason = target_problem(track["target"], by_name)
            if reason:
                self.report(where, reason)
            if track["target"] in seen_targets:
                self.report(where, f"duplicate track for {track['target']!r} "
                                   f"(also {seen_targets[track['target']]})")
            else:
                seen_targets[track["target"]] = self.where[id(track)]

    def check_skin(self, skin: dict, where: str, by_name: dict[str, dict]) -> None:
        armature = by_name.get(skin["armature"])
        if armature is None or armature["kind"] != "armature":
            what = "names no object" if armature is None else "must name an armature object"
            self.report(f"{where}.armature", f"{what} ({skin['armature']!r})")
            return
        n_bones = len(armature["bones"])
        for i, row in enumerate(skin["joints"]):
            for j, bone in enumerate(row):
                if bone >= n_bones:
                    self.report(f"{where}.joints[{i}][{j}]",
                                f"bone index {bone} out of range (armature "
                                f"{armature['name']!r} has {n_bones} bones)")

    def check_parent_cycles(self, objects: list[dict], by_name: dict[str, dict]) -> None:
        reported: set[str] = set()
        for obj in objects:
            chain = [obj["name"]]
            current = obj
            while current["parent"] in by_name:
                current = by_name[current["parent"]]
                if current["name"] in chain:
                    cycle = chain[chain.index(current["name"]):] + [current["name"]]
                    if not reported.intersection(cycle):
                        where = f"{self.where[id(by_name[cycle[0]])]}.parent"
                        self.report(where, "parent cycle: " + " -> ".join(cycle))
                        reported.update(cycle)
                    break
                chain.append(current["name"])


def _triangle(value: Any, path: str) -> list[int]:
    items = _array(value, path)
    if len(items) != 3:
        raise _Bad(path, f"must be a triangle [i, j, k] of vertex indices, got {len(items)} items")
    return [_index(item, _join(path, i)) for i, item in enumerate(items)]


def _name_or_file(value: Any, path: str) -> str:
    text = _string(value, path)
    if not text.strip():
        raise _Bad(path, "must be a non-empty file name")
    return text


def _target(value: Any, path: str) -> str:
    text = _string(value, path)
    try:
        parse_target(text)
    except ValueError as err:
        raise _Bad(path, str(err)) from None
    return text


def _known(names: list[str], limit: int = 8) -> str:
    if not names:
        return ""
    shown = ", ".join(names[:limit]) + (", ..." if len(names) > limit else "")
    return f"; known: {shown}"



def _polygon_problem(points: list[list[float]]) -> str | None:
    """Why ``points`` is not a simple polygon with area, or None."""
    n = len(points)
    area = 0.5 * math.fsum(points[i][0] * points[(i + 1) % n][1] -
                           points[(i + 1) % n][0] * points[i][1] for i in range(n))
    if abs(area) < 1e-12:
        return "the polygon has no area (points are collinear or coincide)"
    if n <= 256:  # the O(n^2) edge test is cheap for hand-made polygons only
        for i in range(n):
            a, b = points[i], points[(i + 1) % n]
            for j in range(i + 2, n):
                if i == 0 and j == n - 1:
                    continue  # adjacent through the closing edge
                c, d = points[j], points[(j + 1) % n]
                if _segments_cross(a, b, c, d):
                    return f"the polygon crosses itself (edges {i} and {j})"
    return None


def _segments_cross(a, b, c, d) -> bool:
    def orient(p, q, r) -> float:
        return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])

    d1, d2 = orient(c, d, a), orient(c, d, b)
    d3, d4 = orient(a, b, c), orient(a, b, d)
    return ((d1 > 0) != (d2 > 0) and d1 * d2 != 0) and ((d3 > 0) != (d4 > 0) and d3 * d4 != 0)


# ---------------------------------------------------------------------------
# Targets
# ---------------------------------------------------------------------------


def parse_target(target: str) -> tuple[str, str | None, str]:
    """Split a track target into ``(object, bone or None, property)``.

    ``"ball/location.x"`` → ``("ball", None, "location.x")``;
    ``"lamp/neck/rotation"`` → ``("lamp", "neck", "rotation")``. Raises
    ``ValueError`` for a string of the wrong shape (it does not look the names up).
    """
    parts = target.split("/")
    if len(parts) not in (2, 3) or not all(part.strip() for part in parts):
        raise ValueError(f"must be 'OBJECT/PROPERTY' or 'OBJECT/BONE/PROPERTY' (got {target!r})")
    if len(parts) == 2:
        return parts[0], None, parts[1]
    return parts[0], parts[1], parts[2]


def target_problem(target: str, objects: dict[str, dict]) -> str | None:
    """Why ``target`` names nothing animatable among ``objects`` (name → checked dict)."""
    obj_name, bone_name, prop = parse_target(target)
    obj = objects.get(obj_name)
    if obj is None:
        return f"names no object ({obj_name!r})" + _known(sorted(objects))
    if bone_name is None:
        if prop not in OBJECT_PROPERTIES:
            return (f"{prop!r} is not an animatable object property "
                    f"(one of {', '.join(OBJECT_PROPERTIES)})")
        return None
    if obj["kind"] != "armature":
        return f"{obj_name!r} is a {obj['kind']} object, not an armature, so it has no bones"
    bones = [bone["name"] for bone in obj.get("bones", [])]
    if bone_name not in bones:
        return f"armature {obj_name!r} has no bone {bone_name!r}" + _known(bones)
    if prop not in BONE_PROPERTIES:
        return (f"{prop!r} is not an animatable bone property "
                f"(one of {', '.join(BONE_PROPERTIES)})")
    return None


def bezier_joint_count(n_points: int, closed: bool) -> int:
    """Joints of a bezier path with ``n_points`` control points.

    Open (3n+1 points): the n−1 interior anchors. Closed (3n points, the last
    two being the handles of the segment back to point 0): n, the last one at
    point 0.
    """
    return n_points // 3 if closed else (n_points - 1) // 3 - 1


# ---------------------------------------------------------------------------
# Public entry points
# ---------------------------------------------------------------------------


def parse_json(text: str, source: str) -> Any:
    """Parse JSON text strictly: no NaN/Infinity literals, no duplicate keys."""

    def no_constants(name: str) -> Any:
        raise _Bad("", f"{name} is not allowed (numbers must be finite)")

    def no_duplicates(pairs: list[tuple[str, Any]]) -> dict:
        result: dict[str, Any] = {}
        for key, value in pairs:
            if key in result:
                raise _Bad("", f"duplicate key {key!r} in a JSON object")
            result[key] = value
        return result

    try:
        return json.loads(text, parse_constant=no_constants, object_pairs_hook=no_duplicates)
    except json.JSONDecodeError as err:
        raise DocumentError(source, "", f"invalid JSON at line {err.lineno}, column {err.colno}: "
                                        f"{err.msg}") from None
    except _Bad as bad:
        raise DocumentError(source, "", f"invalid JSON: {bad.reason}") from None
    except RecursionError:
        raise DocumentError(source, "", "invalid JSON: nested too deeply") from None


def check_document(data: Any, source: str = "<document>") -> dict:
    """Check a parsed document; return its canonical dict or raise :class:`DocumentError`."""
    try:
        return _Checker(source, collect=False).document(data)
    except _SkipItem:  # pragma: no cover - strict mode raises before skipping
        raise DocumentError(source, "", "invalid document") from None


def validate_all(data: Any, source: str = "<document>") -> list[DocumentError]:
    """Every problem found in a parsed document (empty when it is valid)."""
    checker = _Checker(source, collect=True)
    try:
        checker.document(data)
    except _SkipItem:
        pass
    return checker.errors


def check_track(data: Any, source: str = "<track>") -> dict:
    """Check one track dict on its own (target syntax only, not whether it exists)."""
    try:
        return _Checker(source, collect=False).track(data, "")
    except _SkipItem:  # pragma: no cover
        raise DocumentError(source, "", "invalid track") from None
