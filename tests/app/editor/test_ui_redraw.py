"""Partial redraw of the UI: only damaged regions are drawn, with a full frame's pixels."""

from __future__ import annotations

import numpy as np
from imgui_bundle import imgui

from app.editor import graph_editor


def _full_frame_pixels(ui, scratch) -> np.ndarray:
    """The current draw data drawn whole into ``scratch`` (the renderer's memory of what
    its own target holds is left as it was)."""
    renderer = ui.app.renderer
    saved = (renderer._last_frame, renderer._last_signature)
    bg = imgui.get_style().color_(imgui.Col_.docking_empty_bg)
    renderer.render(imgui.get_draw_data(), scratch, force=True, clear=(bg.x, bg.y, bg.z))
    renderer._last_frame, renderer._last_signature = saved
    return np.frombuffer(scratch.read(components=4), np.uint8)


def _target_pixels(ui) -> np.ndarray:
    return np.frombuffer(ui.runner.fbo.read(components=4), np.uint8)


def test_partial_frames_equal_full_frames(open_editor, scene_file, gl_ctx):
    ui = open_editor(scene_file)
    ui.click("outliner:object:dot")        # the Graph Editor shows the dot's curve
    ui.frames(2)
    scratch = gl_ctx.framebuffer(color_attachments=[gl_ctx.texture(ui.runner.fbo.size, 4)])
    renderer = ui.app.renderer
    partial_before = renderer.frames_partial
    checked = 0
    x, y = graph_editor.key_screen_pos(ui.state, 0, 1)
    ui.move_mouse(x, y)
    ui.mouse_down()
    for i in range(8):                     # drag the key: the curve and its panels change
        ui.move_mouse(x - 4 - 5 * i, y + 3 * i)
        assert np.array_equal(_target_pixels(ui), _full_frame_pixels(ui, scratch))
        checked += 1
    ui.mouse_up()
    for frame in (3, 9, 17):               # new frames: the viewport image changes too
        ui.state.set_frame(frame)
        ui.frames(1)
        assert np.array_equal(_target_pixels(ui), _full_frame_pixels(ui, scratch))
        checked += 1
    assert checked == 11
    assert renderer.frames_partial > partial_before   # the partial path was taken
    scratch.color_attachments[0].release()
    scratch.release()


def test_partial_redraw_off_draws_whole_frames(open_editor, scene_file):
    ui = open_editor(scene_file)
    renderer = ui.app.renderer
    renderer.partial = False
    ui.frames(2)
    partial = renderer.frames_partial
    for frame in (2, 5, 8):
        ui.state.set_frame(frame)
        ui.frames(1)
    assert renderer.frames_partial == partial


def test_partial_frames_under_a_modal_dialog_equal_full_frames(open_editor, scene_file, gl_ctx):
    """A modal dims the screen from the front of its draw list: damage still holds."""
    ui = open_editor(scene_file)
    scratch = gl_ctx.framebuffer(color_attachments=[gl_ctx.texture(ui.runner.fbo.size, 4)])
    ui.click("outliner:object:box")
    ui.click("properties:key:box/rotation")      # unsaved: New asks first
    ui.key("n", mods=("ctrl",))
    assert ui.app.dialogs.current.title == "Unsaved changes"
    for frame in (4, 11):
        ui.state.set_frame(frame)
        ui.frames(1)
        assert np.array_equal(_target_pixels(ui), _full_frame_pixels(ui, scratch))
    x, y = ui.center("button:Cancel")
    for i in range(4):                           # hovering the buttons lights them
        ui.move_mouse(x + 3 * i, y)
        assert np.array_equal(_target_pixels(ui), _full_frame_pixels(ui, scratch))
    ui.click("button:Cancel")
    ui.frames(1)
    assert np.array_equal(_target_pixels(ui), _full_frame_pixels(ui, scratch))
    scratch.color_attachments[0].release()
    scratch.release()


def test_window_frames_are_drawn_offscreen_and_copied(open_editor, scene_file, gl_ctx):
    """A window's framebuffer loses its pixels on a swap: the UI is kept offscreen
    (partial redraws there) and each new picture is copied to the window whole."""
    ui = open_editor(scene_file)
    app = ui.app
    app.offscreen_ui = True                 # what a window's framebuffer (glo 0) gets
    scratch = gl_ctx.framebuffer(color_attachments=[gl_ctx.texture(ui.runner.fbo.size, 4)])
    ui.frames(1)
    assert app._canvas is not None and app._canvas is not ui.runner.fbo
    partial = app.renderer.frames_partial
    for frame in (2, 6, 13):
        ui.state.set_frame(frame)
        ui.frames(1)
        assert np.array_equal(_target_pixels(ui), _full_frame_pixels(ui, scratch))
    assert app.renderer.frames_partial > partial
    # A damaged window (exposed, resized) gets the picture again though nothing changed.
    ui.runner.fbo.clear(0.0, 0.0, 0.0, 1.0)
    assert app.frame(1 / 60, ui.runner.fbo, force=True)
    assert np.array_equal(_target_pixels(ui), _full_frame_pixels(ui, scratch))
    assert not app.frame(1 / 60, ui.runner.fbo)   # nothing changed, nothing to present
    scratch.color_attachments[0].release()
    scratch.release()
