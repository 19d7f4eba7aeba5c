"""The Timeline / Dope Sheet panel: transport, frame range, keys as diamonds in rows.

``draw(state)`` runs inside the "Timeline" window. A toolbar (jump / step /
play, loop, current frame, frame range, fps, ripple), then the sheet: a
summary row, one row per object summarising its channels and one row per
track, keys as diamonds. The ruler above scrubs the current frame. Keys are
selected (click, Shift+click, box), moved in whole frames (drag or G, Ctrl:
free; Ripple shifts the later keys of the same channels along), duplicated
(Shift+D), copied and pasted (Ctrl+C / Ctrl+V, onto the picked channels at
the current frame) and deleted (X). Every edit is undoable.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass, field

import numpy as np
from imgui_bundle import imgui

from app.editor import graph_editor as ge
from app.editor import key_edit as ke
from app.editor import (
    key_types,
    markers,
    modal_ops,
    playback,
    retime_dialogs,
    sound,
    time_scale,
    timing_menus,
)
from app.editor import panel_common as pc
from app.editor.channel_colors import channel_colors
from app.editor.graph_view import GraphView
from app.editor.panel_common import editable_keys
from app.editor.playback import RULER_HEIGHT, rgba
from app.editor.state import EditorState

NAME_WIDTH = 200.0
ROW_HEIGHT = 20.0
DIAMOND = 5.5
PICK_RADIUS = 7.0
SUMMARY_ID = "__summary__"
PANEL = "timeline"  # the name modal operators know this panel by

SHEET_BG = rgba(0.205, 0.205, 0.21)
# Row backgrounds by kind; track rows alternate between two shades.
ROW_FILLS = {"summary": rgba(0.30, 0.32, 0.36), "object": rgba(0.26, 0.27, 0.30),
             "track": (rgba(0.215, 0.215, 0.22), rgba(0.225, 0.225, 0.23))}
ROW_ACTIVE = rgba(0.28, 0.47, 0.75, 0.30)
NAME_TEXT, NAME_DIM = rgba(0.86, 0.86, 0.87), rgba(0.62, 0.62, 0.64)
# Diamond fill of a track's keys and of a summary row's, and the outline of both.
KEY_FILL, KEY_SUMMARY = rgba(0.86, 0.86, 0.86), rgba(0.70, 0.72, 0.76)
KEY_OUTLINE = rgba(0.05, 0.05, 0.05)
SPAN_LINE = rgba(0.55, 0.55, 0.58, 0.55)


@dataclass
class Row:
    """One line of the sheet: a summary over tracks or a single track."""

    kind: str  # "summary", "object", "track"
    label: str
    tracks: list[int]
    y: float = 0.0  # top, screen pixels (set while drawing)


@dataclass
class DopeSheetUI(pc.KeyPanelUI):
    view: GraphView = field(default_factory=lambda: GraphView(value_min=0.0, value_max=1.0))
    scroll: float = 0.0
    ripple: bool = False
    fit_width: float = 0.0
    rows: list[Row] = field(default_factory=list)
    area: tuple[float, float, float, float] = (0.0, 0.0, 1.0, 1.0)  # key area rect
    collapsed: set[str] = field(default_factory=set)
    strips: dict = field(default_factory=dict)  # name -> rect of the strips under the rows


ui_for = pc.PerEditor(DopeSheetUI)


def view_for(state: EditorState) -> GraphView:
    """The sheet's time mapping (only its frame axis is used)."""
    return ui_for(state).view


def build_rows(state: EditorState, collapsed: set[str] = frozenset()) -> list[Row]:
    """Summary, then per object its summary row and one row per track."""
    tracks = state.doc.tracks
    rows = [Row("summary", "Summary", list(range(len(tracks))))]
    groups: dict[str, list[int]] = {}
    for i, track in enumerate(tracks):
        groups.setdefault(ge.object_of(track.target), []).append(i)
    for obj, members in groups.items():
        rows.append(Row("object", obj, members))
        if obj in collapsed:
            continue
        for t in members:
            rows.append(Row("track", ge.channel_label(tracks[t].target), [t]))
    return rows


def row_center(state: EditorState, index: int) -> float:
    """Screen y of a row's centre (for tests and tools)."""
    ui = ui_for(state)
    return ui.area[1] + index * ROW_HEIGHT - ui.scroll + ROW_HEIGHT / 2


