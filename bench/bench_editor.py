"""Editor performance on software GL: start-up, frame time, key drag, buffer churn.

Prints figures (no pass/fail). Goals: one editor frame (viewport with overlays +
Graph Editor + UI) on assets/ball.json at 1280x720 <= 16.7 ms median; start-up to
the first frame <= 1.5 s; dragging a key of a 1,000-key track <= 16.7 ms per
frame; no GPU buffer created per frame while the data does not change.

Run: .venv/bin/python bench/bench_editor.py
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BALL = ROOT / "assets" / "ball.json"
SIZE = (1280, 720)


def _ms(values: list[float]) -> str:
    v = sorted(values)
    p90 = v[int(0.9 * (len(v) - 1))]
    return f"median {statistics.median(v) * 1e3:6.2f} ms   p90 {p90 * 1e3:6.2f} ms"


def startup() -> float:
    """Process start to the end of the first UI frame (PNG of it written)."""
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-c", "import sys; from app.cli import main; sys.exit(main())",
               "edit", str(BALL), "--headless", "--frames", "1", "--size", "1280x720",
               "--screenshot", str(Path(tmp) / "first.png")]
        best = float("inf")
        for _ in range(3):
            t0 = time.perf_counter()
            subprocess.run(cmd, check=True, capture_output=True, cwd=ROOT)
            best = min(best, time.perf_counter() - t0)
        return best


class BufferCounter:
    """Counts GPU buffers and textures created through a moderngl context."""

    def __init__(self, ctx) -> None:
        self.created = 0
        for name in ("buffer", "texture", "renderbuffer", "framebuffer", "vertex_array"):
            original = getattr(ctx, name)

            def counting(*args, _original=original, **kwargs):
                self.created += 1
                return _original(*args, **kwargs)

            setattr(ctx, name, counting)


def open_editor(doc_path: Path | None = None, doc=None):
    sys.path.insert(0, str(ROOT))
    from app.document import load
    from app.editor.app import SETTLE_FRAMES, EditorApp
    from app.editor.headless import HeadlessRunner, UIDriver
    from app.editor.state import EditorState

    runner = HeadlessRunner(SIZE)
    state = EditorState(doc if doc is not None else load(doc_path), doc_path)
    app = EditorApp(runner.ctx, state, remember=False)
    app.raise_errors = True
    ui = UIDriver(app, runner)
    ui.frames(SETTLE_FRAMES)
    return ui


def timed_frames(ui, n: int, change=None) -> list[float]:
    ctx = ui.runner.ctx
    times = []
    for i in range(n):
        if change is not None:
            change(i)
        t0 = time.perf_counter()
        ui.frames(1)
        ctx.finish()  # count the GPU work of the frame, not just its submission
        times.append(time.perf_counter() - t0)
    return times


def editor_frames() -> None:
    ui = open_editor(BALL)
    state = ui.state
    state.selection.select_object("ball_rig")   # the Graph Editor shows its three curves
    state.selection.active_track = 0
    ui.frames(3)
    counter = BufferCounter(ui.runner.ctx)
    start, end = int(state.doc.frame_start), int(state.doc.frame_end)

    def step(i: int) -> None:
        state.set_frame(start + i % (end - start + 1))

    # Playing, with a new frame on every UI frame (faster than real playback at 60 Hz).
    state.playing = True
    changing = timed_frames(ui, 120, step)
    state.playing = False
    still = timed_frames(ui, 40, step)      # scrubbing by hand: full-quality scene
    created_changing = counter.created
    idle = timed_frames(ui, 60)
    print(f"editor frame, playing (new frame each time): {_ms(changing)}   (goal <= 16.7 ms)")
    print(f"editor frame, frame set while stopped      : {_ms(still)}")
    print(f"editor frame, nothing changes (idle)       : {_ms(idle)}")
    print(f"GPU objects created during those 180 frames: {counter.created} "
          f"({created_changing} while the frame changed; goal 0)")
    gui = ui.app.renderer
    print(f"viewport renders: {ui.app.viewport.renders}, ImGui buffer growths: "
          f"{gui.buffer_reallocations}, UI frames drawn: {gui.frames_drawn} "
          f"({gui.frames_partial} in part), skipped: {gui.frames_skipped}")
    parts(ui)
    ui.app.shutdown()
    ui.runner.release()


def parts(ui) -> None:
    """Where a frame's time goes: the scene render, the UI draw, the rest (Python)."""
    from imgui_bundle import imgui

    ctx = ui.runner.ctx
    vp = ui.app.viewport
    state = ui.state
    overlays = vp._overlay_set(state)

    def timed(work, n=40) -> list[float]:
        out = []
        for i in range(n):
            ctx.finish()
            t0 = time.perf_counter()
            work(i)
            ctx.finish()
            out.append(time.perf_counter() - t0)
        return out

    for samples in (1, 4):
        vp.renderer.samples = samples
        scene = timed(lambda i: vp.renderer.render(float(1 + i % 70), vp.fbo, vp.size,
                                                   overlays, camera=vp.camera))
        print(f"  viewport scene {vp.size[0]}x{vp.size[1]}, {samples}x MSAA    : {_ms(scene)}")
    draw_data = imgui.get_draw_data()
    gui = timed(lambda i: ui.app.renderer.render(draw_data, ui.runner.fbo, force=True))
    print(f"  UI draw (ImGui, whole window, forced)       : {_ms(gui)}")


