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

from app.gl.shaders import load_program
from app.render.camera import Camera
from app.render.gpu import RESTART_INDEX, GrowingBuffer
from app.render.gpu_batch import TrackingVertexArray, drawing_camera, prepare_draw


def pack_polylines(polylines: Sequence, colors) -> tuple[np.ndarray, np.ndarray]:
    """Interleaved vertices and restart-separated indices for many polylines.

    Parameters
    ----------
    polylines : sequence of (n_i, 2) arrays, or one (n_lines, n, 2) array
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
    if len(colors) != len(polylines):
        raise ValueError(f"{len(colors)} colours for {len(polylines)} polylines")
    if isinstance(polylines, np.ndarray) and polylines.ndim == 3:
        # Equal-length strips (spacing ticks): no per-strip Python work at all.
        pts = polylines.astype(np.float32, copy=False)
        if pts.shape[1] == 1:
            pts = np.repeat(pts, 2, axis=1)
        lengths = np.full(len(pts), pts.shape[1] if len(pts) else 0, dtype=np.int64)
        flat = pts.reshape(-1, 2)
        kept = colors
    else:
        strips = [np.asarray(line, dtype=np.float32).reshape(-1, 2) for line in polylines]
        lengths = np.fromiter((len(s) for s in strips), dtype=np.int64, count=len(strips))
        keep = lengths > 0
        strips = [s if len(s) != 1 else np.repeat(s, 2, axis=0)
                  for s, k in zip(strips, keep, strict=True) if k]
        kept = colors[keep]
        lengths = np.maximum(lengths[keep], 2)
        flat = np.concatenate(strips) if strips else np.zeros((0, 2), np.float32)
    if len(flat) == 0:
        return np.zeros((0, 6), np.float32), np.zeros(0, np.uint32)
    vertices = np.empty((len(flat), 6), np.float32)
    vertices[:, :2] = flat
    vertices[:, 2:] = np.repeat(np.asarray(kept, np.float32), lengths, axis=0)
    return vertices, _strip_indices(flat, lengths)


def _strip_indices(points: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """Adjacency indices of consecutive strips of ``lengths`` points (see pack_polylines)."""
    n_strips = len(lengths)
    starts = np.zeros(n_strips, dtype=np.int64)
    np.cumsum(lengths[:-1], out=starts[1:])
    ends = starts + lengths - 1
    closed = (lengths > 3) & np.all(points[starts] == points[ends], axis=1)
    before = np.where(closed, ends - 1, starts)
    after = np.where(closed, starts + 1, ends)
    # Strip i occupies lengths[i] + 3 slots: before, its points, after, restart.
    slots = lengths + 3
    out_starts = np.zeros(n_strips, dtype=np.int64)
    np.cumsum(slots[:-1], out=out_starts[1:])
    indices = np.empty(int(slots.sum()), dtype=np.int64)
    # Every slot first gets "its own point": slot j of strip i → starts[i] + j - 1.
    strip_of = np.repeat(np.arange(n_strips), slots)
    indices[:] = np.arange(len(indices)) - np.repeat(out_starts, slots) - 1 + starts[strip_of]
    indices[out_starts] = before
    indices[out_starts + lengths + 1] = after
    indices[out_starts + lengths + 2] = RESTART_INDEX
    return indices[:-1].astype(np.uint32)  # no restart after the last strip


class LineBatch:
    """Polylines held on the GPU; ``draw`` changes only uniforms."""

    def __init__(self, ctx: moderngl.Context, polylines: Sequence = (), colors=(1, 1, 1, 1)):
        self.ctx = ctx
        self.program = load_program(ctx, "lines")
        self._vbo = GrowingBuffer(ctx)
        self._ibo = GrowingBuffer(ctx)
        self._vao = TrackingVertexArray((self._vbo, self._ibo), lambda: ctx.vertex_array(
            self.program,
            [(self._vbo.buffer, "2f 4f", "in_pos", "in_color")],
            index_buffer=self._ibo.buffer,
            index_element_size=4,
        ))
        self.count = 0
        self.update(polylines, colors)

    def update(self, polylines: Sequence, colors=(1, 1, 1, 1)) -> None:
        """Replace the polylines (see :func:`pack_polylines`)."""
        vertices, indices = pack_polylines(polylines, colors)
        self._vbo.write(vertices.tobytes())
        self._ibo.write(indices.tobytes())
        self.count = len(indices)

    def draw(self, view: np.ndarray, viewport: tuple[int, int], width: float) -> None:
        """Draw with ``view`` (3×3, point space → NDC), ``width`` in pixels."""
        if self.count == 0:
            return
        prepare_draw(self.ctx, self.program, view, viewport, u_width=float(width))
        self._vao.current().render(moderngl.LINE_STRIP_ADJACENCY, vertices=self.count)

    def release(self) -> None:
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
        camera = drawing_camera(self.camera, camera, "LineDrawer")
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
