"""The Properties panel: the selected key, its channel, the selected object or
bone (each animatable property with a key button), and the document settings.

Hover a property and press I to key it, Alt+I to delete its key at the
current frame. Number fields are continuous edits: a whole drag is one undo
step.
"""

from __future__ import annotations

from collections.abc import Callable

from imgui_bundle import imgui

from app.editor import edits as commands
from app.editor import ik_panel, key_edit, onion_panel, retime_dialogs
from app.editor.state import EditorState
from app.validation import JOINT_TYPES
from app.vocabulary import parse_target
from spline.vocabulary import (
    AUTO_HANDLE_TYPES,
    AUTO_SMOOTHING,
    CYCLE_MODES,
    CYCLE_SIDES,
    DERIVED_HANDLE_TYPES,
    EASING_TYPES,
    EASINGS,
    EXTRAPOLATIONS,
    HANDLE_TYPES,
    INTERPOLATIONS,
    cycle_modes,
)

# Drag speed per animatable property (app.validation.OBJECT_PROPERTIES / BONE_PROPERTIES).
PROPERTY_SPEED = {"rotation": 0.5, "opacity": 0.005, "squash": 0.005, "path_offset": 0.002,
                  "scale.x": 0.005, "scale.y": 0.005}
KEY_ON = imgui.ImVec4(0.98, 0.78, 0.25, 1.0)       # a key at this frame
KEY_ANIMATED = imgui.ImVec4(0.45, 0.72, 1.0, 1.0)  # animated, no key here
KEY_OFF = imgui.ImVec4(0.45, 0.45, 0.48, 1.0)
COLOR_FLAGS = int(imgui.ColorEditFlags_.float | imgui.ColorEditFlags_.no_inputs)


def _section(title: str, open_by_default: bool = True) -> bool:
    """A collapsing header in neutral grey (the accent colour means "selected")."""
    style = imgui.get_style()
    base = style.color_(imgui.Col_.button)
    imgui.push_style_color(imgui.Col_.header, base)
    imgui.push_style_color(imgui.Col_.header_hovered, style.color_(imgui.Col_.button_hovered))
    imgui.push_style_color(imgui.Col_.header_active, style.color_(imgui.Col_.button_active))
    flags = imgui.TreeNodeFlags_.default_open.value if open_by_default else 0
    opened = imgui.collapsing_header(title, flags)
    imgui.pop_style_color(3)
    return opened


def _pretty(name: str) -> str:
    return name.replace("_", " ").replace(".", " ").capitalize()


# ---------------------------------------------------------------------------
# Small building blocks
# ---------------------------------------------------------------------------

def _continuous(state: EditorState, label: str, changed: bool, apply: Callable[[], None]) -> None:
    """Bracket a widget's edits as one undo entry (drag from activation to release)."""
    if imgui.is_item_activated():
        state.begin_drag(label)
    if changed:
        apply()
    if imgui.is_item_deactivated():
        state.end_drag()


def _combo(label: str, current: str, options, state: EditorState | None = None,
           pretty: bool = True) -> str | None:
    """A combo of names; returns the newly picked one or None.

    ``options`` is a tuple of names, or a function giving them (called only
    while the combo is open). With ``state``, the combo is recorded as
    ``combo:LABEL`` and each open entry as ``combo:LABEL/OPTION`` (for tests
    and scripts).
    """
    picked = None
    show = _pretty if pretty else str
    opened = imgui.begin_combo(label, show(current), imgui.ComboFlags_.height_largest.value)
    name = f"combo:{label.lstrip('#')}"
    if state is not None:
        state.record_item(name)
    if opened:
        for option in options() if callable(options) else options:
            if imgui.selectable(show(option), option == current)[0] and option != current:
                picked = option
            if state is not None:
                state.record_item(f"{name}/{option}")
        imgui.end_combo()
    return picked


def _row_label(text: str) -> None:
    imgui.table_next_row()
    imgui.table_next_column()
    imgui.align_text_to_frame_padding()
    imgui.text_disabled(text)
    imgui.table_next_column()
    imgui.set_next_item_width(-1)


