"""Small GPU helpers shared by the drawers: blend state and growable buffers."""

from __future__ import annotations

import moderngl

# Every program here writes premultiplied alpha; this is the matching blend.
PREMULTIPLIED = (
    moderngl.ONE, moderngl.ONE_MINUS_SRC_ALPHA, moderngl.ONE, moderngl.ONE_MINUS_SRC_ALPHA
)

RESTART_INDEX = 0xFFFFFFFF


def use_premultiplied_blend(ctx: moderngl.Context) -> None:
    """Enable alpha blending for premultiplied colours, no depth test, no culling."""
    ctx.enable(moderngl.BLEND)
    ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
    ctx.blend_func = PREMULTIPLIED
    ctx.blend_equation = moderngl.FUNC_ADD


class GrowingBuffer:
    """A GPU buffer rewritten in place, reallocated (doubling) only when data outgrows it."""

    def __init__(self, ctx: moderngl.Context, initial: int = 4096):
        self.ctx = ctx
        self.buffer = ctx.buffer(reserve=initial, dynamic=True)
        self.generation = 0  # bumps on reallocation: vertex arrays built on it must be rebuilt

    def write(self, data: bytes) -> None:
        size = len(data)
        if size > self.buffer.size:
            capacity = self.buffer.size
            while capacity < size:
                capacity *= 2
            self.buffer.release()
            self.buffer = self.ctx.buffer(reserve=capacity, dynamic=True)
            self.generation += 1
        if size:
            self.buffer.write(data)

    def release(self) -> None:
        self.buffer.release()