def track_row(state: EditorState, track: int) -> int | None:
    for i, row in enumerate(ui_for(state).rows):
        if row.kind == "track" and row.tracks == [track]:
            return i
    return None


def key_screen_pos(state: EditorState, track: int, key: int) -> tuple[float, float]:
    """Where a track's key diamond is drawn (screen pixels)."""
    ui = ui_for(state)
    row = track_row(state, track)
    frame = state.fcurve(track).keys[key].frame
    return float(ui.view.frame_to_x(frame)), row_center(state, row if row is not None else 0)


# ---------------------------------------------------------------------------
# The panel
# ---------------------------------------------------------------------------
def draw(state: EditorState) -> None:
    ui = ui_for(state)
    _toolbar(state, ui)
    avail = imgui.get_content_region_avail()
    width, height = max(avail.x, 120.0), max(avail.y, 40.0)
    origin = imgui.get_cursor_screen_pos()
    hovered = pc.canvas_button("##dope_sheet", width, height)
    x0, y0 = origin.x, origin.y
    x1, y1 = x0 + width, y0 + height
    kx0 = x0 + NAME_WIDTH
    # Below the rows: the sound's waveform (when there is one) and the marker row.
    ui.strips = strip_rects(state, kx0, x1, y0, y1)
    ry1 = min((r[1] for r in ui.strips.values()), default=y1)
    ui.area = (kx0, y0 + RULER_HEIGHT, x1, ry1)
    state.record_rect("timeline:sheet", x0, y0, x1, y1)
    state.record_rect("timeline:ruler", kx0, y0, x1, y0 + RULER_HEIGHT)
    state.record_rect("timeline:keys", kx0, y0 + RULER_HEIGHT, x1, ry1)
    for name, rect in ui.strips.items():
        state.record_rect(f"timeline:{name}", *rect)
    ui.view.set_rect(kx0, y0 + RULER_HEIGHT, x1 - kx0, ry1 - y0 - RULER_HEIGHT)
    if not ui.framed or (not ui.user_view and ui.fit_width != width):
        frame_range(state)
        ui.framed = True
        ui.fit_width = width
    ui.rows = build_rows(state, ui.collapsed)
    _clamp_scroll(ui)
    _interact(state, ui, hovered)
    ui.rows = build_rows(state, ui.collapsed)  # an edit may have removed tracks
    _clamp_scroll(ui)
    _draw(state, ui, x0, y0, x1, y1)
    _popups(state, ui)


def strip_rects(state: EditorState, kx0: float, x1: float, y0: float, y1: float
                ) -> dict[str, tuple[float, float, float, float]]:
    """The strips under the rows, bottom up: the markers and the sound, each only when
    the document has some (as Blender shows its marker row)."""
    rects = {}
    top = y1
    if state.doc.markers:
        rects["markers"] = (kx0, y1 - markers.ROW_HEIGHT, x1, y1)
        top -= markers.ROW_HEIGHT
    if state.doc.sound is not None:
        # A short panel keeps most of its height for the rows.
        height = min(sound.STRIP_HEIGHT, max(0.15 * (y1 - y0), 14.0))
        rects["sound"] = (kx0, top - height, x1, top)
    return rects


def frame_range(state: EditorState) -> None:
    """Home: show the scene's frame range."""
    ui = ui_for(state)
    doc = state.doc
    ui.user_view = False
    ui.view.fit(float(doc.frame_start), float(doc.frame_end), 0.0, 1.0, margin_px=24.0)


def _toolbar(state: EditorState, ui: DopeSheetUI) -> None:
    playback.transport(state)
    imgui.same_line()
    imgui.text_disabled("|")
    imgui.same_line()
    playback.frame_fields(state)
    imgui.same_line()
    imgui.text_disabled("|")
    imgui.same_line()
    _, ui.ripple = imgui.checkbox("Ripple", ui.ripple)
    state.record_item("timeline:ripple")
    if imgui.is_item_hovered(imgui.HoveredFlags_.delay_short):
        imgui.set_tooltip("Moving keys also shifts every later key of the same channels")
    for label, name, tip, act in (
            ("<M", "marker_prev", "Jump to the previous marker",
             lambda: markers.jump(state, False)),
            ("M>", "marker_next", "Jump to the next marker", lambda: markers.jump(state, True)),
            ("Sound", "sound_button", "Attach a sound (waveform, playback, scrubbing)",
             lambda: sound.open_popup(state))):
        imgui.same_line()
        if imgui.small_button(f"{label}##{name}"):
            act()
        state.record_item(f"timeline:{name}")
        if imgui.is_item_hovered(imgui.HoveredFlags_.delay_short):
            imgui.set_tooltip(tip)
    sound.popup(state)


