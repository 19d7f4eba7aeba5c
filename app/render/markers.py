"""Instanced markers (program ``markers``): keys, control points, tangent handles.

A marker has a position (world or pixel space), a shape (``"circle"``,
``"square"``, ``"diamond"``), a size in pixels, a straight RGBA fill (alpha 0
gives a hollow ring), and a selected flag (drawn in the selection colour).
:class:`MarkerBatch` keeps static markers on the GPU; :class:`MarkerDrawer`
draws one-off markers::

    renderer.markers.draw(points, shape="diamond", size=9, color=(1, 1, 1, 1),
                          selected=[False, True, False])
"""

from __future__ import annotations

import moderngl
import numpy as np

from app.gl.shaders import load_program
from app.render.camera import Camera
from app.render.gpu import GrowingBuffer
from app.render.gpu_batch import TrackingVertexArray, drawing_camera, prepare_draw
from app.render.lines import view_for

SHAPES = {"circle": 0.0, "square": 1.0, "diamond": 2.0}

OUTLINE_COLOR = (0.08, 0.08, 0.1, 0.95)
SELECTED_COLOR = (1.0, 0.62, 0.15, 1.0)
OUTLINE_WIDTH = 1.5


def pack_markers(positions, shape="circle", size=8.0, color=(1, 1, 1, 1), selected=False):
    """Per-instance rows ``x, y, size, shape, r, g, b, a, selected`` as (n, 9) float32.

    ``shape``, ``size``, ``color`` and ``selected`` are one value for all markers or
    one per marker (``color`` (4,) or (n, 4)).
    """
    pos = np.asarray(positions, dtype=np.float32).reshape(-1, 2)
    n = len(pos)
    rows = np.empty((n, 9), np.float32)
    rows[:, :2] = pos
    rows[:, 2] = np.broadcast_to(np.asarray(size, np.float32), (n,))
    if isinstance(shape, str):
        rows[:, 3] = _shape_code(shape)
    else:
        rows[:, 3] = [_shape_code(s) if isinstance(s, str) else float(s) for s in shape]
    rows[:, 4:8] = np.broadcast_to(np.asarray(color, np.float32), (n, 4))
    rows[:, 8] = np.broadcast_to(np.asarray(selected, np.float32), (n,))
    return rows


def _shape_code(shape: str) -> float:
    try:
        return SHAPES[shape]
    except KeyError:
        raise ValueError(f"unknown marker shape {shape!r} (use {', '.join(SHAPES)})") from None


class MarkerBatch:
    """Markers held on the GPU; ``draw`` changes only uniforms."""

    def __init__(self, ctx: moderngl.Context, positions=(), **style):
        self.ctx = ctx
        self.program = load_program(ctx, "markers")
        corners = np.array([[-1, -1], [1, -1], [-1, 1], [1, 1]], np.float32)
        self._quad = ctx.buffer(corners.tobytes())
        self._instances = GrowingBuffer(ctx)
        self._vao = TrackingVertexArray((self._instances,), lambda: ctx.vertex_array(
            self.program,
            [
                (self._quad, "2f", "in_corner"),
                (
                    self._instances.buffer,
                    "2f 1f 1f 4f 1f/i",
                    "in_center",
                    "in_size",
                    "in_shape",
                    "in_color",
                    "in_selected",
                ),
            ],
        ))
        self.count = 0
        self.update(positions, **style)

    def update(self, positions, **style) -> None:
        """Replace the markers (arguments of :func:`pack_markers`)."""
        rows = pack_markers(positions, **style)
        self._instances.write(rows.tobytes())
        self.count = len(rows)

    def draw(self, view: np.ndarray, viewport: tuple[int, int]) -> None:
        if self.count == 0:
            return
        prepare_draw(self.ctx, self.program, view, viewport, u_outline_color=OUTLINE_COLOR,
                     u_selected_color=SELECTED_COLOR, u_outline_width=OUTLINE_WIDTH)
        self._vao.current().render(moderngl.TRIANGLE_STRIP, vertices=4, instances=self.count)

    def release(self) -> None:
        self._vao.release()
        self._quad.release()
        self._instances.release()


class MarkerDrawer:
    """Immediate markers; ``camera`` is set by the renderer on every render."""

    def __init__(self, ctx: moderngl.Context):
        self.camera: Camera | None = None
        self._batch = MarkerBatch(ctx)

    def draw(
        self,
        positions,
        shape="circle",
        size=8.0,
        color=(1.0, 1.0, 1.0, 1.0),
        selected=False,
        space: str = "world",
        camera: Camera | None = None,
    ) -> None:
        """Draw markers now (see :func:`pack_markers` for per-marker arguments)."""
        camera = drawing_camera(self.camera, camera, "MarkerDrawer")
        self._batch.update(positions, shape=shape, size=size, color=color, selected=selected)
        self._batch.draw(view_for(camera, space), camera.size)

    def release(self) -> None:
        self._batch.release()
