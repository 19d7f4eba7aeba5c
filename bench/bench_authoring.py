"""Making a shot in the editor: frame times while drawing and after adding / deleting.

Prints figures (no pass/fail). Goals (issue 10): drawing a polygon or a motion path
with the mouse costs no scene rebuild per mouse move and keeps the editor frame at
<= 16.7 ms on the reference scene (assets/ball.json, 1280x720); an Add or a Delete
is one frame of about that budget.

Run: .venv/bin/python bench/bench_authoring.py
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from bench_editor import BALL, _ms, open_editor, timed_frames  # noqa: E402


def main() -> None:
    import numpy as np

    from app.editor import add_menu, add_objects
    from app.editor.viewport_tools import PenTool, PolygonTool

    ui = open_editor(BALL)
    state = ui.state
    vp = ui.app.viewport
    canvas = ui.state.ui_rects["viewport:canvas"]
    cx, cy = (canvas[0] + canvas[2]) / 2, (canvas[1] + canvas[3]) / 2
    ui.move_mouse(cx, cy)
    start, end = int(state.doc.frame_start), int(state.doc.frame_end)
    state.playing = True
    playing = timed_frames(ui, 60, lambda i: state.set_frame(start + i % (end - start + 1)))
    state.playing = False
    print(f"editor frame, playing, the ball demo as it is  : {_ms(playing)}")
    baseline = timed_frames(ui, 40, lambda i: ui.io.add_mouse_pos_event(cx + i % 7, cy))
    rebuilds = 0
    original = state.scene.rebuild

    def counting() -> None:
        nonlocal rebuilds
        rebuilds += 1
        original()

    state.scene.rebuild = counting
    for name, tool in (("polygon", PolygonTool()), ("pen", PenTool())):
        add_menu.start_tool(state, tool)
        for k in range(12):      # points already placed: the preview has some length
            tool_point = np.array([np.cos(k), np.sin(k)]) * 2
            if name == "polygon":
                tool.points.append(tool_point)
        ui.frames(2)
        drawing = timed_frames(
            ui, 60, lambda i: ui.io.add_mouse_pos_event(cx + 40 * np.cos(i / 5),
                                                         cy + 30 * np.sin(i / 5)))
        print(f"editor frame, drawing a {name:7s} (mouse moving): {_ms(drawing)}")
        state.tool = None
    print(f"editor frame, mouse moving, no tool            : {_ms(baseline)}")
    print(f"scene rebuilds during those mouse moves        : {rebuilds} (goal 0)")
    state.scene.rebuild = original

    adds, deletes = [], []
    for i in range(20):
        t0 = time.perf_counter()
        add_objects.add_circle(state, (0.1 * i, 0.0))
        ui.frames(1)
        ui.runner.ctx.finish()
        adds.append(time.perf_counter() - t0)
    start, end = int(state.doc.frame_start), int(state.doc.frame_end)

    def step(i: int) -> None:
        state.set_frame(start + i % (end - start + 1))

    state.playing = True
    playing = timed_frames(ui, 60, step)
    state.playing = False
    print(f"editor frame, playing, after 20 added circles  : {_ms(playing)}   (goal <= 16.7 ms)")
    from app.editor import edits

    for _ in range(20):
        name = state.doc.objects[-1].name
        t0 = time.perf_counter()
        edits.delete_object(state, name)
        ui.frames(1)
        ui.runner.ctx.finish()
        deletes.append(time.perf_counter() - t0)
    print(f"add a circle + the frame that shows it         : {_ms(adds)}")
    print(f"delete an object + the frame that shows it     : {_ms(deletes)}")
    print(f"viewport renders: {vp.renders}")
    ui.app.shutdown()
    ui.runner.release()


if __name__ == "__main__":
    main()
