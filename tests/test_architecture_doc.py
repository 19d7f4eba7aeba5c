"""docs/architecture.md names every module of the engine and the application.

A newcomer finds each file's job there: a module added without its row (or a
row left behind for a module that is gone) fails here, not in a review.
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
#: Packages whose modules are listed by bare name in their package's one row.
LISTED_IN_ONE_ROW = ("app/editor/graph_editor",)


def _modules() -> list[Path]:
    found = []
    for package in ("spline", "app"):
        for path in sorted((ROOT / package).rglob("*.py")):
            if path.name != "__init__.py" and "__pycache__" not in path.parts:
                found.append(path.relative_to(ROOT))
    return found


def _named(module: Path) -> bool:
    folder = module.parent.as_posix()
    if folder in LISTED_IN_ONE_ROW:
        return f"`{module.stem}`" in DOC
    return f"`{module.as_posix()}`" in DOC or f"`{module.name}`" in DOC


def test_every_module_has_a_row():
    missing = [m.as_posix() for m in _modules() if not _named(m)]
    assert missing == []


def test_every_row_names_a_module_that_exists():
    rows = re.findall(r"^\| `([a-z_/]+\.py)` \|", DOC, flags=re.MULTILINE)
    assert rows, "no module rows found"
    names = {m.as_posix() for m in _modules()} | {m.name for m in _modules()}
    names |= {p.relative_to(ROOT).as_posix() for p in ROOT.glob("*/__init__.py")}
    stale = [row for row in rows if row not in names and row != "__init__.py"]
    assert stale == []