def _begin_table(name: str, key_column: bool = False) -> bool:
    flags = int(imgui.TableFlags_.sizing_stretch_prop | imgui.TableFlags_.pad_outer_x)
    if not imgui.begin_table(name, 3 if key_column else 2, flags):
        return False
    em = imgui.get_font_size()
    if key_column:
        imgui.table_setup_column("key", imgui.TableColumnFlags_.width_fixed.value,
                                 imgui.get_frame_height())
    imgui.table_setup_column("label", imgui.TableColumnFlags_.width_fixed.value, em * 6.5)
    imgui.table_setup_column("value", imgui.TableColumnFlags_.width_stretch.value)
    return True


def _key_button(state: EditorState, target: str) -> None:
    """Diamond: yellow = key here, blue = animated, grey = not animated. Click toggles."""
    index = state.track_index(target)
    keyed_here = index is not None and \
        key_edit.find_key(state.fcurve(index), state.frame) is not None
    size = imgui.get_frame_height()
    pos = imgui.get_cursor_screen_pos()
    clicked = imgui.invisible_button(f"##key{target}", imgui.ImVec2(size, size))
    state.record_item(f"properties:key:{target}")
    hovered = imgui.is_item_hovered()
    color = KEY_ON if keyed_here else KEY_ANIMATED if index is not None else KEY_OFF
    cx, cy, r = pos.x + size / 2, pos.y + size / 2, size * 0.26
    pts = [imgui.ImVec2(cx, cy - r), imgui.ImVec2(cx + r, cy), imgui.ImVec2(cx, cy + r),
           imgui.ImVec2(cx - r, cy)]
    dl = imgui.get_window_draw_list()
    col = imgui.color_convert_float4_to_u32(color)
    if keyed_here:
        dl.add_convex_poly_filled(pts, col)
    else:
        dl.add_polyline(pts, col, 1.5 if hovered else 1.0, imgui.ImDrawFlags_.closed.value)
    if hovered:
        imgui.set_tooltip("Delete the key at this frame" if keyed_here
                          else "Insert a key at this frame (I)")
    if clicked:
        if keyed_here:
            commands.delete_key(state, target)
        else:
            commands.insert_key(state, target)


def _hover_keys(state: EditorState, target: str) -> None:
    """I / Alt+I over the field just drawn."""
    if not imgui.is_item_hovered() or imgui.get_io().want_text_input:
        return
    if imgui.is_key_pressed(imgui.Key.i, False):
        if imgui.get_io().key_alt:
            commands.delete_key(state, target)
        else:
            commands.insert_key(state, target)
        _Ui.hover_used = True


class _Ui:
    hover_used = False
    rename_buffer: dict[str, str] = {}


def _animatable_row(state: EditorState, target: str, label: str) -> None:
    imgui.table_next_row()
    imgui.table_next_column()
    _key_button(state, target)
    imgui.table_next_column()
    imgui.align_text_to_frame_padding()
    imgui.text_disabled(label)
    imgui.table_next_column()
    imgui.set_next_item_width(-1)
    value = commands.current_value(state, target)
    prop = parse_target(target)[2]
    fmt = "%.1f°" if prop == "rotation" else "%.3f"
    changed, new = imgui.drag_float(f"##{target}", value, PROPERTY_SPEED.get(prop, 0.01),
                                    0.0, 0.0, fmt)
    state.record_item(f"properties:{target}")
    _continuous(state, f"Set {target}", changed,
                lambda: commands.set_value(state, target, new, create_key=True))
    _hover_keys(state, target)


# ---------------------------------------------------------------------------
# The panel
# ---------------------------------------------------------------------------

