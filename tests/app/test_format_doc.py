"""docs/format.md names the vocabulary's choices and defaults, in its order.

The page is prose for people, so it cannot import the vocabulary; this reads
its field tables and its target paragraph and compares them with the objects
the loader uses (spline.vocabulary, app.vocabulary).
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from app import vocabulary as scene
from spline import vocabulary as curve

TEXT = (Path(__file__).resolve().parents[2] / "docs" / "format.md").read_text(encoding="utf-8")


def _rows(heading: str) -> dict[str, tuple[str, str]]:
    """``{field: (type column, default column)}`` of the tables under ``## heading``."""
    section = TEXT.split(f"## {heading}", 1)[1].split("\n## ", 1)[0]
    rows = {}
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) >= 3 and cells[0].startswith("`"):
            for name in re.findall(r"`([^`]+)`", cells[0]):
                rows[name] = (cells[1], cells[2])
    return rows


def _names(cell: str) -> tuple[str, ...]:
    return tuple(re.findall(r"`([^`]+)`", cell))


def _number(cell: str) -> float:
    return float(re.search(r"`(-?[\d.]+)`", cell).group(1))


KEYS = _rows("7. Tracks and keys")
OBJECTS = _rows("3. Objects")
PATHS = _rows("6. Motion paths")


@pytest.mark.parametrize(("field", "names"), [
    ("interpolation", curve.INTERPOLATIONS), ("easing", curve.EASINGS),
    ("handle_left_type", curve.HANDLE_TYPES), ("handle_right_type", curve.HANDLE_TYPES),
    ("extrapolation", curve.EXTRAPOLATIONS), ("auto_smoothing", curve.AUTO_SMOOTHING),
])
def test_key_and_track_choices(field, names):
    choices, default = KEYS[field]
    assert _names(choices) == names
    expected = {**curve.KEY_DEFAULTS, **curve.TRACK_DEFAULTS}[field]
    assert _names(default) == (expected,)


@pytest.mark.parametrize("field", curve.EASING_PARAMETERS)
def test_easing_parameter_defaults(field):
    assert _number(KEYS[field][1]) == curve.KEY_DEFAULTS[field]


def test_cycles_modes_and_their_default():
    row = next(line for line in TEXT.splitlines() if line.startswith("| `cycles`"))
    modes = row.split("MODE is", 1)[1].split("(back and forth)", 1)[0]
    assert _names(modes) == curve.CYCLE_MODES
    assert f"a missing side defaults to `{curve.DEFAULT_CYCLE_MODE}`" in row
    assert _names(KEYS["cycles"][1]) == ("null",) and curve.TRACK_DEFAULTS["cycles"] is None


def test_object_and_path_kinds():
    assert _names(OBJECTS["kind"][0]) == scene.OBJECT_KINDS
    assert _names(PATHS["kind"][0]) == scene.PATH_KINDS
    assert _names(PATHS["joints"][0]) == scene.JOINT_TYPES
    assert _number(PATHS["tension"][1]) == scene.DEFAULT_TENSION


def test_object_property_defaults():
    for prop, default in scene.OBJECT_PROPERTIES.items():
        assert _number(OBJECTS[prop][1]) == default, prop


def test_the_target_paragraph_lists_the_animatable_properties():
    paragraph = TEXT.split("**Targets.**", 1)[1].split("\n\n", 1)[0]
    objects = paragraph.split("Object properties:", 1)[1].split("Bone properties:", 1)[0]
    bones = paragraph.split("Bone properties:", 1)[1].split(". A target", 1)[0]
    assert _names(objects) == tuple(scene.OBJECT_PROPERTIES)
    assert _names(bones) == tuple(scene.BONE_PROPERTIES)


def test_document_defaults():
    top = _rows("2. The document")
    assert _number(top["fps"][1]) == scene.DEFAULT_FPS
    assert _number(top["frame_start"][1]) == scene.DEFAULT_FRAME_START
    assert _number(top["frame_end"][1]) == scene.DEFAULT_FRAME_END
    background = [float(v) for v in re.findall(r"[\d.]+", top["background"][1])]
    assert tuple(background) == scene.DEFAULT_BACKGROUND
    assert _number(top["height"][1]) == scene.DEFAULT_CAMERA_HEIGHT
    color = [float(v) for v in re.findall(r"[\d.]+", OBJECTS["color"][1])]
    assert tuple(color) == scene.DEFAULT_COLOR


# --- version 2 --------------------------------------------------------------------

BONES = _rows("4. Armatures and bones")
TOP = _rows("2. The document")


def _numbers(cell: str) -> list[float]:
    return [float(v) for v in re.findall(r"-?\d+(?:\.\d+)?", cell)]


def test_key_types_and_their_default():
    choices, default = KEYS["type"]
    assert _names(choices) == curve.KEY_TYPES
    assert _names(default) == (curve.DEFAULT_KEY_TYPE,)


def test_physics_settings_defaults():
    for name, default in scene.DEFAULT_PHYSICS.items():
        assert _number(OBJECTS[name][1]) == default, name
    assert _numbers(OBJECTS["step"][0]) == [scene.MIN_PHYSICS_STEP, scene.MAX_PHYSICS_STEP]


def test_bone_property_and_ik_defaults():
    for prop, default in scene.BONE_PROPERTIES.items():
        assert _number(BONES[prop][1]) == default, prop
    for name in ("chain", "bend"):
        assert _number(BONES[name][1]) == scene.DEFAULT_IK[name], name
    assert _names(BONES["stretch"][1]) == ("false",) and scene.DEFAULT_IK["stretch"] is False
    assert _names(BONES["pole"][1]) == ("null",) and scene.DEFAULT_IK["pole"] is None
    assert _names(BONES["bend"][0]) == tuple(map(str, scene.IK_BENDS))


def test_anchor_sound_and_onion_defaults():
    assert tuple(_numbers(OBJECTS["anchor"][1])) == scene.DEFAULT_ANCHOR
    assert _number(TOP["volume"][1]) == scene.DEFAULT_SOUND_VOLUME
    onion = scene.DEFAULT_ONION
    assert _names(TOP["mode"][0]) == scene.ONION_MODES
    assert _names(TOP["mode"][1]) == (onion["mode"],)
    assert _numbers(TOP["before"][1]) == [onion["before"], onion["after"]]
    assert _numbers(TOP["before"][0]) == [0, scene.MAX_ONION_GHOSTS]
    assert _number(TOP["step"][1]) == onion["step"]
    assert _number(TOP["opacity"][1]) == onion["opacity"]
    assert _numbers(TOP["before_color"][1]) == [*onion["before_color"], *onion["after_color"]]
    assert _names(TOP["falloff"][1]) == (str(onion["falloff"]).lower(),)


def test_the_version_history_names_every_version_2_field():
    from app import validation

    history = TEXT.split("### Version history", 1)[1].split("\n## ", 1)[0]
    added = history.split("**Version 2** adds:", 1)[1].split("\n- ", 1)[0]
    named = set(_names(added))
    for fields in (validation._V2_TOP_KEYS, validation._V2_OBJECT_KEYS,
                   validation._V2_BONE_KEYS, validation._V2_KEY_KEYS):
        assert set(fields) <= named, set(fields) - named
    assert f"this page is version **{scene.VERSION}**" in TEXT
    assert TEXT.startswith(f"# The Inbetween document format (version {scene.VERSION})")
