"""Fixtures for the editor tests: a private home, small documents, a headless editor."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest


def _use_the_real_app_package() -> None:
    """``tests/app/`` has no ``__init__.py``; with ``tests/`` on sys.path it can be taken
    for a namespace package ``app`` whose ``app.editor`` is this folder. Putting the
    repository first makes ``app`` resolve to the real package (a regular package wins
    over namespace portions), and repairs it if the namespace was imported already."""
    root = Path(__file__).resolve().parents[3]
    if str(root) not in sys.path:
        sys.path.insert(0, str(root))
    pkg = sys.modules.get("app")
    if pkg is not None and getattr(pkg, "__file__", None) is None:
        pkg.__path__ = [str(root / "app")]
        editor = sys.modules.get("app.editor")
        if editor is not None and getattr(editor, "__file__", None) is None:
            del sys.modules["app.editor"]


_use_the_real_app_package()
sys.path.insert(0, str(Path(__file__).parent))  # the harness module beside this file

from harness import EditorHarness  # noqa: E402

from app.document import Document, save  # noqa: E402
from app.gl.context import make_current  # noqa: E402


@pytest.fixture(autouse=True)
def shared_context_current(gl_ctx):
    """Commands run in-process (``inbetween edit --headless``) make and release their own
    GL context, which leaves none current: make the session's current again after."""
    yield
    make_current(gl_ctx)


@pytest.fixture(autouse=True)
def private_home(tmp_path, monkeypatch):
    """Config and cache go to the test's own folder, never to the user's home."""
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "config"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    return tmp_path


def scene_dict() -> dict:
    """A small scene with known geometry: a box, a dot, a one-bone armature, a path."""
    return {
        "format": "inbetween", "version": 1, "fps": 24, "frame_start": 1, "frame_end": 24,
        "background": [0.1, 0.2, 0.3], "camera": {"center": [0, 0], "height": 10},
        "objects": [
            {"name": "box", "kind": "rectangle", "width": 2, "height": 1,
             "location.x": 2.5, "location.y": 1.0, "color": [0.9, 0.5, 0.2]},
            {"name": "dot", "kind": "circle", "radius": 0.6, "location.x": -3.0,
             "location.y": 0.5, "color": [0.2, 0.8, 0.4]},
            {"name": "arm", "kind": "armature", "location.x": 0.0, "location.y": -3.0,
             "bones": [{"name": "upper", "head": [0, 0], "length": 2.0,
                        "rest_rotation": 0}]},
        ],
        "paths": [
            {"name": "arc", "kind": "bezier", "closed": False, "joints": ["smooth"],
             "points": [[-4, 3], [-3, 4], [-1, 4], [0, 3], [1, 2], [3, 2], [4, 3]]},
        ],
        "tracks": [
            {"target": "dot/location.y",
             "keys": [{"frame": 1, "value": 0.5}, {"frame": 24, "value": 2.5}]},
        ],
    }


@pytest.fixture
def scene_data() -> dict:
    """The test scene as a fresh JSON dict, for tests that add to it."""
    return scene_dict()


@pytest.fixture
def scene_doc() -> Document:
    return Document.from_dict(scene_dict(), "<test scene>")


@pytest.fixture
def scene_file(tmp_path, scene_doc) -> Path:
    path = tmp_path / "scene.json"
    save(scene_doc, path)
    return path


@pytest.fixture
def panel_doc() -> Document:
    """What the Graph Editor and Timeline tests edit: a ball with two location channels
    (4 and 2 keys) and a box with one rotation channel."""
    return Document.from_dict(_panel_dict(), "<panel test document>")


def _panel_dict() -> dict:
    return {
        "format": "inbetween", "version": 1, "fps": 24, "frame_start": 1, "frame_end": 48,
        "objects": [{"name": "ball", "kind": "circle", "radius": 0.5},
                    {"name": "box", "kind": "rectangle", "width": 1, "height": 1}],
        "tracks": [
            {"target": "ball/location.y",
             "keys": [{"frame": 1, "value": 0}, {"frame": 12, "value": 4},
                      {"frame": 24, "value": 0}, {"frame": 36, "value": 2}]},
            {"target": "ball/location.x",
             "keys": [{"frame": 1, "value": -1}, {"frame": 40, "value": 3}]},
            {"target": "box/rotation",
             "keys": [{"frame": 1, "value": 0}, {"frame": 30, "value": 90}]},
        ],
    }  # fmt: skip


@pytest.fixture
def open_editor(gl_ctx):
    """Factory: ``ui = open_editor(doc_or_path, size=(w, h), scale=1)``; closed afterwards."""
    opened: list[EditorHarness] = []

    def make(doc, **kwargs) -> EditorHarness:
        ui = EditorHarness.open(gl_ctx, doc, **kwargs)
        opened.append(ui)
        return ui

    yield make
    for ui in opened:
        ui.close()
