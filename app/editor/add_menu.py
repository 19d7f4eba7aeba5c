"""The Add menu: the same items in the menu bar (``Add``) and under Shift+A in the Viewport.

Shapes, empties and armatures appear at once at the 2-D cursor (Shift+right
click in the Viewport places it; the view centre until then). The polygon and
the motion path start a Viewport tool that makes them from clicks; a mesh from
an image asks for the image file first. Each item's rectangle is recorded as
``add:LABEL`` (tests and scripts click them by name).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from imgui_bundle import imgui

from app.editor import add_objects
from app.editor.edits import EditRefused
from app.editor.state import EditorState
from app.editor.viewport_tools import Frame, PenTool, PolygonTool, ViewportTool
from app.validation import DocumentError

POPUP_ID = "Add##viewport"


def cursor_point(state: EditorState) -> np.ndarray:
    """Where new things go: the 2-D cursor, else the document camera's centre."""
    cursor = getattr(state, "cursor", None)
    if cursor is None:
        cursor = state.doc.camera.center
    return np.asarray(cursor, float)


def _instant(make: Callable[[EditorState, np.ndarray], str]) -> Callable[[EditorState], None]:
    def run(state: EditorState) -> None:
        try:
            name = make(state, cursor_point(state))
        except (EditRefused, DocumentError) as exc:
            state.notify(str(exc))
            return
        state.notify(f"Added {name}")
    return run


def start_tool(state: EditorState, tool: ViewportTool) -> None:
    """Make ``tool`` the Viewport's tool (the one before is left unfinished)."""
    old = getattr(state, "tool", None)
    if old is not None:
        old.cancel(state)
    state.tool = tool
    # The Viewport's corner keeps the tool's live hint; the status bar says it started.
    state.notify(f"{tool.name}: see the Viewport for its keys (Enter finishes, Esc cancels)")


def _polygon(state: EditorState) -> None:
    start_tool(state, PolygonTool())


def _path(state: EditorState) -> None:
    followers = sorted(n for n in state.selection.objects
                       if state.doc.object(n).kind != "armature")
    start_tool(state, PenTool(followers=followers))


def _image(state: EditorState) -> None:
    if state.path is None:
        state.notify("Save the document first: an image is named relative to its folder")
        return
    start_tool(state, ImagePrompt())


#: (label, what it does) in menu order.
ITEMS: tuple[tuple[str, Callable[[EditorState], None]], ...] = (
    ("Empty", _instant(add_objects.add_empty)),
    ("Circle", _instant(add_objects.add_circle)),
    ("Rectangle", _instant(add_objects.add_rectangle)),
    ("Polygon", _polygon),
    ("Mesh from Image...", _image),
    ("Armature", _instant(add_objects.add_armature)),
    ("Motion Path", _path),
)


def run_item(state: EditorState, label: str) -> None:
    dict(ITEMS)[label](state)


def draw_items(state: EditorState, prefix: str = "add:") -> None:
    """The items, inside an open menu or popup."""
    for label, action in ITEMS:
        clicked = imgui.menu_item(label, "", False)[0]
        state.record_item(f"{prefix}{label}")
        if clicked:
            action(state)


def open_popup() -> None:
    imgui.open_popup(POPUP_ID)


def draw_popup(state: EditorState) -> None:
    """The Shift+A popup (call every frame inside the Viewport window)."""
    if imgui.begin_popup(POPUP_ID):
        imgui.text_disabled("Add")
        imgui.separator()
        draw_items(state)
        imgui.end_popup()


# ---------------------------------------------------------------------------
# Mesh from Image: the file to use
# ---------------------------------------------------------------------------

@dataclass
class ImagePrompt(ViewportTool):
    """A small modal asking for the image file (a path relative to the document's
    folder, or absolute inside it)."""

    text: str = ""
    outline: bool = True
    _opened: bool = False
    _focus: bool = True
    problem: str = field(default="")
    name = "Mesh from Image"
    takes_text = True

    def hint(self, state: EditorState) -> str:
        return "Mesh from Image: type the PNG's path (relative to the document), Enter adds it"

    def update(self, f: Frame) -> bool:
        state = f.state
        title = "Mesh from Image##prompt"
        if not self._opened:
            imgui.open_popup(title)
            self._opened = True
        done = False
        if imgui.begin_popup_modal(title, None,
                                   imgui.WindowFlags_.always_auto_resize.value)[0]:
            imgui.text("Image file (PNG), relative to the document's folder:")
            if self._focus:
                imgui.set_keyboard_focus_here()
                self._focus = False
            imgui.set_next_item_width(imgui.get_font_size() * 28)
            entered, self.text = imgui.input_text("##image_path", self.text,
                                                  imgui.InputTextFlags_.enter_returns_true.value)
            state.record_item("add:image:path")
            _, self.outline = imgui.checkbox("Outline from alpha", self.outline)
            state.record_item("add:image:outline")
            if self.problem:
                imgui.text_colored(imgui.ImVec4(1.0, 0.45, 0.4, 1.0), self.problem)
            ok = imgui.button("Add")
            state.record_item("add:image:ok")
            imgui.same_line()
            cancel = imgui.button("Cancel") or imgui.is_key_pressed(imgui.Key.escape)
            state.record_item("add:image:cancel")
            if (ok or entered) and self.text.strip():
                done = self._add(state)
            elif cancel:
                done = True
            if done:
                imgui.close_current_popup()
            imgui.end_popup()
        else:
            done = True
        return done

    def _add(self, state: EditorState) -> bool:
        typed = Path(self.text.strip()).expanduser()
        image = typed if typed.is_absolute() else state.path.resolve().parent / typed
        try:
            name = add_objects.add_mesh_from_image(state, image, cursor_point(state),
                                                    outline=self.outline)
        except EditRefused as exc:
            self.problem = str(exc)
            state.notify(str(exc))
            return False
        state.notify(f"Added {name}")
        return True
