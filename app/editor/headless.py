"""The editor without a window: Mesa EGL, an offscreen framebuffer, simulated input.

Runs exactly the frame code of the windowed editor (``EditorApp.frame``);
only the source of display metrics and input differs. Used by
``inbetween edit --headless`` for screenshots, by scripted sessions and by
the UI tests.
"""

from __future__ import annotations

from pathlib import Path

import moderngl
import numpy as np

# A steady 60 Hz clock: headless runs must not depend on how fast the machine is.
HEADLESS_DT = 1.0 / 60.0


class HeadlessRunner:
    """Owns an EGL context and an RGBA framebuffer of ``size`` pixels.

    ``scale`` simulates a high-DPI display: ImGui lays out in
    ``size / scale`` logical units and draws into the full framebuffer.
    """

    def __init__(self, size: tuple[int, int], ctx: moderngl.Context | None = None,
                 scale: float = 1.0) -> None:
        self.owns_context = ctx is None
        if ctx is None:
            from app.gl.context import create_headless_context

            ctx = create_headless_context()
        else:
            from app.gl.context import make_current

            make_current(ctx)  # moderngl talks to whichever context is current
        self.ctx = ctx
        self.size = (int(size[0]), int(size[1]))
        self.scale = float(scale)
        self.color = ctx.renderbuffer(self.size, 4)
        self.fbo = ctx.framebuffer(color_attachments=[self.color])

    @property
    def logical_size(self) -> tuple[float, float]:
        return (self.size[0] / self.scale, self.size[1] / self.scale)

    def prepare_io(self) -> None:
        """Display metrics for the next frame (what the window does from glfw)."""
        from imgui_bundle import imgui

        io = imgui.get_io()
        w, h = self.logical_size
        io.display_size = imgui.ImVec2(w, h)
        io.display_framebuffer_scale = imgui.ImVec2(self.scale, self.scale)
        io.delta_time = HEADLESS_DT

    def read_rgb(self) -> np.ndarray:
        """The framebuffer as an (H, W, 3) uint8 array, top row first."""
        data = self.fbo.read(components=4, alignment=1)
        img = np.frombuffer(data, dtype=np.uint8).reshape(self.size[1], self.size[0], 4)
        return np.ascontiguousarray(img[::-1, :, :3])

    def screenshot(self, path: Path | str) -> Path:
        """Write the framebuffer to a PNG (see :func:`write_image`)."""
        return write_image(path, self.read_rgb())

    def release(self) -> None:
        self.fbo.release()
        self.color.release()
        if self.owns_context:
            self.ctx.release()


def write_image(path: Path | str, rgb: np.ndarray) -> Path:
    """Write an (H, W, 3) uint8 picture to ``path`` through :mod:`app.atomic`.

    The format follows the suffix (PNG when it names none Pillow knows); ``-``
    writes it to stdout. Missing folders are created. A symlink or anything but a
    regular file at ``path`` is refused (``UnsafeDestinationError``), and a failed
    write leaves no half-written picture behind.
    """
    import io

    from PIL import Image

    from app.atomic import STDOUT, atomic_write_bytes

    path = Path(path)
    fmt = Image.registered_extensions().get(path.suffix.lower(), "PNG")
    if str(path) != STDOUT:
        path.parent.mkdir(parents=True, exist_ok=True)
    buffer = io.BytesIO()
    options = {"compress_level": 1} if fmt == "PNG" else {}
    Image.fromarray(rgb, "RGB").save(buffer, format=fmt, **options)
    atomic_write_bytes(path, buffer.getvalue())
    return path


# ---------------------------------------------------------------------------
# Simulated input (scripts and tests)
# ---------------------------------------------------------------------------

_MODS = ("ctrl", "shift", "alt", "super")