def draw(state: EditorState) -> None:
    _Ui.hover_used = False
    sel = state.selection
    drawn = False
    if sel.active_key is not None:
        _key_section(state, *sel.active_key)
        drawn = True
    if sel.active_track is not None and 0 <= sel.active_track < len(state.doc.tracks):
        _channel_section(state, sel.active_track)
        drawn = True
    if sel.active_bone is not None:
        _bone_section(state, *sel.active_bone)
        drawn = True
    elif sel.active_object is not None:
        try:
            obj = state.doc.object(sel.active_object)
        except KeyError:
            obj = None
        if obj is not None:
            _object_section(state, obj)
            drawn = True
    if sel.paths:
        name, index = min(sel.paths)
        try:
            _path_section(state, state.doc.path(name), index)
            drawn = True
        except KeyError:
            pass
    if not drawn:
        imgui.text_disabled("Select an object, a bone or a key.")
        imgui.spacing()
    _document_section(state)
    onion_open = _section("Onion Skins", False)
    state.record_item("onion:header")
    if onion_open:
        onion_panel.fields(state)
    # I with nothing hovered in this panel keys the selection's transform.
    if imgui.is_window_hovered() and not _Ui.hover_used and not imgui.get_io().want_text_input \
            and imgui.is_key_pressed(imgui.Key.i, False):
        targets = commands.transform_targets(state)
        with state.edit("Insert keys" if not imgui.get_io().key_alt else "Delete keys"):
            for target in targets:
                if imgui.get_io().key_alt:
                    commands.delete_key(state, target)
                else:
                    commands.insert_key(state, target)


def _key_section(state: EditorState, track_index: int, key_index: int) -> None:
    if track_index >= len(state.doc.tracks):
        return
    track = state.doc.tracks[track_index]
    fc = track.fcurve
    if key_index >= len(fc.keys):
        return
    key = fc.keys[key_index]
    n_sel = len(state.selection.keys)
    title = f"Key  {track.target}" + (f"  (+{n_sel - 1} more)" if n_sel > 1 else "")
    if not _section(f"{title}###keyheader"):
        return
    if not _begin_table("##key"):
        return
    locked = state.is_locked(track_index)
    imgui.begin_disabled(locked)

    def set_key(**fields) -> None:
        with state.edit("Edit key"):
            for name, value in fields.items():
                setattr(key, name, value)
            state.touch([track_index])
            _reselect(state, track_index, key)

    _row_label("Frame")
    changed, frame = imgui.drag_float("##kframe", key.frame, 0.1, 0.0, 0.0, "%.2f")
    state.record_item("properties:key.frame")
    _continuous(state, "Move key", changed, lambda: set_key(frame=frame))
    _row_label("Value")
    changed, value = imgui.drag_float("##kvalue", key.value, 0.01, 0.0, 0.0, "%.4f")
    state.record_item("properties:key.value")
    _continuous(state, "Set key value", changed, lambda: set_key(value=value))

    selected = sorted(state.selection.keys) or [(track_index, key_index)]

    def set_all(label: str, name: str, value) -> None:
        """Interpolation, easing and handle types apply to every selected key."""
        with state.edit(label):
            touched = set()
            for t, k in selected:
                if t < len(state.doc.tracks) and k < len(state.fcurve(t).keys) \
                        and not state.is_locked(t):
                    setattr(state.fcurve(t).keys[k], name, value)
                    touched.add(t)
            state.touch(touched)

    _row_label("Interpolation")
    picked = _combo("##interp", key.interpolation, INTERPOLATIONS, state)
    state.record_item("properties:key.interpolation")
    if picked:
        set_all(f"Interpolation {picked}", "interpolation", picked)
    if key.interpolation in EASING_TYPES:
        _row_label("Easing")
        picked = _combo("##easing", key.easing, EASINGS, state)
        if picked:
            set_all(f"Easing {picked}", "easing", picked)
    if key.interpolation == "back":
        _row_label("Back")
        changed, back = imgui.drag_float("##back", key.back, 0.01, 0.0, 10.0, "%.3f")
        _continuous(state, "Set back", changed, lambda: set_key(back=back))
    if key.interpolation == "elastic":
        _row_label("Amplitude")
        changed, amp = imgui.drag_float("##amp", key.amplitude, 0.01, 0.0, 10.0, "%.3f")
        _continuous(state, "Set amplitude", changed, lambda: set_key(amplitude=amp))
        _row_label("Period")
        changed, period = imgui.drag_float("##period", key.period, 0.05, 0.0, 100.0, "%.2f")
        _continuous(state, "Set period", changed, lambda: set_key(period=period))
    handles = fc.handles()
    hl = handles[key_index][0]
    hr = handles[key_index][1]
    for side, current, pos in (("left", key.handle_left_type, hl),
                               ("right", key.handle_right_type, hr)):
        _row_label(f"{side.capitalize()} handle")
        picked = _combo(f"##h{side}type", current, HANDLE_TYPES, state)
        if picked:
            set_all(f"Handle type {picked}", f"handle_{side}_type", picked)
        _row_label("")
        changed, xy = imgui.drag_float2(f"##h{side}pos", [float(pos[0]), float(pos[1])], 0.02,
                                        0.0, 0.0, "%.3f")
        state.record_item(f"properties:key.handle_{side}")

        def move_handle(side=side, xy=xy) -> None:
            fields = {f"handle_{side}": (float(xy[0]), float(xy[1]))}
            # As in Blender: moving an automatic handle by hand makes it aligned.
            if getattr(key, f"handle_{side}_type") in DERIVED_HANDLE_TYPES:
                fields[f"handle_{side}_type"] = "aligned"
                other = "right" if side == "left" else "left"
                if getattr(key, f"handle_{other}_type") in AUTO_HANDLE_TYPES:
                    fields[f"handle_{other}_type"] = "aligned"
                    o = handles[key_index][1 if other == "right" else 0]
                    fields[f"handle_{other}"] = (float(o[0]), float(o[1]))
            set_key(**fields)

        _continuous(state, f"Move {side} handle", changed, move_handle)
    imgui.end_disabled()
    imgui.end_table()


