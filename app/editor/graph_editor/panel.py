"""The Graph Editor panel: toolbar, channel list and canvas, laid out in its window."""

from __future__ import annotations

from imgui_bundle import imgui

from app.editor import panel_common as pc
from app.editor.graph_editor.channels import channel_list, drawn_tracks, shown_tracks
from app.editor.graph_editor.drawing import draw_canvas
from app.editor.graph_editor.framing import frame
from app.editor.graph_editor.interaction import interact
from app.editor.graph_editor.menus import popups, preset_items
from app.editor.graph_editor.model import GraphEditorUI, ui_for, update_mappings
from app.editor.graph_editor.operations import apply_preset, presets
from app.editor.graph_editor.timing import PIVOT_LABELS, PIVOTS
from app.editor.graph_editor.widgets import tip
from app.editor.playback import RULER_HEIGHT
from app.editor.state import EditorState


def draw(state: EditorState) -> None:
    """The Graph Editor, inside a window the application has begun."""
    ui = ui_for(state)
    shown = shown_tracks(state)
    _toolbar(state, ui, shown)
    avail = imgui.get_content_region_avail()
    height = max(avail.y, 60.0)
    channel_list(state, shown, height)
    imgui.same_line(0, 4)
    drawn = [t for t in shown if state.is_visible(t)]
    _canvas(state, ui, drawn, max(imgui.get_content_region_avail().x, 60.0), height)


def _toolbar(state: EditorState, ui: GraphEditorUI, shown: list[int]) -> None:
    _, ui.normalized = imgui.checkbox("Normalize", ui.normalized)
    state.record_item("graph:normalize")
    tip("Scale every curve into -1..1")
    imgui.same_line()
    changed, ui.speed = imgui.checkbox("Speed graph", ui.speed)
    state.record_item("graph:speed")
    tip("Show d value / d frame instead of the value (keys still move in time)")
    if changed:
        ui.framed = False
    imgui.same_line()
    _, ui.snap = imgui.checkbox("Snap", ui.snap)
    tip("Snap keys to whole frames (hold Ctrl to invert)")
    imgui.same_line()
    _pivot_picker(state, ui)
    imgui.same_line()
    imgui.text_disabled("|")
    imgui.same_line()
    _preset_picker(state)
    imgui.same_line()
    if imgui.small_button("Frame all"):
        frame(state, ui, shown, selected=False)
    imgui.same_line()
    if imgui.small_button("Frame selected"):
        frame(state, ui, shown, selected=True)


def _pivot_picker(state: EditorState, ui: GraphEditorUI) -> None:
    """What S scales about: the selected keys' median point or the 2-D cursor."""
    imgui.set_next_item_width(110)
    if imgui.begin_combo("##pivot", PIVOT_LABELS[ui.pivot]):
        for p in PIVOTS:
            if imgui.selectable(PIVOT_LABELS[p], p == ui.pivot)[0]:
                ui.pivot = p
        imgui.end_combo()
    state.record_item("graph:pivot")
    tip("Pivot of S (scale): the selected keys' median point, or the 2-D cursor")
    if ui.pivot == "cursor":
        imgui.same_line()
        imgui.set_next_item_width(70)
        _, ui.cursor_value = imgui.drag_float("##cursor_value", ui.cursor_value, 0.05)
        state.record_item("graph:cursor_value")
        tip("The 2-D cursor's value (its frame is the current frame)")


def _preset_picker(state: EditorState) -> None:
    items, _ = presets()
    imgui.set_next_item_width(150)
    enabled = bool(items) and bool(state.selection.keys)
    imgui.begin_disabled(not enabled)
    if imgui.begin_combo("##preset", "Easing preset", imgui.ComboFlags_.height_large):
        preset_items(lambda name: apply_preset(state, name))
        imgui.end_combo()
    imgui.end_disabled()
    state.record_item("graph:preset")
    tip("Apply a named easing to the segments that start at the selected keys")


def _canvas(state: EditorState, ui: GraphEditorUI, drawn: list[int], width: float, height: float
            ) -> None:
    origin = imgui.get_cursor_screen_pos()
    hovered = pc.canvas_button("##graph_canvas", width, height)
    x0, y0 = origin.x, origin.y
    x1, y1 = x0 + width, y0 + height
    state.record_rect("graph:canvas", x0, y0, x1, y1)
    state.record_rect("graph:ruler", x0, y0, x1, y0 + RULER_HEIGHT)
    ui.view.set_rect(x0, y0 + RULER_HEIGHT, width, height - RULER_HEIGHT)
    if not ui.framed or (not ui.user_view and ui.fit_size != (width, height)):
        frame(state, ui, drawn, selected=False)
        ui.framed = True
        ui.fit_size = (width, height)
    update_mappings(ui, state, drawn)
    n_tracks = len(state.doc.tracks)
    interact(state, ui, drawn, hovered)
    if len(state.doc.tracks) != n_tracks:
        # Keys deleted with their tracks: indices moved, look again.
        drawn = drawn_tracks(state)
    draw_canvas(state, ui, drawn, x0, y0, x1, y1)
    popups(state, ui, drawn)