class UIDriver:
    """Drives an :class:`~app.editor.app.EditorApp` headlessly like a person would.

    Every event is followed by a frame: ImGui consumes queued input events one
    per frame (the trickle queue), so a press and its release must be frames
    apart to count as a click. Coordinates are ImGui's (logical pixels, y down).
    """

    def __init__(self, app, runner: HeadlessRunner) -> None:
        self.app = app
        self.runner = runner
        self.mouse = (0.0, 0.0)

    @property
    def state(self):
        return self.app.state

    @property
    def io(self):
        from imgui_bundle import imgui

        imgui.set_current_context(self.app.imgui_ctx)
        return imgui.get_io()

    def frames(self, n: int = 1) -> None:
        for _ in range(n):
            self.runner.prepare_io()
            self.app.frame(HEADLESS_DT, self.runner.fbo)

    # -- finding things -------------------------------------------------------
    def rect(self, name: str) -> tuple[float, float, float, float]:
        """Screen rectangle (x0, y0, x1, y1) recorded under ``name`` in the last frame."""
        try:
            return self.state.ui_rects[name]
        except KeyError:
            known = ", ".join(sorted(k for k in self.state.ui_rects if not k.startswith("_")))
            raise KeyError(f"no UI rectangle {name!r} in the last frame; known: {known}") \
                from None

    def center(self, name: str) -> tuple[float, float]:
        x0, y0, x1, y1 = self.rect(name)
        return ((x0 + x1) / 2, (y0 + y1) / 2)

    # -- mouse ---------------------------------------------------------------
    def move_mouse(self, x: float, y: float, frames: int = 1) -> None:
        self.mouse = (float(x), float(y))
        self.io.add_mouse_pos_event(*self.mouse)
        self.frames(frames)

    def mouse_down(self, button: int = 0) -> None:
        self.io.add_mouse_button_event(button, True)
        self.frames(1)

    def mouse_up(self, button: int = 0) -> None:
        self.io.add_mouse_button_event(button, False)
        self.frames(1)

    def _at(self, where) -> tuple[float, float]:
        if isinstance(where, str):
            # One frame first: a window that just appeared places and sizes itself over
            # its first frames, so the rectangle recorded then may be stale.
            self.frames(1)
            return self.center(where)
        return (float(where[0]), float(where[1]))

    def click(self, where=None, button: int = 0, mods: tuple[str, ...] = ()) -> None:
        """Click at a point or at the centre of a named rectangle."""
        if where is not None:
            self.move_mouse(*self._at(where))
        self._mods(mods, True)
        self.mouse_down(button)
        self.mouse_up(button)
        self._mods(mods, False)

    def double_click(self, where=None, button: int = 0) -> None:
        if where is not None:
            self.move_mouse(*self._at(where))
        for _ in range(2):
            self.mouse_down(button)
            self.mouse_up(button)

    def drag(self, start, end, steps: int = 6, button: int = 0,
             mods: tuple[str, ...] = ()) -> None:
        """Press at ``start``, move in ``steps`` to ``end``, release."""
        a, b = np.asarray(self._at(start)), np.asarray(self._at(end))
        self.move_mouse(*a)
        self._mods(mods, True)
        self.mouse_down(button)
        for t in np.linspace(0.0, 1.0, steps + 1)[1:]:
            self.move_mouse(*(a + (b - a) * t))
        self.mouse_up(button)
        self._mods(mods, False)

    def scroll(self, dy: float, where=None) -> None:
        if where is not None:
            self.move_mouse(*self._at(where))
        self.io.add_mouse_wheel_event(0.0, float(dy))
        self.frames(1)

    # -- keyboard --------------------------------------------------------------
    def _mods(self, mods: tuple[str, ...], down: bool) -> None:
        from imgui_bundle import imgui

        if not mods:
            return
        for m in mods:
            if m not in _MODS:
                raise ValueError(f"unknown modifier {m!r} (use {', '.join(_MODS)})")
            self.io.add_key_event(getattr(imgui.Key, f"mod_{m}"), down)
        self.frames(1)

    def key(self, name: str, mods: tuple[str, ...] = ()) -> None:
        """Press and release a key by its ImGui name (``"i"``, ``"space"``, ``"home"``)."""
        from imgui_bundle import imgui

        key = getattr(imgui.Key, name)
        self._mods(mods, True)
        self.io.add_key_event(key, True)
        self.frames(1)
        self.io.add_key_event(key, False)
        self.frames(1)
        self._mods(mods, False)

    def type_text(self, text: str) -> None:
        """Type characters into the focused field (one frame first: a field focused
        by code becomes active on the next frame, as a person would wait to see it)."""
        self.frames(1)
        for ch in text:
            self.io.add_input_character(ord(ch))
        self.frames(2)  # characters queued together are taken in one frame

    def screenshot(self, path) -> Path:
        return self.runner.screenshot(path)