def _reselect(state: EditorState, track_index: int, key) -> None:
    """Keys re-sort after an edit: follow the edited key to its new index."""
    keys = state.fcurve(track_index).keys
    for i, k in enumerate(keys):
        if k is key:
            others = {(t, j) for t, j in state.selection.keys if t != track_index}
            state.selection.keys = others | {(track_index, i)}
            return


def _channel_section(state: EditorState, index: int) -> None:
    track = state.doc.tracks[index]
    fc = track.fcurve
    if not _section(f"Channel  {track.target}###channel", False):
        return
    if not _begin_table("##channel"):
        return

    def set_curve(label: str, **fields) -> None:
        with state.edit(label):
            for name, value in fields.items():
                setattr(fc, name, value)
            state.touch([index])

    _row_label("Extrapolation")
    picked = _combo("##extrap", fc.extrapolation, EXTRAPOLATIONS, state)
    if picked:
        set_curve(f"Extrapolation {picked}", extrapolation=picked)
    # a missing side shows (and is kept as) the mode the engine gives it
    cycles = dict(zip(CYCLE_SIDES, cycle_modes(fc.cycles), strict=True))
    for side in CYCLE_SIDES:
        _row_label(f"Cycles {side}")
        picked = _combo(f"##cyc{side}", cycles[side], CYCLE_MODES, state)
        if picked:
            new = dict(cycles, **{side: picked})
            value = None if all(v == "none" for v in new.values()) else new
            set_curve(f"Cycles {side} {picked}", cycles=value)
    _row_label("Smoothing")
    picked = _combo("##smooth", fc.auto_smoothing, AUTO_SMOOTHING, state)
    if picked:
        set_curve(f"Auto smoothing {picked}", auto_smoothing=picked)
    imgui.end_table()


def _name_field(state: EditorState, ident: str, name: str, rename: Callable[[str], None]) -> None:
    buf = _Ui.rename_buffer.get(ident, name)
    changed, buf = imgui.input_text(f"##name{ident}", buf,
                                    imgui.InputTextFlags_.enter_returns_true.value)
    state.record_item(f"properties:name:{ident}")
    if imgui.is_item_active():
        _Ui.rename_buffer[ident] = buf
    if changed or imgui.is_item_deactivated_after_edit():
        _Ui.rename_buffer.pop(ident, None)
        try:
            rename(buf)
        except commands.EditRefused as exc:
            state.notify(str(exc))
    elif not imgui.is_item_active():
        _Ui.rename_buffer.pop(ident, None)


