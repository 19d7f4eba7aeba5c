"""Checking an Inbetween document: JSON values in, canonical checked values out.

:func:`parse_json` refuses what Python's parser would choke on or take long
over (integer literals longer than :data:`app.limits.MAX_INT_DIGITS`, nesting
deeper than :data:`app.limits.MAX_JSON_DEPTH`). :func:`check_document` walks
the parsed JSON once, converts every number to a float of magnitude at most
:data:`app.limits.MAX_MAGNITUDE` (or an int where the format wants an
index), refuses strings that cannot be written back as UTF-8, fills in
defaults, and returns a *canonical* plain dict (fixed key order, every
optional field present). The dataclasses in :mod:`app.document` take that dict
as it is; the engine (:mod:`spline`) is also used without a document, so it
keeps its own checks, and :mod:`app.document` reports anything it still
refuses (a path whose length overflows, a handle the recalculation pushes out
of range) with the JSON path too.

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
import re
from collections.abc import Callable
from typing import Any

from app.limits import (
    MAX_BONES,
    MAX_INT_DIGITS,
    MAX_JSON_DEPTH,
    MAX_MAGNITUDE,
    MAX_POLYGON_POINTS,
)
from app.strict_json import (
    JsonRefused,
    has_digit_run,
    nesting_depth,
    refuse_constant,
    unique_keys,
)

# The vocabulary of the format is defined once, in spline.vocabulary (curve
# terms) and app.vocabulary (scene terms); it is imported here, and these names
# stay importable from this module.
from app.vocabulary import (
    BONE_PROPERTIES,
    DEFAULT_ANCHOR,
    DEFAULT_BACKGROUND,
    DEFAULT_BONE_LENGTH,
    DEFAULT_CAMERA_CENTER,
    DEFAULT_CAMERA_HEIGHT,
    DEFAULT_COLOR,
    DEFAULT_FPS,
    DEFAULT_FRAME_END,
    DEFAULT_FRAME_START,
    DEFAULT_IK,
    DEFAULT_ONION,
    DEFAULT_PHYSICS,
    DEFAULT_RADIUS,
    DEFAULT_SIZE,
    DEFAULT_SOUND_VOLUME,
    DEFAULT_TENSION,
    FORMAT,
    IK_BENDS,
    JOINT_TYPES,
    MAX_ONION_GHOSTS,
    MAX_PHYSICS_STEP,
    MIN_PHYSICS_STEP,
    OBJECT_KINDS,
    OBJECT_PROPERTIES,
    ONION_MODES,
    PATH_KINDS,
    READ_VERSIONS,
    TARGET_REF_KINDS,
    VERSION,
    VERSION_2_PROPERTIES,
    parse_target,
)
from spline.vocabulary import (
    AUTO_SMOOTHING,
    CYCLE_MODES,
    CYCLE_SIDES,
    DEFAULT_CYCLE_MODE,
    DEFAULT_KEY_TYPE,
    DERIVED_HANDLE_TYPES,
    EASING_PARAMETERS,
    EASINGS,
    EXTRAPOLATIONS,
    HANDLE_TYPES,
    INTERPOLATIONS,
    KEY_DEFAULTS,
    KEY_TYPES,
    TRACK_DEFAULTS,
)

#: Skin weights of a vertex must sum to 1 within this (float32 exporters round).
WEIGHT_SUM_TOLERANCE = 1e-3
#: Joint influences per skinned vertex (as glTF's JOINTS_0 / WEIGHTS_0).
INFLUENCES = 4

_TOP_KEYS = (
    "format", "version", "fps", "frame_start", "frame_end", "background",
    "camera", "objects", "paths", "tracks", "markers", "sound", "onion",
)
_COMMON_OBJECT_KEYS = (
    "name", "kind", "parent", "color", "z", "anchor", *OBJECT_PROPERTIES,
    "auto_stretch", "follow_path", "physics",
)
_KIND_KEYS: dict[str, tuple[str, ...]] = {
    "empty": (),
    "circle": ("radius",),
    "rectangle": ("width", "height"),
    "polygon": ("points",),
    "mesh": ("vertices", "triangles", "uvs", "texture", "skin"),
    "armature": ("bones",),
}
_BONE_KEYS = ("name", "parent", "head", "length", "rest_rotation", *BONE_PROPERTIES,
              "ik", "physics")
_PATH_KEYS: dict[str, tuple[str, ...]] = {
    "bezier": ("name", "kind", "points", "joints", "closed"),
    "hermite": ("name", "kind", "points", "tangents", "closed"),
    "catmull_rom": ("name", "kind", "points", "tension", "closed"),
}
_TRACK_KEYS = ("target", "extrapolation", "cycles", "auto_smoothing", "keys")
_KEY_KEYS = ("frame", "value", *KEY_DEFAULTS, "type")

# Fields that version 2 added: a version 1 file that has one is refused (it was not
# written by an Inbetween that knew the field, so what it means there is unknown).
_V2_TOP_KEYS = ("markers", "sound", "onion")
_V2_OBJECT_KEYS = ("anchor", "physics", *VERSION_2_PROPERTIES)
_V2_BONE_KEYS = ("ik", "physics", *VERSION_2_PROPERTIES)
_V2_KEY_KEYS = ("type",)
_SOUND_KEYS = ("path", "offset", "volume")
_MARKER_KEYS = ("name", "frame")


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


#: Every number of a document lies within ±MAX_MAGNITUDE (see app/limits.py).
_IN_RANGE = f"must be a finite number within ±{MAX_MAGNITUDE:g}"


class _LongInteger(float):
    """An integer literal longer than MAX_INT_DIGITS, as :func:`parse_json` reads it.

    No number of a document needs that many digits, converting one costs time
    quadratic in its length, and Python refuses past 4,300 digits (with a
    traceback); so the parser keeps only the length. As an infinite float it
    fails every number check, which reports it at its JSON path.
    """

    def __new__(cls, literal: str) -> _LongInteger:
        self = super().__new__(cls, "-inf" if literal.startswith("-") else "inf")
        self.digits = len(literal.lstrip("-"))
        return self


def _number(value: Any, path: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _Bad(path, f"must be a finite number (got {_json_type(value)})")
    if isinstance(value, _LongInteger):
        raise _Bad(path, f"{_IN_RANGE} (got an integer of {value.digits} digits)")
    try:
        result = float(value)
    except OverflowError:  # a huge integer handed to validate_all directly
        raise _Bad(path, f"{_IN_RANGE} (got an integer of {_digits(value)} digits)") from None
    if not math.isfinite(result):
        raise _Bad(path, "must be a finite number")
    if abs(result) > MAX_MAGNITUDE:
        raise _Bad(path, f"{_IN_RANGE} (got {result:g})")
    return result


def _digits(number: int) -> int:
    """Decimal digits of ``number``, without str() (which refuses over 4,300 digits)."""
    number = abs(number)
    digits = max(1, int(number.bit_length() * math.log10(2)))
    return digits + 1 if number >= 10**digits else digits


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


# JSON's \uXXXX escapes can spell half of a surrogate pair on its own; such a
# string is not Unicode text and cannot be saved as UTF-8 (a valid pair is
# joined into one character by the parser, so every match here is lone).
_SURROGATE = re.compile("[\ud800-\udfff]")


def _string(value: Any, path: str) -> str:
    if not isinstance(value, str):
        raise _Bad(path, f"must be a string (got {_json_type(value)})")
    if not value.isascii():
        lone = _SURROGATE.search(value)
        if lone:
            raise _Bad(path, f"contains a lone surrogate (U+{ord(lone.group()):04X}), which "
                             "is not text and could not be saved as UTF-8")
    return value


def _printable(key: Any) -> str:
    """A field name as it can be shown in a message (lone surrogates escaped)."""
    return str(key).encode("utf-8", "backslashreplace").decode("utf-8")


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


def _at_least_one(value: Any, path: str) -> int:
    count = _index(value, path)
    if count < 1:
        raise _Bad(path, f"must be an integer >= 1 (got {count})")
    return count


def _ghost_count(value: Any, path: str) -> int:
    count = _index(value, path)
    if count > MAX_ONION_GHOSTS:
        raise _Bad(path, f"must be at most {MAX_ONION_GHOSTS} ghosts (got {count})")
    return count


def _bend(value: Any, path: str) -> int:
    if isinstance(value, float) and value.is_integer():
        value = int(value)  # (as _index: 1.0 is 1)
    if isinstance(value, bool) or value not in IK_BENDS:
        number = isinstance(value, (int, float)) and not isinstance(value, bool)
        shown = repr(value) if number else _json_type(value)
        raise _Bad(path, f"must be 1 (counter-clockwise) or -1 (clockwise) (got {shown})")
    return value


def _physics_step(value: Any, path: str) -> float:
    result = _number(value, path)
    if not MIN_PHYSICS_STEP <= result <= MAX_PHYSICS_STEP:
        raise _Bad(path, f"must be between {MIN_PHYSICS_STEP:g} and {MAX_PHYSICS_STEP:g} "
                         f"substeps per second (got {result!r})")
    return result


def _label(value: Any, path: str) -> str:
    text = _string(value, path)
    if not text.strip():
        raise _Bad(path, "must be a non-empty name")
    return text


def _target_ref(value: Any, path: str) -> dict:
    """An IK target or pole: ``{"object": NAME}`` or ``{"bone": NAME}`` (names checked later)."""
    shape = 'must be {"object": NAME} or {"bone": NAME}'
    if not isinstance(value, dict):
        raise _Bad(path, f"{shape} (got {_json_type(value)})")
    if len(value) != 1 or next(iter(value)) not in TARGET_REF_KINDS:
        fields = ", ".join(map(_printable, value)) or "no field"
        raise _Bad(path, f"{shape}: exactly one field (got {fields})")
    kind = next(iter(value))
    return {kind: _name(value[kind], _join(path, kind))}


#: A folder that does not exist: :func:`_relative_file` asks
#: :func:`app.safe_io.resolve_inside` about a name alone, with no file system under it
#: (the document's own folder is not known to the checker; loaders of the file
#: resolve it again, inside that folder, symlinks included).
_NOWHERE = "/inbetween-document-folder"


def _relative_file(value: Any, path: str) -> str:
    """A file name relative to the document's folder that cannot lead outside it."""
    from app.safe_io import UnsafePathError, resolve_inside

    text = _string(value, path)
    if not text.strip():
        raise _Bad(path, "must be a non-empty file name")
    try:
        resolve_inside(_NOWHERE, text)
    except UnsafePathError as err:
        reason = str(err)
        if "leads outside" in reason:
            reason = f"'{text}' leads outside the document's folder"
        raise _Bad(path, reason) from None
    return text


