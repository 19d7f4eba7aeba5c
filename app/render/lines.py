"""Thick anti-aliased polylines (program ``lines``).

Static geometry (motion paths, spacing ticks) lives in a :class:`LineBatch`
uploaded once; per frame only the view uniforms change. Many polylines share one
vertex buffer and one draw: ``GL_LINE_STRIP_ADJACENCY`` with 32-bit indices and
primitive restart between strips (the neighbours let the shader draw each join
once). For one-off drawing (the editor's selection highlights), :class:`LineDrawer`
reuses one growing buffer::

    renderer.lines.draw([points_a, points_b], color=(1, 0.6, 0.1, 1), width=3)
    renderer.lines.draw([[(10, 10), (200, 10)]], color=(1, 1, 1, 1), width=1, space="pixels")

Points are world coordinates (``space="world"``, mapped by the renderer's current
camera) or pixel coordinates with a top-left origin (``space="pixels"``); width is in
pixels; colours are straight RGBA in 0..1.
"""

from __future__ import annotations

from collections.abc import Sequence

import moderngl
import numpy as np

from app.gl.shaders import load_program, set_uniforms
from app.render.camera import Camera, mat3_bytes
from app.render.gpu import RESTART_INDEX, GrowingBuffer, use_premultiplied_blend


def pack_polylines(polylines: Sequence, colors) -> tuple[np.ndarray, np.ndarray]:
    """Interleaved vertices and restart-separated indices for many polylines.

    Parameters
    ----------
    polylines : sequence of (n_i, 2) arrays
        A single point becomes a dot (the point doubled); empty ones are skipped.
    colors : (4,) or (n_lines, 4) array-like
        Straight RGBA per polyline.

    Returns
    -------
    vertices : (N, 6) float32 array, ``x, y, r, g, b, a``
    indices : (N + 3 n_lines - 1,) uint32 array for ``GL_LINE_STRIP_ADJACENCY``: each
        strip's indices framed by its neighbours (its own end points for an open
        strip, the wrapped-around points for a closed one whose last point repeats the
        first), ``RESTART_INDEX`` between strips.
    """
    colors = np.asarray(colors, dtype=np.float32)
    if colors.ndim == 1:
        colors = np.broadcast_to(colors, (len(polylines), 4))
    strips, kept_colors = [], []
    for line, color in zip(polylines, colors, strict=True):
        pts = np.asarray(line, dtype=np.float32).reshape(-1, 2)
        if len(pts) == 0:
            continue
        if len(pts) == 1:
            pts = np.repeat(pts, 2, axis=0)
        strips.append(pts)
        kept_colors.append(color)
    if not strips:
        return np.zeros((0, 6), np.float32), np.zeros(0, np.uint32)
    lengths = np.array([len(s) for s in strips])
    vertices = np.empty((lengths.sum(), 6), np.float32)
    vertices[:, :2] = np.concatenate(strips)
    vertices[:, 2:] = np.repeat(np.asarray(kept_colors, np.float32), lengths, axis=0)
    pieces = []
    offset = 0
    for strip in strips:
        n = len(strip)
        own = np.arange(offset, offset + n, dtype=np.uint32)
        closed = n > 3 and np.array_equal(strip[0], strip[-1])
        before = own[-2] if closed else own[0]
        after = own[1] if closed else own[-1]
        pieces.append(np.concatenate([[before], own, [after, RESTART_INDEX]]))
        offset += n
    indices = np.concatenate(pieces)[:-1]  # no restart after the last strip
    return vertices, indices.astype(np.uint32)


class LineBatch:
    """Polylines held on the GPU; ``draw`` changes only uniforms."""

    def __init__(self, ctx: moderngl.Context, polylines: Sequence = (), colors=(1, 1, 1, 1)):
        self.ctx = ctx
        self.program = load_program(ctx, "lines")
        self._vbo = GrowingBuffer(ctx)
        self._ibo = GrowingBuffer(ctx)
        self._vao = None
        self._generations = None
        self.count = 0
        self.update(polylines, colors)

    def update(self, polylines: Sequence, colors=(1, 1, 1, 1)) -> None:
        """Replace the polylines (see :func:`pack_polylines`)."""
        vertices, indices = pack_polylines(polylines, colors)
        self._vbo.write(vertices.tobytes())
        self._ibo.write(indices.tobytes())
        self.count = len(indices)
        generations = (self._vbo.generation, self._ibo.generation)
        if self._vao is None or generations != self._generations:
            if self._vao is not None:
                self._vao.release()
            self._vao = self.ctx.vertex_array(
                self.program,
                [(self._vbo.buffer, "2f 4f", "in_pos", "in_color")],
                index_buffer=self._ibo.buffer,
                index_element_size=4,
            )
            self._generations = generations

    def draw(self, view: np.ndarray, viewport: tuple[int, int], width: float) -> None:
        """Draw with ``view`` (3×3, point space → NDC), ``width`` in pixels."""
        if self.count == 0:
            return
        use_premultiplied_blend(self.ctx)
        set_uniforms(
            self.program,
            u_view=mat3_bytes(view),
            u_viewport=(float(viewport[0]), float(viewport[1])),
            u_width=float(width),
        )
        self._vao.render(moderngl.LINE_STRIP_ADJACENCY, vertices=self.count)

    def release(self) -> None:
        if self._vao is not None:
            self._vao.release()
        self._vbo.release()
        self._ibo.release()


class LineDrawer:
    """Immediate polylines for overlays that change every frame (editor highlights, bones).

    ``camera`` is set by the renderer on every :meth:`Renderer.render`; pass one
    explicitly to draw outside a render.
    """

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self.camera: Camera | None = None
        self._batch = LineBatch(ctx)

    def draw(
        self,
        polylines: Sequence,
        color=(1.0, 1.0, 1.0, 1.0),
        width: float = 2.0,
        space: str = "world",
        camera: Camera | None = None,
    ) -> None:
        """Draw polylines now (``color`` (4,) or one RGBA per polyline; width in pixels)."""
        camera = camera or self.camera
        if camera is None:
            raise ValueError("LineDrawer.draw needs a camera (render once or pass camera=)")
        self._batch.update(polylines, color)
        self._batch.draw(view_for(camera, space), camera.size, width)

    def release(self) -> None:
        self._batch.release()


def view_for(camera: Camera, space: str) -> np.ndarray:
    """The point → NDC matrix for ``space`` ``"world"`` or ``"pixels"``."""
    if space == "world":
        return camera.view_matrix()
    if space == "pixels":
        return camera.pixel_matrix()
    raise ValueError(f"unknown space {space!r} (use 'world' or 'pixels')")
