"""The Object menu (menu bar) and the Ctrl+P popup of the Viewport: what can be done to
the selected objects without the mouse, each item recorded as ``object:LABEL``.
"""

from __future__ import annotations

from collections.abc import Callable

from imgui_bundle import imgui

from app.editor import menu_items, object_ops, skin_ops
from app.editor.add_objects import follow, unfollow
from app.editor.edits import EditRefused
from app.editor.state import EditorState

PARENT_POPUP = "Parent##viewport"


def _pivot(state: EditorState) -> str:
    from app.editor.pivot_tool import PivotTool

    tool = PivotTool.start(state)
    if tool is not None:
        state.tool = tool
        return tool.hint(state)
    return ""


def _edit_mode(state: EditorState) -> str:
    from app.editor.armature_edit import ArmatureEditTool

    tool = ArmatureEditTool.start(state)
    if tool is not None:
        state.tool = tool
        return tool.hint(state)
    return ""


def _weight_paint(state: EditorState) -> str:
    from app.editor.weight_paint import WeightPaintTool

    tool = WeightPaintTool.start(state)
    if tool is not None:
        state.tool = tool
        return tool.hint(state)
    return ""


def follow_selected(state: EditorState) -> str:
    """The selected objects follow the path of a selected path point (or the only path)."""
    paths = sorted({p for p, _ in state.selection.paths})
    if not paths and len(state.doc.paths) == 1:
        paths = [state.doc.paths[0].name]
    if len(paths) != 1:
        raise EditRefused("Follow Path: select the objects and one point of the path")
    names = [n for n in object_ops.selected_objects(state)
             if state.doc.object(n).kind not in ("armature",)]
    follow(state, names, paths[0])
    return f"{', '.join(names)} follow(s) {paths[0]}"


def _unfollow(state: EditorState) -> str:
    names = [n for n in object_ops.selected_objects(state)
             if state.doc.object(n).follow_path is not None]
    if not names:
        raise EditRefused("None of the selected objects follows a path")
    unfollow(state, names)
    return f"{', '.join(names)} no longer follow(s) a path"


def _parent(state: EditorState) -> str:
    return f"Parented to {object_ops.parent_selected(state)}"


def _clear_parent(state: EditorState) -> str:
    return f"Cleared the parent of {', '.join(object_ops.clear_parent_selected(state))}"


def _delete(state: EditorState) -> str:
    return f"Deleted {', '.join(object_ops.delete_selected(state))}"


#: (label, shortcut action, what it does → status line).
ITEMS: tuple[tuple[str, str, Callable[[EditorState], str]], ...] = (
    ("Set Pivot", "v_pivot", _pivot),
    ("Parent (Keep Transform)", "v_parent", _parent),
    ("Clear Parent (Keep Transform)", "v_clear_parent", _clear_parent),
    ("Bind with Automatic Weights", "", lambda s: skin_ops.bind_selected(s, "auto")),
    ("Bind with Rigid Weights", "", lambda s: skin_ops.bind_selected(s, "rigid")),
    ("Unbind", "", skin_ops.unbind_selected),
    ("Follow Path", "", follow_selected),
    ("Clear Follow Path", "", _unfollow),
    ("Armature Edit Mode", "v_edit_mode", _edit_mode),
    ("Weight Paint Mode", "v_weight_paint", _weight_paint),
    ("Delete", "v_delete", _delete),
)


def run_item(state: EditorState, label: str) -> None:
    menu_items.run_item(state, ITEMS, label)


def draw_items(state: EditorState, prefix: str = "object:") -> None:
    menu_items.draw_items(state, ITEMS, prefix)


def open_parent_popup() -> None:
    imgui.open_popup(PARENT_POPUP)


def draw_parent_popup(state: EditorState) -> None:
    """Ctrl+P with a mesh and an armature selected: parent, or bind (as Blender asks)."""
    if imgui.begin_popup(PARENT_POPUP):
        imgui.text_disabled("Parent")
        imgui.separator()
        for label in ("Parent (Keep Transform)", "Bind with Automatic Weights",
                      "Bind with Rigid Weights"):
            clicked = imgui.menu_item(label, "", False)[0]
            state.record_item(f"parent:{label}")
            if clicked:
                run_item(state, label)
        imgui.end_popup()
