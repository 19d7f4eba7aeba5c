"""The frame clock's widgets, shared by the Graph Editor and the Timeline.

A time ruler with frame numbers that scrubs the current frame when dragged,
the current-frame indicator, the transport buttons (jump, step, play) and the
frame range / fps fields. The clock itself is ``EditorState.advance_playback``
(called by the application once per UI frame with the real dt).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from imgui_bundle import imgui

from app.editor.graph_view import GraphView
from app.editor.state import EditorState

RULER_HEIGHT = 22.0
# Frame numbers keep this many pixels clear of the current-frame badge.
BADGE_CLEARANCE = 3.0


def rgba(r: float, g: float, b: float, a: float = 1.0) -> int:
    """ImGui colour from floats 0..1."""

    def c(v: float) -> int:
        return max(0, min(255, int(round(v * 255))))

    return (c(a) << 24) | (c(b) << 16) | (c(g) << 8) | c(r)


# Colours of a Blender-like dark theme.
RULER_BG = rgba(0.20, 0.20, 0.21)
RULER_TEXT = rgba(0.75, 0.75, 0.76)
RULER_TICK = rgba(0.45, 0.45, 0.46)
RANGE_MARK = rgba(0.55, 0.55, 0.57, 0.45)
FRAME_LINE = rgba(0.33, 0.55, 0.92)
FRAME_LABEL_BG = rgba(0.28, 0.47, 0.80)
FRAME_LABEL_TEXT = rgba(1.0, 1.0, 1.0)
OUT_OF_RANGE = rgba(0.0, 0.0, 0.0, 0.18)


def frame_under(view: GraphView, x: float) -> float:
    """The whole frame under a pixel column (what scrubbing sets)."""
    return float(round(float(view.x_to_frame(x))))


def frame_badge(view: GraphView, frame: float) -> tuple[str, float, float]:
    """The current-frame badge on the ruler: its text and left and right edges."""
    text = f"{frame:g}"
    x = float(view.frame_to_x(frame))
    w = max(imgui.calc_text_size(text).x + 10, 24.0)
    lo = x - w / 2
    return text, lo, lo + w


def draw_ruler(dl: Any, view: GraphView, x0: float, y0: float, x1: float,
               state: EditorState) -> None:
    """Frame numbers, ticks and the scene's frame range over [x0, x1] at y0.

    A number the current-frame badge would cover is left out (the badge, drawn
    over the ruler, shows where time is; a half-hidden number reads wrong).
    """
    y1 = y0 + RULER_HEIGHT
    _, badge_lo, badge_hi = frame_badge(view, state.frame)
    dl.add_rect_filled((x0, y0), (x1, y1), RULER_BG)
    dl.add_line((x0, y1 - 0.5), (x1, y1 - 0.5), rgba(0.09, 0.09, 0.10), 1.0)
    step, ticks = view.frame_grid(min_px=56.0)
    minor = step / 5 if step >= 5 else (step / 2 if step >= 2 else 0)
    if minor:
        for f in _range(view, minor):
            x = float(view.frame_to_x(f))
            dl.add_line((x, y1 - 4), (x, y1 - 1), RULER_TICK, 1.0)
    for f in ticks.tolist():
        x = float(view.frame_to_x(f))
        if x < x0 - 40 or x > x1 + 40:
            continue
        dl.add_line((x, y1 - 8), (x, y1 - 1), RULER_TICK, 1.0)
        text = f"{f:.0f}"
        w = imgui.calc_text_size(text).x
        if x + w / 2 + BADGE_CLEARANCE > badge_lo and x - w / 2 - BADGE_CLEARANCE < badge_hi:
            continue
        dl.add_text((x - w / 2, y0 + 2), RULER_TEXT, text)
    doc = state.doc
    for f in (doc.frame_start, doc.frame_end):
        x = float(view.frame_to_x(f))
        if x0 <= x <= x1:
            dl.add_line((x, y0), (x, y1), RANGE_MARK, 1.0)


def _range(view: GraphView, step: float) -> list[float]:
    first = math.ceil(view.frame_min / step)
    last = math.floor(view.frame_max / step)
    if last - first > 1500:
        return []
    return [i * step for i in range(first, last + 1)]


def draw_out_of_range(dl: Any, view: GraphView, x0: float, y0: float, x1: float, y1: float,
                      state: EditorState) -> None:
    """Darken the time outside the scene's frame range."""
    xs = float(view.frame_to_x(state.doc.frame_start))
    xe = float(view.frame_to_x(state.doc.frame_end))
    if xs > x0:
        dl.add_rect_filled((x0, y0), (min(xs, x1), y1), OUT_OF_RANGE)
    if xe < x1:
        dl.add_rect_filled((max(xe, x0), y0), (x1, y1), OUT_OF_RANGE)


