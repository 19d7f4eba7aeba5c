"""The Viewport's editing keys (Blender's where Blender has one): Shift+A add, G / R / S
transform, X / Delete delete, Shift+D duplicate, Ctrl+P / Alt+P parent, H / Alt+H hide
and show, F2 rename,
Page Up / Page Down draw order, Tab armature edit mode, Ctrl+Tab weight paint, Y set
pivot, Shift+I / Ctrl+Alt+I add / remove IK. The keys are listed in
:mod:`app.editor.shortcuts` (area "Viewport").
"""

from __future__ import annotations

from dataclasses import dataclass

from imgui_bundle import imgui

from app.editor import add_menu, ik_panel, object_menu, object_ops, skin_ops
from app.editor import edits as commands
from app.editor.edits import EditRefused
from app.editor.viewport_tools import Frame, ViewportTool
from app.validation import DocumentError

K = imgui.Key


def _mods(io) -> tuple[bool, bool, bool]:
    return io.key_ctrl, io.key_shift, io.key_alt


def handle(f: Frame) -> None:
    """Run the key pressed this frame, if it is one of the Viewport's editing keys."""
    from app.editor.transform_modal import TransformTool

    state = f.state
    ctrl, shift, alt = _mods(f.io)
    plain = not (ctrl or shift or alt)
    try:
        if shift and not ctrl and not alt and f.key(K.a):
            add_menu.open_popup()
        elif plain and (f.key(K.g) or f.key(K.r) or f.key(K.s)):
            mode = "move" if f.key(K.g) else "rotate" if f.key(K.r) else "scale"
            tool = TransformTool.start(f, mode)
            if tool is not None:
                state.tool = tool
        elif plain and (f.key(K.x) or f.key(K.delete)):
            if state.selection.bones:
                raise EditRefused("Bones are deleted in armature edit mode (Tab); "
                                  "Alt+A deselects them to delete the armature")
            names = object_ops.delete_selected(state)
            state.notify(f"Deleted {', '.join(names)}")
        elif shift and not ctrl and f.key(K.d):
            copies = object_ops.duplicate_selected(state)
            state.notify(f"Duplicated as {', '.join(copies)}")
            tool = TransformTool.start(f, "move")
            if tool is not None:
                state.tool = tool
        elif ctrl and not alt and not shift and f.key(K.p):
            if _bind_pair(state):
                object_menu.open_parent_popup()  # parent, or bind: Blender asks the same
            else:
                parent = object_ops.parent_selected(state)
                state.notify(f"Parented to {parent}")
        elif alt and not ctrl and f.key(K.p):
            bound = [n for n in state.selection.objects
                     if state.doc.object(n).kind == "mesh"
                     and state.doc.object(n).skin is not None]
            if bound:
                state.notify(skin_ops.unbind_selected(state))
            else:
                names = object_ops.clear_parent_selected(state)
                state.notify(f"Cleared the parent of {', '.join(names)}")
        elif plain and f.key(K.h):
            names = object_ops.selected_objects(state)
            if not names:
                raise EditRefused("H: select the objects to hide")
            f.viewport.hidden.update(names)
            state.selection.clear_scene()
            state.notify(f"Hid {', '.join(names)} (Alt+H shows them again)")
        elif alt and not ctrl and not shift and f.key(K.h):
            shown = sorted(n for n in f.viewport.hidden
                           if any(o.name == n for o in state.doc.objects))
            f.viewport.hidden.clear()
            for n in shown:
                state.selection.objects.add(n)
            state.notify(f"Showed {', '.join(shown)}" if shown else "Nothing is hidden")
        elif plain and f.key(K.f2):
            start_rename(state)
        elif plain and (f.key(K.page_up) or f.key(K.page_down)):
            name = state.selection.active_object
            if name is None:
                raise EditRefused("Select an object to change its draw order")
            step = 1 if f.key(K.page_up) else -1
            if not object_ops.move_in_draw_order(state, name, step):
                state.notify(f"{name} is drawn {'last' if step > 0 else 'first'} already")
        elif not shift and not alt and f.key(K.tab):
            _modes(f, ctrl)
        elif shift and not ctrl and not alt and f.key(K.i):
            state.notify(ik_panel.add_to_selected(state))
        elif ctrl and alt and not shift and f.key(K.i):
            state.notify(ik_panel.remove_from_selected(state))
        elif plain and f.key(K.y):
            from app.editor.pivot_tool import PivotTool

            tool = PivotTool.start(state)
            if tool is not None:
                state.tool = tool
    except (EditRefused, DocumentError) as exc:
        state.notify(str(exc))


