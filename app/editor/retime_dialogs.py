"""The Timeline's retiming pop-ups: a new frame rate ("keep timing in seconds" rescales
every key, handle, marker, the sound's offset and the end frame; "keep frame numbers"
only changes the fps) and Insert / Remove Time at the current frame (everything after
it shifts). The work is :mod:`app.document_time` (pure, shared with the command line);
each is one undo step, and a refused value is one status-bar line with nothing changed.
"""

from __future__ import annotations

from dataclasses import dataclass

from imgui_bundle import imgui

from app.editor import panel_common as pc
from app.editor.state import EditorState

FPS_POPUP = "##change_fps"
TIME_POPUP = "##insert_time"
MAX_FPS = 240


@dataclass
class RetimeUI:
    fps: int = 24
    frames: int = 10
    # A pop-up asked for from inside a menu: opened by popups(), in the Timeline's window.
    opening: str | None = None


ui_for = pc.PerEditor(RetimeUI)


def change_fps(state: EditorState, new_fps: float, keep: str) -> bool:
    """Set the document's fps, keeping the timing in ``"seconds"`` or the ``"frames"``."""
    from app.document_time import change_document_fps

    if not 1 <= new_fps <= MAX_FPS:
        state.notify(f"Frame rate must be within 1..{MAX_FPS} (got {new_fps:g}); nothing changed")
        return False
    if new_fps == state.doc.fps:
        return False
    label = "Change fps (keep seconds)" if keep == "seconds" else "Change fps (keep frames)"
    try:
        with state.edit(label):
            change_document_fps(state.doc, new_fps, keep=keep)
            state.touch(None)
    except ValueError as err:
        state.notify(f"Change fps: {err}; nothing changed")
        return False
    state.selection.clear_keys()
    return True


def shift_time(state: EditorState, frames: float, insert: bool) -> bool:
    """Insert (or remove) ``frames`` frames of time at the current frame."""
    from app.document_time import insert_document_time, remove_document_time

    if not frames > 0:
        state.notify(f"Insert / remove time: the number of frames must be > 0 (got {frames:g});"
                     " nothing changed")
        return False
    work = insert_document_time if insert else remove_document_time
    try:
        with state.edit("Insert time" if insert else "Remove time"):
            work(state.doc, float(state.frame), float(frames))
            state.touch(None)
    except ValueError as err:
        state.notify(f"{'Insert' if insert else 'Remove'} time: {err}; nothing changed")
        return False
    state.selection.clear_keys()
    return True


def open_fps(state: EditorState) -> None:
    ui = ui_for(state)
    ui.fps = int(round(float(state.doc.fps)))
    ui.opening = FPS_POPUP


def open_time(state: EditorState) -> None:
    ui_for(state).opening = TIME_POPUP


def popups(state: EditorState) -> None:
    """Draw whichever retiming pop-up is open (in the Timeline's window)."""
    ui = ui_for(state)
    if ui.opening is not None:
        imgui.open_popup(ui.opening)
        ui.opening = None
    if imgui.begin_popup(FPS_POPUP):
        imgui.text(f"Frame rate (now {float(state.doc.fps):g} fps)")
        imgui.set_next_item_width(100)
        _, ui.fps = imgui.input_int("New fps", ui.fps, 0, 0)
        state.record_item("fps:new")
        for keep, label, tip in (
                ("seconds", "Keep timing in seconds",
                 "Rescale every key, handle, marker and the sound's offset"),
                ("frames", "Keep frame numbers", "Keys stay on their frames: the animation "
                 "plays faster or slower")):
            if imgui.button(label):
                if change_fps(state, ui.fps, keep) or ui.fps == state.doc.fps:
                    imgui.close_current_popup()
            state.record_item(f"fps:{keep}")
            if imgui.is_item_hovered():
                imgui.set_tooltip(tip)
        imgui.end_popup()
    if imgui.begin_popup(TIME_POPUP):
        imgui.text(f"At frame {state.frame:g}")
        imgui.set_next_item_width(100)
        _, ui.frames = imgui.input_int("Frames", ui.frames, 0, 0)
        state.record_item("time:frames")
        if imgui.button("Insert Time"):
            if shift_time(state, ui.frames, insert=True):
                imgui.close_current_popup()
        state.record_item("time:insert")
        imgui.same_line()
        if imgui.button("Remove Time"):
            if shift_time(state, ui.frames, insert=False):
                imgui.close_current_popup()
        state.record_item("time:remove")
        imgui.end_popup()
