"""Modal key operators (S scale, the slider operators): live preview while the mouse
moves, a typed value, Enter / left click to confirm, Esc / right click to cancel.

An operator is started by a panel's key press and from then on owns that panel's
mouse and keys until it ends. It is one continuous edit (``state.begin_drag`` /
``end_drag``): each frame puts the keys back to where they were and applies the
operator again with the current factor, so nothing drifts and Esc restores exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

from imgui_bundle import imgui

from app.editor import panel_common as pc
from app.editor.playback import rgba
from app.editor.state import EditorState

HEADER_BG = rgba(0.10, 0.10, 0.11, 0.85)
HEADER_TEXT = rgba(1.0, 1.0, 1.0)

K = imgui.Key
_DIGITS = {getattr(K, f"_{d}"): str(d) for d in range(10)}
_DIGITS.update({getattr(K, f"keypad{d}"): str(d) for d in range(10)})
_POINTS = (K.period, K.keypad_decimal)
_MINUS = (K.minus, K.keypad_subtract)


@dataclass
class NumberEntry:
    """A number typed while an operator runs (digits, '.', '-', Backspace)."""

    text: str = ""

    def feed(self) -> None:
        """Take this frame's key presses."""
        for key, ch in _DIGITS.items():
            if imgui.is_key_pressed(key, False):
                self.text += ch
        if any(imgui.is_key_pressed(k, False) for k in _POINTS) and "." not in self.text:
            self.text += "."
        if any(imgui.is_key_pressed(k, False) for k in _MINUS):
            self.text = self.text[1:] if self.text.startswith("-") else "-" + self.text
        if imgui.is_key_pressed(K.backspace, True):
            self.text = self.text[:-1]

    @property
    def value(self) -> float | None:
        """The typed number, None while nothing (or only a sign or point) is typed."""
        try:
            v = float(self.text)
        except ValueError:
            return None
        return v if math.isfinite(v) else None


class ModalOperator(Protocol):
    label: str  # the undo entry's name

    def preview(self, mouse: tuple[float, float], ctrl: bool, typed: float | None) -> str:
        """Apply from the original keys for this mouse / typed value; the header text."""

    def restore(self) -> None:
        """Put every key back as it was when the operator began (no update)."""

    def refusal(self, typed: float | None) -> str | None:
        """Why confirming now must not change the document (None: it may)."""

    @property
    def tracks(self) -> set[int]:
        """Tracks the operator changes."""


@dataclass
class _Running:
    panel: str
    op: ModalOperator
    entry: NumberEntry = field(default_factory=NumberEntry)
    header: str = ""
    shortcuts: dict = field(default_factory=dict)


_running = pc.PerEditor(lambda: [None])


def active(state: EditorState, panel: str | None = None) -> ModalOperator | None:
    """The operator running (in ``panel`` when given), if any."""
    run = _running(state)[0]
    if run is None or (panel is not None and run.panel != panel):
        return None
    return run.op


def start(state: EditorState, panel: str, op: ModalOperator,
          mouse: tuple[float, float]) -> None:
    """Begin ``op`` in ``panel`` (one undo step from here until it is confirmed)."""
    state.begin_drag(op.label)
    run = _Running(panel, op)
    _running(state)[0] = run
    run.header = op.preview(mouse, False, None)
    state.touch(op.tracks)


def step(state: EditorState, panel: str) -> bool:
    """One UI frame of the operator running in ``panel``; False if none runs there (the
    panel handles its input itself), True if the operator took this frame's input."""
    run = _running(state)[0]
    if run is None or run.panel != panel:
        return False
    if not state.dragging:
        # The continuous edit ended under us (Ctrl+Z cancels it, a new document clears
        # it): the operator has nothing left to change.
        _running(state)[0] = None
        return False
    io = imgui.get_io()
    mouse = (io.mouse_pos.x, io.mouse_pos.y)
    if pc.cancel_pressed():
        cancel(state)
        return True
    run.entry.feed()
    run.header = run.op.preview(mouse, io.key_ctrl, run.entry.value)
    state.touch(run.op.tracks)
    if pc.confirm_pressed():
        confirm(state)
    return True


def confirm(state: EditorState) -> bool:
    """Keep the operator's result (one undo step); False (and nothing changed) if the
    operator refuses its current value, e.g. a zero scale factor."""
    run = _running(state)[0]
    if run is None:
        return False
    why = run.op.refusal(run.entry.value)
    if why is not None:
        state.notify(why)
        cancel(state)
        return False
    _running(state)[0] = None
    state.end_drag()
    return True


def cancel(state: EditorState) -> None:
    """Esc / right click: every key as it was, no undo entry."""
    run = _running(state)[0]
    if run is None:
        return
    _running(state)[0] = None
    run.op.restore()
    state.touch(run.op.tracks)
    state.cancel_drag()


def draw_header(state: EditorState, panel: str, x: float, y: float) -> None:
    """The running operator's value, as Blender shows it in the header, at (x, y)."""
    run = _running(state)[0]
    if run is None or run.panel != panel:
        return
    text = run.header + (f"   typed: {run.entry.text}" if run.entry.text else "")
    text += "   (Enter / click: apply, Esc: cancel)"
    dl = imgui.get_window_draw_list()
    size = imgui.calc_text_size(text)
    dl.add_rect_filled((x, y), (x + size.x + 12, y + size.y + 6), HEADER_BG, 3.0)
    dl.add_text((x + 6, y + 3), HEADER_TEXT, text)
    state.record_rect(f"{panel}:modal_header", x, y, x + size.x + 12, y + size.y + 6)