def _bind_pair(state) -> bool:
    """A mesh and an armature selected, the armature active (Blender's Ctrl+P to bind)."""
    try:
        _mesh, armature = skin_ops.bind_pair(state)
    except EditRefused:
        return False
    return state.selection.active_object == armature


CONTEXT_POPUP = "Context##viewport"


def open_context_menu() -> None:
    """Right click (no drag in progress): what can be added, and done to the selection."""
    imgui.open_popup(CONTEXT_POPUP)


def draw_popups(state) -> None:
    """The popups these keys open (call every frame inside the Viewport window)."""
    add_menu.draw_popup(state)
    object_menu.draw_parent_popup(state)
    ik_panel.popups(state)
    if imgui.begin_popup(CONTEXT_POPUP):
        if imgui.begin_menu("Add"):
            state.record_item("context:Add")
            add_menu.draw_items(state, "context:Add/")
            imgui.end_menu()
        else:
            state.record_item("context:Add")
        imgui.separator()
        object_menu.draw_items(state, "context:")
        imgui.separator()
        ik_panel.draw_items(state, "context:")  # the Pose menu's items
        imgui.end_popup()


def _modes(f: Frame, ctrl: bool) -> None:
    state = f.state
    if ctrl:
        from app.editor.weight_paint import WeightPaintTool

        tool = WeightPaintTool.start(state)
    else:
        from app.editor.armature_edit import ArmatureEditTool

        tool = ArmatureEditTool.start(state)
    if tool is not None:
        state.tool = tool
        state.notify(tool.hint(state))


# ---------------------------------------------------------------------------
# F2: rename
# ---------------------------------------------------------------------------

def start_rename(state) -> None:
    sel = state.selection
    if sel.active_bone is not None:
        state.tool = RenameTool(sel.active_bone[0], sel.active_bone[1], sel.active_bone[1])
    elif sel.active_object is not None:
        state.tool = RenameTool(sel.active_object, None, sel.active_object)
    else:
        raise EditRefused("Select an object or a bone to rename it")


@dataclass
class RenameTool(ViewportTool):
    """A small popup with the name: Enter renames, Esc leaves it."""

    owner: str
    bone: str | None
    text: str
    _opened: bool = False
    _focus: bool = True
    name = "Rename"
    takes_text = True

    def hint(self, state) -> str:
        return "Rename: type the new name, Enter to rename, Esc to cancel"

    def update(self, f: Frame) -> bool:
        title = "Rename##viewport"
        if not self._opened:
            imgui.open_popup(title)
            self._opened = True
        if not imgui.begin_popup(title):
            return True
        done = False
        if self._focus:
            imgui.set_keyboard_focus_here()
            self._focus = False
        entered, self.text = imgui.input_text(
            "##rename", self.text, imgui.InputTextFlags_.enter_returns_true.value
            | imgui.InputTextFlags_.auto_select_all.value)
        f.state.record_item("viewport:rename")
        if entered:
            try:
                if self.bone is None:
                    commands.rename_object(f.state, self.owner, self.text)
                else:
                    commands.rename_bone(f.state, self.owner, self.bone, self.text)
            except EditRefused as exc:
                f.state.notify(f"Cannot rename: {exc}")
            done = True
        elif imgui.is_key_pressed(K.escape):
            done = True
        if done:
            imgui.close_current_popup()
        imgui.end_popup()
        return done
