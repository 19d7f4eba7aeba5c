"""Driving the real editor headlessly in tests: simulated mouse and keys between frames.

::

    ui = EditorHarness.open(gl_ctx, path)
    ui.click("outliner:object:ball")          # a rectangle the app recorded by name
    ui.drag(ui.world_to_screen((0, 0)), ui.world_to_screen((1, 0)))
    ui.key("z", mods=("ctrl",))
    ui.close()

Rectangles: every panel is recorded as ``panel:NAME``, notable widgets under
the names the panels give them (``viewport:canvas``, ``properties:ball/rotation``,
``properties:key:ball/rotation``, ``menu:File``, ``button:OK``...): see
``state.ui_rects`` after a frame.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from app.document import Document, load
from app.editor.app import SETTLE_FRAMES, EditorApp
from app.editor.headless import HeadlessRunner, UIDriver
from app.editor.state import EditorState


class EditorHarness(UIDriver):
    """A headless editor plus the helpers tests need."""

    @classmethod
    def open(cls, ctx, doc: Document | str | Path, size=(1280, 720), scale: float = 1.0,
             autosave_seconds: float = 1e9, cache_directory: Path | None = None
             ) -> EditorHarness:
        if isinstance(doc, (str, Path)):
            state = EditorState(load(doc), Path(doc))
        else:
            state = EditorState(doc, None)
        runner = HeadlessRunner(size, ctx=ctx, scale=scale)
        app = EditorApp(ctx, state, remember=False, autosave_seconds=autosave_seconds,
                        cache_directory=cache_directory)
        app.raise_errors = True  # a bug in a panel must fail the test, not be reported
        ui = cls(app, runner)
        ui.frames(SETTLE_FRAMES)
        return ui

    def close(self) -> None:
        self.app.shutdown()
        self.runner.release()

    # -- the viewport ------------------------------------------------------------
    def world_to_screen(self, p) -> tuple[float, float]:
        x, y = self.app.viewport.world_to_screen(np.asarray(p, dtype=float))
        return float(x), float(y)

    def world_position(self, name: str) -> np.ndarray:
        """World position of an object's origin at the current frame."""
        return np.asarray(self.state.pose.world[name][:2, 2], dtype=float)

    @property
    def pixels_per_unit(self) -> float:
        """Logical (ImGui) pixels per world unit in the viewport."""
        return self.app.viewport.camera.pixels_per_unit / self.app.viewport.scale

    def menu(self, *path: str) -> None:
        """Open a menu and click an item: ``ui.menu("File", "Open...")``."""
        self.click(f"menu:{path[0]}")
        for depth in range(1, len(path)):
            self.click("menu:" + "/".join(path[: depth + 1]))
        self.frames(2)  # let a dialog opened by the item appear and settle
