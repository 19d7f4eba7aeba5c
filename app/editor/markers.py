"""Timeline markers (``Document.markers``): named frames, as Blender's.

M adds ``F_<frame>`` at the current frame (nothing if a marker is there already) and
selects it alone; a marker is dragged in whole frames in the Timeline's marker row,
renamed with F2 or a double click, deleted with X / Delete over the row; Jump to
Previous / Next Marker move the current frame. Every change is one undo step. Every
time-based panel draws them (:func:`draw_lines`), the Timeline also their row
(:func:`draw_row`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from imgui_bundle import imgui

from app.editor import panel_common as pc
from app.editor.playback import rgba
from app.editor.state import EditorState

ROW_HEIGHT = 20.0
PICK_PX = 7.0
RENAME_POPUP = "##marker_rename"
SAME_FRAME = 1e-6

LINE = rgba(0.95, 0.95, 0.95, 0.22)
LINE_SELECTED = rgba(1.0, 0.75, 0.35, 0.55)
ROW_BG = rgba(0.16, 0.16, 0.17)
FILL = rgba(0.85, 0.85, 0.86)
FILL_SELECTED = rgba(1.0, 0.72, 0.25)
TEXT = rgba(0.86, 0.86, 0.87)


@dataclass
class MarkerUI:
    selected: set[int] = field(default_factory=set)
    # A drag in progress: (mouse x where it began, the frames of the markers then).
    drag: tuple[float, dict[int, float]] | None = None
    rename: int | None = None  # the marker whose name the rename pop-up edits
    rename_text: str = ""
    focus_rename: bool = False


ui_for = pc.PerEditor(MarkerUI)


def markers(state: EditorState) -> list:
    return state.doc.markers


def _prune(state: EditorState) -> MarkerUI:
    """The marker UI with indices the document no longer has dropped (after undo...)."""
    ui = ui_for(state)
    n = len(markers(state))
    ui.selected = {i for i in ui.selected if i < n}
    if ui.rename is not None and ui.rename >= n:
        ui.rename = None
    return ui


# -- edits ----------------------------------------------------------------------------
def add_marker(state: EditorState, frame: float | None = None, name: str | None = None
               ) -> int | None:
    """Add a marker (default: at the current frame, named ``F_<frame>``) and select it
    alone; None (nothing changed) if one is at that frame already."""
    from app.document import Marker

    frame = float(state.frame if frame is None else frame)
    for m in markers(state):
        if abs(m.frame - frame) < SAME_FRAME:
            return None
    name = name or f"F_{frame:g}"
    with state.edit("Add marker"):
        markers(state).append(Marker(name, frame))
        state.touch([])
    index = len(markers(state)) - 1
    ui_for(state).selected = {index}
    return index


def rename_marker(state: EditorState, index: int, name: str) -> bool:
    """Give marker ``index`` a new name (one undo step); an empty name is refused."""
    name = name.strip()
    if not name:
        state.notify("Rename marker: the name must not be empty; nothing changed")
        return False
    if not 0 <= index < len(markers(state)) or markers(state)[index].name == name:
        return False
    with state.edit("Rename marker"):
        markers(state)[index].name = name
        state.touch([])
    return True


def delete_selected(state: EditorState) -> int:
    ui = _prune(state)
    if not ui.selected:
        return 0
    gone = sorted(ui.selected, reverse=True)
    with state.edit("Delete markers"):
        for i in gone:
            del markers(state)[i]
        state.touch([])
    ui.selected = set()
    return len(gone)


def jump(state: EditorState, forward: bool) -> bool:
    """Move the current frame to the next (previous) marker; False if there is none."""
    frames = sorted(m.frame for m in markers(state))
    if forward:
        later = [f for f in frames if f > state.frame + SAME_FRAME]
        target = later[0] if later else None
    else:
        earlier = [f for f in frames if f < state.frame - SAME_FRAME]
        target = earlier[-1] if earlier else None
    if target is None:
        return False
    state.set_frame(target)
    return True


def begin_drag(state: EditorState, mouse_x: float) -> bool:
    ui = _prune(state)
    if not ui.selected:
        return False
    state.begin_drag("Move markers")
    ui.drag = (float(mouse_x), {i: markers(state)[i].frame for i in ui.selected})
    return True


def drag_to(state: EditorState, view, mouse_x: float) -> None:
    """Place the dragged markers as if the mouse were at ``mouse_x`` (whole frames)."""
    ui = ui_for(state)
    if ui.drag is None:
        return
    x0, starts = ui.drag
    shift = round((mouse_x - x0) / view.px_per_frame)
    for i, f in starts.items():
        if i < len(markers(state)):
            markers(state)[i].frame = f + shift
    state.touch([])


def end_drag(state: EditorState, cancel: bool = False) -> None:
    ui = ui_for(state)
    if ui.drag is None:
        return
    if cancel:
        for i, f in ui.drag[1].items():
            if i < len(markers(state)):
                markers(state)[i].frame = f
        state.touch([])
        state.cancel_drag()
    else:
        state.end_drag()
    ui.drag = None


# -- picking ---------------------------------------------------------------------------
def pick(state: EditorState, view, x: float) -> int | None:
    """The marker drawn nearest pixel column ``x`` (within PICK_PX), if any."""
    best, best_d = None, PICK_PX
    for i, m in enumerate(markers(state)):
        d = abs(float(view.frame_to_x(m.frame)) - x)
        if d <= best_d:
            best, best_d = i, d
    return best


def marker_screen_x(state: EditorState, view, index: int) -> float:
    return float(view.frame_to_x(markers(state)[index].frame))


def start_rename(state: EditorState, index: int) -> None:
    ui = ui_for(state)
    ui.rename = index
    ui.rename_text = markers(state)[index].name
    ui.focus_rename = True
    imgui.open_popup(RENAME_POPUP)


def rename_popup(state: EditorState) -> None:
    """The rename pop-up (F2 / double click), drawn by the panel that opened it."""
    ui = _prune(state)
    if not imgui.begin_popup(RENAME_POPUP):
        return
    if ui.rename is None:
        imgui.close_current_popup()
        imgui.end_popup()
        return
    imgui.text("Rename Marker")
    if ui.focus_rename:
        imgui.set_keyboard_focus_here()
        ui.focus_rename = False
    imgui.set_next_item_width(180)
    entered, ui.rename_text = imgui.input_text(
        "##marker_name", ui.rename_text, imgui.InputTextFlags_.enter_returns_true)
    state.record_item("marker:rename:field")
    if entered or imgui.button("OK"):
        rename_marker(state, ui.rename, ui.rename_text)
        ui.rename = None
        imgui.close_current_popup()
    state.record_item("marker:rename:ok")
    imgui.end_popup()


# -- the Timeline's marker row ----------------------------------------------------------
def row_interact(state: EditorState, view, rect: tuple[float, float, float, float],
                 mx: float, my: float, io) -> bool:
    """Mouse and keys over the marker row ``rect``; True when it took the input."""
    ui = _prune(state)
    if ui.drag is not None and not state.dragging:  # undone (Ctrl+Z) while dragging
        ui.drag = None
    if ui.drag is not None:
        if pc.cancel_pressed():
            end_drag(state, cancel=True)
        else:
            drag_to(state, view, mx)
            if not imgui.is_mouse_down(imgui.MouseButton_.left):
                end_drag(state)
        return True
    x0, y0, x1, y1 = rect
    if not (x0 <= mx <= x1 and y0 <= my <= y1):
        return False
    hit = pick(state, view, mx)
    if imgui.is_mouse_double_clicked(imgui.MouseButton_.left) and hit is not None:
        start_rename(state, hit)
        return True
    if imgui.is_mouse_clicked(imgui.MouseButton_.left):
        if hit is None:
            if not io.key_shift:
                ui.selected = set()
        elif io.key_shift:
            ui.selected ^= {hit}
        else:
            if hit not in ui.selected:
                ui.selected = {hit}
            begin_drag(state, mx)
        return True
    if pc.pressed(imgui.Key.x) or pc.pressed(imgui.Key.delete):
        delete_selected(state)
        return True
    return False


def shortcuts(state: EditorState, io) -> bool:
    """M (add) and F2 (rename the selected marker) anywhere over the Timeline."""
    if io.key_ctrl or io.key_alt:
        return False
    if pc.pressed(imgui.Key.m):
        add_marker(state)
        return True
    if pc.pressed(imgui.Key.f2):
        ui = _prune(state)
        if ui.selected:
            start_rename(state, min(ui.selected))
            return True
    return False


# -- drawing -------------------------------------------------------------------------
def draw_lines(dl, state: EditorState, view, y0: float, y1: float) -> None:
    """A thin line at every marker across a time-based panel (the caller clips)."""
    sel = ui_for(state).selected
    for i, m in enumerate(markers(state)):
        x = float(view.frame_to_x(m.frame))
        if view.x0 - 2 <= x <= view.x0 + view.width + 2:
            dl.add_line((x, y0), (x, y1), LINE_SELECTED if i in sel else LINE, 1.0)


def draw_row(dl, state: EditorState, view, x0: float, y0: float, x1: float) -> None:
    """The marker row: a triangle and the name of each marker."""
    y1 = y0 + ROW_HEIGHT
    dl.add_rect_filled((x0, y0), (x1, y1), ROW_BG)
    sel = ui_for(state).selected
    for i, m in enumerate(markers(state)):
        x = float(view.frame_to_x(m.frame))
        if x < x0 - 100 or x > x1 + 2:
            continue
        fill = FILL_SELECTED if i in sel else FILL
        dl.add_triangle_filled((x - 5, y0 + 3), (x + 5, y0 + 3), (x, y0 + 11), fill)
        dl.add_line((x, y0 + 11), (x, y1 - 2), fill, 1.0)
        dl.add_text((x + 6, y0 + 3), fill if i in sel else TEXT, m.name)
