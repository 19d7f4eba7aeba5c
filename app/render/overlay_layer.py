"""An overlay that depends only on the document and the view, kept in a texture and
laid over each new frame (the renderer uses it for the spacing ticks).

Playing or scrubbing changes the frame but not the ticks: drawing thousands of
ticks and trail segments again each frame is the dearest part of a viewport frame
on a software rasterizer, while laying one texture over the frame costs one pass.
The layer is redrawn when its key changes (what it was built from, the view, the
size). It is drawn into a transparent texture with the same premultiplied blend
the overlays use on the frame, so laying it over gives the picture drawing them
directly would (to the rounding of one 8-bit layer).
"""

from __future__ import annotations

import moderngl

from app.gl.shaders import load_program, set_uniforms
from app.render.gpu import use_premultiplied_blend


class OverlayLayer:
    """One cached RGBA layer; :meth:`draw_over` redraws it only for a new ``key``."""

    def __init__(self, ctx: moderngl.Context) -> None:
        self.ctx = ctx
        self._fbo: moderngl.Framebuffer | None = None
        self._key: tuple | None = None
        self._program = load_program(ctx, "layer_composite")
        self._vao = ctx.vertex_array(self._program, [])
        self.redraws = 0

    def draw_over(self, target: moderngl.Framebuffer, size: tuple[int, int], key: tuple,
                  draw) -> None:
        """Lay the layer over ``target``; ``draw()`` fills it first when ``key`` is new."""
        if self._fbo is None or tuple(self._fbo.size) != tuple(size):
            self._drop_texture()
            color = self.ctx.texture(size, 4)
            self._fbo = self.ctx.framebuffer(color_attachments=[color])
        if key != self._key:
            self._fbo.use()
            self._fbo.viewport = (0, 0, *size)
            self._fbo.clear(0.0, 0.0, 0.0, 0.0)
            draw()
            self._key = key
            self.redraws += 1
        target.use()
        target.viewport = (0, 0, *size)
        use_premultiplied_blend(self.ctx)
        self._fbo.color_attachments[0].use(location=0)
        set_uniforms(self._program, u_layer=0)
        self._vao.render(moderngl.TRIANGLES, vertices=3)

    def forget(self) -> None:
        """Redraw at the next :meth:`draw_over` whatever its key."""
        self._key = None

    def release(self) -> None:
        self._drop_texture()
        self._vao.release()

    def _drop_texture(self) -> None:
        if self._fbo is not None:
            for attachment in self._fbo.color_attachments:
                attachment.release()
            self._fbo.release()
            self._fbo = None
        self._key = None
