"""What the Graph Editor and the Dope Sheet share: per-editor panel state, the mouse
press record, the canvas button, box selection, the G-move loop and key diamonds."""

from __future__ import annotations

import weakref
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Generic, TypeVar

import numpy as np
from imgui_bundle import imgui

from app.editor import key_edit as ke
from app.editor import playback
from app.editor.graph_view import GraphView
from app.editor.playback import rgba
from app.editor.state import EditorState, track_fcurve

DRAG_THRESHOLD = 3.0  # pixels a press travels before it becomes a drag

KEY_SELECTED = rgba(1.0, 0.62, 0.16)
BOX_FILL = rgba(1.0, 1.0, 1.0, 0.06)
BOX_LINE = rgba(1.0, 1.0, 1.0, 0.55)

UI = TypeVar("UI")


class PerEditor(Generic[UI]):
    """``ui_for(state)``: one panel state per editor, made on first use, dropped with it."""

    def __init__(self, make: Callable[[], UI]):
        self._make = make
        self._by_state: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()

    def __call__(self, state: EditorState) -> UI:
        ui = self._by_state.get(state)
        if ui is None:
            ui = self._by_state[state] = self._make()
        return ui


@dataclass
class Press:
    """A mouse press on a panel and what it may become."""

    button: int
    x: float
    y: float
    kind: str  # "select", "box", "pan", "scrub", "context"
    hit: tuple | None = None
    extend: bool = False
    subtract: bool = False
    ctrl: bool = False
    moved: bool = False
    last: tuple[float, float] = (0.0, 0.0)

    def box_mode(self) -> str:
        """How a finished box changes the selection: ``set``, ``extend`` or ``subtract``."""
        return "subtract" if self.subtract else ("extend" if self.extend else "set")

    def travelled(self, mx: float, my: float) -> bool:
        """True the first time the mouse has gone past the drag threshold."""
        if self.moved or abs(mx - self.x) + abs(my - self.y) <= DRAG_THRESHOLD:
            return False
        self.moved = True
        return True


@dataclass
class KeyPanelUI:
    """State both key panels keep: the view, the press and the key move in progress."""

    view: GraphView = field(default_factory=GraphView)
    framed: bool = False
    # Until the user pans, zooms or frames the selection, the view keeps showing
    # everything, also when the panel is resized (the first frames lay out docks).
    user_view: bool = False
    box_armed: bool = False  # B pressed: the next left drag draws a box
    press: Press | None = None
    drag: ke.KeyDrag | None = None
    grab: bool = False  # a G move (mouse moves without a button)
    drag_origin: tuple[float, float] = (0.0, 0.0)
    drag_applied: tuple | None = None


def canvas_button(id_: str, width: float, height: float) -> bool:
    """An invisible button taking all three mouse buttons; True while hovered."""
    buttons = (imgui.ButtonFlags_.mouse_button_left | imgui.ButtonFlags_.mouse_button_right
               | imgui.ButtonFlags_.mouse_button_middle)
    imgui.invisible_button(id_, (width, height), buttons)
    return imgui.is_item_hovered()


def popup_open() -> bool:
    return imgui.is_popup_open("", imgui.PopupFlags_.any_popup_id)


# -- selection ------------------------------------------------------------------------
def editable_keys(state: EditorState) -> set[tuple[int, int]]:
    """Selected keys of existing, unlocked tracks."""
    return {(t, k) for t, k in state.selection.keys
            if t < len(state.doc.tracks) and not state.is_locked(t)}


def editable_handles(state: EditorState) -> set[tuple[int, int, str]]:
    return {r for r in state.selection.handles
            if r[0] < len(state.doc.tracks) and not state.is_locked(r[0])}


def combine(current: set, found: set, mode: str) -> set:
    """A selection after a box in ``mode`` (``set``, ``extend``, ``subtract``) found ``found``."""
    if mode == "extend":
        return current | found
    if mode == "subtract":
        return current - found
    return set(found)


def clear_on_miss(state: EditorState, extend: bool) -> None:
    """A click on nothing deselects the keys, unless Shift extends the selection."""
    if not extend:
        state.selection.clear_keys()