def _list_of(convert: Callable[[Any, str], Any], min_items: int = 0,
             plain: Callable[[list], list | None] | None = None):
    """Check every item with ``convert``; ``plain`` (see :func:`_plain_rows`) may give
    the same result for the whole list at once, or None to have each item checked."""
    def convert_list(value: Any, path: str) -> list:
        items = _array(value, path, min_items)
        if plain is not None:
            rows = plain(items)
            if rows is not None:
                return rows
        return [convert(item, _join(path, i)) for i, item in enumerate(items)]

    return convert_list


def _plain_rows(size: int, low: float, high: float | None, integer: bool = False):
    """A whole-list check for rows of ``size`` numbers (vertices, triangles, weights).

    Returns what checking each row with ``_fixed(_number / _unit / _index, size)``
    returns when every row is a plain list of ints or floats within
    [low, high] (ints only, if ``integer``), else None: then the rows are
    checked one by one, which finds and words the problem. A mesh has one row
    per vertex, and this costs a few C-speed passes instead of a dozen calls
    a row.
    """
    allowed = {int} if integer else {int, float}

    def rows(items: list) -> list | None:
        import numpy as np

        for row in items:
            if type(row) is not list or len(row) != size:
                return None
        flat = [number for row in items for number in row]
        if not set(map(type, flat)) <= allowed:
            return None  # (a bool, a string, a _LongInteger, ...)
        try:
            numbers = np.array(flat, dtype=np.int64 if integer else np.float64)
        except OverflowError:
            return None
        in_range = numbers >= low
        if high is not None:
            in_range &= numbers <= high  # NaN fails both
        if not in_range.all():
            return None
        return numbers.reshape(-1, size).tolist()

    return rows


