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
        if ctx is None:
            from app.gl.context import create_headless_context

            ctx = create_headless_context()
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
        """Write the framebuffer to a PNG."""
        from PIL import Image

        path = Path(path)
        if path.parent and not path.parent.exists():
            path.parent.mkdir(parents=True, exist_ok=True)
        Image.fromarray(self.read_rgb(), "RGB").save(path, compress_level=1)
        return path

    def release(self) -> None:
        self.fbo.release()
        self.color.release()
