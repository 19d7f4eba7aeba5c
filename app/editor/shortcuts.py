"""Keyboard shortcuts: one table for dispatch, the menus, the Help window and README.

The keys follow Blender wherever Blender has one. Each entry names the area
where it applies; global entries are dispatched by the application, panel
entries by the panel under the mouse. The global entries' actions, with the
few commands only a menu runs, are the application's commands
(:data:`COMMANDS`, run through :class:`app.editor.actions.Actions`): a menu
item shows the same keys its command has here.
"""

from __future__ import annotations

from dataclasses import dataclass

from imgui_bundle import imgui


@dataclass(frozen=True)
class Shortcut:
    action: str          # identifier used by the code that dispatches it
    keys: str            # how it is written for people
    description: str
    area: str            # "Global", "Viewport", "Graph Editor", "Timeline", "Properties"
    chord: int = 0       # ImGui key chord (mods | key); 0 = handled by the panel itself


def chord(*parts: imgui.Key) -> int:
    value = 0
    for p in parts:
        value |= int(p)
    return value


K = imgui.Key
CTRL, SHIFT, ALT = K.mod_ctrl, K.mod_shift, K.mod_alt

SHORTCUTS: tuple[Shortcut, ...] = (
    # Global
    Shortcut("new", "Ctrl+N", "New document", "Global", chord(CTRL, K.n)),
    Shortcut("open", "Ctrl+O", "Open a document", "Global", chord(CTRL, K.o)),
    Shortcut("save", "Ctrl+S", "Save", "Global", chord(CTRL, K.s)),
    Shortcut("save_as", "Ctrl+Shift+S", "Save as", "Global", chord(CTRL, SHIFT, K.s)),
    Shortcut("render", "F12", "Render the animation to images", "Global", chord(K.f12)),
    Shortcut("quit", "Ctrl+Q", "Quit", "Global", chord(CTRL, K.q)),
    Shortcut("undo", "Ctrl+Z", "Undo", "Global", chord(CTRL, K.z)),
    Shortcut("redo", "Ctrl+Shift+Z", "Redo", "Global", chord(CTRL, SHIFT, K.z)),
    Shortcut("redo_alt", "Ctrl+Y", "Redo", "Global", chord(CTRL, K.y)),
    Shortcut("history", "Ctrl+Alt+Z", "Undo history", "Global", chord(CTRL, ALT, K.z)),
    Shortcut("play", "Space", "Play / pause", "Global", chord(K.space)),
    Shortcut("prev_frame", "Left", "Previous frame", "Global", chord(K.left_arrow)),
    Shortcut("next_frame", "Right", "Next frame", "Global", chord(K.right_arrow)),
    Shortcut("first_frame", "Shift+Left", "Jump to start", "Global", chord(SHIFT, K.left_arrow)),
    Shortcut("last_frame", "Shift+Right", "Jump to end", "Global", chord(SHIFT, K.right_arrow)),
    Shortcut("help", "F1", "This list of shortcuts", "Global", chord(K.f1)),
    # Viewport
    Shortcut("v_select", "Left click", "Select object / bone / path point (Shift: add)",
             "Viewport"),
    Shortcut("v_select_exact", "Ctrl+click",
             "Select the shape itself, not the animated parent it rides on", "Viewport"),
    Shortcut("v_drag", "Left drag", "Move object, rotate bone, move path point or handle",
             "Viewport"),
    Shortcut("v_cancel", "Right click / Esc", "Cancel the drag in progress", "Viewport"),
    Shortcut("v_pan", "Middle drag", "Pan the view", "Viewport"),
    Shortcut("v_zoom", "Wheel", "Zoom around the cursor", "Viewport"),
    Shortcut("v_home", "Home", "Frame all", "Viewport"),
    Shortcut("v_insert", "I", "Insert keys for the selection's transform", "Viewport"),
    Shortcut("v_delete_key", "Alt+I", "Delete the selection's keys at this frame", "Viewport"),
    Shortcut("v_deselect", "Alt+A", "Deselect all", "Viewport"),
    Shortcut("v_autokey", "Shift+Alt+K", "Toggle auto-key (not Blender: no record button)",
             "Viewport"),
    Shortcut("v_pose_copy", "Ctrl+C / Ctrl+V / Ctrl+Shift+V",
             "Copy the selection's pose / paste it as keys / paste it flipped (.L/.R ...)",
             "Viewport"),
    Shortcut("v_trail", "Drag a trail dot / handle",
             "Move the location keys of that frame / their x and y handles together",
             "Viewport"),
    # Viewport: making a shot (app/editor/viewport_keys.py and the tools it starts)
    Shortcut("v_add", "Shift+A", "Add menu: empty, circle, rectangle, polygon, mesh from image, "
             "armature, motion path", "Viewport"),
    Shortcut("v_context", "Right click", "Context menu: Add, and the Object menu's items",
             "Viewport"),
    Shortcut("v_cursor", "Shift+right click", "Place the 2-D cursor (where new objects go)",
             "Viewport"),
    Shortcut("v_box", "Drag on empty space", "Box select (Shift: add to the selection)",
             "Viewport"),
    Shortcut("v_grab", "G / R / S", "Move / rotate / scale the selection (then X / Y: axis, "
             "a number: exact, Ctrl: snap, Enter: confirm, Esc: cancel)", "Viewport"),
    Shortcut("v_duplicate", "Shift+D", "Duplicate the selected objects and move them",
             "Viewport"),
    Shortcut("v_delete", "X / Delete", "Delete the selected objects (bones in edit mode)",
             "Viewport"),
    Shortcut("v_parent", "Ctrl+P", "Parent to the active object keeping the world transform "
             "(mesh + armature: bind with automatic or rigid weights)", "Viewport"),
    Shortcut("v_clear_parent", "Alt+P", "Clear the parent keeping the world transform "
             "(a bound mesh: unbind)", "Viewport"),
    Shortcut("v_hide", "H / Alt+H", "Hide the selected objects in the Viewport / show all",
             "Viewport"),
    Shortcut("v_rename", "F2", "Rename the active object or bone", "Viewport"),
    Shortcut("v_order", "Page Up / Page Down", "Draw the active object later / earlier",
             "Viewport"),
    Shortcut("v_pivot", "Y", "Set Pivot mode (drag; B bottom, C centre, V vertex, T cursor)",
             "Viewport"),
    Shortcut("v_edit_mode", "Tab", "Armature edit mode (drag: new bone, E: extrude, drag an "
             "end: move it)", "Viewport"),
    Shortcut("v_weight_paint", "Ctrl+Tab", "Weight paint mode on a bound mesh (1/2/3: add / "
             "subtract / smooth, [ ]: radius, B: next bone)", "Viewport"),
    Shortcut("v_add_ik", "Shift+I", "Add IK to the active bone (a target empty at its tail: "
             "drag it or G to pose the chain; Pose menu)", "Viewport"),
    Shortcut("v_remove_ik", "Ctrl+Alt+I", "Remove the IK of the active bone (or of the "
             "selected target)", "Viewport"),
    Shortcut("v_tool_points", "Click / Backspace / Enter / Esc",
             "Polygon and pen tools: add a point / remove the last / finish / cancel "
             "(pen: drag pulls handles, Alt-drag a corner)", "Viewport"),
    # Properties
    Shortcut("p_insert", "I over a field", "Insert a key for the hovered property",
             "Properties"),
    Shortcut("p_delete", "Alt+I over a field", "Delete the hovered property's key",
             "Properties"),
    # Graph Editor (handled by the Graph Editor panel)
    Shortcut("g_select", "Click / Shift+click", "Select keys and handles (Shift: toggle)",
             "Graph Editor"),
    Shortcut("g_box", "Drag on empty space / B", "Box select (Shift: add, Ctrl: remove)",
             "Graph Editor"),
    Shortcut("g_all", "A / Alt+A", "Select all / none", "Graph Editor"),
    Shortcut("g_move", "Drag / G", "Move keys or handles (Ctrl: toggle snapping)",
             "Graph Editor"),
    Shortcut("g_cancel", "Right click / Esc", "Cancel the move", "Graph Editor"),
    Shortcut("g_interp", "T", "Interpolation menu", "Graph Editor"),
    Shortcut("g_ease", "Ctrl+E", "Easing menu", "Graph Editor"),
    Shortcut("g_handle", "V", "Handle type menu", "Graph Editor"),
    Shortcut("g_extrap", "Shift+E", "Extrapolation / cycles menu", "Graph Editor"),
    Shortcut("g_insert", "I", "Insert keys at the current frame", "Graph Editor"),
    Shortcut("g_insert_mouse", "Ctrl+right click", "Insert a key at the mouse",
             "Graph Editor"),
    Shortcut("g_delete", "X / Delete", "Delete selected keys", "Graph Editor"),
    Shortcut("g_dup", "Shift+D", "Duplicate selected keys", "Graph Editor"),
    Shortcut("g_copy", "Ctrl+C / Ctrl+V", "Copy / paste keys", "Graph Editor"),
    Shortcut("g_home", "Home", "Frame all", "Graph Editor"),
    Shortcut("g_frame_sel", "Numpad . / F", "Frame selected", "Graph Editor"),
    Shortcut("g_view", "Middle drag / wheel", "Pan / zoom time (Ctrl+wheel: zoom values)",
             "Graph Editor"),
    Shortcut("g_insert_click", "Ctrl+click", "Insert a key at the mouse", "Graph Editor"),
    Shortcut("g_curve", "Click a curve", "Select all its keys and make it the active channel",
             "Graph Editor"),
    Shortcut("g_jump", "Up / Down", "Jump to the next / previous key", "Graph Editor"),
    Shortcut("g_key_type", "R", "Keyframe type of the selected keys (keyframe, breakdown ...)",
             "Graph Editor"),
    Shortcut("g_scale", "S", "Scale selected keys about the pivot (median / 2-D cursor; "
             "X / Y: frames / values only, a number: exact, Ctrl: steps of 0.1, "
             "Enter / click: apply, Esc: cancel)", "Graph Editor"),
    Shortcut("g_slider", "Alt+D", "Blend: Blend to Neighbor, Breakdown, Ease, Push Pull, "
             "Scale Average ... (drag sideways, a number: percent, Esc: cancel)", "Graph Editor"),
    Shortcut("g_cleanup", "Alt+S", "Clean Up: Smooth, Decimate, Clean Channels, Bake, "
             "Angle Filter", "Graph Editor"),
    # Timeline / Dope Sheet
    Shortcut("t_scrub", "Drag in the ruler", "Scrub the current frame", "Timeline"),
    Shortcut("t_select", "Click / drag / B", "Select keys, box select", "Timeline"),
    Shortcut("t_all", "A / Alt+A", "Select all / none", "Timeline"),
    Shortcut("t_move", "Drag / G", "Move selected keys (Ripple: later keys follow)",
             "Timeline"),
    Shortcut("t_dup", "Shift+D", "Duplicate selected keys", "Timeline"),
    Shortcut("t_copy", "Ctrl+C / Ctrl+V", "Copy / paste keys (also onto other channels)",
             "Timeline"),
    Shortcut("t_delete", "X / Delete", "Delete selected keys", "Timeline"),
    Shortcut("t_interp", "T", "Interpolation menu", "Timeline"),
    Shortcut("t_jump", "Up / Down", "Jump to the next / previous key", "Timeline"),
    Shortcut("t_home", "Home", "Show the whole frame range", "Timeline"),
    Shortcut("t_view", "Middle drag / wheel / Ctrl+wheel",
             "Pan time / scroll rows (zoom when they fit) / zoom time", "Timeline"),
    Shortcut("t_free", "Ctrl while moving", "Move keys off whole frames", "Timeline"),
    Shortcut("t_channels", "Click / Shift+click a channel name", "Pick channels to paste into",
             "Timeline"),
    Shortcut("t_key_type", "R", "Keyframe type of the selected keys (keyframe, breakdown ...)",
             "Timeline"),
    Shortcut("t_scale", "S", "Scale selected keys about the current frame (a number: exact, "
             "Ctrl: steps of 0.1, Enter / click: apply, Esc: cancel)", "Timeline"),
    Shortcut("t_slider", "Alt+D", "Blend: the slider operators, as in the Graph Editor",
             "Timeline"),
    Shortcut("t_cleanup", "Alt+S", "Clean Up: Smooth, Decimate, Clean Channels, Bake, "
             "Angle Filter", "Timeline"),
    Shortcut("t_marker_add", "M", "Add a marker at the current frame", "Timeline"),
    Shortcut("t_marker_edit", "Drag / F2 / double-click / X in the marker row",
             "Move / rename / rename / delete markers", "Timeline"),
    Shortcut("t_sound", "Drag the waveform", "Move the sound's offset (whole frames); the "
             "Sound button attaches or removes one", "Timeline"),
)

