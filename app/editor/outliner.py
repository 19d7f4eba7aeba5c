"""The Outliner: objects (with their children and bones), paths and tracks.

Click selects, double-click (or F2) renames in place, dragging an object onto
another parents it (onto the "Scene" row: unparents), the context menu and
Delete remove things. Everything goes through :mod:`app.editor.edits`.
"""

from __future__ import annotations

from imgui_bundle import imgui

from app.editor import edits
from app.editor.state import EditorState

_PAYLOAD = "INBETWEEN_OBJECT"
LEAF = int(imgui.TreeNodeFlags_.leaf | imgui.TreeNodeFlags_.no_tree_push_on_open)


class _Ui:
    """Per-panel transient state (which row is being renamed)."""

    renaming: tuple | None = None
    rename_text: str = ""
    focus: bool = False


_ui = _Ui()

KIND_TAGS = {"empty": "E", "circle": "C", "rectangle": "R", "polygon": "P", "mesh": "M",
             "armature": "A"}


def _refuse(state: EditorState, exc: Exception) -> None:
    state.notify(str(exc))


def _rename_field(state: EditorState, ref: tuple) -> bool:
    """Inline rename; returns True while it is shown (instead of the row)."""
    if _ui.renaming != ref:
        return False
    if _ui.focus:
        imgui.set_keyboard_focus_here()
        _ui.focus = False
    imgui.set_next_item_width(-1)
    done, _ui.rename_text = imgui.input_text(
        f"##rename{ref}", _ui.rename_text,
        int(imgui.InputTextFlags_.enter_returns_true | imgui.InputTextFlags_.auto_select_all))
    state.record_item("outliner:rename")
    if done:
        try:
            kind = ref[0]
            if kind == "object":
                edits.rename_object(state, ref[1], _ui.rename_text)
            elif kind == "bone":
                edits.rename_bone(state, ref[1], ref[2], _ui.rename_text)
            elif kind == "path":
                edits.rename_path(state, ref[1], _ui.rename_text)
        except edits.EditRefused as exc:
            _refuse(state, exc)
        _ui.renaming = None
    elif imgui.is_item_deactivated() or imgui.is_key_pressed(imgui.Key.escape):
        _ui.renaming = None
    return True


def _start_rename(ref: tuple, current: str) -> None:
    _ui.renaming = ref
    _ui.rename_text = current
    _ui.focus = True


def draw(state: EditorState) -> None:
    doc = state.doc
    sel = state.selection
    base = int(imgui.TreeNodeFlags_.open_on_arrow | imgui.TreeNodeFlags_.span_avail_width)
    children: dict[str | None, list] = {}
    for obj in doc.objects:
        children.setdefault(obj.parent, []).append(obj)

    scene_open = imgui.tree_node_ex("Scene", int(imgui.TreeNodeFlags_.default_open
                                                 | imgui.TreeNodeFlags_.span_avail_width))
    state.record_item("outliner:scene")
    _drop_target(state, None)
    _add_context(state)
    if scene_open:
        for obj in children.get(None, []):
            _object_row(state, obj, children, base)
        imgui.tree_pop()

    if doc.paths and imgui.tree_node_ex("Paths", int(imgui.TreeNodeFlags_.default_open)):
        for path in list(doc.paths):
            ref = ("path", path.name)
            if _rename_field(state, ref):
                continue
            flags = base | LEAF
            if any(p == path.name for p, _ in sel.paths):
                flags |= int(imgui.TreeNodeFlags_.selected)
            imgui.tree_node_ex(f"{path.name}  ({path.kind})##path{path.name}", flags)
            state.record_item(f"outliner:path:{path.name}")
            if imgui.is_item_clicked() and not imgui.is_item_toggled_open():
                sel.clear_scene()
                sel.paths = {(path.name, i) for i in range(len(path.points))}
            if imgui.is_item_hovered() and imgui.is_mouse_double_clicked(0):
                _start_rename(ref, path.name)
            if imgui.begin_popup_context_item(f"##ctx{ref}"):
                if imgui.menu_item("Rename", "F2", False)[0]:
                    _start_rename(ref, path.name)
                if imgui.menu_item("Delete", "X", False)[0]:
                    edits.delete_path(state, path.name)
                imgui.end_popup()
        imgui.tree_pop()

    if doc.tracks and imgui.tree_node_ex(f"Tracks ({len(doc.tracks)})##tracks", 0):
        doomed = None
        for i, track in enumerate(doc.tracks):
            flags = base | LEAF
            if sel.active_track == i:
                flags |= int(imgui.TreeNodeFlags_.selected)
            imgui.tree_node_ex(f"{track.target}  [{track.key_count}]##track{i}", flags)
            state.record_item(f"outliner:track:{track.target}")
            if imgui.is_item_clicked():
                sel.active_track = i
                sel.keys = {(i, k) for k in range(track.key_count)}
                sel.handles.clear()
            if imgui.begin_popup_context_item(f"##ctxtrack{i}"):
                if imgui.menu_item("Delete track", "", False)[0]:
                    doomed = i
                imgui.end_popup()
        if doomed is not None:
            edits.delete_tracks(state, [doomed])
        imgui.tree_pop()

    # Keyboard: F2 renames, X / Delete deletes the active object when this panel has focus.
    if imgui.is_window_focused() and _ui.renaming is None and not imgui.get_io().want_text_input:
        active = sel.active_object
        if active is not None and imgui.is_key_pressed(imgui.Key.f2):
            _start_rename(("object", active), active)
        elif active is not None and (imgui.is_key_pressed(imgui.Key.delete)
                                     or imgui.is_key_pressed(imgui.Key.x)):
            edits.delete_object(state, active)