def draw_frame_indicator(dl: Any, view: GraphView, ruler_y: float, y1: float, state: EditorState,
                         x0: float, x1: float) -> None:
    """The current-frame line with its number in a box on the ruler."""
    x = float(view.frame_to_x(state.frame))
    if x < x0 - 30 or x > x1 + 30:
        return
    dl.add_line((x, ruler_y + RULER_HEIGHT), (x, y1), FRAME_LINE, 2.0)
    text, bx0, bx1 = frame_badge(view, state.frame)
    size = imgui.calc_text_size(text)
    dl.add_rect_filled((bx0, ruler_y + 2), (bx1, ruler_y + RULER_HEIGHT - 2),
                       FRAME_LABEL_BG, 4.0)
    dl.add_text((x - size.x / 2, ruler_y + (RULER_HEIGHT - size.y) / 2), FRAME_LABEL_TEXT, text)


def jump_to_key(state: EditorState, forward: bool) -> bool:
    """Up / Down arrow: the next / previous frame that has a key (Blender)."""
    parts = [np.fromiter((k.frame for k in getattr(t, "fcurve", t).keys), dtype=float)
             for t in state.doc.tracks]
    if not parts:
        return False
    frames = np.unique(np.concatenate(parts))
    if forward:
        later = frames[frames > state.frame + 1e-6]
        if len(later):
            state.set_frame(float(later[0]))
            return True
    else:
        earlier = frames[frames < state.frame - 1e-6]
        if len(earlier):
            state.set_frame(float(earlier[-1]))
            return True
    return False


def transport(state: EditorState) -> None:
    """Jump / step / play buttons and the loop toggle, on one line."""
    doc = state.doc
    if _button("|<", "Jump to start (Shift+Left)"):
        state.set_frame(doc.frame_start)
    imgui.same_line(0, 2)
    if _button("<", "Previous frame (Left)"):
        state.set_frame(state.frame - 1)
    imgui.same_line(0, 2)
    label = "Pause" if state.playing else "Play"
    if _button(f"{label}##play", "Play / pause (Space)", width=52):
        state.toggle_playback()
    imgui.same_line(0, 2)
    if _button(">", "Next frame (Right)"):
        state.set_frame(state.frame + 1)
    imgui.same_line(0, 2)
    if _button(">|", "Jump to end (Shift+Right)"):
        state.set_frame(doc.frame_end)
    imgui.same_line()
    _, state.loop = imgui.checkbox("Loop", state.loop)
    state.record_item("timeline:loop")


def _button(label: str, tip: str, width: float = 0.0) -> bool:
    clicked = imgui.button(label, (width, 0))
    if imgui.is_item_hovered():
        imgui.set_tooltip(tip)
    return clicked


def frame_fields(state: EditorState) -> None:
    """Current frame, start / end and fps as drag fields (each change undoable)."""
    doc = state.doc
    imgui.set_next_item_width(62)
    changed, value = imgui.drag_int("##frame", int(round(state.frame)), 0.2)
    if imgui.is_item_hovered():
        imgui.set_tooltip("Current frame")
    if changed:
        state.set_frame(value)
    imgui.same_line()
    _document_int(state, "Start", "frame_start", 0.2, lambda v: v < doc.frame_end, "timeline:start")
    imgui.same_line()
    _document_int(state, "End", "frame_end", 0.2, lambda v: v > doc.frame_start, "timeline:end")
    imgui.same_line()
    _fps_button(state)


def _fps_button(state: EditorState) -> None:
    """The frame rate: a click asks for the new one and whether the timing in seconds or
    the frame numbers stay (see :mod:`app.editor.retime_dialogs`, which also draws the
    Timeline's Insert / Remove Time pop-up)."""
    from app.editor import retime_dialogs

    imgui.align_text_to_frame_padding()
    imgui.text_disabled("FPS")
    imgui.same_line(0, 4)
    if imgui.button(f"{float(state.doc.fps):g}##fps", (52, 0)):
        retime_dialogs.open_fps(state)
    state.record_item("timeline:fps")
    if imgui.is_item_hovered(imgui.HoveredFlags_.delay_short):
        imgui.set_tooltip("Change the frame rate (keep timing in seconds or frame numbers)")
    retime_dialogs.popups(state)


def _document_int(state: EditorState, label: str, attr: str, speed: float, valid,
                  rect_name: str) -> None:
    """A drag field on a document number: one undo entry per drag or typed value."""
    imgui.align_text_to_frame_padding()
    imgui.text_disabled(label)
    imgui.same_line(0, 4)
    imgui.set_next_item_width(52)
    current = getattr(state.doc, attr)
    changed, value = imgui.drag_int(f"##{attr}", int(round(current)), speed)
    state.record_item(rect_name)
    if imgui.is_item_activated():
        state.begin_drag(f"Set {label.lower()}")
    if changed and valid(value) and value != current:
        setattr(state.doc, attr, float(value) if isinstance(current, float) else value)
        state.touch([])
    if imgui.is_item_deactivated():
        state.end_drag()
