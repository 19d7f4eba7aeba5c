"""Menus built from a table of (label, shortcut action, operation) rows.

The Object and Pose menus appear in the menu bar and in the Viewport's
context menu alike; both draw and run their rows here, so a refusal reads the
same wherever the item was clicked.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from imgui_bundle import imgui

from app.editor.edits import EditRefused
from app.editor.shortcuts import keys_for
from app.editor.state import EditorState
from app.validation import DocumentError

#: One row: the label, the shortcut table's action ("" for none) and the operation,
#: which returns the status line to show ("" for none) or raises a refusal.
MenuItem = tuple[str, str, Callable[[EditorState], str]]


def run_item(state: EditorState, items: Sequence[MenuItem], label: str) -> None:
    """Run the row called ``label``; a refusal becomes the status line, nothing changed."""
    action = next(a for lab, _keys, a in items if lab == label)
    try:
        text = action(state)
    except (EditRefused, DocumentError) as exc:
        state.notify(str(exc))
        return
    if text:
        state.notify(text)


def draw_items(state: EditorState, items: Sequence[MenuItem], prefix: str) -> None:
    """Draw every row as a menu item (its shortcut beside it) and run the one clicked."""
    for label, keys, _action in items:
        clicked = imgui.menu_item(label, keys_for(keys) if keys else "", False)[0]
        state.record_item(f"{prefix}{label}")
        if clicked:
            run_item(state, items, label)
