"""Imports point one way: spline ← document, scene ← render ← editor ← command line.

Read from the source (every import statement, those inside functions and
``if TYPE_CHECKING:`` included), and for the menus and dialogs also by
importing them with the application module made unimportable.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imported(path: Path) -> set[str]:
    """Every module ``path`` imports; ``from a.b import c`` counts as a.b and a.b.c
    (c may be a module)."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            names.add(node.module)
            names.update(f"{node.module}.{alias.name}" for alias in node.names)
    return names


def sources(*packages: str) -> list[Path]:
    return sorted(p for package in packages for p in (ROOT / package).rglob("*.py"))


def within(name: str, package: str) -> bool:
    return name == package or name.startswith(package + ".")


def offenders(packages: tuple[str, ...], forbidden: tuple[str, ...],
              allowed: tuple[str, ...] = ()) -> list[str]:
    found = []
    for path in sources(*packages):
        if module_name(path) in allowed:
            continue
        bad = sorted(n for n in imported(path) if any(within(n, f) for f in forbidden))
        if bad:
            found.append(f"{path.relative_to(ROOT)}: {', '.join(bad)}")
    return found


def test_the_collector_sees_every_kind_of_import(tmp_path, monkeypatch):
    """The rules below are only as good as this: a test of the test."""
    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    source = tmp_path / "m.py"
    source.write_text("from typing import TYPE_CHECKING\nimport app.cli\n"
                      "if TYPE_CHECKING:\n    from app.editor.app import EditorApp\n"
                      "def f():\n    from app.editor import app as application\n")
    names = imported(source)
    assert {"app.cli", "app.editor.app", "app.editor"} <= names


@pytest.mark.parametrize("packages, forbidden, allowed", [
    (("spline",), ("app",), ()),
    (("app/render",), ("app.editor", "app.commands", "app.cli"), ()),
    (("app/editor",), ("app.commands", "app.cli"), ()),
    # The application is started by the launcher alone; menus, dialogs and panels are
    # drawn by it and reach it through app.editor.actions.
    (("app",), ("app.editor.app",), ("app.editor.launch",)),
    (("app",), ("app.editor.launch",), ("app.commands.edit",)),
], ids=["spline is pure", "render below editor and CLI", "editor below CLI",
        "only the launcher imports the app", "only `inbetween edit` launches"])
def test_imports_point_one_way(packages, forbidden, allowed):
    assert offenders(packages, forbidden, allowed) == []


def test_menus_and_dialogs_import_without_the_application():
    """Not even indirectly: with ``app.editor.app`` unimportable they still import."""
    code = ("import sys\n"
            "sys.modules['app.editor.app'] = None  # any import of it raises ImportError\n"
            "import app.editor.menus, app.editor.dialogs\n"
            "print('ok')\n")
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0 and proc.stdout.strip() == "ok", proc.stderr


def _strings_outside_docstrings(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    docstrings = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                docstrings.add(id(body[0].value))
    return [node.value for node in ast.walk(tree)
            if isinstance(node, ast.Constant) and isinstance(node.value, str)
            and id(node) not in docstrings]


def test_only_the_cli_words_the_error_line():
    """``inbetween: error: ...`` is written by app.cli.error alone (and its parser):
    a command that printed its own copy could drift from the house format."""
    found = [str(path.relative_to(ROOT)) for path in sources("app")
             if path != ROOT / "app" / "cli.py"
             and any("inbetween: error" in s for s in _strings_outside_docstrings(path))]
    assert found == []