AREAS = ("Global", "Viewport", "Properties", "Graph Editor", "Timeline")


def global_shortcuts() -> list[Shortcut]:
    return [s for s in SHORTCUTS if s.area == "Global" and s.chord]


#: Commands a menu runs that no global key does (a panel may have a key of its own
#: for the same thing, e.g. Home frames all in the Viewport).
MENU_ONLY_COMMANDS = ("export", "frame_all", "reset_layout")

#: Every command the application runs by name (see :class:`app.editor.actions.Actions`):
#: the global shortcuts' actions, then the menu-only ones.
COMMANDS: tuple[str, ...] = tuple(dict.fromkeys(
    [s.action for s in global_shortcuts()] + list(MENU_ONLY_COMMANDS)))


def keys_for(action: str) -> str:
    """The shortcut text for a menu item ("" if none)."""
    for s in SHORTCUTS:
        if s.action == action:
            return s.keys
    return ""


# Held down, these repeat (stepping through frames), as in Blender.
REPEATING = {chord(K.left_arrow), chord(K.right_arrow)}


def pressed(action_chord: int) -> bool:
    """True on the frame a chord is pressed (exact modifiers; arrows repeat when held)."""
    if action_chord in REPEATING:
        io = imgui.get_io()
        no_mods = not (io.key_ctrl or io.key_shift or io.key_alt or io.key_super)
        return no_mods and imgui.is_key_pressed(imgui.Key(action_chord), True)
    return imgui.is_key_chord_pressed(action_chord)


def markdown_table() -> str:
    """The shortcut list as a Markdown table (kept in README)."""
    lines = ["| Area | Keys | Action |", "|---|---|---|"]
    for s in SHORTCUTS:
        lines.append(f"| {s.area} | {s.keys} | {s.description} |")
    return "\n".join(lines)