def curves_of(state: EditorState) -> list:
    """The document's f-curves, one per track, in track order."""
    return [track_fcurve(t) for t in state.doc.tracks]


# -- moving keys ----------------------------------------------------------------------
def merge_selection(state: EditorState, drag: ke.KeyDrag) -> tuple[set, set]:
    """(keys, handles) selected: the drag's own, plus those of tracks it does not move."""
    keys, handles = drag.selection()
    others_k = {r for r in state.selection.keys if r[0] not in drag.tracks}
    others_h = {r for r in state.selection.handles if r[0] not in drag.tracks}
    return keys | others_k, handles | others_h


def settle_drag(state: EditorState, drag: ke.KeyDrag) -> set[int]:
    """Apply a new drag at zero offset, unsnapped, and update: handle types it
    converted and duplicates it holds are then part of the document from the start."""
    tracks = drag.apply(0.0, 0.0, snap=False)
    state.touch(tracks)
    state.selection.keys, state.selection.handles = merge_selection(state, drag)
    return tracks


def start_move(state: EditorState, ui: KeyPanelUI, drag: ke.KeyDrag, mouse: tuple[float, float]
               ) -> set[int]:
    """Make ``drag`` the panel's move, measured from ``mouse``; the tracks it settled."""
    ui.drag = drag
    ui.drag_origin = mouse
    ui.drag_applied = None
    return settle_drag(state, drag)


def place_move(state: EditorState, ui: KeyPanelUI, applied: tuple,
               apply: Callable[[], set[int]]) -> set[int] | None:
    """Place the move for ``applied`` (its offsets and snapping) by ``apply()``, unless
    it is placed there already; the tracks it changed (None: nothing to do)."""
    if applied == ui.drag_applied:
        return None
    ui.drag_applied = applied
    tracks = apply()
    state.touch(tracks)
    state.selection.keys, state.selection.handles = merge_selection(state, ui.drag)
    return tracks


def end_move(state: EditorState, ui: KeyPanelUI, cancel: bool) -> bool:
    """Keep the move in progress (one undo step) or put everything back; False if none."""
    if ui.drag is None:
        return False
    if cancel:
        held = ke.KeyRefs.capture(curves_of(state), state.selection.keys,
                                  state.selection.handles)
        state.touch(ui.drag.cancel())
        state.selection.keys, state.selection.handles = held.resolve(curves_of(state))
    ui.drag = None
    ui.grab = False
    if cancel:
        state.cancel_drag()
    else:
        state.end_drag()
    return True


# -- the press and the G move ---------------------------------------------------------
def cancel_pressed() -> bool:
    """Esc or a right click: a move in progress goes back."""
    return imgui.is_key_pressed(imgui.Key.escape) or imgui.is_mouse_clicked(
        imgui.MouseButton_.right)


def confirm_pressed() -> bool:
    """A left click or Enter: a G move is placed."""
    return (imgui.is_mouse_clicked(imgui.MouseButton_.left) or imgui.is_key_pressed(imgui.Key.enter)
            or imgui.is_key_pressed(imgui.Key.keypad_enter))


def follow_grab(move: Callable[[], None], finish: Callable[[], None],
                cancel: Callable[[], None]) -> None:
    """One UI frame of a G move: cancel, or follow the mouse and maybe place it."""
    if cancel_pressed():
        cancel()
        return
    move()
    if confirm_pressed():
        finish()


def pan_step(ui: KeyPanelUI, press: Press, mx: float, my: float,
             pan: Callable[[float, float], None]) -> None:
    """Middle drag: ``pan(dx, dy)`` by the mouse motion until the button is let go."""
    ui.user_view = True
    pan(mx - press.last[0], my - press.last[1])
    press.last = (mx, my)
    if not imgui.is_mouse_down(imgui.MouseButton_.middle):
        ui.press = None


def scrub_step(state: EditorState, ui: KeyPanelUI, mx: float) -> None:
    """Left drag on the ruler: the current frame follows the mouse."""
    state.set_frame(playback.frame_under(ui.view, mx))
    if not imgui.is_mouse_down(imgui.MouseButton_.left):
        ui.press = None