def key_drag_1000() -> None:
    from app.document import Document
    from app.editor import graph_editor

    keys = [{"frame": float(i), "value": float((i * 37) % 11)} for i in range(1, 1001)]
    doc = Document.from_dict({
        "format": "inbetween", "version": 1, "frame_start": 1, "frame_end": 1000,
        "objects": [{"name": "dot", "kind": "circle"}],
        "tracks": [{"target": "dot/location.y", "keys": keys}],
    })
    ui = open_editor(doc=doc)
    state = ui.state
    state.selection.select_object("dot")
    state.selection.active_track = 0
    ui.frames(3)
    ui.move_mouse(*ui.center("panel:Graph Editor"))
    ui.key("home")
    ui.frames(2)
    x, y = graph_editor.key_screen_pos(state, 0, 500)
    ui.move_mouse(x, y)
    ui.mouse_down()
    ui.move_mouse(x + 6, y)
    times = []
    ctx = ui.runner.ctx
    renders_before = ui.app.viewport.renders
    partial_before = ui.app.renderer.frames_partial
    counter = BufferCounter(ctx)
    with_scene, without_scene = [], []
    for i in range(60):
        renders = ui.app.viewport.renders
        t0 = time.perf_counter()
        ui.move_mouse(x + 6 + (i % 20), y - (i % 7))
        ctx.finish()
        times.append(time.perf_counter() - t0)
        (with_scene if ui.app.viewport.renders > renders else without_scene).append(times[-1])
    ui.mouse_up()
    print(f"dragging a key of a 1,000-key track         : {_ms(times)}   (goal <= 16.7 ms)")
    # The viewport follows a panel drag every other frame or less often: both kinds.
    for label, part in (("with a scene render", with_scene), ("without", without_scene)):
        if part:
            print(f"  frames {label:<19}: {len(part):2d}, {_ms(part)}")
    print(f"  viewport renders during the drag: {ui.app.viewport.renders - renders_before} "
          f"of {len(times)} frames; UI frames drawn in part: "
          f"{ui.app.renderer.frames_partial - partial_before}; GPU objects created: "
          f"{counter.created}")
    print(f"  undo entries after the drag: {state.history.labels[-1:]}")
    ui.app.shutdown()
    ui.runner.release()


def main() -> None:
    print(f"start-up to first frame (process, 1280x720): {startup() * 1e3:7.1f} ms   "
          "(goal <= 1500 ms)")
    editor_frames()
    key_drag_1000()


if __name__ == "__main__":
    main()
