"""Dear ImGui draw data drawn with moderngl (no PyOpenGL).

Implements the Dear ImGui 1.92 texture protocol (the backend creates and
updates the font atlas texture on request) and draws every command list with
one vertex array whose buffers only grow: nothing is re-created per frame.
The same class draws into a window's screen framebuffer and into an
offscreen framebuffer for headless screenshots and tests.

An offscreen framebuffer keeps its pixels between frames, so there only the
regions whose draw lists changed are drawn again (the clip rectangles of those
lists, before and after, and those of images whose texture changed): every
command is replayed in its order, scissored to the damaged rectangles, which
gives those pixels exactly as a full redraw would while the rest stays as it was.
"""

from __future__ import annotations

import ctypes

import moderngl
import numpy as np
from imgui_bundle import imgui

from app.gl.shaders import load_program
from app.render.camera import mat3_bytes

# ImDrawVert: pos 2×f32, uv 2×f32, col 4×u8 (RGBA); indices are 32-bit in imgui-bundle.
VERTEX_SIZE = 20
INDEX_SIZE = imgui.INDEX_SIZE
_VERT_DTYPE = np.dtype([("pos", np.float32, 2), ("uv", np.float32, 2), ("col", np.uint8, 4)])
# Solid triangles smaller than this (pixels²) stay blended: a state change costs more.
OPAQUE_MIN_AREA = 600.0
# Solid triangles at least this big (pixels²) skip the texture fetch (flat program).
FLAT_MIN_AREA = 40.0
# Damage covering more than this share of the framebuffer is drawn as a full frame.
PARTIAL_MAX_SHARE = 0.5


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
        # Programs come from shaders/imgui.glsl, cached per context (not released here).
        self.program = load_program(ctx, "imgui")
        self.program["u_texture"].value = 0
        # Solid shapes (the atlas's white texel) need no texture fetch: on a software
        # rasterizer the fetch is most of the cost of a pixel, so they get this program.
        self.flat_program = load_program(ctx, "imgui", defines={"FLAT": 1})
        self._vbo_capacity = 1 << 16
        self._ibo_capacity = 1 << 16
        self.vbo = ctx.buffer(reserve=self._vbo_capacity, dynamic=True)
        self.ibo = ctx.buffer(reserve=self._ibo_capacity, dynamic=True)
        self.vao = self._make_vao(self.program)
        self.flat_vao = self._make_vao(self.flat_program, flat=True)
        self._textures: dict[int, moderngl.Texture] = {}
        self._atlas_ids: set[int] = set()
        self._textures_version = 0     # any texture: atlas or user image
        self._atlas_version = 0        # the font atlas only (a change redraws everything)
        self._images_version = 0       # user images only (redraws the rectangles showing them)
        self._last_signature = None
        self._last_frame: tuple | None = None   # what the framebuffer holds (see _damage)
        self.partial = True            # redraw only damaged regions of offscreen targets
        self._marks_cache: dict = {}
        self._classes_cache: dict = {}   # per draw list signature: its triangle classes
        self.frames_partial = 0
        self._white_uv = (0.0, 0.0)
        self.buffer_reallocations = 0  # growth events, counted for the benchmark
        self.frames_drawn = 0
        self.frames_skipped = 0

    def _make_vao(self, program: moderngl.Program, flat: bool = False) -> moderngl.VertexArray:
        # The flat program has no texture coordinates: skip those 8 bytes of each vertex.
        layout = (self.vbo, "2f 8x 4f1", "in_pos", "in_col") if flat else \
            (self.vbo, "2f 2f 4f1", "in_pos", "in_uv", "in_col")
        return self.ctx.vertex_array(
            program,
            [layout],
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
                self._atlas_ids.discard(tex.get_tex_id())
                if gl_tex is not None:
                    gl_tex.release()
                self._atlas_version += 1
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
        self._atlas_ids.add(gl_tex.glo)
        self._textures_version += 1
        self._atlas_version += 1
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
        self._textures_version += 1
        self._atlas_version += 1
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

    def texture_changed(self) -> None:
        """A registered texture got new pixels: the next frame must be drawn."""
        self._textures_version += 1
        self._images_version += 1

    def render(self, draw_data: imgui.ImDrawData, framebuffer: moderngl.Framebuffer,
               force: bool = False, clear: tuple[float, float, float] | None = None) -> bool:
        """Draw ``draw_data`` into ``framebuffer``; returns False when it was skipped.

        A frame whose draw data, textures and target are exactly those of the
        previous one is not drawn again: the framebuffer already holds it (a
        window then skips its buffer swap). An idle editor costs no fill.
        """
        self._update_textures()
        dw, dh = draw_data.display_size.x, draw_data.display_size.y
        fb_w, fb_h = framebuffer.size
        if dw <= 0 or dh <= 0 or fb_w <= 0 or fb_h <= 0:
            return False
        lists = [self._snapshot(dl) for dl in draw_data.cmd_lists]
        signature = (id(framebuffer), framebuffer.size, dw, dh, draw_data.display_pos.x,
                     draw_data.display_pos.y, draw_data.framebuffer_scale.x,
                     self._textures_version, tuple(item[3] for item in lists))
        if not force and signature == self._last_signature:
            self.frames_skipped += 1
            return False
        self._last_signature = signature
        origin = (draw_data.display_pos.x, draw_data.display_pos.y)
        scale = (draw_data.framebuffer_scale.x, draw_data.framebuffer_scale.y)
        packed = self._pack(lists)
        frame = (id(framebuffer), framebuffer.glo, (fb_w, fb_h), dw, dh, origin, scale,
                 self._atlas_version, clear, len(lists),
                 self._command_marks(packed, [item[3] for item in lists], origin, scale, fb_h),
                 self._images_version)
        regions = None if force else self._damage(self._last_frame, frame)
        self._last_frame = frame
        if regions is not None and not regions:
            self.frames_skipped += 1
            return False
        framebuffer.use()
        if clear is not None:
            for region in regions or (None,):
                framebuffer.clear(*clear, 1.0, viewport=region)
        # A forced frame classifies every triangle afresh (no reuse of earlier frames).
        reaches = [mark[1] for row in frame[10] for mark in row]
        self._draw(draw_data, framebuffer, packed, regions, None if force else lists, reaches)
        self.frames_drawn += 1
        self.frames_partial += regions is not None
        return True

    def _command_marks(self, packed, signatures, origin, scale, fb_h: int
                       ) -> list[list[tuple]]:
        """Per draw list, per command: (what it draws, where, its texture, its triangle
        corners, its clip rectangle).

        "What" hashes the corners (the vertex of each triangle corner in drawing
        order, so it does not depend on where the list's data starts) with the
        texture and clip; "where" is the GL box it can touch: its clip rectangle cut
        to the bounds of its corners, None if nothing.
        """
        vertices, indices, commands, per_list = packed
        marks: list[list[tuple]] = []
        known = self._marks_cache
        self._marks_cache = {}
        words = None
        n = 0
        for count, signature in zip(per_list, signatures, strict=True):
            key = (signature, origin, scale, fb_h)
            if key in known:  # an unchanged list: its marks are those of the last frame
                marks.append(known[key])
                self._marks_cache[key] = known[key]
                n += count
                continue
            if words is None:
                words = vertices.view(np.uint32).reshape(-1, VERTEX_SIZE // 4)
            row = []
            for c_count, offset, tex_id, *clip in commands[n:n + count]:
                # Each triangle corner's vertex, in drawing order: what the command
                # draws, whatever the position of its data in the buffers.
                corners = words[indices[offset:offset + c_count]]
                what = (hash(corners.tobytes()), tex_id, *clip)
                row.append((what, _reach(corners, clip, origin, scale, fb_h), tex_id,
                            corners, tuple(clip)))
            marks.append(row)
            self._marks_cache[key] = row
            n += count
        return marks

    def _damage(self, before: tuple | None, now: tuple) -> list[tuple] | None:
        """Rectangles to redraw over what the framebuffer holds; None: the whole frame.

        Only for an offscreen target (a window's back buffer does not keep its
        pixels across a swap) that was cleared and holds the previous frame of the
        same layout: same size, display, atlas and number of draw lists.
        """
        if (not self.partial or before is None or now[1] == 0 or now[8] is None
                or before[:10] != now[:10]):
            return None
        images_changed = before[11] != now[11]
        user = {tex for tex in self._textures if tex not in self._atlas_ids}
        boxes = []
        for old_list, new_list in zip(before[10], now[10], strict=True):
            # Commands compared by position: any difference damages both boxes.
            for i in range(max(len(old_list), len(new_list))):
                old = old_list[i] if i < len(old_list) else None
                new = new_list[i] if i < len(new_list) else None
                if old is None or new is None or old[0] != new[0]:
                    boxes.extend(_changed_boxes(old, new, now[5], now[6], now[2][1]))
                elif images_changed and new[2] in user:
                    boxes.append(new[1])
        regions = _merge_boxes([b for b in boxes if b is not None])
        fb_w, fb_h = now[2]
        if sum(w * h for _, _, w, h in regions) > PARTIAL_MAX_SHARE * fb_w * fb_h:
            return None
        return regions

    def _snapshot(self, dl: imgui.ImDrawList):
        """(vertex bytes view, index bytes view, commands, signature) of one draw list."""
        n_vtx, n_idx = dl.vtx_buffer.size(), dl.idx_buffer.size()
        if n_vtx == 0 or n_idx == 0:
            return None, None, (), (0, 0)
        # Zero-copy views of the draw list's own arrays.
        vtx = (ctypes.c_ubyte * (n_vtx * VERTEX_SIZE)).from_address(dl.vtx_buffer.data_address())
        idx = (ctypes.c_ubyte * (n_idx * INDEX_SIZE)).from_address(dl.idx_buffer.data_address())
        cmds = tuple(
            (c.elem_count, c.idx_offset, c.tex_ref.get_tex_id(), c.clip_rect.x, c.clip_rect.y,
             c.clip_rect.z, c.clip_rect.w)
            for c in dl.cmd_buffer if c.elem_count
        )
        return vtx, idx, cmds, (hash(bytes(vtx)), hash(bytes(idx)), cmds)

    def _draw(self, draw_data, framebuffer, packed, regions=None, lists=None,
              reaches=None) -> None:
        ctx = self.ctx
        fb_w, fb_h = framebuffer.size
        dx, dy = draw_data.display_pos.x, draw_data.display_pos.y
        dw, dh = draw_data.display_size.x, draw_data.display_size.y
        sx, sy = draw_data.framebuffer_scale.x, draw_data.framebuffer_scale.y
        framebuffer.use()
        ctx.viewport = (0, 0, fb_w, fb_h)
        view = mat3_bytes(display_to_ndc(dx, dy, dw, dh))
        for program in (self.program, self.flat_program):
            program["u_view"].write(view)
        ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        ctx.blend_func = (
            moderngl.SRC_ALPHA,
            moderngl.ONE_MINUS_SRC_ALPHA,
            moderngl.ONE,
            moderngl.ONE_MINUS_SRC_ALPHA,
        )
        ctx.blend_equation = moderngl.FUNC_ADD
        white = imgui.get_font_tex_uv_white_pixel()
        self._white_uv = (white.x, white.y)
        # One upload per frame for all draw lists: rewriting a buffer between draws
        # would make the driver finish the pending draws first (a stall per list).
        vertices, indices, commands, _per_list = packed
        if not commands:
            return
        self._ensure_capacity(vertices.nbytes, indices.nbytes)
        self.vbo.write(vertices)
        self.ibo.write(indices)
        classes = (self._triangle_classes(vertices, indices, commands) if lists is None
                   else self._list_classes(lists))
        try:
            for region in regions or (None,):
                self._draw_commands(commands, classes, (dx, dy), (sx, sy), fb_h, region,
                                    reaches)
        finally:
            ctx.scissor = None
            ctx.disable(moderngl.BLEND)

    @staticmethod
    def _pack(lists):
        """All draw lists in one vertex and one index array (indices rebased), the
        commands (offsets rebased) and how many commands each list has."""
        vtx_parts, idx_parts, commands, per_list = [], [], [], []
        n_vertices = n_indices = 0
        for vtx, idx, cmds, _sig in lists:
            per_list.append(len(cmds))
            if not cmds:
                continue
            v = np.frombuffer(vtx, dtype=_VERT_DTYPE)
            i = np.frombuffer(idx, dtype=np.uint32)
            vtx_parts.append(v)
            idx_parts.append(i + np.uint32(n_vertices) if n_vertices else i)
            commands.extend((count, offset + n_indices, *rest)
                            for count, offset, *rest in cmds)
            n_vertices += len(v)
            n_indices += len(i)
        if not commands:
            return None, None, [], per_list
        return np.concatenate(vtx_parts), np.concatenate(idx_parts), commands, per_list

    def _list_classes(self, lists) -> np.ndarray:
        """:meth:`_triangle_classes` of the packed lists, list by list: an unchanged
        list (same signature, white texel and textures) reuses last frame's classes."""
        textures = (self._white_uv, tuple(sorted(self._textures)), tuple(sorted(self._atlas_ids)))
        known = self._classes_cache
        self._classes_cache = {}
        parts = []
        for vtx, idx, cmds, sig in lists:
            if not cmds:
                continue
            key = (sig, textures)
            classes = known.get(key)
            if classes is None:
                classes = self._triangle_classes(np.frombuffer(vtx, dtype=_VERT_DTYPE),
                                                 np.frombuffer(idx, dtype=np.uint32), cmds)
            self._classes_cache[key] = classes
            parts.append(classes)
        return np.concatenate(parts) if parts else np.zeros(0, dtype=np.int8)

    def _triangle_classes(self, verts: np.ndarray, indices: np.ndarray, cmds) -> np.ndarray:
        """Per triangle: bit 0 = may be drawn without blending, bit 1 = solid colour.

        On a software rasterizer, blending and texture fetches are most of the
        cost of a pixel. A triangle of solid colour (every vertex on the atlas's
        white texel) needs no fetch, and with alpha 255, or as an opaque user
        image (the viewport), gives the same pixels without blending. Small
        triangles keep the general path: a state change costs more than they do.
        """
        raw = verts.view(np.float32).reshape(-1, 5)       # x, y, u, v, colour bits
        alpha = verts.view(np.uint8).reshape(-1, VERTEX_SIZE)[:, 19]
        tri = indices.reshape(-1, 3)
        a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
        x, y = raw[:, 0], raw[:, 1]
        area = 0.5 * np.abs((x[b] - x[a]) * (y[c] - y[a]) - (y[b] - y[a]) * (x[c] - x[a]))
        solid = (alpha[a] == 255) & (alpha[b] == 255) & (alpha[c] == 255)
        wu, wv = self._white_uv
        on_white = (np.abs(raw[:, 2] - wu) < 1e-6) & (np.abs(raw[:, 3] - wv) < 1e-6)
        white = on_white[a] & on_white[b] & on_white[c]
        # Commands that sample a user texture (not a font atlas) are opaque images.
        user_image = np.zeros(len(tri), dtype=bool)
        for count, offset, tex_id, *_ in cmds:
            if tex_id in self._textures and tex_id not in self._atlas_ids:
                user_image[offset // 3:(offset + count) // 3] = True
        white &= ~user_image
        opaque = solid & (white | user_image) & (area >= OPAQUE_MIN_AREA)
        flat = white & (area >= FLAT_MIN_AREA)
        return opaque.astype(np.int8) | (flat.astype(np.int8) << 1)

    def _draw_commands(self, cmds, classes: np.ndarray, origin, scale, fb_h: int,
                       region: tuple | None = None, reaches=None) -> None:
        """Draw the commands in order, each scissored to its clip rectangle (and to
        ``region``, a GL box, when only part of the frame is redrawn).

        In a partial redraw a command is cut to its ``reaches`` entry (the box its
        triangles can touch, see :func:`_reach`) rather than to its whole clip
        rectangle: the many commands of a panel that share its clip but lie away
        from the damage are then skipped, and the pixels are the same (a command
        writes nothing outside its reach).
        """
        ctx = self.ctx
        current_tex = None
        blending = None
        for i, (count, offset, tex_id, *clip) in enumerate(cmds):
            if region is not None and reaches is not None:
                box = reaches[i]
            else:
                box = _scissor_box(clip, origin, scale, fb_h)
            if box is not None and region is not None:
                box = _intersect(box, region)
            if box is None:
                continue
            ctx.scissor = box
            if tex_id != current_tex:
                gl_tex = self._textures.get(tex_id)
                if gl_tex is None:
                    continue
                gl_tex.use(0)
                current_tex = tex_id
            # Runs of consecutive triangles of one class, drawn in their order.
            codes = classes[offset // 3:(offset + count) // 3]
            cuts = np.flatnonzero(np.diff(codes)) + 1
            bounds = [0, *cuts.tolist(), len(codes)]
            for a, b in zip(bounds[:-1], bounds[1:], strict=False):
                code = int(codes[a])
                blend = not code & 1
                if blend != blending:
                    (ctx.enable if blend else ctx.disable)(moderngl.BLEND)
                    blending = blend
                vao = self.flat_vao if code & 2 else self.vao
                vao.render(moderngl.TRIANGLES, vertices=(b - a) * 3, first=offset + a * 3)

    def release(self) -> None:
        for tex in self._textures.values():
            tex.release()
        self._textures.clear()
        self.vao.release()
        self.flat_vao.release()
        self.vbo.release()
        self.ibo.release()


def display_to_ndc(x: float, y: float, width: float, height: float) -> np.ndarray:
    """The 3×3 matrix from ImGui display coordinates (origin (x, y) at the top left,
    y down, ``width`` × ``height``) to normalized device coordinates (y up)."""
    sx, sy = 2.0 / width, 2.0 / height
    return np.array([[sx, 0.0, -x * sx - 1.0],
                     [0.0, -sy, y * sy + 1.0],
                     [0.0, 0.0, 1.0]])


def _scissor_box(clip, origin, scale, fb_h: int) -> tuple[int, int, int, int] | None:
    """An ImGui clip rectangle (x1, y1, x2, y2, top-left origin, display units) as a GL
    scissor box (x, y, w, h in framebuffer pixels, bottom-left origin); None if empty."""
    (cx1, cy1, cx2, cy2), (dx, dy), (sx, sy) = clip, origin, scale
    x1, y1 = (cx1 - dx) * sx, (cy1 - dy) * sy
    x2, y2 = (cx2 - dx) * sx, (cy2 - dy) * sy
    ix, iy = max(int(x1), 0), max(int(y1), 0)
    iw, ih = int(x2) - ix, int(y2) - iy
    if iw <= 0 or ih <= 0:
        return None
    return (ix, fb_h - (iy + ih), iw, ih)


def _intersect(a: tuple, b: tuple) -> tuple | None:
    x0, y0 = max(a[0], b[0]), max(a[1], b[1])
    x1, y1 = min(a[0] + a[2], b[0] + b[2]), min(a[1] + a[3], b[1] + b[3])
    return (x0, y0, x1 - x0, y1 - y0) if x1 > x0 and y1 > y0 else None


def _bounding(boxes: list) -> tuple | None:
    boxes = [b for b in boxes if b is not None]
    if not boxes:
        return None
    x0, y0 = min(b[0] for b in boxes), min(b[1] for b in boxes)
    x1, y1 = max(b[0] + b[2] for b in boxes), max(b[1] + b[3] for b in boxes)
    return (x0, y0, x1 - x0, y1 - y0)


def _merge_boxes(boxes: list) -> list:
    """Disjoint boxes covering ``boxes``: overlapping ones are merged into their bound
    (so no pixel is redrawn twice, which would blend it twice)."""
    merged = list(boxes)
    changed = True
    while changed:
        changed = False
        for i in range(len(merged)):
            for j in range(i + 1, len(merged)):
                if _intersect(merged[i], merged[j]) is not None:
                    merged[i] = _bounding([merged[i], merged[j]])
                    del merged[j]
                    changed = True
                    break
            if changed:
                break
    return merged


def _reach(corners: np.ndarray, clip, origin, scale, fb_h: int) -> tuple | None:
    """The GL box triangles with these corners (uint32 vertex rows) can touch inside
    ``clip``: the bounds of their positions, grown by a pixel or two for rounding."""
    if len(corners) == 0:
        return None
    # Column by column: numpy reduces a strided 1-D view much faster than an (m, 2) one.
    x, y = corners[:, 0].view(np.float32), corners[:, 1].view(np.float32)
    reach = (max(clip[0], float(x.min()) - 1.0), max(clip[1], float(y.min()) - 1.0),
             min(clip[2], float(x.max()) + 2.0), min(clip[3], float(y.max()) + 2.0))
    return _scissor_box(reach, origin, scale, fb_h)


def _changed_boxes(old, new, origin, scale, fb_h: int) -> list:
    """Where a command at one position of a list drew differently in two frames.

    Triangles before the first one that differs are the same, drawn in the same
    order over the same pixels: only the triangles from there on, in both frames,
    can have changed a pixel (an edit at the end of a panel, such as the
    current-frame line over a curve canvas, damages little).
    """
    if old is None or new is None or old[2] != new[2] or old[4] != new[4]:
        return [m[1] for m in (old, new) if m is not None]
    a, b = old[3], new[3]
    common = min(len(a), len(b)) // 3 * 3
    first = common
    if common:
        unequal = a[:common].ravel() != b[:common].ravel()   # word by word, 5 per row
        at = int(unequal.argmax())
        if unequal[at]:
            first = at // a.shape[1] // 3 * 3
    return [_reach(a[first:], old[4], origin, scale, fb_h),
            _reach(b[first:], new[4], origin, scale, fb_h)]