def context_step(ui: KeyPanelUI, popup: str, select_under: Callable[[], None]) -> None:
    """Right click: on release, ``select_under()`` the mouse and open the context menu."""
    if imgui.is_mouse_released(imgui.MouseButton_.right):
        ui.press = None
        select_under()
        imgui.open_popup(popup)


# -- keys -----------------------------------------------------------------------------
def pressed(key) -> bool:
    """The key went down this frame (no auto-repeat)."""
    return imgui.is_key_pressed(key, False)


def shared_shortcuts(state: EditorState, ui: KeyPanelUI, io: Any, *, select_all: Callable[[], None],
                     move: Callable[[], bool], duplicate: Callable[[], bool],
                     delete: Callable[[], Any], copy: Callable[[], Any],
                     paste: Callable[[], Any]) -> bool:
    """The keys both panels answer alike (Blender): A / Alt+A select all / none, B box,
    G move, Shift+D duplicate, X / Delete, Ctrl+C / Ctrl+V, Up / Down next / previous
    key. True when one of them was pressed."""
    K = imgui.Key
    ctrl = io.key_ctrl
    if pressed(K.a) and not ctrl:
        if io.key_alt:
            state.selection.clear_keys()
        else:
            select_all()
    elif pressed(K.b) and not ctrl:
        ui.box_armed = True
    elif pressed(K.g) and not ctrl:
        ui.grab = move() or ui.grab  # the keys follow the mouse until a click places them
    elif pressed(K.d) and io.key_shift:
        ui.grab = duplicate() or ui.grab
    elif (pressed(K.x) or pressed(K.delete)) and not ctrl:
        delete()
    elif pressed(K.c) and ctrl:
        copy()
    elif pressed(K.v) and ctrl:
        paste()
    elif pressed(K.up_arrow) or pressed(K.down_arrow):
        playback.jump_to_key(state, forward=pressed(K.up_arrow))
    else:
        return False
    return True


# -- key arrays, shared by the panels ---------------------------------------------
# Per curve: (document revision, frames, values). Both panels read the same keys
# several times a frame; while a drag edits the document, reading them once per
# revision keeps the per-key Python out of all but one of those reads.
_KEY_ARRAYS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def key_arrays(state: EditorState, track: int) -> tuple[np.ndarray, np.ndarray]:
    """Frames and values of a track's keys, shapes (n,) and (n,), read-only arrays
    cached per curve until it changes (``state.curve_revision``)."""
    fc = state.fcurve(track)
    hit = _KEY_ARRAYS.get(fc)
    if hit is not None and hit[0] >= state.curve_revision(fc) and len(hit[1]) == len(fc.keys):
        return hit[1], hit[2]
    frames, values = ke.key_frames(fc), ke.key_values(fc)
    frames.flags.writeable = False
    values.flags.writeable = False
    _KEY_ARRAYS[fc] = (state.revision, frames, values)
    return frames, values


# -- drawing --------------------------------------------------------------------------
def draw_box(dl: Any, press: Press | None) -> None:
    """The rubber band of a box selection being dragged."""
    if press is None or press.kind != "box" or not press.moved:
        return
    mouse = imgui.get_io().mouse_pos
    a = (min(press.x, mouse.x), min(press.y, mouse.y))
    b = (max(press.x, mouse.x), max(press.y, mouse.y))
    dl.add_rect_filled(a, b, BOX_FILL)
    dl.add_rect(a, b, BOX_LINE, 0.0, 1.0)


def draw_diamonds(dl: Any, points, r: float, fill: int, outline: int | None = None,
                  rim: float = 1.2) -> None:
    """Key diamonds of half-diagonal ``r`` at (x, y) points, framed ``rim`` px wide in
    ``outline`` (none: no frame)."""
    quad = dl.add_quad_filled
    if outline is None:
        for x, y in points:
            quad((x - r, y), (x, y - r), (x + r, y), (x, y + r), fill)
        return
    o = r + rim
    for x, y in points:
        quad((x - o, y), (x, y - o), (x + o, y), (x, y + o), outline)
        quad((x - r, y), (x, y - r), (x + r, y), (x, y + r), fill)
