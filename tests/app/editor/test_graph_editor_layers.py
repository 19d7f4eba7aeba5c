"""The Graph Editor package's modules import one another in one direction only."""

from __future__ import annotations

import ast
from pathlib import Path

import app.editor.graph_editor as package

# Lowest first: a module may import only modules before it (see the package docstring).
LAYERS = ("model", "widgets", "geometry", "channels", "picking", "framing", "moving",
          "timing", "operations", "menus", "interaction", "drawing", "panel")
PREFIX = "app.editor.graph_editor"


def _imported_siblings(path: Path) -> set[str]:
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.module:
            if node.module.startswith(PREFIX + "."):
                found.add(node.module.split(".")[3])
            elif node.module == PREFIX:
                found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.Import):
            found.update(a.name.split(".")[3] for a in node.names
                         if a.name.startswith(PREFIX + "."))
    return found


def test_every_module_has_a_layer():
    folder = Path(package.__file__).parent
    modules = {p.stem for p in folder.glob("*.py")} - {"__init__"}
    assert modules == set(LAYERS)


def test_imports_go_one_way():
    folder = Path(package.__file__).parent
    for rank, name in enumerate(LAYERS):
        for sibling in _imported_siblings(folder / f"{name}.py"):
            assert LAYERS.index(sibling) < rank, f"{name} imports {sibling}"


def test_public_names_still_come_from_the_package():
    """What the application, the Timeline and the tests use, under the old module path."""
    for name in ("draw", "key_screen_pos", "handle_screen_pos", "curve_polylines",
                 "display_mapping", "view_for", "pick", "apply_preset", "shown_tracks",
                 "object_of", "channel_label", "pick_channels", "select_channel",
                 "delete_selected", "copy_selected", "paste", "menu_interpolation",
                 "menu_handles"):
        assert callable(getattr(package, name)), name