def _clamp_scroll(ui: DopeSheetUI) -> None:
    visible = ui.area[3] - ui.area[1]
    content = len(ui.rows) * ROW_HEIGHT
    ui.scroll = float(min(max(ui.scroll, 0.0), max(content - visible + 4, 0.0)))


# ---------------------------------------------------------------------------
# Picking and selection
# ---------------------------------------------------------------------------
def _row_at(ui: DopeSheetUI, y: float) -> int | None:
    i = int((y - ui.area[1] + ui.scroll) // ROW_HEIGHT)
    return i if 0 <= i < len(ui.rows) and y >= ui.area[1] else None


def _row_frames(state: EditorState, row: Row) -> np.ndarray:
    """Frames of the diamonds of a row (unique across tracks for summaries)."""
    if row.kind == "track":
        return ke.key_frames(state.fcurve(row.tracks[0]))
    parts = [ke.key_frames(state.fcurve(t)) for t in row.tracks]
    if not parts:
        return np.zeros(0)
    return np.unique(np.round(np.concatenate(parts), 6))


def keys_at(state: EditorState, row: Row, frame_lo: float, frame_hi: float) -> set[tuple[int, int]]:
    """Keys of a row's tracks whose frame lies in [lo, hi] (with a hair of tolerance)."""
    out = set()
    for t in row.tracks:
        fr = ke.key_frames(state.fcurve(t))
        hit = np.flatnonzero((fr >= frame_lo - 1e-6) & (fr <= frame_hi + 1e-6))
        out.update((t, int(k)) for k in hit)
    return out


def pick(state: EditorState, x: float, y: float) -> tuple[int, float] | None:
    """(row index, frame) of the diamond under a pixel, or None."""
    ui = ui_for(state)
    r = _row_at(ui, y)
    if r is None:
        return None
    frames = _row_frames(state, ui.rows[r])
    if not len(frames):
        return None
    xs = ui.view.frame_to_x(frames)
    i = int(np.argmin(np.abs(xs - x)))
    if abs(xs[i] - x) > PICK_RADIUS:
        return None
    return r, float(frames[i])


def _hit_keys(state: EditorState, hit: tuple[int, float]) -> set[tuple[int, int]]:
    row = ui_for(state).rows[hit[0]]
    return keys_at(state, row, hit[1], hit[1])


def click_select(state: EditorState, hit: tuple[int, float] | None, extend: bool) -> None:
    sel = state.selection
    if hit is None:
        pc.clear_on_miss(state, extend)
        return
    keys = _hit_keys(state, hit)
    if extend:
        sel.keys = ke.toggle(sel.keys, keys)
    else:
        sel.keys, sel.handles = set(keys), set()
    row = ui_for(state).rows[hit[0]]
    ge.pick_channels(state, {t for t, _ in keys}, extend)
    if row.kind == "track":
        sel.active_track = row.tracks[0]


def select_box(state: EditorState, x_a: float, y_a: float, x_b: float, y_b: float,
               mode: str = "set") -> None:
    """Keys of the rows the box touches, between the frames at its left and right edges."""
    ui = ui_for(state)
    xa, xb = sorted((x_a, x_b))
    ya, yb = sorted((y_a, y_b))
    f0, f1 = float(ui.view.x_to_frame(xa)), float(ui.view.x_to_frame(xb))
    first = _row_at(ui, max(ya, ui.area[1]))
    last = _row_at(ui, min(yb, ui.area[3] - 1))
    keys: set[tuple[int, int]] = set()
    if first is not None:
        last = last if last is not None else len(ui.rows) - 1
        for r in range(first, last + 1):
            keys |= keys_at(state, ui.rows[r], f0, f1)
    sel = state.selection
    sel.keys = pc.combine(sel.keys, keys, mode)
    if mode == "set":
        sel.handles = set()
    if keys and mode != "subtract":
        ge.pick_channels(state, {t for t, _ in keys}, mode == "extend")


def _hit_selected(state: EditorState, hit: tuple[int, float]) -> bool:
    keys = _hit_keys(state, hit)
    return bool(keys) and keys <= state.selection.keys


# ---------------------------------------------------------------------------
# Interaction
# ---------------------------------------------------------------------------
def _interact(state: EditorState, ui: DopeSheetUI, hovered: bool) -> None:
    io = imgui.get_io()
    mx, my = io.mouse_pos.x, io.mouse_pos.y
    if ui.drag is not None and ui.grab:
        _grab_frame(state, ui, mx, my)
        return
    if modal_ops.step(state, PANEL):
        return
    row = ui.strips.get("markers")
    if ui.press is None and row is not None and markers.row_interact(state, ui.view, row, mx,
                                                                     my, io):
        return
    strip = ui.strips.get("sound")
    if ui.press is None and strip is not None and sound.strip_interact(state, ui.view, strip,
                                                                       mx, my):
        return
    if hovered and io.mouse_wheel != 0 and ui.press is None:
        fits = len(ui.rows) * ROW_HEIGHT <= ui.area[3] - ui.area[1]
        # The wheel scrolls the rows when they overflow, else it zooms time (Ctrl: always).
        if io.key_ctrl or my < ui.area[1] or fits:
            ui.user_view = True
            ui.view.zoom(1.15 ** io.mouse_wheel, 1.0, max(mx, ui.area[0]), my)
        else:
            ui.scroll -= io.mouse_wheel * ROW_HEIGHT * 2
            _clamp_scroll(ui)
    if hovered and ui.press is None:
        _start_press(state, ui, mx, my, io)
    if ui.press is not None:
        _continue_press(state, ui, mx, my, io)
    if hovered and ui.press is None and not io.want_text_input and not pc.popup_open():
        _shortcuts(state, ui, mx, my, io)


def _start_press(state: EditorState, ui: DopeSheetUI, mx: float, my: float, io) -> None:
    in_names = mx < ui.area[0]
    if imgui.is_mouse_clicked(imgui.MouseButton_.middle):
        ui.press = pc.Press(2, mx, my, "pan", last=(mx, my))
    elif imgui.is_mouse_clicked(imgui.MouseButton_.left):
        if my < ui.area[1]:
            if not in_names:
                ui.press = pc.Press(0, mx, my, "scrub")
                state.set_frame(playback.frame_under(ui.view, mx))
            return
        if in_names:
            _click_name(state, ui, my, io.key_shift)
            return
        hit = None if ui.box_armed else pick(state, mx, my)
        kind = "box" if ui.box_armed or hit is None else "select"
        ui.box_armed = False
        ui.press = pc.Press(0, mx, my, kind, hit, extend=io.key_shift,
                          subtract=io.key_ctrl and kind == "box")
        if hit is not None and (io.key_shift or not _hit_selected(state, hit)):
            click_select(state, hit, io.key_shift)
    elif imgui.is_mouse_clicked(imgui.MouseButton_.right) and not in_names:
        ui.press = pc.Press(1, mx, my, "context")


def _click_name(state: EditorState, ui: DopeSheetUI, my: float, extend: bool) -> None:
    r = _row_at(ui, my)
    if r is None:
        return
    row = ui.rows[r]
    if row.kind == "object":
        # A click on an object row folds or unfolds its channels.
        if row.label in ui.collapsed:
            ui.collapsed.discard(row.label)
        else:
            ui.collapsed.add(row.label)
    elif row.kind == "track":
        ge.select_channel(state, row.tracks[0], extend)


def _continue_press(state: EditorState, ui: DopeSheetUI, mx: float, my: float, io) -> None:
    p = ui.press
    if p.kind == "pan":
        pc.pan_step(ui, p, mx, my, lambda dx, dy: _pan(ui, dx, dy))
        return
    if p.kind == "scrub":
        pc.scrub_step(state, ui, mx)
        return
    if p.kind == "context":
        pc.context_step(ui, "##dope_context", lambda: _select_for_menu(state, mx, my))
        return
    if p.travelled(mx, my) and p.kind == "select":
        begin_move(state, (p.x, p.y))
    if ui.drag is not None:
        if pc.cancel_pressed():
            cancel_move(state)
            ui.press = None
            return
        move_to(state, mx, io.key_ctrl)
    if not imgui.is_mouse_down(imgui.MouseButton_.left):
        ui.press = None
        if ui.drag is not None:
            finish_move(state)
        elif p.kind == "box":
            if p.moved:
                select_box(state, p.x, p.y, mx, my, p.box_mode())
            else:
                click_select(state, None, p.extend)
        elif p.kind == "select" and not p.moved and not p.extend:
            click_select(state, p.hit, False)


def _pan(ui: DopeSheetUI, dx: float, dy: float) -> None:
    """Middle drag: time follows the mouse sideways, the rows scroll up and down."""
    ui.view.pan_pixels(dx, 0.0)
    ui.scroll -= dy
    _clamp_scroll(ui)


def _select_for_menu(state: EditorState, mx: float, my: float) -> None:
    """A right click on an unselected diamond selects it before the menu opens."""
    hit = pick(state, mx, my)
    if hit is not None and not _hit_selected(state, hit):
        click_select(state, hit, False)


def _shortcuts(state: EditorState, ui: DopeSheetUI, mx: float, my: float, io) -> None:
    K, pressed = imgui.Key, pc.pressed
    if pc.shared_shortcuts(
        state, ui, io,
        select_all=lambda: select_all(state),
        move=lambda: begin_move(state, (mx, my)),
        duplicate=lambda: duplicate(state, (mx, my)),
        delete=lambda: ge.delete_selected(state),
        copy=lambda: ge.copy_selected(state),
        paste=lambda: ge.paste(state),
    ):
        return
    if markers.shortcuts(state, io):
        return
    if pressed(K.home):
        frame_range(state)
    elif pressed(K.t) and not io.key_ctrl:
        imgui.open_popup("##dope_interp")
    else:
        timing_menus.shortcuts(state, PANEL, (mx, my), io, lambda m: begin_scale(state, m))


def select_all(state: EditorState) -> None:
    state.selection.keys = {
        (t, k) for t in range(len(state.doc.tracks)) for k in range(len(state.fcurve(t).keys))
    }
    state.selection.handles = set()


def begin_scale(state: EditorState, mouse: tuple[float, float]) -> bool:
    """S: scale the selected keys' frames about the current frame (handles translated,
    frames on whole frames as G; see :mod:`app.editor.time_scale`)."""
    keys = editable_keys(state)
    if not keys:
        return False
    view = ui_for(state).view
    op = time_scale.ScaleKeys(state, keys, (state.frame, 0.0), "time",
                              lambda f, v: (float(view.frame_to_x(f)), 0.0), mouse,
                              snap_frames=True)
    modal_ops.start(state, PANEL, op, mouse)
    return True


# -- moving -------------------------------------------------------------------------------
def begin_move(state: EditorState, mouse: tuple[float, float]) -> bool:
    """Start moving the selected keys in time (drag, G)."""
    ui = ui_for(state)
    keys = editable_keys(state)
    if not keys:
        return False
    state.begin_drag("Move keys (ripple)" if ui.ripple else "Move keys")
    pc.start_move(state, ui, ke.KeyDrag(pc.curves_of(state), keys, ripple=ui.ripple), mouse)
    return True


def move_to(state: EditorState, mx: float, ctrl: bool = False) -> None:
    """Place the move in progress as if the mouse were at column ``mx``."""
    ui = ui_for(state)
    if ui.drag is None:
        return
    dframe = (mx - ui.drag_origin[0]) / ui.view.px_per_frame
    snap = not ctrl
    pc.place_move(state, ui, (dframe, snap), lambda: ui.drag.apply(dframe, 0.0, snap=snap))


def finish_move(state: EditorState) -> None:
    pc.end_move(state, ui_for(state), cancel=False)


def cancel_move(state: EditorState) -> None:
    pc.end_move(state, ui_for(state), cancel=True)


def duplicate(state: EditorState, mouse: tuple[float, float]) -> bool:
    """Shift+D: copies of the selected keys, which then follow the mouse (G)."""
    ui = ui_for(state)
    keys = editable_keys(state)
    if not keys:
        return False
    state.begin_drag("Duplicate keys")
    curves = pc.curves_of(state)
    new_keys, _ = ke.duplicate_keys(curves, keys).resolve(curves)
    state.selection.keys, state.selection.handles = new_keys, set()
    pc.start_move(state, ui, ke.KeyDrag(curves, new_keys, ripple=False), mouse)
    return True


def _grab_frame(state: EditorState, ui: DopeSheetUI, mx: float, my: float) -> None:
    ctrl = imgui.get_io().key_ctrl
    pc.follow_grab(lambda: move_to(state, mx, ctrl),
                   lambda: finish_move(state), lambda: cancel_move(state))


# ---------------------------------------------------------------------------
# Menus
# ---------------------------------------------------------------------------
def _popups(state: EditorState, ui: DopeSheetUI) -> None:
    timing_menus.popups(state, PANEL)
    markers.rename_popup(state)
    if imgui.begin_popup("##dope_interp"):
        ge.menu_interpolation(state)
        imgui.end_popup()
    if imgui.begin_popup("##dope_context"):
        has = bool(editable_keys(state))
        if imgui.begin_menu("Interpolation Mode", has):
            ge.menu_interpolation(state)
            imgui.end_menu()
        if imgui.begin_menu("Handle Type", has):
            ge.menu_handles(state)
            imgui.end_menu()
        timing_menus.context_items(state, PANEL)
        imgui.separator()
        if imgui.menu_item("Copy", "Ctrl+C", False, has)[0]:
            ge.copy_selected(state)
        if imgui.menu_item("Paste", "Ctrl+V", False, bool(state.clipboard))[0]:
            ge.paste(state)
        if imgui.menu_item("Duplicate", "Shift+D", False, has)[0]:
            mouse = imgui.get_io().mouse_pos
            if duplicate(state, (mouse.x, mouse.y)):
                ui.grab = True
        if imgui.menu_item("Delete Keys", "X", False, has)[0]:
            ge.delete_selected(state)
        imgui.separator()
        _marker_items(state)
        imgui.separator()
        if imgui.menu_item("Select All", "A", False)[0]:
            select_all(state)
        ui.ripple = imgui.menu_item("Ripple Moves", "", ui.ripple)[1]
        if imgui.menu_item("View Frame Range", "Home", False)[0]:
            frame_range(state)
        imgui.end_popup()


# ---------------------------------------------------------------------------
# Drawing
# ---------------------------------------------------------------------------
def _draw(state: EditorState, ui: DopeSheetUI, x0: float, y0: float, x1: float, y1: float) -> None:
    dl = imgui.get_window_draw_list()
    view = ui.view
    kx0, ky0 = ui.area[0], ui.area[1]
    dl.push_clip_rect((x0, y0), (x1, y1), True)
    dl.add_rect_filled((x0, ky0), (x1, y1), SHEET_BG)
    # Frame grid behind the rows.
    step, ticks = view.frame_grid(min_px=56.0)
    dl.push_clip_rect((kx0, ky0), (x1, y1), True)
    for f in ticks.tolist():
        x = float(view.frame_to_x(f))
        dl.add_line((x, ky0), (x, y1), rgba(0.26, 0.26, 0.27), 1.0)
    dl.pop_clip_rect()
    sel = state.selection
    selected_by_track: dict[int, set[int]] = {}
    for t, k in sel.keys:
        selected_by_track.setdefault(t, set()).add(k)
    first = max(int(ui.scroll // ROW_HEIGHT), 0)
    last = min(int((ui.scroll + (y1 - ky0)) // ROW_HEIGHT) + 1, len(ui.rows))
    chosen = ke.selected_channels(state)
    tracks = state.doc.tracks
    colors = channel_colors(state)
    for r in range(first, last):
        row = ui.rows[r]
        ry = ky0 + r * ROW_HEIGHT - ui.scroll
        row.y = ry
        bg = ROW_FILLS[row.kind]
        if row.kind == "track":
            bg = bg[r % 2]
        dl.add_rect_filled((x0, ry), (x1, ry + ROW_HEIGHT), bg)
        is_active = row.kind == "track" and (
            sel.active_track == row.tracks[0] or tracks[row.tracks[0]].target in chosen)
        if is_active:
            dl.add_rect_filled((x0, ry), (kx0, ry + ROW_HEIGHT), ROW_ACTIVE)
        _draw_name(dl, state, ui, row, x0, ry, colors)
        dl.push_clip_rect((kx0, ky0), (x1, y1), True)
        _draw_row_keys(dl, state, view, row, ry + ROW_HEIGHT / 2, selected_by_track)
        dl.pop_clip_rect()
    dl.add_line((kx0 - 0.5, ky0), (kx0 - 0.5, y1), rgba(0.1, 0.1, 0.11), 1.0)
    dl.push_clip_rect((kx0, ky0), (x1, y1), True)
    playback.draw_out_of_range(dl, view, kx0, ky0, x1, y1, state)
    markers.draw_lines(dl, state, view, ky0, y1)
    dl.pop_clip_rect()
    _draw_strips(dl, state, ui, x0)
    # Ruler and the current frame over everything.
    dl.add_rect_filled((x0, y0), (kx0, y0 + RULER_HEIGHT), playback.RULER_BG)
    dl.push_clip_rect((kx0, y0), (x1, y1), True)
    playback.draw_ruler(dl, view, kx0, y0, x1, state)
    playback.draw_frame_indicator(dl, view, y0, y1, state, kx0, x1)
    pc.draw_box(dl, ui.press)
    dl.pop_clip_rect()
    modal_ops.draw_header(state, PANEL, kx0 + 6, ky0 + 4)
    dl.pop_clip_rect()


def _marker_items(state: EditorState) -> None:
    if imgui.menu_item("Insert / Remove Time...", "", False)[0]:
        retime_dialogs.open_time(state)
    state.record_item("timeline:context:time")
    if imgui.menu_item("Add Marker", "M", False)[0]:
        markers.add_marker(state)
    if imgui.menu_item("Jump to Previous Marker", "", False)[0]:
        markers.jump(state, False)
    if imgui.menu_item("Jump to Next Marker", "", False)[0]:
        markers.jump(state, True)
    if imgui.menu_item("Delete Markers", "X over markers", False,
                       bool(markers.ui_for(state).selected))[0]:
        markers.delete_selected(state)


def _draw_strips(dl, state: EditorState, ui: DopeSheetUI, x0: float) -> None:
    """The sound and marker strips under the rows, named in the name column."""
    if not ui.strips:
        return
    top = min(r[1] for r in ui.strips.values())
    kx0, _, x1, y1 = ui.area[0], top, ui.area[2], max(r[3] for r in ui.strips.values())
    dl.add_rect_filled((x0, top), (kx0, y1), ROW_FILLS["object"])
    ty = (ROW_HEIGHT - imgui.get_text_line_height()) / 2
    if "sound" in ui.strips:
        sound.draw_waveform(dl, state, ui.view, *ui.strips["sound"])
        dl.add_text((x0 + 8, ui.strips["sound"][1] + ty), NAME_TEXT, "Sound")
    if "markers" in ui.strips:
        my0 = ui.strips["markers"][1]
        markers.draw_row(dl, state, ui.view, kx0, my0, x1)
        dl.add_text((x0 + 8, my0 + ty), NAME_TEXT, "Markers")
    dl.add_line((x0, top - 0.5), (x1, top - 0.5), rgba(0.1, 0.1, 0.11), 1.0)


def _draw_name(dl, state: EditorState, ui: DopeSheetUI, row: Row, x0: float, ry: float,
               colors: list[tuple]) -> None:
    ty = ry + (ROW_HEIGHT - imgui.get_text_line_height()) / 2
    if row.kind == "summary":
        dl.add_text((x0 + 8, ty), NAME_TEXT, "Summary")
        return
    if row.kind == "object":
        cx, cy = x0 + 12, ry + ROW_HEIGHT / 2
        if row.label in ui.collapsed:
            dl.add_triangle_filled((cx - 3, cy - 4), (cx - 3, cy + 4), (cx + 3, cy), NAME_TEXT)
        else:
            dl.add_triangle_filled((cx - 4, cy - 2), (cx + 4, cy - 2), (cx, cy + 3), NAME_TEXT)
        dl.add_text((x0 + 22, ty), NAME_TEXT, row.label)
        return
    t = row.tracks[0]
    dl.add_rect_filled((x0 + 24, ry + 5), (x0 + 28, ry + ROW_HEIGHT - 5), rgba(*colors[t]), 1.0)
    color = NAME_DIM if state.is_locked(t) else NAME_TEXT
    label = row.label + ("  (locked)" if state.is_locked(t) else "")
    dl.add_text((x0 + 34, ty), color, label)


def _draw_row_keys(dl, state: EditorState, view: GraphView, row: Row, cy: float,
                   selected_by_track: dict[int, set[int]]) -> None:
    if row.kind == "track":
        t = row.tracks[0]
        frames = pc.key_arrays(state, t)[0]
        chosen = selected_by_track.get(t, set())
        selected = np.zeros(len(frames), dtype=bool)
        if chosen:
            selected[[k for k in chosen if k < len(frames)]] = True
        size, fill = DIAMOND, KEY_FILL
        types = _key_types(state, t)
    else:
        frames_all, sel_all, types_all = [], [], []
        for t in row.tracks:
            fr = pc.key_arrays(state, t)[0]
            chosen = selected_by_track.get(t, set())
            s = np.zeros(len(fr), dtype=bool)
            if chosen:
                s[[k for k in chosen if k < len(fr)]] = True
            frames_all.append(fr)
            sel_all.append(s)
            types_all.append(_key_types(state, t))
        if not frames_all:
            return
        fr = np.round(np.concatenate(frames_all), 6)
        s = np.concatenate(sel_all)
        frames, first, inverse = np.unique(fr, return_index=True, return_inverse=True)
        # A summary diamond is selected when every key it stands for is.
        unselected = np.bincount(inverse, weights=~s, minlength=len(frames))
        selected = unselected == 0
        # Its type: keyframe if any key there is one (Blender's keylist), else the first's.
        kinds = np.concatenate(types_all)
        proper = np.bincount(inverse, weights=kinds == "keyframe", minlength=len(frames)) > 0
        types = np.where(proper, "keyframe", kinds[first])
        size, fill = DIAMOND + 0.5, KEY_SUMMARY
    if not len(frames):
        return
    xs = view.frame_to_x(frames)
    if row.kind == "track" and len(xs) > 1:
        # Held values (two equal neighbouring keys) get a bar, as in Blender.
        vals = pc.key_arrays(state, row.tracks[0])[1]
        same = np.flatnonzero(np.isclose(vals[1:], vals[:-1]))
        for i in same.tolist():
            dl.add_rect_filled((float(xs[i]), cy - 2), (float(xs[i + 1]), cy + 2), SPAN_LINE)
    vis = (xs >= view.x0 - 10) & (xs <= view.x0 + view.width + 10)
    # Diamonds closer than their size overlap: one per pixel column, no outline.
    dense = len(xs) > 1 and float(np.min(np.diff(xs))) < 2 * size
    r = size - 2.0 if dense else size
    _draw_typed_keys(dl, xs, types, vis & ~selected, vis & selected, cy, r, dense, fill)


_KEY_TYPES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _key_types(state: EditorState, track: int) -> np.ndarray:
    """The key types of a track's keys, shape (n,), cached per curve until it changes, as
    pc.key_arrays is (the summary row reads every track's each frame)."""
    fc = state.fcurve(track)
    hit = _KEY_TYPES.get(fc)
    if hit is not None and hit[0] >= state.curve_revision(fc) and len(hit[1]) == len(fc.keys):
        return hit[1]
    types = np.array([key_types.key_type_of(k) for k in fc.keys], dtype=object)
    types.flags.writeable = False
    _KEY_TYPES[fc] = (state.revision, types)
    return types


def _draw_typed_keys(dl, xs: np.ndarray, types: np.ndarray, unselected: np.ndarray,
                     selected: np.ndarray, cy: float, r: float, dense: bool,
                     keyframe_fill: int) -> None:
    """Diamonds in their key type's size and colour (Blender's); plain keyframes of a
    summary row keep the row's own fill."""
    for kind in sorted(set(types.tolist())):
        style = key_types.style_of(kind)
        of_kind = types == kind
        fill = keyframe_fill if kind == "keyframe" else style.fill
        for mask, color in ((unselected, fill), (selected, style.fill_selected)):
            column = xs[mask & of_kind]
            if dense:
                column = np.unique(np.round(column))
            pc.draw_diamonds(dl, [(x, cy) for x in column.tolist()], r * style.size, color,
                             None if dense else KEY_OUTLINE, rim=1.3)