def _object_section(state: EditorState, obj) -> None:
    if not _section(f"Object  {obj.name}###object"):
        return
    if _begin_table("##objinfo"):
        _row_label("Name")
        _name_field(state, "object", obj.name,
                    lambda new: commands.rename_object(state, obj.name, new))
        _row_label("Kind")
        imgui.text(obj.kind)
        _row_label("Parent")
        def parents() -> tuple[str, ...]:
            # Not the object itself nor its descendants: that would make a cycle.
            return ("(none)", *(o.name for o in state.doc.objects
                                if obj.name not in commands.ancestors(state.doc, o.name)))

        picked = _combo("##parent", obj.parent or "(none)", parents, state, pretty=False)
        if picked is not None:
            try:
                commands.set_parent(state, obj.name, None if picked == "(none)" else picked)
            except commands.EditRefused as exc:
                state.notify(str(exc))
        _row_label("Colour")
        changed, color = imgui.color_edit3("##color", list(obj.color), COLOR_FLAGS)
        _continuous(state, f"Colour of {obj.name}", changed,
                    lambda: commands.set_attribute(state, obj, "color", tuple(color),
                                                   f"Colour of {obj.name}"))
        _shape_rows(state, obj)
        _pivot_rows(state, obj)
        _mesh_rows(state, obj)
        imgui.end_table()
    imgui.separator_text("Animation")
    if _begin_table("##objprops", key_column=True):
        for prop in obj.props:
            if prop == "path_offset" and obj.follow_path is None:
                continue
            _animatable_row(state, f"{obj.name}/{prop}", _pretty(prop))
        imgui.end_table()
    if state.doc.paths and _begin_table("##objpath"):
        _row_label("Follow path")
        current = obj.follow_path.path if obj.follow_path else "(none)"
        picked = _combo("##follow", current, ("(none)", *(p.name for p in state.doc.paths)),
                        state, pretty=False)
        if picked is not None:
            from app.document import FollowPath

            value = None if picked == "(none)" else FollowPath(
                picked, obj.follow_path.orient if obj.follow_path else False)
            commands.set_attribute(state, obj, "follow_path", value, f"Follow path {picked}")
        if obj.follow_path is not None:
            _row_label("Orient")
            changed, orient = imgui.checkbox("##orient", obj.follow_path.orient)
            if changed:
                from app.document import FollowPath

                commands.set_attribute(state, obj, "follow_path",
                                       FollowPath(obj.follow_path.path, orient), "Orient")
        imgui.end_table()


def _shape_rows(state: EditorState, obj) -> None:
    fields = {"circle": ("radius",), "rectangle": ("width", "height")}.get(obj.kind, ())
    for name in (*fields, "z", "auto_stretch"):
        _row_label(_pretty(name))
        changed, value = imgui.drag_float(f"##{name}", float(getattr(obj, name)), 0.01,
                                          0.0, 0.0, "%.3f")
        if name in fields:
            value = max(value, 1e-3)
        if name == "auto_stretch":
            value = max(value, 0.0)
        _continuous(state, f"{_pretty(name)} of {obj.name}", changed,
                    lambda name=name, value=value: commands.set_attribute(
                        state, obj, name, value, f"{_pretty(name)} of {obj.name}"))


def _pivot_rows(state: EditorState, obj) -> None:
    """The pivot (format ``anchor``): typed or dragged, the shape stays where it is."""
    from app.editor.pivot_tool import bottom_and_centre, pivot_refusal, set_anchor

    if pivot_refusal(obj) is not None:
        return
    for axis, label in enumerate(("Pivot x", "Pivot y")):
        _row_label(label)
        changed, value = imgui.drag_float(f"##anchor{axis}", float(obj.anchor[axis]), 0.01,
                                          0.0, 0.0, "%.3f")
        state.record_item(f"properties:{obj.name}/anchor.{'xy'[axis]}")
        new = list(obj.anchor)
        new[axis] = value
        _continuous(state, f"Set pivot of {obj.name}", changed,
                    lambda new=new: _refusing(state, lambda: set_anchor(state, obj.name, new)))
    _row_label("Pivot to")
    bottom, centre = bottom_and_centre(state, obj)
    if imgui.small_button("Bottom##pivot"):
        _refusing(state, lambda: set_anchor(state, obj.name, bottom,
                                            f"Pivot of {obj.name} to its bottom"))
    state.record_item("properties:pivot:bottom")
    _row_label("")
    if imgui.small_button("Centre##pivot"):
        _refusing(state, lambda: set_anchor(state, obj.name, centre,
                                            f"Pivot of {obj.name} to its centre"))
    state.record_item("properties:pivot:centre")