_VEC2_ROWS = _plain_rows(2, -MAX_MAGNITUDE, MAX_MAGNITUDE)
_TRIANGLE_ROWS = _plain_rows(3, 0, None, integer=True)
_JOINT_ROWS = _plain_rows(INFLUENCES, 0, None, integer=True)
_WEIGHT_ROWS = _plain_rows(INFLUENCES, 0.0, 1.0)


def _indices_at_least(rows: list[list[int]], limit: int) -> list[tuple[int, int]]:
    """(row, column) of every checked index in ``rows`` that is ``limit`` or more, in order."""
    import numpy as np

    if not rows:
        return []
    try:
        table = np.array(rows, dtype=np.int64)
    except OverflowError:  # an index beyond 2**63: look row by row
        return [(i, j) for i, row in enumerate(rows) for j, v in enumerate(row) if v >= limit]
    return [(int(i), int(j)) for i, j in np.argwhere(table >= limit)]


def _rows_off_one(rows: list[list[float]]) -> list[int]:
    """Rows of skin weights whose exact sum (math.fsum) is off 1 by more than the tolerance."""
    import numpy as np

    if not rows:
        return []
    sums = np.array(rows).sum(axis=1)  # a float sum of 4 numbers in 0..1 is off by < 1e-15
    maybe = np.flatnonzero(np.abs(sums - 1.0) > WEIGHT_SUM_TOLERANCE - 1e-12)
    return [int(i) for i in maybe if abs(math.fsum(rows[i]) - 1.0) > WEIGHT_SUM_TOLERANCE]


