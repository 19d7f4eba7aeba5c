"""The IK tools in the UI: the Pose menu (menu bar, and the Viewport's context menu),
Shift+I / Ctrl+Alt+I, the IK rows of a bone's Properties and the "Bake IK to FK Keys"
dialog. The edits themselves are :mod:`app.editor.ik_tools` (one undo step each);
this module only finds what they apply to and reports the result on the status bar.

The target empty is an ordinary object, so it is selected, dragged and moved with G
like any other; the dashed link from a chain's end to its target is drawn by
:func:`links` / :func:`draw_links` over the Viewport's bones.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from imgui_bundle import imgui

from app.editor import edits as commands
from app.editor import menu_items
from app.editor import panel_common as pc
from app.editor.edits import EditRefused
from app.editor.ik_tools import add_ik, bake_rig, remove_ik
from app.editor.shortcuts import keys_for
from app.editor.state import EditorState
from app.validation import DocumentError

BAKE_POPUP = "Bake IK to FK Keys##bake_ik"
LINK_COLOR = (1.0, 0.78, 0.3, 0.95)
LINK_WIDTH = 1.5           # pixels
DASH_PIXELS = 6.0          # dash and gap length, in screen pixels
TARGET_PIXELS = 11.0       # the diamond on a target


@dataclass
class BakeUI:
    start: float = 1.0
    end: float = 24.0
    tolerance: float = 1e-3
    opening: bool = False  # asked for from a menu: opened by popups() in the Viewport window


ui_for = pc.PerEditor(BakeUI)


# -- what the tools apply to ---------------------------------------------------------

def _constrained_by(state: EditorState, target: str) -> tuple[str, str] | None:
    """The (armature, bone) whose IK reaches for the object ``target``, if one does."""
    for obj in state.doc.objects:
        for bone in obj.bones:
            ik = bone.ik
            if ik is not None and ik.target.kind == "object" and ik.target.name == target:
                return obj.name, bone.name
    return None


def target_objects(doc) -> list[str]:
    """The objects some IK constraint reaches for."""
    return [b.ik.target.name for o in doc.objects for b in o.bones
            if b.ik is not None and b.ik.target.kind == "object"]


def _bone_for(state: EditorState, what: str, or_target: bool = False) -> tuple[str, str]:
    """The active bone; with ``or_target``, else the bone the active object is the IK
    target of (Remove IK with the target selected)."""
    sel = state.selection
    if sel.active_bone is not None:
        return sel.active_bone
    if or_target and sel.active_object is not None:
        ref = _constrained_by(state, sel.active_object)
        if ref is not None:
            return ref
    raise EditRefused(f"{what}: select a bone (click it in the Viewport)")


def add_to_selected(state: EditorState) -> str:
    armature, bone = _bone_for(state, "Add IK")
    name = add_ik(state, armature, bone)
    chain = state.doc.object(armature).bone(bone).ik.chain
    return f"Added IK to {bone} (chain {chain}): drag {name} (or G) to pose it"


def remove_from_selected(state: EditorState) -> str:
    armature, bone = _bone_for(state, "Remove IK", or_target=True)
    remove_ik(state, armature, bone)
    return f"Removed the IK of {bone} (its target stays)"


def open_bake(state: EditorState) -> str:
    if not any(b.ik is not None or b.physics is not None
               for o in state.doc.objects for b in o.bones) \
            and not any(o.physics is not None for o in state.doc.objects):
        raise EditRefused("Bake IK to FK Keys: nothing to bake (no IK or physics)")
    ui = ui_for(state)
    ui.start, ui.end = float(state.doc.frame_start), float(state.doc.frame_end)
    ui.opening = True
    return ""


def bake(state: EditorState, start: float, end: float, tolerance: float) -> bool:
    """Run the bake; False (and a status-bar line, nothing changed) when refused."""
    if not (tolerance > 0):
        state.notify(f"bake: the tolerance must be > 0 (got {tolerance:g}); nothing changed")
        return False
    try:
        count = bake_rig(state, start, end, tolerance=tolerance)
    except (EditRefused, DocumentError) as exc:
        state.notify(f"{exc}; nothing changed")
        return False
    state.notify(f"Baked {count} channel(s) to keys over frames {start:g}..{end:g}")
    return True


#: The Pose menu: (label, shortcut action, what it does → status line).
ITEMS: tuple[tuple[str, str, Callable[[EditorState], str]], ...] = (
    ("Add IK", "v_add_ik", add_to_selected),
    ("Remove IK", "v_remove_ik", remove_from_selected),
    ("Bake IK to FK Keys...", "", open_bake),
)


def run_item(state: EditorState, label: str) -> None:
    menu_items.run_item(state, ITEMS, label)


def draw_items(state: EditorState, prefix: str = "pose:") -> None:
    menu_items.draw_items(state, ITEMS, prefix)


def popups(state: EditorState) -> None:
    """The bake dialog (call every frame inside the Viewport window)."""
    ui = ui_for(state)
    if ui.opening:
        imgui.open_popup(BAKE_POPUP)
        ui.opening = False
    if not imgui.begin_popup(BAKE_POPUP):
        return
    imgui.text("Bake IK and physics to FK keys")
    for label, attr, fmt in (("Start", "start", "%g"), ("End", "end", "%g"),
                             ("Tolerance", "tolerance", "%.4g")):
        imgui.set_next_item_width(110)
        _, value = imgui.input_float(f"{label}##bake", getattr(ui, attr), 0.0, 0.0, fmt)
        setattr(ui, attr, float(value))
        state.record_item(f"bake:{attr}")
    if imgui.button("Bake"):
        if bake(state, ui.start, ui.end, ui.tolerance):
            imgui.close_current_popup()
    state.record_item("bake:ok")
    imgui.same_line()
    if imgui.button("Cancel"):
        imgui.close_current_popup()
    state.record_item("bake:cancel")
    imgui.end_popup()


# -- Properties ----------------------------------------------------------------------

def _ancestry(state: EditorState, armature: str, bone: str) -> int:
    arm = state.doc.object(armature)
    parents = {b.name: b.parent for b in arm.bones}
    depth, name = 0, bone
    while name is not None:
        depth, name = depth + 1, parents[name]
    return depth


def set_field(state: EditorState, armature: str, bone: str, field: str, value) -> None:
    """Set the chain / bend / stretch of a bone's IK (one undo step), checked as the
    loader checks it."""
    ik = state.doc.object(armature).bone(bone).ik
    if ik is None:
        raise EditRefused(f"{bone} has no IK constraint")
    if field == "chain":
        depth = _ancestry(state, armature, bone)
        if not 1 <= int(value) <= depth:
            raise EditRefused(f"IK chain of {bone} must be within 1..{depth} "
                              f"(its ancestry); got {int(value)}")
        value = int(value)
    elif field == "bend":
        if value not in (1, -1):
            raise EditRefused(f"IK bend must be +1 or -1; got {value}")
    elif field == "stretch":
        value = bool(value)
    else:
        raise EditRefused(f"no IK field {field!r}")
    commands.set_attribute(state, ik, field, value, f"IK {field} of {bone}")


def fields(state: EditorState, armature: str, bone_name: str) -> None:
    """The IK rows of the bone's Properties section (the FK/IK mix is among its
    animatable Pose rows, with a key button like the others)."""
    bone = state.doc.object(armature).bone(bone_name)
    imgui.separator_text("Inverse kinematics")
    ik = bone.ik
    if ik is None:
        if imgui.small_button("Add IK"):
            run_item(state, "Add IK")
        state.record_item("properties:add_ik")
        imgui.same_line()
        imgui.text_disabled(f"({keys_for('v_add_ik')}: a target empty at the tail)")
        return

    def refusing(field: str, value) -> None:
        try:
            set_field(state, armature, bone_name, field, value)
        except EditRefused as exc:
            state.notify(str(exc))

    imgui.text_disabled("Target")
    imgui.same_line()
    imgui.text(f"{ik.target.name} ({ik.target.kind})")
    imgui.text_disabled("Chain length")
    imgui.same_line()
    imgui.set_next_item_width(90)
    changed, chain = imgui.input_int("##ik_chain", ik.chain, 1, 1)
    state.record_item("properties:ik_chain")
    if changed:
        refusing("chain", max(1, chain))
    if imgui.radio_button("Bend +##ik", ik.bend == 1) and ik.bend != 1:
        refusing("bend", 1)
    state.record_item("properties:ik_bend+")
    imgui.same_line()
    if imgui.radio_button("Bend -##ik", ik.bend == -1) and ik.bend != -1:
        refusing("bend", -1)
    state.record_item("properties:ik_bend-")
    if ik.pole is not None:
        imgui.same_line()
        imgui.text_disabled(f"(pole {ik.pole.name} decides)")
    clicked, stretch = imgui.checkbox("Stretch##ik", ik.stretch)
    state.record_item("properties:ik_stretch")
    if clicked:
        refusing("stretch", stretch)
    if imgui.small_button("Remove IK"):
        run_item(state, "Remove IK")
    state.record_item("properties:remove_ik")
    imgui.same_line()
    if imgui.small_button("Bake IK to FK Keys..."):
        run_item(state, "Bake IK to FK Keys...")
    state.record_item("properties:bake_ik")


# -- the Viewport's link from chain to target ------------------------------------------

def links(doc, pose) -> list[tuple[np.ndarray, np.ndarray]]:
    """(chain end, target point) in world space for every IK at ``pose``: the end bone's
    tail, and the target object's location or the target bone's head."""
    out = []
    for obj in doc.objects:
        for bone in obj.bones:
            ik = bone.ik
            end = pose.bones.get((obj.name, bone.name))
            if ik is None or end is None:
                continue
            if ik.target.kind == "object":
                world = pose.world.get(ik.target.name)
                point = None if world is None else np.asarray(world)[:2, 2]
            else:
                target = pose.bones.get((obj.name, ik.target.name))
                point = None if target is None else target.head
            if point is not None:
                out.append((np.asarray(end.tail, float), np.asarray(point, float)))
    return out


def dashes(a: np.ndarray, b: np.ndarray, dash: float) -> list[np.ndarray]:
    """The segment a→b as dashes of length ``dash`` with gaps as long, the first at a."""
    length = float(np.hypot(*(b - a)))
    if length == 0.0 or dash <= 0.0:
        return []
    starts = np.arange(0.0, length, 2.0 * dash)
    ends = np.minimum(starts + dash, length)
    u = (b - a) / length
    return [np.array([a + s * u, a + e * u]) for s, e in zip(starts, ends, strict=True)]


def draw_links(state: EditorState, lines, markers, camera) -> None:
    """The dashed links, and a diamond on each target (an empty has no shape of its own
    to see or grab)."""
    pieces, targets = [], []
    dash = DASH_PIXELS / camera.pixels_per_unit
    for a, b in links(state.doc, state.pose):
        pieces.extend(dashes(a, b, dash))
        targets.append(b)
    if pieces:
        lines.draw(pieces, LINK_COLOR, LINK_WIDTH, camera=camera)
    if targets:
        markers.draw(targets, "diamond", TARGET_PIXELS, LINK_COLOR, camera=camera)
