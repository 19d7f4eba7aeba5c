"""The ImGui renderer's programs come from shaders/ and map display pixels exactly."""

from __future__ import annotations

import numpy as np

from app.editor.imgui_renderer import ImGuiRenderer, display_to_ndc
from app.gl.shaders import load_program, program_names


def test_display_corners_land_on_the_clip_square():
    m = display_to_ndc(10.0, 20.0, 800.0, 600.0)
    corners = np.array([[10, 20, 1], [810, 20, 1], [10, 620, 1], [810, 620, 1]], float)
    ndc = corners @ m.T
    # Top left of the display is the top left of clip space (y flips: ImGui's y is down).
    assert np.allclose(ndc[:, :2], [[-1, 1], [1, 1], [-1, -1], [1, -1]])
    assert np.allclose(ndc[:, 2], 1.0)


def test_programs_are_the_shipped_imgui_program(gl_ctx, open_editor, scene_file):
    assert "imgui" in program_names()
    ui = open_editor(scene_file)
    renderer = ui.app.renderer
    assert isinstance(renderer, ImGuiRenderer)
    assert renderer.program is load_program(gl_ctx, "imgui")
    assert renderer.flat_program is load_program(gl_ctx, "imgui", defines={"FLAT": 1})
    # The flat variant fetches no texture: it has neither the sampler nor coordinates.
    assert "u_texture" in renderer.program and "in_uv" in renderer.program
    assert "u_texture" not in renderer.flat_program and "in_uv" not in renderer.flat_program


def test_released_renderer_leaves_the_shared_programs_usable(gl_ctx, open_editor, scene_file):
    """Programs are cached per context: one editor closing must not break the next."""
    from harness import EditorHarness

    first = EditorHarness.open(gl_ctx, scene_file)
    first.close()
    second = open_editor(scene_file)
    second.frames(2)
    assert second.app.renderer.program is load_program(gl_ctx, "imgui")
    assert second.runner.read_rgb().std() > 5          # a real picture, not a blank one