def _refusing(state: EditorState, edit: Callable[[], None]) -> None:
    try:
        edit()
    except commands.EditRefused as exc:
        state.notify(str(exc))


def _mesh_rows(state: EditorState, obj) -> None:
    """A mesh's texture and binding (bind from the Object menu or Ctrl+P)."""
    if obj.kind != "mesh":
        return
    from app.editor import skin_ops

    _row_label("Texture")
    imgui.text(obj.texture or "(none)")
    _row_label("Vertices")
    imgui.text(f"{len(obj.vertices)} in {len(obj.triangles)} triangles")
    _row_label("Bound to")
    if obj.skin is None:
        imgui.text_disabled("(nothing: select an armature too, Ctrl+P)")
        return
    imgui.text(obj.skin.armature)
    _row_label("Re-bind")
    for method, label in zip(skin_ops.METHODS, ("Automatic", "Rigid"), strict=True):
        if imgui.small_button(f"{label}##rebind"):
            _refusing(state, lambda m=method: skin_ops.bind(state, obj.name,
                                                               obj.skin.armature, m))
        state.record_item(f"properties:rebind:{method}")
        imgui.same_line()
    imgui.new_line()
    _row_label("")
    if imgui.small_button("Unbind"):
        _refusing(state, lambda: skin_ops.unbind(state, obj.name))
    state.record_item("properties:unbind")


#: Bone properties whose plain name would not say what they do.
BONE_LABELS = {"ik_mix": "FK / IK mix", "physics_mix": "Physics mix"}


def _bone_section(state: EditorState, armature: str, bone_name: str) -> None:
    try:
        bone = state.doc.object(armature).bone(bone_name)
    except KeyError:
        return
    if not _section(f"Bone  {armature} / {bone_name}###bone"):
        return
    if _begin_table("##boneinfo"):
        _row_label("Name")
        _name_field(state, "bone", bone.name,
                    lambda new: commands.rename_bone(state, armature, bone.name, new))
        _row_label("Parent")
        _bone_parent_combo(state, armature, bone)
        for axis, label in enumerate(("Head x", "Head y")):
            _row_label(label)
            changed, value = imgui.drag_float(f"##bhead{axis}", float(bone.head[axis]), 0.01,
                                              0.0, 0.0, "%.3f")
            head = list(bone.head)
            head[axis] = value
            _continuous(state, f"Head of {bone.name}", changed,
                        lambda head=head: commands.set_attribute(
                            state, bone, "head", (float(head[0]), float(head[1])),
                            f"Head of {bone.name}"))
        _row_label("Length")
        changed, length = imgui.drag_float("##blen", bone.length, 0.01, 0.0, 0.0, "%.3f")
        _continuous(state, f"Length of {bone.name}", changed,
                    lambda: commands.set_attribute(state, bone, "length", max(length, 1e-3),
                                                   f"Length of {bone.name}"))
        _row_label("Rest rotation")
        changed, rest = imgui.drag_float("##brest", bone.rest_rotation, 0.5, 0.0, 0.0, "%.1f°")
        _continuous(state, f"Rest rotation of {bone.name}", changed,
                    lambda: commands.set_attribute(state, bone, "rest_rotation", rest,
                                                   f"Rest rotation of {bone.name}"))
        imgui.end_table()
    imgui.separator_text("Pose")
    if _begin_table("##boneprops", key_column=True):
        for prop in bone.props:
            _animatable_row(state, f"{armature}/{bone.name}/{prop}",
                            BONE_LABELS.get(prop, _pretty(prop)))
        imgui.end_table()
    ik_panel.fields(state, armature, bone.name)


def _bone_parent_combo(state: EditorState, armature: str, bone) -> None:
    """Re-parent keeping the bone where it is (the edit mode's rule)."""
    from app.editor.armature_edit import reparent_bones

    arm = state.doc.object(armature)

    def options() -> tuple[str, ...]:
        below = {bone.name}
        for b in arm.bones:  # parents come first: one pass finds every descendant
            if b.parent in below:
                below.add(b.name)
        return ("(none)", *(b.name for b in arm.bones if b.name not in below))

    picked = _combo("##boneparent", bone.parent or "(none)", options, state, pretty=False)
    if picked is not None:
        _refusing(state, lambda: reparent_bones(state, armature, [bone.name],
                                                None if picked == "(none)" else picked))