def _object_row(state: EditorState, obj, children: dict, base: int) -> None:
    sel = state.selection
    ref = ("object", obj.name)
    kids = children.get(obj.name, [])
    has_children = bool(kids) or (obj.kind == "armature" and obj.bones)
    if _rename_field(state, ref):
        return
    flags = base | int(imgui.TreeNodeFlags_.default_open)
    if not has_children:
        flags |= int(imgui.TreeNodeFlags_.leaf)
    if obj.name in sel.objects and not sel.bones:
        flags |= int(imgui.TreeNodeFlags_.selected)
    tag = KIND_TAGS.get(obj.kind, "?")
    opened = imgui.tree_node_ex(f"{obj.name}##obj{obj.name}", flags)
    state.record_item(f"outliner:object:{obj.name}")
    # Kind and colour swatch at the right of the row.
    rmin, rmax = imgui.get_item_rect_min(), imgui.get_item_rect_max()
    dl = imgui.get_window_draw_list()
    size = rmax.y - rmin.y
    col = imgui.color_convert_float4_to_u32(imgui.ImVec4(*obj.color, 1.0))
    x = rmax.x - size * 0.9
    dl.add_rect_filled(imgui.ImVec2(x, rmin.y + size * 0.25),
                       imgui.ImVec2(x + size * 0.5, rmax.y - size * 0.25), col, 2.0)
    dl.add_text(imgui.ImVec2(x - size * 0.9, rmin.y + 1),
                imgui.get_color_u32(imgui.Col_.text_disabled), tag)
    if imgui.is_item_clicked() and not imgui.is_item_toggled_open():
        sel.select_object(obj.name, extend=imgui.get_io().key_shift)
    if imgui.is_item_hovered() and imgui.is_mouse_double_clicked(0):
        _start_rename(ref, obj.name)
    if imgui.is_item_hovered(imgui.HoveredFlags_.delay_normal.value):
        n_tracks = sum(1 for t in state.doc.tracks if t.target.startswith(obj.name + "/"))
        imgui.set_tooltip(f"{obj.kind}, {n_tracks} track(s)\n"
                          "Double-click to rename, drag onto another object to parent")
    _drag_source(obj.name)
    _drop_target(state, obj.name)
    _object_context(state, obj)
    if opened:
        for child in kids:
            _object_row(state, child, children, base)
        if obj.kind == "armature":
            _bone_rows(state, obj, base)
        imgui.tree_pop()


def _bone_rows(state: EditorState, arm, base: int) -> None:
    sel = state.selection
    for bone in arm.bones:
        ref = ("bone", arm.name, bone.name)
        if _rename_field(state, ref):
            continue
        flags = base | LEAF
        if (arm.name, bone.name) in sel.bones:
            flags |= int(imgui.TreeNodeFlags_.selected)
        depth = 0
        parent = bone.parent
        while parent is not None and depth < 32:
            depth += 1
            parent = arm.bone(parent).parent
        imgui.tree_node_ex(f"{'  ' * depth}~ {bone.name}##bone{arm.name}/{bone.name}", flags)
        state.record_item(f"outliner:bone:{arm.name}/{bone.name}")
        if imgui.is_item_clicked():
            sel.select_bone(arm.name, bone.name, extend=imgui.get_io().key_shift)
        if imgui.is_item_hovered() and imgui.is_mouse_double_clicked(0):
            _start_rename(ref, bone.name)
        if imgui.begin_popup_context_item(f"##ctx{ref}"):
            if imgui.menu_item("Rename", "F2", False)[0]:
                _start_rename(ref, bone.name)
            imgui.end_popup()


def _drag_source(name: str) -> None:
    if imgui.begin_drag_drop_source():
        imgui.set_drag_drop_payload_py_id(_PAYLOAD, _payload_id(name))
        imgui.text(f"Parent {name} to ...")
        imgui.end_drag_drop_source()


_payload_names: dict[int, str] = {}


def _payload_id(name: str) -> int:
    key = abs(hash(name)) % (1 << 30)
    _payload_names[key] = name
    return key


def _drop_target(state: EditorState, parent: str | None) -> None:
    if imgui.begin_drag_drop_target():
        payload = imgui.accept_drag_drop_payload_py_id(_PAYLOAD)
        if payload is not None:
            child = _payload_names.get(payload.data_id)
            if child is not None and child != parent:
                try:
                    edits.set_parent(state, child, parent)
                except edits.EditRefused as exc:
                    _refuse(state, exc)
        imgui.end_drag_drop_target()


def _add_context(state: EditorState) -> None:
    """Right click on "Scene": the Add menu (new objects go to the 2-D cursor)."""
    from app.editor import add_menu

    if imgui.begin_popup_context_item("##ctxscene"):
        imgui.text_disabled("Add")
        imgui.separator()
        add_menu.draw_items(state, "outliner:add:")
        imgui.end_popup()


def _object_context(state: EditorState, obj) -> None:
    if not imgui.begin_popup_context_item(f"##ctxobj{obj.name}"):
        return
    if imgui.menu_item("Rename", "F2", False)[0]:
        _start_rename(("object", obj.name), obj.name)
    if imgui.begin_menu("Parent to"):
        if imgui.menu_item("(none)", "", obj.parent is None)[0]:
            edits.set_parent(state, obj.name, None)
        blocked = set()
        for other in state.doc.objects:
            if obj.name in edits.ancestors(state.doc, other.name):
                blocked.add(other.name)
        for other in state.doc.objects:
            if other.name in blocked:
                continue
            if imgui.menu_item(other.name, "", obj.parent == other.name)[0]:
                edits.set_parent(state, obj.name, other.name)
        imgui.end_menu()
    imgui.separator()
    if imgui.menu_item("Delete", "X", False)[0]:
        edits.delete_object(state, obj.name)
    imgui.end_popup()
