"""What the batched drawers (lines, markers) share: a vertex array that follows its
growing buffers, the per-draw view uniforms, and the camera an immediate drawer uses."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import moderngl
import numpy as np

from app.gl.shaders import set_uniforms
from app.render.camera import Camera, mat3_bytes
from app.render.gpu import GrowingBuffer, use_premultiplied_blend


class TrackingVertexArray:
    """A vertex array over :class:`GrowingBuffer` s, rebuilt only after one of them
    was reallocated (a vertex array keeps pointing at the buffer it was built on)."""

    def __init__(self, buffers: Sequence[GrowingBuffer], build: Callable[[], moderngl.VertexArray]):
        self._buffers = tuple(buffers)
        self._build = build
        self._vao: moderngl.VertexArray | None = None
        self._generations: tuple[int, ...] | None = None

    def current(self) -> moderngl.VertexArray:
        generations = tuple(b.generation for b in self._buffers)
        if self._vao is None or generations != self._generations:
            self.release()
            self._vao = self._build()
            self._generations = generations
        return self._vao

    def release(self) -> None:
        if self._vao is not None:
            self._vao.release()
            self._vao = None


def prepare_draw(ctx: moderngl.Context, program: moderngl.Program, view: np.ndarray,
                 viewport: tuple[int, int], **uniforms) -> None:
    """Blend state and the uniforms every batch program takes (``view`` 3×3, point space
    → NDC; ``viewport`` in pixels), plus the program's own ``uniforms``."""
    use_premultiplied_blend(ctx)
    set_uniforms(program, u_view=mat3_bytes(view),
                 u_viewport=(float(viewport[0]), float(viewport[1])), **uniforms)


def drawing_camera(own: Camera | None, given: Camera | None, drawer: str) -> Camera:
    """The camera an immediate draw uses: the one passed, else the renderer's last."""
    camera = given or own
    if camera is None:
        raise ValueError(f"{drawer}.draw needs a camera (render once or pass camera=)")
    return camera