def _joint_of(path, index: int) -> int | None:
    """The joint (interior knot) a bezier control point belongs to, if any."""
    n = len(path.points)
    anchor = index if index % 3 == 0 else (index - 1 if index % 3 == 1 else index + 1)
    anchor %= n
    n_joints = len(path.to_path2d().joints)
    for j in range(n_joints):
        if (3 * (j + 1)) % n == anchor:
            return j
    return None


def _path_section(state: EditorState, path, index: int) -> None:
    from app.document import MotionPath

    if not _section(f"Path  {path.name}###path"):
        return
    if not _begin_table("##path"):
        return

    def replace(p2, label: str) -> None:
        with state.edit(label):
            i = state.doc.paths.index(path)
            state.doc.paths[i] = MotionPath.from_dict({**p2.to_dict(), "name": path.name})
            state.touch([])

    _row_label("Kind")
    imgui.text(path.kind.replace("_", "-"))
    p2 = path.to_path2d()
    points = p2.editable_points()
    if 0 <= index < len(points):
        role = p2.editable_roles()[index]
        _row_label("Point")
        imgui.text(f"{index} ({role})")
        _row_label("Position")
        changed, xy = imgui.drag_float2("##ppos", [float(v) for v in points[index]], 0.02,
                                        0.0, 0.0, "%.3f")
        state.record_item("properties:path.point")

        def move() -> None:
            edited = path.to_path2d()
            edited.move_point(index, (float(xy[0]), float(xy[1])))
            replace(edited, f"Move point of {path.name}")

        _continuous(state, f"Move point of {path.name}", changed, move)
        joint = _joint_of(path, index) if path.kind == "bezier" else None
        if joint is not None:
            _row_label("Joint")
            picked = _combo("##joint", p2.joints[joint], JOINT_TYPES, state)
            if picked:
                edited = path.to_path2d()
                edited.set_joint(joint, picked)
                replace(edited, f"Joint {picked}")
    imgui.end_table()


def _document_section(state: EditorState) -> None:
    doc = state.doc
    opened = _section("Document", False)
    state.record_item("properties:document")
    if not opened:
        return
    if not _begin_table("##doc"):
        return
    _row_label("FPS")
    # A new rate asks whether the timing in seconds or the frame numbers stay (the
    # Timeline's pop-up, app/editor/retime_dialogs.py).
    if imgui.button(f"{float(doc.fps):g} fps...##fps"):
        retime_dialogs.open_fps(state)
    state.record_item("properties:fps")
    _row_label("Frame range")
    changed, rng = imgui.drag_float2("##range", [float(doc.frame_start), float(doc.frame_end)],
                                     0.2, 0.0, 0.0, "%.0f")

    def set_range() -> None:
        start, end = round(rng[0]), round(rng[1])
        with state.edit("Frame range"):
            doc.frame_start, doc.frame_end = float(start), float(max(end, start))
            state.touch([], geometry=True)

    _continuous(state, "Frame range", changed, set_range)
    _row_label("Background")
    changed, bg = imgui.color_edit3("##bg", list(doc.background), COLOR_FLAGS)
    _continuous(state, "Background", changed,
                lambda: commands.set_attribute(state, doc, "background", tuple(bg),
                                               "Background"))
    _row_label("Camera centre")
    changed, c = imgui.drag_float2("##camc", list(doc.camera.center), 0.05, 0.0, 0.0, "%.2f")
    _continuous(state, "Camera", changed,
                lambda: commands.set_attribute(state, doc.camera, "center", tuple(c), "Camera"))
    _row_label("Camera height")
    changed, h = imgui.drag_float("##camh", float(doc.camera.height), 0.05, 0.01, 1e4, "%.2f")
    _continuous(state, "Camera", changed,
                lambda: commands.set_attribute(state, doc.camera, "height", max(h, 0.01),
                                               "Camera"))
    imgui.end_table()
