"""Dear ImGui draw data drawn with moderngl (no PyOpenGL).

Implements the Dear ImGui 1.92 texture protocol (the backend creates and
updates the font atlas texture on request) and draws every command list with
one vertex array whose buffers only grow: nothing is re-created per frame.
The same class draws into a window's screen framebuffer and into an
offscreen framebuffer for headless screenshots and tests.
"""

from __future__ import annotations

import ctypes

import moderngl
import numpy as np
from imgui_bundle import imgui

# ImDrawVert: pos 2×f32, uv 2×f32, col 4×u8 (RGBA); indices are 32-bit in imgui-bundle.
VERTEX_SIZE = 20
INDEX_SIZE = imgui.INDEX_SIZE

_VERTEX_SHADER = """
#version 330
uniform vec2 u_offset;   // display_pos
uniform vec2 u_scale;    // 2 / display_size
in vec2 in_pos;
in vec2 in_uv;
in vec4 in_col;
out vec2 v_uv;
out vec4 v_col;
void main() {
    v_uv = in_uv;
    v_col = in_col;
    vec2 p = (in_pos - u_offset) * u_scale;
    gl_Position = vec4(p.x - 1.0, 1.0 - p.y, 0.0, 1.0);
}
"""

_FRAGMENT_SHADER = """
#version 330
uniform sampler2D u_texture;
in vec2 v_uv;
in vec4 v_col;
out vec4 f_color;
void main() {
    f_color = v_col * texture(u_texture, v_uv);
}
"""