#: Checks of the animatable properties' static values that are not plain numbers.
_PROPERTY_CHECKS: dict[str, Callable[[Any, str], Any]] = {
    "opacity": _unit, "squash": _positive, "physics_mix": _unit, "ik_mix": _unit,
}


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
        # The file's version (fields newer than it are refused); a lone track is
        # checked as the newest version's.
        self.version = VERSION
        self.key_fields = _KEY_FIELDS

    # -- reporting ---------------------------------------------------------

    def report(self, path: str, reason: str) -> None:
        error = DocumentError(self.source, path, reason)
        if not self.collect:
            raise error
        self.errors.append(error)

    def newer_fields(self, value: dict, path: str, names: tuple[str, ...]) -> None:
        """Report each of ``names`` that ``value`` has, when the file predates them."""
        if self.version >= 2:
            return
        for name in names:
            if name in value:
                self.report(_join(path, name), f"is a version 2 field (this file says "
                                               f'"version": {self.version})')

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
                self.report(_join(path, _printable(key)), f"unknown field of {what} "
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
        if version not in READ_VERSIONS:
            self.report("version", f"must be {' or '.join(map(str, READ_VERSIONS))} "
                                   f"(got {version})")
            raise _SkipItem
        self.version = version
        if version < 2:
            self.key_fields = _KEY_FIELDS_V1
        self.mapping(data, "", _TOP_KEYS, "the document")
        self.newer_fields(data, "", _V2_TOP_KEYS)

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
        out["markers"] = self.items(data, "markers", "", self.marker)
        out["sound"] = self.field(data, "sound", "", self.sound(start), None)
        out["onion"] = self.onion(data)
        self.cross_check(out)
        return out

    def marker(self, value: Any, path: str) -> dict:
        self.mapping(value, path, _MARKER_KEYS, "a marker")
        return {"name": self.field(value, "name", path, _label),
                "frame": self.field(value, "frame", path, _number)}

    def sound(self, frame_start: float):
        def convert(value: Any, path: str) -> dict | None:
            if value is None:
                return None
            try:
                self.mapping(value, path, _SOUND_KEYS, "the sound")
                return {
                    "path": self.field(value, "path", path, _relative_file),
                    # (the default: the sound starts with the scene)
                    "offset": self.field(value, "offset", path, _number, frame_start),
                    "volume": self.field(value, "volume", path, _unit, DEFAULT_SOUND_VOLUME),
                }
            except _SkipItem:
                return None

        return convert

    def onion(self, data: dict) -> dict:
        default = {k: list(v) if isinstance(v, tuple) else v for k, v in DEFAULT_ONION.items()}
        if "onion" not in data:
            return default
        try:
            given = self.mapping(data["onion"], "onion", tuple(DEFAULT_ONION), "the onion skins")
        except _SkipItem:
            return default
        checks = {"before": _ghost_count, "after": _ghost_count, "step": _at_least_one,
                  "mode": _enum(ONION_MODES), "before_color": _color, "after_color": _color,
                  "opacity": _unit, "falloff": _boolean}
        return {name: self.field(given, name, "onion", checks[name], default[name])
                for name in DEFAULT_ONION}

    def physics(self, value: Any, path: str) -> dict | None:
        """A PhysicsSettings dict (an object's or a bone's ``physics``), or None."""
        if value is None:
            return None
        try:
            self.mapping(value, path, tuple(DEFAULT_PHYSICS), "physics settings")
        except _SkipItem:
            return None
        checks = {"inertia": _unit, "strength": _non_negative, "damping": _unit,
                  "mass": _positive, "gravity": _number, "wind": _number,
                  "step": _physics_step}
        return {name: self.field(value, name, path, checks[name], default)
                for name, default in DEFAULT_PHYSICS.items()}

    def ik(self, value: Any, path: str) -> dict | None:
        """A bone's IK constraint (its names are checked with the armature's bones)."""
        if value is None:
            return None
        try:
            self.mapping(value, path, ("target", *DEFAULT_IK), "an IK constraint")
            target = self.field(value, "target", path, _target_ref)
        except _SkipItem:
            return None
        d = DEFAULT_IK
        return {
            "target": target,
            "chain": self.field(value, "chain", path, _at_least_one, d["chain"]),
            "bend": self.field(value, "bend", path, _bend, d["bend"]),
            "pole": self.field(value, "pole", path, _optional(_target_ref), d["pole"]),
            "stretch": self.field(value, "stretch", path, _boolean, d["stretch"]),
        }

    def camera(self, data: dict) -> dict:
        default = {"center": list(DEFAULT_CAMERA_CENTER), "height": DEFAULT_CAMERA_HEIGHT}
        if "camera" not in data:
            return default
        try:
            cam = self.mapping(data["camera"], "camera", ("center", "height"), "the camera")
        except _SkipItem:
            return default
        return {
            "center": self.field(cam, "center", "camera", _vec2, list(DEFAULT_CAMERA_CENTER)),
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
        self.newer_fields(value, path, _V2_OBJECT_KEYS)

        out: dict[str, Any] = {"name": name, "kind": kind}
        out["parent"] = self.field(value, "parent", path, _optional(_name), None)
        out["color"] = self.field(value, "color", path, _color, list(DEFAULT_COLOR))
        out["z"] = self.field(value, "z", path, _number, 0.0)
        out["anchor"] = self.field(value, "anchor", path, _vec2, list(DEFAULT_ANCHOR))
        for prop, default in OBJECT_PROPERTIES.items():
            out[prop] = self.field(value, prop, path, _PROPERTY_CHECKS.get(prop, _number),
                                   default)
        out["auto_stretch"] = self.field(value, "auto_stretch", path, _non_negative, 0.0)
        out["follow_path"] = self.field(value, "follow_path", path, self.follow_path, None)
        out["physics"] = self.field(value, "physics", path, self.physics, None)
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
        points = self.field(value, "points", path, _list_of(_vec2, 3, _VEC2_ROWS))
        where = _join(path, "points")
        if len(points) > MAX_POLYGON_POINTS:
            self.report(where, f"has {len(points):,} points, more than the limit of "
                               f"{MAX_POLYGON_POINTS:,} for a polygon")
        else:
            problem = _polygon_problem(points)
            if problem:
                self.report(where, problem)
        out["points"] = points

    def kind_mesh(self, value: dict, path: str, out: dict) -> None:
        vertices = self.field(value, "vertices", path, _list_of(_vec2, 3, _VEC2_ROWS))
        triangles = self.field(value, "triangles", path, _list_of(_triangle, 1, _TRIANGLE_ROWS))
        n = len(vertices)
        for i, j in _indices_at_least(triangles, n):
            self.report(f"{path}.triangles[{i}][{j}]",
                        f"vertex index {triangles[i][j]} out of range (the mesh has {n} vertices)")
        uvs = self.field(value, "uvs", path, _optional(_list_of(_vec2, 0, _VEC2_ROWS)), None)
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
                    "joints": self.field(value, "joints", path, _list_of(
                        _fixed(_index, INFLUENCES, "[b0, b1, b2, b3]"), 0, _JOINT_ROWS)),
                    "weights": self.field(value, "weights", path, _list_of(
                        _fixed(_unit, INFLUENCES, "[w0, w1, w2, w3]"), 0, _WEIGHT_ROWS)),
                }
            except _SkipItem:
                return None
            for key in ("joints", "weights"):
                if len(out[key]) != n_vertices:
                    self.report(f"{path}.{key}", f"must have one row per vertex ({n_vertices}), "
                                                 f"got {len(out[key])}")
            for i in _rows_off_one(out["weights"]):
                total = math.fsum(out["weights"][i])
                self.report(f"{path}.weights[{i}]", f"must sum to 1 (got {total!r})")
            return out

        return convert

    def kind_armature(self, value: dict, path: str, out: dict) -> None:
        where = _join(path, "bones")
        given = value.get("bones")
        if isinstance(given, list) and len(given) > MAX_BONES:
            self.report(where, f"has {len(given):,} bones, more than the limit of "
                               f"{MAX_BONES} per armature (the skinning shader's)")
        bones = self.items(value, "bones", path, self.bone)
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
        self.check_ik(bones, where)

    def check_ik(self, bones: list[dict], where: str) -> None:
        """Chain lengths, bone names and cycles of an armature's IK constraints.

        A chain is its end bone (the one carrying ``ik``) and ``chain - 1`` of its
        ancestors. The chain's root turns everything below it, so a target or pole
        bone at or below the root would move with the solution it steers: refused,
        as is a loop of constraints each aiming at a bone another one moves.
        """
        parent_of = {bone["name"]: bone["parent"] for bone in bones}

        def ancestry(name: str) -> list[str]:
            """The bone, its parent, ... up to the root (a bad parent ends the walk)."""
            line: dict[str, None] = {}  # (a dict: ordered, and O(1) to ask)
            while name in parent_of and name not in line:
                line[name] = None
                name = parent_of[name]
            return list(line)

        constraints: dict[str, tuple[str, str, list[str]]] = {}  # end: (path, root, aims)
        for i, bone in enumerate(bones):
            ik = bone["ik"]
            if ik is None:
                continue
            path = f"{where}[{i}].ik"
            line = ancestry(bone["name"])
            if ik["chain"] > len(line):
                self.report(f"{path}.chain", f"is {ik['chain']}, longer than the bone's "
                                             f"ancestry ({len(line)} bone"
                                             f"{'s' * (len(line) != 1)}: "
                                             f"{' -> '.join(line)})")
                continue
            chain = line[:ik["chain"]]
            aims, sound = [], True
            for side in ("target", "pole"):
                ref = ik[side]
                if ref is None or "bone" not in ref:
                    continue
                name = ref["bone"]
                if name not in parent_of:
                    self.report(f"{path}.{side}.bone", f"names no bone of this armature "
                                                       f"({name!r})" + _known(list(parent_of)))
                    sound = False
                elif chain[-1] in ancestry(name):
                    place = "in the IK chain" if name in chain else "below the IK chain's root"
                    self.report(f"{path}.{side}.bone",
                                f"{name!r} is {place} ({' -> '.join(reversed(chain))}), so "
                                "it moves with the pose it is to steer")
                    sound = False
                else:
                    aims.append(name)
            if sound:
                constraints[bone["name"]] = (path, chain[-1], aims)
        self.check_ik_cycles(constraints, ancestry)

    def check_ik_cycles(self, constraints: dict[str, tuple[str, str, list[str]]],
                        ancestry: Callable[[str], list[str]]) -> None:
        """Report the first loop of IK constraints that aim at bones each other moves."""
        # c -> d: a bone c aims at lies at or below d's chain root, so d's solution
        # must be known before c's can be computed.
        moved_by = {end: {name for aim in aims for name in ancestry(aim)}
                    for end, (_, _, aims) in constraints.items()}
        after = {end: [other for other, (_, root, _) in constraints.items()
                       if other != end and root in moved_by[end]]
                 for end in constraints}
        done: set[str] = set()
        for start in constraints:
            stack, on_stack = [(start, iter(after[start]))], [start]
            while stack and start not in done:
                node, edges = stack[-1]
                nxt = next(edges, None)
                if nxt is None:
                    stack.pop()
                    on_stack.pop()
                    done.add(node)
                elif nxt in on_stack:
                    loop = on_stack[on_stack.index(nxt):] + [nxt]
                    self.report(f"{constraints[nxt][0]}.target",
                                "IK cycle: " + " -> ".join(loop) + " (each chain aims at a "
                                "bone the next one moves)")
                    return
                elif nxt not in done:
                    stack.append((nxt, iter(after[nxt])))
                    on_stack.append(nxt)

    def bone(self, value: Any, path: str) -> dict:
        if not isinstance(value, dict):
            self.report(path, f"must be an object (got {_json_type(value)})")
            raise _SkipItem
        self.mapping(value, path, _BONE_KEYS, "a bone")
        self.newer_fields(value, path, _V2_BONE_KEYS)
        out = {
            "name": self.field(value, "name", path, _name),
            "parent": self.field(value, "parent", path, _optional(_name), None),
            "head": self.field(value, "head", path, _vec2, [0.0, 0.0]),
            "length": self.field(value, "length", path, _positive, DEFAULT_BONE_LENGTH),
            "rest_rotation": self.field(value, "rest_rotation", path, _number, 0.0),
        }
        for prop, default in BONE_PROPERTIES.items():
            out[prop] = self.field(value, prop, path, _PROPERTY_CHECKS.get(prop, _number),
                                   default)
        out["ik"] = self.field(value, "ik", path, self.ik, None)
        out["physics"] = self.field(value, "physics", path, self.physics, None)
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
        points = self.field(value, "points", path, _list_of(_vec2, 2, _VEC2_ROWS))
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
            tangents = self.field(value, "tangents", path, _list_of(_vec2, 0, _VEC2_ROWS))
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
        keys = []
        for i, item in enumerate(value["keys"]):
            checked = _plain_key(item, self.key_fields)
            if checked is None:  # something to report: the full check says what
                try:
                    checked = self.key(item, f"{where}[{i}]")
                except _SkipItem:
                    continue
            keys.append(checked)
        if not keys:
            raise _SkipItem
        out["keys"] = keys
        return out

    def cycles(self, value: Any, path: str) -> dict | None:
        if value is None:
            return None
        try:
            self.mapping(value, path, CYCLE_SIDES, "cycles")
        except _SkipItem:
            return None
        mode = _enum(CYCLE_MODES)
        return {side: self.field(value, side, path, mode, DEFAULT_CYCLE_MODE)
                for side in CYCLE_SIDES}

    def key(self, value: Any, path: str) -> dict:
        if not isinstance(value, dict):
            self.report(path, f"must be an object (got {_json_type(value)})")
            raise _SkipItem
        self.mapping(value, path, _KEY_KEYS, "a key")
        self.newer_fields(value, path, _V2_KEY_KEYS)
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
            given = value.get(f"handle_{side}") is not None  # (if bad, reported just now)
            if handle is None and kind not in DERIVED_HANDLE_TYPES and not given:
                self.report(_join(path, f"handle_{side}"),
                            f"is required when handle_{side}_type is {kind!r} "
                            "(an absolute [frame, value] point)")
            # Derived data is not kept: these handles are recomputed from the keys.
            out[f"handle_{side}"] = None if kind in DERIVED_HANDLE_TYPES else handle
        for param in EASING_PARAMETERS:
            out[param] = self.field(value, param, path, _number, d[param])
        out["type"] = self.field(value, "type", path, _enum(KEY_TYPES), DEFAULT_KEY_TYPE)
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
            for bone in obj.get("bones", ()):
                self.check_ik_objects(obj, bone, by_name)
        self.check_parent_cycles(objects, by_name)

        seen_targets: dict[str, str] = {}
        for track in out["tracks"]:
            where = f"{self.where[id(track)]}.target"
            reason = target_problem(track["target"], by_name)
            if reason:
                self.report(where, reason)
            elif self.version < 2 and parse_target(track["target"])[2] in VERSION_2_PROPERTIES:
                self.report(where, f"{parse_target(track['target'])[2]!r} is a version 2 "
                                   f'property (this file says "version": {self.version})')
            if track["target"] in seen_targets:
                self.report(where, f"duplicate track for {track['target']!r} "
                                   f"(also {seen_targets[track['target']]})")
            else:
                seen_targets[track["target"]] = self.where[id(track)]

    def check_ik_objects(self, armature: dict, bone: dict, by_name: dict[str, dict]) -> None:
        """The objects a bone's IK target and pole name exist and are not its armature."""
        ik = bone["ik"]
        if ik is None:
            return
        for side in ("target", "pole"):
            ref = ik[side]
            if ref is None or "object" not in ref:
                continue
            where = f"{self.where[id(bone)]}.ik.{side}.object"
            name = ref["object"]
            if name not in by_name:
                self.report(where, f"names no object ({name!r})" + _known(sorted(by_name)))
            elif name == armature["name"]:
                self.report(where, f"{name!r} is the armature itself (its bones would aim at "
                                   "the point they move); name a bone of it instead")

    def check_skin(self, skin: dict, where: str, by_name: dict[str, dict]) -> None:
        armature = by_name.get(skin["armature"])
        if armature is None or armature["kind"] != "armature":
            what = "names no object" if armature is None else "must name an armature object"
            self.report(f"{where}.armature", f"{what} ({skin['armature']!r})")
            return
        n_bones = len(armature["bones"])
        for i, j in _indices_at_least(skin["joints"], n_bones):
            self.report(f"{where}.joints[{i}][{j}]",
                        f"bone index {skin['joints'][i][j]} out of range (armature "
                        f"{armature['name']!r} has {n_bones} bones)")

    def check_parent_cycles(self, objects: list[dict], by_name: dict[str, dict]) -> None:
        # Each object is walked up from once: a walk ends at an object an earlier
        # walk settled, so a chain of n objects costs O(n), not O(n²) walks of
        # O(n) look-ups. The first walk into a cycle reports it, from the first
        # cycle member it reached.
        settled: set[str] = set()
        for obj in objects:
            walk: dict[str, None] = {}  # names on this walk, in order
            name, again = obj["name"], None
            while name not in settled:
                if name in walk:
                    again = name
                    break
                walk[name] = None
                parent = by_name[name]["parent"] if name in by_name else None
                if parent is None or parent not in by_name:
                    break
                name = parent
            if again is not None:
                names = list(walk)
                cycle = names[names.index(again):] + [again]
                where = f"{self.where[id(by_name[cycle[0]])]}.parent"
                self.report(where, "parent cycle: " + " -> ".join(cycle))
            settled.update(walk)


_KEY_TEMPLATE: dict[str, Any] = {"frame": None, "value": None, **KEY_DEFAULTS,
                                 "type": DEFAULT_KEY_TYPE}
_KEY_FIELDS = frozenset(_KEY_KEYS)
#: A version 1 key's fields (its "type" is the default).
_KEY_FIELDS_V1 = _KEY_FIELDS - frozenset(_V2_KEY_KEYS)
_KEY_NUMBERS = ("frame", "value", *EASING_PARAMETERS)
_KEY_CHOICES = (("interpolation", frozenset(INTERPOLATIONS)), ("easing", frozenset(EASINGS)),
                ("handle_left_type", frozenset(HANDLE_TYPES)),
                ("handle_right_type", frozenset(HANDLE_TYPES)), ("type", frozenset(KEY_TYPES)))
_DERIVED = frozenset(DERIVED_HANDLE_TYPES)


def _plain_number(value: Any) -> bool:
    kind = type(value)  # exact: a bool or a _LongInteger is not plain
    return (kind is float or kind is int) and -MAX_MAGNITUDE <= value <= MAX_MAGNITUDE


def _plain_key(value: Any, fields: frozenset = _KEY_FIELDS) -> dict | None:
    """What :meth:`_Checker.key` returns for ``value``, when the key has nothing to
    report; None otherwise (the full check then finds and words the problem).

    Keys are most of a document (a long track has a million), and the full
    check costs a dozen calls per key; this one is a few dict operations.
    """
    if type(value) is not dict or not fields.issuperset(value):
        return None
    out = _KEY_TEMPLATE.copy()
    out.update(value)  # the template's order is the canonical order
    for name in _KEY_NUMBERS:  # (_plain_number, inlined: five per key)
        number = out[name]
        kind = type(number)
        if kind is float:
            if not -MAX_MAGNITUDE <= number <= MAX_MAGNITUDE:  # NaN fails this too
                return None
        elif kind is int and -MAX_MAGNITUDE <= number <= MAX_MAGNITUDE:
            out[name] = float(number)
        else:
            return None
    for name, allowed in _KEY_CHOICES:
        choice = out[name]
        if type(choice) is not str or choice not in allowed:
            return None
    for side in ("handle_left", "handle_right"):
        handle = out[side]
        if handle is not None:
            if (type(handle) is not list or len(handle) != 2
                    or not _plain_number(handle[0]) or not _plain_number(handle[1])):
                return None
            handle = [float(handle[0]), float(handle[1])]
        if out[side + "_type"] in _DERIVED:
            handle = None  # derived data is not kept (see _Checker.key)
        elif handle is None:
            return None  # a free or aligned side needs its handle
        out[side] = handle
    return out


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
    import numpy as np

    a = np.asarray(points, dtype=np.float64)
    b = np.roll(a, -1, axis=0)  # edge i runs from a[i] to b[i] = a[i + 1]
    area = 0.5 * math.fsum((a[:, 0] * b[:, 1] - b[:, 0] * a[:, 1]).tolist())
    if abs(area) < 1e-12:
        return "the polygon has no area (points are collinear or coincide)"
    crossing = _first_crossing(a, b)
    if crossing is not None:
        return f"the polygon crosses itself (edges {crossing[0]} and {crossing[1]})"
    return None


#: Edge pairs tested per numpy pass in :func:`_first_crossing` (bounds its
#: temporaries to a few tens of MB, whatever the polygon).
_PAIR_CHUNK = 1 << 18


def _first_crossing(a, b) -> tuple[int, int] | None:
    """The first pair (i, j), i < j, of non-adjacent polygon edges a[i]–b[i] and
    a[j]–b[j] that cross (strictly: touching or overlapping does not count).

    Only pairs whose bounding boxes overlap can cross: edges are sorted by
    where they start along x (or y), edge s can only meet the edges that start
    before it ends, and those are tested in chunks with vectorized orientation
    tests. An ordinary outline has a handful of such pairs per edge; the worst
    case (boxes overlapping along both axes, as in a many-pointed star) is all
    n²/2 pairs, which :data:`MAX_POLYGON_POINTS` bounds.
    """
    import numpy as np

    n = len(a)
    lo, hi = np.minimum(a, b), np.maximum(a, b)

    def sweep(axis: int):
        order = np.argsort(lo[:, axis], kind="stable")
        reach = np.searchsorted(lo[order, axis], hi[order, axis], side="right")
        # edges after s (in this order) that start before s ends
        return order, reach - np.arange(n) - 1

    # Sweep along the axis that leaves fewer candidates (a comb of long
    # horizontal teeth overlaps everywhere in x, hardly at all in y).
    order, counts = min(sweep(0), sweep(1), key=lambda swept: int(swept[1].sum()))
    first = np.concatenate([[0], np.cumsum(counts)])  # pair number of s's first candidate
    best: tuple[int, int] | None = None
    s0 = 0
    while s0 < n and first[s0] < first[-1]:
        s1 = max(s0 + 1, int(np.searchsorted(first, first[s0] + _PAIR_CHUNK, "right")) - 1)
        s1 = min(s1, n)
        s = np.repeat(np.arange(s0, s1), counts[s0:s1])
        t = s + 1 + np.arange(len(s)) - (first[s] - first[s0])
        i, j = order[s], order[t]
        gap = (j - i) % n
        keep = ((lo[i, 1] <= hi[j, 1]) & (lo[j, 1] <= hi[i, 1])
                & (gap != 1) & (gap != n - 1))  # neighbours share a vertex
        i, j = i[keep], j[keep]
        hit = _cross(a[i], b[i], a[j], b[j])
        if hit.any():
            lo_ij = np.minimum(i[hit], j[hit])
            hi_ij = np.maximum(i[hit], j[hit])
            k = np.lexsort((hi_ij, lo_ij))[0]
            pair = (int(lo_ij[k]), int(hi_ij[k]))
            best = pair if best is None else min(best, pair)
        s0 = s1
    return best


def _cross(a, b, c, d):
    """Whether segments a–b and c–d cross at a point inside both (arrays of (k, 2) points)."""
    import numpy as np

    def side(p, q, r):
        # sign of the orientation of r relative to the line p → q
        return np.sign((q[:, 0] - p[:, 0]) * (r[:, 1] - p[:, 1])
                       - (q[:, 1] - p[:, 1]) * (r[:, 0] - p[:, 0]))

    return ((side(c, d, a) * side(c, d, b) < 0) & (side(a, b, c) * side(a, b, d) < 0))


# ---------------------------------------------------------------------------
# Targets
# ---------------------------------------------------------------------------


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
    """Parse JSON text strictly: no NaN/Infinity literals, no duplicate keys, no
    nesting deeper than :data:`MAX_JSON_DEPTH`; integer literals longer than
    :data:`MAX_INT_DIGITS` are kept as :class:`_LongInteger` (refused, with their
    JSON path, by the number checks)."""

    def integer(literal: str) -> Any:
        return _LongInteger(literal) if len(literal) > MAX_INT_DIGITS else int(literal)

    data = text.encode("utf-8", "surrogatepass")
    depth = nesting_depth(data)
    if depth > MAX_JSON_DEPTH:
        raise DocumentError(source, "", f"invalid JSON: nested {depth} levels deep, more than "
                                        f"the limit of {MAX_JSON_DEPTH}")
    # The integer hook costs a Python call per integer: only pay for it when the
    # text has a run of digits long enough to need it.
    hooks = {"parse_int": integer} if has_digit_run(data, MAX_INT_DIGITS + 1) else {}
    try:
        return json.loads(text, parse_constant=refuse_constant, object_pairs_hook=unique_keys,
                          **hooks)
    except json.JSONDecodeError as err:
        raise DocumentError(source, "", f"invalid JSON at line {err.lineno}, column {err.colno}: "
                                        f"{err.msg}") from None
    except JsonRefused as refused:
        raise DocumentError(source, "", f"invalid JSON: {refused}") from None
    except RecursionError:  # pragma: no cover - the depth check comes first
        raise DocumentError(source, "", "invalid JSON: nested too deeply") from None


def check_document(data: Any, source: str = "<document>") -> dict:
    """Check a parsed document; return its canonical dict or raise :class:`DocumentError`."""
    try:
        return _Checker(source, collect=False).document(data)
    except _SkipItem:  # pragma: no cover - strict mode raises before skipping
        raise DocumentError(source, "", "invalid document") from None


def validate_all(data: Any, source: str = "<document>") -> list[DocumentError]:
    """Every problem found in a parsed document (empty when it is valid)."""
    return check_all(data, source)[1]


def check_all(data: Any, source: str = "<document>") -> tuple[dict | None, list[DocumentError]]:
    """``(canonical dict, [])`` for a valid document, ``(None, every problem)`` otherwise.

    One pass does both: what ``inbetween validate`` needs to go on to the
    engine's checks without walking the document a second time.
    """
    checker = _Checker(source, collect=True)
    try:
        checked = checker.document(data)
    except _SkipItem:
        checked = None
    return (None, checker.errors) if checker.errors else (checked, [])


def check_track(data: Any, source: str = "<track>") -> dict:
    """Check one track dict on its own (target syntax only, not whether it exists)."""
    try:
        return _Checker(source, collect=False).track(data, "")
    except _SkipItem:  # pragma: no cover
        raise DocumentError(source, "", "invalid track") from None
