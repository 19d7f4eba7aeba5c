"""World-aligned grid and axes (program ``grid``), one full-screen pass."""

from __future__ import annotations

import math

import moderngl

from app.gl.shaders import load_program, set_uniforms
from app.render.camera import Camera, mat3_bytes
from app.render.gpu import use_premultiplied_blend

MIN_MINOR_PIXELS = 20.0  # minor lines closer than this switch to the next power of ten
MAJOR_EVERY = 5

MINOR_COLOR = (1.0, 1.0, 1.0, 0.05)
MAJOR_COLOR = (1.0, 1.0, 1.0, 0.11)
X_AXIS_COLOR = (0.86, 0.33, 0.33, 0.55)
Y_AXIS_COLOR = (0.42, 0.75, 0.33, 0.55)


def grid_spacing(pixels_per_unit: float) -> tuple[float, float]:
    """(minor, major) world spacing: the smallest power of ten at least 20 px apart."""
    minor = 10.0 ** math.ceil(math.log10(MIN_MINOR_PIXELS / pixels_per_unit))
    return minor, minor * MAJOR_EVERY


class GridPass:
    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self.program = load_program(ctx, "grid")
        self._vao = ctx.vertex_array(self.program, [])

    def draw(self, camera: Camera) -> None:
        minor, major = grid_spacing(camera.pixels_per_unit)
        use_premultiplied_blend(self.ctx)
        set_uniforms(
            self.program,
            u_ndc_to_world=mat3_bytes(camera.ndc_to_world()),
            u_pixels_per_unit=float(camera.pixels_per_unit),
            u_minor=float(minor),
            u_major=float(major),
            u_minor_color=MINOR_COLOR,
            u_major_color=MAJOR_COLOR,
            u_x_axis_color=X_AXIS_COLOR,
            u_y_axis_color=Y_AXIS_COLOR,
        )
        self._vao.render(moderngl.TRIANGLES, vertices=3)

    def release(self) -> None:
        self._vao.release()