class ImGuiRenderer:
    """Draws ``imgui.get_draw_data()`` into a moderngl framebuffer.

    User textures (the viewport image) are registered with
    :meth:`register_texture`, which returns the id to pass to
    ``imgui.image(imgui.ImTextureRef(id), ...)``.
    """

    def __init__(self, ctx: moderngl.Context) -> None:
        self.ctx = ctx
        io = imgui.get_io()
        # We implement the texture protocol, so ImGui may grow the atlas itself.
        io.backend_flags |= imgui.BackendFlags_.renderer_has_textures.value
        self.program = ctx.program(vertex_shader=_VERTEX_SHADER, fragment_shader=_FRAGMENT_SHADER)
        self.program["u_texture"].value = 0
        self._vbo_capacity = 1 << 16
        self._ibo_capacity = 1 << 16
        self.vbo = ctx.buffer(reserve=self._vbo_capacity, dynamic=True)
        self.ibo = ctx.buffer(reserve=self._ibo_capacity, dynamic=True)
        self.vao = self._make_vao()
        self._textures: dict[int, moderngl.Texture] = {}
        self.buffer_reallocations = 0  # growth events, counted for the benchmark

    def _make_vao(self) -> moderngl.VertexArray:
        return self.ctx.vertex_array(
            self.program,
            [(self.vbo, "2f 2f 4f1", "in_pos", "in_uv", "in_col")],
            index_buffer=self.ibo,
            index_element_size=INDEX_SIZE,
        )

    # -- textures ---------------------------------------------------------
    def register_texture(self, texture: moderngl.Texture) -> int:
        """Make a moderngl texture drawable by ``imgui.image``; returns its id."""
        self._textures[texture.glo] = texture
        return texture.glo

    def unregister_texture(self, texture: moderngl.Texture) -> None:
        self._textures.pop(texture.glo, None)

    def _update_textures(self) -> None:
        for tex in imgui.get_platform_io().textures:
            status = tex.status
            if status == imgui.ImTextureStatus.want_create:
                self._create_texture(tex)
            elif status == imgui.ImTextureStatus.want_updates:
                self._write_texture_updates(tex)
            elif status == imgui.ImTextureStatus.want_destroy and tex.unused_frames > 0:
                gl_tex = self._textures.pop(tex.get_tex_id(), None)
                if gl_tex is not None:
                    gl_tex.release()
                tex.set_tex_id(0)
                tex.status = imgui.ImTextureStatus.destroyed

    @staticmethod
    def _components(tex: imgui.ImTextureData) -> int:
        return 4 if tex.format == imgui.ImTextureFormat.rgba32 else 1

    def _create_texture(self, tex: imgui.ImTextureData) -> None:
        comps = self._components(tex)
        pixels = np.asarray(tex.get_pixels_array(), dtype=np.uint8)
        gl_tex = self.ctx.texture((tex.width, tex.height), comps, pixels.tobytes())
        if comps == 1:
            # Alpha-only atlas: white glyphs whose coverage is the alpha.
            gl_tex.swizzle = "111R"
        gl_tex.filter = (moderngl.LINEAR, moderngl.LINEAR)
        self._textures[gl_tex.glo] = gl_tex
        tex.set_tex_id(gl_tex.glo)
        tex.status = imgui.ImTextureStatus.ok

    def _write_texture_updates(self, tex: imgui.ImTextureData) -> None:
        gl_tex = self._textures.get(tex.get_tex_id())
        if gl_tex is None:
            self._create_texture(tex)
            return
        comps = self._components(tex)
        pixels = np.asarray(tex.get_pixels_array(), dtype=np.uint8).reshape(
            tex.height, tex.width, comps
        )
        for rect in tex.updates:
            block = np.ascontiguousarray(
                pixels[rect.y : rect.y + rect.h, rect.x : rect.x + rect.w]
            )
            gl_tex.write(block.tobytes(), viewport=(rect.x, rect.y, rect.w, rect.h))
        tex.status = imgui.ImTextureStatus.ok

    # -- drawing ----------------------------------------------------------
    def _ensure_capacity(self, vtx_bytes: int, idx_bytes: int) -> None:
        grown = False
        if vtx_bytes > self._vbo_capacity:
            while self._vbo_capacity < vtx_bytes:
                self._vbo_capacity *= 2
            self.vbo.orphan(self._vbo_capacity)
            grown = True
        if idx_bytes > self._ibo_capacity:
            while self._ibo_capacity < idx_bytes:
                self._ibo_capacity *= 2
            self.ibo.orphan(self._ibo_capacity)
            grown = True
        if grown:
            self.buffer_reallocations += 1

    def render(self, draw_data: imgui.ImDrawData, framebuffer: moderngl.Framebuffer) -> None:
        """Draw ``draw_data`` into ``framebuffer`` (its size is the framebuffer size)."""
        self._update_textures()
        ctx = self.ctx
        fb_w, fb_h = framebuffer.size
        dx, dy = draw_data.display_pos.x, draw_data.display_pos.y
        dw, dh = draw_data.display_size.x, draw_data.display_size.y
        if dw <= 0 or dh <= 0 or fb_w <= 0 or fb_h <= 0:
            return
        sx, sy = draw_data.framebuffer_scale.x, draw_data.framebuffer_scale.y
        framebuffer.use()
        ctx.viewport = (0, 0, fb_w, fb_h)
        self.program["u_offset"].value = (dx, dy)
        self.program["u_scale"].value = (2.0 / dw, 2.0 / dh)
        ctx.enable_only(moderngl.BLEND)
        ctx.blend_func = (
            moderngl.SRC_ALPHA,
            moderngl.ONE_MINUS_SRC_ALPHA,
            moderngl.ONE,
            moderngl.ONE_MINUS_SRC_ALPHA,
        )
        ctx.blend_equation = moderngl.FUNC_ADD
        try:
            for cmd_list in draw_data.cmd_lists:
                self._draw_list(cmd_list, (dx, dy), (sx, sy), fb_h)
        finally:
            ctx.scissor = None
            ctx.disable(moderngl.BLEND)

    def _draw_list(self, dl: imgui.ImDrawList, origin, scale, fb_h: int) -> None:
        n_vtx, n_idx = dl.vtx_buffer.size(), dl.idx_buffer.size()
        if n_vtx == 0 or n_idx == 0:
            return
        vtx_bytes, idx_bytes = n_vtx * VERTEX_SIZE, n_idx * INDEX_SIZE
        self._ensure_capacity(vtx_bytes, idx_bytes)
        # Zero-copy views of the draw list's own arrays.
        vtx = (ctypes.c_ubyte * vtx_bytes).from_address(dl.vtx_buffer.data_address())
        idx = (ctypes.c_ubyte * idx_bytes).from_address(dl.idx_buffer.data_address())
        self.vbo.write(vtx)
        self.ibo.write(idx)
        dx, dy = origin
        sx, sy = scale
        current_tex = None
        for cmd in dl.cmd_buffer:
            if cmd.elem_count == 0:
                continue
            clip = cmd.clip_rect
            x1, y1 = (clip.x - dx) * sx, (clip.y - dy) * sy
            x2, y2 = (clip.z - dx) * sx, (clip.w - dy) * sy
            if x2 <= x1 or y2 <= y1:
                continue
            ix, iy = max(int(x1), 0), max(int(y1), 0)
            iw, ih = int(x2) - ix, int(y2) - iy
            if iw <= 0 or ih <= 0:
                continue
            self.ctx.scissor = (ix, fb_h - (iy + ih), iw, ih)
            tex_id = cmd.tex_ref.get_tex_id()
            if tex_id != current_tex:
                gl_tex = self._textures.get(tex_id)
                if gl_tex is None:
                    continue
                gl_tex.use(0)
                current_tex = tex_id
            self.vao.render(moderngl.TRIANGLES, vertices=cmd.elem_count, first=cmd.idx_offset)

    def release(self) -> None:
        for tex in self._textures.values():
            tex.release()
        self._textures.clear()
        self.vao.release()
        self.vbo.release()
        self.ibo.release()
        self.program.release()
