"""README lists the same shortcuts as the Help window (one table, app/editor/shortcuts.py)."""

from pathlib import Path

from app.editor.shortcuts import SHORTCUTS, markdown_table

README = Path(__file__).resolve().parents[3] / "README.md"


def test_readme_carries_the_shortcut_table():
    text = README.read_text(encoding="utf-8")
    assert markdown_table() in text, (
        "README's shortcut table is out of date: paste the output of "
        "`python -c 'from app.editor.shortcuts import markdown_table; print(markdown_table())'`"
    )
    assert len(SHORTCUTS) > 40
