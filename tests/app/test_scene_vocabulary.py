"""One home for every vocabulary name: spline.vocabulary (curve terms), app.vocabulary (scene).

The checks are on the imported objects (``is``), not on the text of the
sources: a module that spells a name again holds an equal but distinct object.
"""

from __future__ import annotations

import ast
import importlib
import pkgutil
import subprocess
import sys
from pathlib import Path

import pytest

import app
import spline
from app import document, validation
from app import vocabulary as scene
from spline import vocabulary as curve

ROOT = Path(__file__).resolve().parents[2]

CURVE_NAMES = [n for n in curve.__all__ if n.isupper()]
SCENE_NAMES = [n for n in scene.__all__ if n.isupper()]


def _vocabulary_object(name: str):
    return getattr(scene, name) if name in SCENE_NAMES else getattr(curve, name)


@pytest.mark.parametrize("name", ["INTERPOLATIONS", "EASINGS", "HANDLE_TYPES",
                                  "DERIVED_HANDLE_TYPES", "EXTRAPOLATIONS", "CYCLE_MODES",
                                  "CYCLE_SIDES", "EASING_PARAMETERS", "AUTO_SMOOTHING",
                                  "KEY_DEFAULTS", "TRACK_DEFAULTS", "DEFAULT_CYCLE_MODE"])
def test_the_checker_takes_the_curve_terms_from_the_engine(name):
    assert getattr(validation, name) is getattr(curve, name)


@pytest.mark.parametrize("name", SCENE_NAMES)
def test_the_checker_and_the_document_take_the_scene_terms_from_app_vocabulary(name):
    for module in (validation, document):
        if hasattr(module, name):
            assert getattr(module, name) is getattr(scene, name), (module.__name__, name)
    assert validation.parse_target is scene.parse_target is document.parse_target


def test_the_renderer_uses_the_vocabulary():
    import app.render
    from app.render import overlays

    assert app.render.OVERLAY_NAMES is scene.OVERLAY_NAMES
    assert overlays.MOTION_PROPERTIES is scene.MOTION_PROPERTIES
    assert not hasattr(overlays, "TRANSFORM_PROPERTIES")  # (it meant MOTION_PROPERTIES)


def test_the_name_groups_say_what_they_are():
    assert scene.OVERLAY_NAMES == (*scene.DOCUMENT_OVERLAYS, "grid")
    assert set(scene.TRANSFORM_PROPERTIES) <= set(scene.MOTION_PROPERTIES)
    assert set(scene.MOTION_PROPERTIES) == set(scene.OBJECT_PROPERTIES) - {"opacity"}
    assert list(scene.BONE_PROPERTIES) == [*scene.TRANSFORM_PROPERTIES, "ik_mix", "physics_mix"]
    # vector defaults are tuples: no importer can change them for the others
    for default in (scene.DEFAULT_CAMERA_CENTER, scene.DEFAULT_COLOR, scene.DEFAULT_BACKGROUND):
        assert isinstance(default, tuple)


def test_the_property_defaults_are_read_only():
    with pytest.raises(TypeError):
        scene.OBJECT_PROPERTIES["opacity"] = 0.5
    with pytest.raises(TypeError):
        scene.BONE_PROPERTIES["rotation"] = 1.0
    # the dataclasses take their own copies to edit
    obj = document.SceneObject("ball")
    obj.props["opacity"] = 0.5
    assert scene.OBJECT_PROPERTIES["opacity"] == 1.0


@pytest.mark.parametrize(("target", "parts"), [
    ("ball/location.x", ("ball", None, "location.x")),
    ("lamp/neck/rotation", ("lamp", "neck", "rotation")),
    ("a b/c d", ("a b", None, "c d")),
])
def test_parse_target(target, parts):
    assert scene.parse_target(target) == parts


@pytest.mark.parametrize("target", ["ball", "ball/", "/x", "a/b/c/d", "a/ /c", ""])
def test_parse_target_refuses_other_shapes(target):
    with pytest.raises(ValueError, match="OBJECT/PROPERTY"):
        scene.parse_target(target)


def test_importing_the_scene_vocabulary_and_the_renderer_names_is_light():
    probe = ("import sys, app.vocabulary, app.render; "
             "print(sorted(m for m in sys.modules "
             "if m.split('.')[0] in ('numpy', 'moderngl') or m == 'app.validation'))")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         cwd=ROOT, check=True)
    assert out.stdout.strip() == "[]"


# Same name, another thing: not copies.
HOMONYMS = {
    ("app.interchange.baked", "FORMAT"),       # the baked-curves file's format name
    ("app.interchange.baked", "VERSION"),      # the baked-curves file's own version
    ("app.interchange.lottie", "DEFAULT_SIZE"),  # the Lottie canvas, in pixels
    ("spline.handles", "HANDLE_TYPES"),        # the kernel's handle-type codes
}
# Copies in modules other engineers are moving over (this list may only shrink).
NOT_YET_SWITCHED = {
    ("app.editor.edits", "TRANSFORM_PROPERTIES"),
    ("app.editor.state", "OVERLAY_NAMES"),     # = DOCUMENT_OVERLAYS (the grid is always on)
    ("app.editor.menus", "OVERLAY_NAMES"),     # (imported from state)
    ("app.editor.viewport", "OVERLAY_NAMES"),  # (imported from state)
    ("app.interchange.gltf_import", "DEFAULT_FPS"),
    ("app.interchange.gltf_import", "DEFAULT_FRAME_START"),
}


def _modules():
    for package in (app, spline):
        for info in pkgutil.walk_packages(package.__path__, package.__name__ + "."):
            yield importlib.import_module(info.name)


def test_no_module_defines_a_vocabulary_name_again():
    copies = set()
    for module in _modules():
        for name in CURVE_NAMES + SCENE_NAMES:
            if hasattr(module, name) and getattr(module, name) is not _vocabulary_object(name):
                copies.add((module.__name__, name))
    unexpected = copies - HOMONYMS - NOT_YET_SWITCHED
    assert not unexpected, f"import these from the vocabulary instead: {sorted(unexpected)}"


# Modules still splitting targets by hand, being moved to parse_target (may only shrink).
NOT_YET_PARSING_TARGETS: set[str] = set()


def _splits_on_slash(tree):
    """Line numbers of ``x.split("/")``-like calls: the ways a target was taken apart by hand."""
    takers = {"split", "rsplit", "partition", "rpartition", "count", "index", "find", "rfind"}
    for node in ast.walk(tree):
        if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                and node.func.attr in takers and node.args
                and isinstance(node.args[0], ast.Constant) and node.args[0].value == "/"):
            yield node.lineno


def test_track_targets_are_parsed_only_by_parse_target():
    hand_splits = []
    for package in ("app", "spline"):
        for source in sorted((ROOT / package).rglob("*.py")):
            name = source.relative_to(ROOT).as_posix()
            if name == "app/vocabulary.py" or name in NOT_YET_PARSING_TARGETS:
                continue
            tree = ast.parse(source.read_text(encoding="utf-8"))
            hand_splits += [f"{name}:{line}" for line in _splits_on_slash(tree)]
    assert not hand_splits, f"use app.vocabulary.parse_target: {hand_splits}"


def test_the_hand_split_probe_finds_a_hand_split():
    tree = ast.parse('a = t.split("/", 1)[0]\nb = t.rpartition("/")[2]\nc = t.count("/")\n')
    assert sorted(_splits_on_slash(tree)) == [1, 2, 3]
