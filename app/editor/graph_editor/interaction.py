"""Mouse and keys on the canvas, following Blender (see ``app/editor/shortcuts.py``).

A press becomes a pan (middle), a scrub (left on the ruler), a click or a move
(left on a key or handle), a box (left on empty space) or the context menu
(right); the wheel zooms. Keys open the T / Ctrl+E / V / Shift+E menus, frame
the view, insert keys and share the rest with the Timeline (``panel_common``).
"""

from __future__ import annotations

from typing import Any

from imgui_bundle import imgui

from app.editor import panel_common as pc
from app.editor import playback, timing_menus
from app.editor.graph_editor import menus as m
from app.editor.graph_editor import timing
from app.editor.graph_editor.framing import frame
from app.editor.graph_editor.model import GraphEditorUI
from app.editor.graph_editor.moving import (
    apply_move,
    begin_move,
    cancel_move,
    duplicate_selected,
    finish_move,
    grab_frame,
)
from app.editor.graph_editor.operations import (
    copy_selected,
    delete_selected,
    insert_key_at_mouse,
    insert_keys_at_frame,
    paste,
)
from app.editor.graph_editor.picking import (
    click_select,
    curve_at,
    hit_selected,
    pick,
    select_all,
    select_box,
    select_curve,
)
from app.editor.panel_common import popup_open
from app.editor.state import EditorState


def interact(state: EditorState, ui: GraphEditorUI, drawn: list[int], hovered: bool) -> None:
    io = imgui.get_io()
    mx, my = io.mouse_pos.x, io.mouse_pos.y
    if ui.drag is not None and ui.grab:
        grab_frame(state, ui, mx, my)
        return
    if timing.step(state):
        return
    if hovered and io.mouse_wheel != 0 and ui.press is None:
        _zoom(ui, io, mx, my)
    if hovered and ui.press is None:
        _start_press(state, ui, drawn, mx, my, io)
    if ui.press is not None:
        _continue_press(state, ui, drawn, mx, my, io)
    if hovered and ui.press is None and not io.want_text_input and not popup_open():
        _shortcuts(state, ui, drawn, mx, my, io)


def _zoom(ui: GraphEditorUI, io: Any, mx: float, my: float) -> None:
    """Wheel: zoom time about the mouse (Ctrl: zoom values)."""
    factor = 1.15 ** io.mouse_wheel
    ui.user_view = True
    if io.key_ctrl:
        ui.view.zoom(1.0, factor, mx, my)
    else:
        ui.view.zoom(factor, 1.0, mx, my)


def _start_press(state: EditorState, ui: GraphEditorUI, drawn, mx, my, io) -> None:
    view = ui.view
    if imgui.is_mouse_clicked(imgui.MouseButton_.middle):
        ui.press = pc.Press(2, mx, my, "pan", last=(mx, my))
    elif imgui.is_mouse_clicked(imgui.MouseButton_.left):
        if my < view.y0:
            ui.press = pc.Press(0, mx, my, "scrub")
            state.set_frame(playback.frame_under(view, mx))
            return
        _start_left_press(state, ui, drawn, mx, my, io)
    elif imgui.is_mouse_clicked(imgui.MouseButton_.right):
        if io.key_ctrl and my >= view.y0:
            insert_key_at_mouse(state, mx, my, drawn)
        else:
            ui.press = pc.Press(1, mx, my, "context")


def _start_left_press(state: EditorState, ui: GraphEditorUI, drawn, mx, my, io) -> None:
    """A left press on the curves: on a key or handle (select, maybe move) or a box."""
    hit = None if ui.box_armed else pick(state, mx, my, drawn)
    kind = "box" if ui.box_armed or hit is None else "select"
    ui.box_armed = False
    ui.press = pc.Press(0, mx, my, kind, hit, extend=io.key_shift,
                        subtract=io.key_ctrl and kind == "box", ctrl=io.key_ctrl)
    if hit is not None and (io.key_shift or not hit_selected(state, hit)):
        click_select(state, hit, io.key_shift)


def _continue_press(state: EditorState, ui: GraphEditorUI, drawn, mx, my, io) -> None:
    p = ui.press
    if p.kind == "pan":
        pc.pan_step(ui, p, mx, my, ui.view.pan_pixels)
        return
    if p.kind == "context":
        pc.context_step(ui, m.CONTEXT_POPUP, lambda: _select_for_menu(state, mx, my, drawn))
        return
    if p.kind == "scrub":
        pc.scrub_step(state, ui, mx)
        return
    if p.travelled(mx, my) and p.kind == "select":
        begin_move(state, drawn, mouse=(p.x, p.y))
    if ui.drag is not None:
        if pc.cancel_pressed():
            cancel_move(state)
            ui.press = None
            return
        apply_move(state, ui, mx, my, io.key_ctrl)
    if imgui.is_mouse_released(imgui.MouseButton_.left) or not imgui.is_mouse_down(
        imgui.MouseButton_.left
    ):
        _release(state, ui, drawn, mx, my)


def _select_for_menu(state: EditorState, mx, my, drawn) -> None:
    """A right click on something unselected selects it before the menu opens."""
    hit = pick(state, mx, my, drawn)
    if hit is not None and not hit_selected(state, hit):
        click_select(state, hit, False)


def _release(state: EditorState, ui: GraphEditorUI, drawn, mx, my) -> None:
    p = ui.press
    ui.press = None
    if ui.drag is not None:
        finish_move(state)
    elif p.kind == "box":
        _release_box(state, p, drawn, mx, my)
    elif p.kind == "select" and not p.moved and not p.extend:
        click_select(state, p.hit, False)


def _release_box(state: EditorState, p: pc.Press, drawn, mx, my) -> None:
    """A left press on empty space ends: a box, a Ctrl+click key, a curve click or a miss."""
    if p.moved:
        select_box(state, p.x, p.y, mx, my, p.box_mode(), drawn)
    elif p.ctrl:
        insert_key_at_mouse(state, mx, my, drawn)
    else:
        t = curve_at(state, mx, my, drawn)
        if t is None:
            click_select(state, None, p.extend)
        else:
            select_curve(state, t, p.extend)


def _shortcuts(state: EditorState, ui: GraphEditorUI, drawn, mx, my, io) -> None:
    K, pressed = imgui.Key, pc.pressed
    ctrl, shift = io.key_ctrl, io.key_shift
    if pc.shared_shortcuts(
        state, ui, io,
        select_all=lambda: select_all(state, drawn),
        move=lambda: begin_move(state, drawn, mouse=(mx, my)),
        duplicate=lambda: duplicate_selected(state, drawn),
        delete=lambda: delete_selected(state),
        copy=lambda: copy_selected(state),
        paste=lambda: paste(state),
    ) or timing_menus.shortcuts(state, timing.PANEL, (mx, my), io,
                                lambda mouse: timing.begin_scale(state, mouse)):
        return
    if pressed(K.home):
        frame(state, ui, drawn, selected=False)
    elif pressed(K.keypad_decimal) or (pressed(K.f) and not ctrl):
        frame(state, ui, drawn, selected=True)
    elif pressed(K.t) and not ctrl:
        imgui.open_popup(m.INTERPOLATION_POPUP)
    elif pressed(K.e) and ctrl:
        imgui.open_popup(m.EASING_POPUP)
    elif pressed(K.e) and shift:
        imgui.open_popup(m.EXTRAPOLATION_POPUP)
    elif pressed(K.v) and not ctrl:
        imgui.open_popup(m.HANDLES_POPUP)
    elif pressed(K.i) and not ctrl and not io.key_alt:
        insert_keys_at_frame(state, drawn)

