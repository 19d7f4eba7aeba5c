"""Editor performance on software GL: start-up, frame time, interaction, buffer churn.

Prints figures (no pass/fail). Goals: start-up to the first frame <= 1.5 s; no GPU
buffer created per frame while the data does not change; every UI frame at
1280x720 within one 60 Hz frame (p90 <= 16.7 ms) while playing, scrubbing the
Timeline ruler, dragging a Graph Editor key, a handle, and an object in the
Viewport, on assets/ball.json and on a large scene (60 shapes, a 20,000-triangle
skinned mesh, 100 tracks of 1,000 keys), printed side by side with each case's
median process CPU time per frame (the figure to read on a shared, loaded machine:
``uptime`` says how loaded it is).

Run: .venv/bin/python bench/bench_editor.py
"""

from __future__ import annotations

import math
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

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


def large_document():
    """The large bench scene: 60 shapes, a 20,000-triangle mesh skinned to an 8-bone
    chain, and 100 tracks of 1,000 keys each (on the shapes' location and rotation)."""
    sys.path.insert(0, str(ROOT / "bench"))
    from bench_gpu import many_objects
    from bench_render import heavy_document

    from app.document import Document

    mesh_doc, _triangles = heavy_document(n_curves=0, grid=101, n_bones=8)
    data = mesh_doc.to_dict()
    shapes = many_objects(60).to_dict()
    data["objects"] = data["objects"] + shapes["objects"]
    frames = np.arange(1.0, 1001.0)
    tracks = []
    for i in range(100):
        name, prop = f"o{i % 60}", ("location.x", "location.y", "rotation")[i // 60 + (i % 2)]
        wave = np.sin(frames * (0.05 + 0.003 * i)) * (30.0 if prop == "rotation" else 0.5)
        tracks.append({"target": f"{name}/{prop}",
                       "keys": [{"frame": float(f), "value": float(v)}
                                for f, v in zip(frames, wave, strict=True)]})
    data["tracks"] = data["tracks"] + tracks
    data["frame_start"], data["frame_end"] = 1, 1000
    return Document.from_dict(data)


SCENES = ("ball", "large")
CASES = ("playing", "scrubbing", "dragging a key", "dragging a handle", "dragging an object")
CASE_FRAMES = 60
BEFORE_CASES = ("playing", "scrubbing")


def _open_scene(name: str):
    ui = open_editor(BALL) if name == "ball" else open_editor(doc=large_document())
    state = ui.state
    owner = "ball_rig" if name == "ball" else "o0"
    track = next(i for i, t in enumerate(state.doc.tracks) if t.target.startswith(owner + "/")
                 and not t.target.endswith("squash"))
    state.selection.select_object(owner)
    state.selection.active_track = track
    ui.frames(3)
    return ui, owner, track


class Clock:
    """Wall and process CPU time of each measured UI frame (GPU work included: llvmpipe
    runs on this process's threads, so its CPU time is in process_time)."""

    def __init__(self, ui) -> None:
        self.ui, self.wall, self.cpu = ui, [], []

    def frame(self, work) -> None:
        ctx = self.ui.runner.ctx
        w0, c0 = time.perf_counter(), time.process_time()
        work()
        ctx.finish()  # count the GPU work of the frame, not just its submission
        self.wall.append(time.perf_counter() - w0)
        self.cpu.append(time.process_time() - c0)


def _drag(ui, clock: Clock, start, offsets) -> None:
    """Press at ``start``, then time one UI frame per mouse move by each offset."""
    x, y = start
    ui.move_mouse(x, y)
    revision = ui.state.revision
    ui.mouse_down()
    ui.move_mouse(x + 4, y)  # past the drag threshold: the drag has begun
    for dx, dy in offsets:
        clock.frame(lambda dx=dx, dy=dy: ui.move_mouse(x + 4 + dx, y + dy))
    if ui.state.revision == revision:
        print(f"  (warning: the drag at {x:.0f}, {y:.0f} edited nothing)")
    ui.mouse_up()
    ui.key("z", mods=("ctrl",))  # leave the document as it was for the next case


def _wiggle(n: int, amplitude: float = 30.0) -> list[tuple[float, float]]:
    return [(amplitude * math.sin(i * 0.3), 0.4 * amplitude * math.cos(i * 0.2))
            for i in range(n)]


def run_case(ui, case: str, owner: str, track: int) -> Clock:
    from app.editor.graph_editor import geometry

    state, clock = ui.state, Clock(ui)
    start, end = int(state.doc.frame_start), int(state.doc.frame_end)
    n = CASE_FRAMES
    if case == "playing":
        state.playing = True
        for i in range(n):
            clock.frame(lambda i=i: (state.set_frame(start + i % (end - start + 1)),
                                     ui.frames(1)))
        state.playing = False
    elif case == "scrubbing":
        x0, y0, x1, y1 = ui.rect("timeline:ruler")
        y = (y0 + y1) / 2
        ui.move_mouse(x0 + 10, y)
        ui.mouse_down()
        for i in range(n):
            t = 0.5 - 0.45 * math.cos(i * math.pi / 20)  # back and forth over the ruler
            clock.frame(lambda t=t: ui.move_mouse(x0 + 10 + t * (x1 - x0 - 20), y))
        ui.mouse_up()
    elif case in ("dragging a key", "dragging a handle"):
        ui.move_mouse(*ui.center("panel:Graph Editor"))
        ui.key("home")
        ui.frames(2)
        keys = state.fcurve(track).keys
        k = len(keys) // 2
        ui.click(geometry.key_screen_pos(state, track, k))  # selected: its handles show
        ui.frames(2)
        where = geometry.key_screen_pos(state, track, k) if case == "dragging a key" \
            else geometry.handle_screen_pos(state, track, k, "right")
        _drag(ui, clock, where, _wiggle(n, 12.0))
    else:
        ui.state.selection.clear_scene()
        state.set_frame(start)
        ui.frames(2)
        shape = "ball" if owner == "ball_rig" else owner  # the ball is what one grabs
        where = ui.app.viewport.world_to_screen(np.asarray(state.pose.world[shape][:2, 2]))
        _drag(ui, clock, (float(where[0]), float(where[1])), _wiggle(n))
    return clock


def _figures(values: list[float]) -> tuple[float, float]:
    v = sorted(values)
    return statistics.median(v) * 1e3, v[int(0.9 * (len(v) - 1))] * 1e3


def interaction_table() -> dict:
    """Every case on both scenes, printed side by side: wall median / p90 and process
    CPU median per frame."""
    results = {}
    for scene in SCENES:
        ui, owner, track = _open_scene(scene)
        for case in CASES:
            results[(scene, case)] = run_case(ui, case, owner, track)
        # Before / after in the same run: the spacing ticks drawn on every frame, as
        # before the cached ticks layer (app/render/overlay_layer.py).
        for case in BEFORE_CASES:
            ui.app.viewport.renderer.cache_ticks = False
            results[(scene, f"{case}, ticks uncached")] = run_case(ui, case, owner, track)
        ui.app.shutdown()
        ui.runner.release()
    head = "".join(f" | {s:^31}" for s in SCENES)
    print(f"\n{'1280x720, per UI frame':<32}{head}")
    print(f"{'':<32}" + " | median  p90  (cpu median)" * len(SCENES))
    for case in (*CASES, *(f"{c}, ticks uncached" for c in BEFORE_CASES)):
        cells = []
        for scene in SCENES:
            c = results[(scene, case)]
            med, p90 = _figures(c.wall)
            cells.append(f" | {med:6.1f} {p90:6.1f} ms ({_figures(c.cpu)[0]:5.1f} ms)")
        print(f"{case:<32}" + "".join(cells))
    worst = max(_figures(results[(s, c)].wall)[1] for s in SCENES for c in CASES)
    print(f"worst p90: {worst:.1f} ms (goal <= 16.7 ms every case)")
    return results


def main() -> None:
    print(f"start-up to first frame (process, 1280x720): {startup() * 1e3:7.1f} ms   "
          "(goal <= 1500 ms)")
    editor_frames()
    interaction_table()


if __name__ == "__main__":
    main()
