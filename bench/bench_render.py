"""Render speed: ``inbetween render`` on each demo, and a heavy synthetic frame.

Prints, for each demo at 1280x720, frames per second of the whole render
command path (evaluate, draw, read back, PNG encode in the writer threads, files
on disk), without overlays and with paths+ticks; then the renderer's frame time
(GPU finished) for 1,000 motion paths plus a 20k-triangle mesh skinned to 32
bones. Run: ``.venv/bin/python bench/bench_render.py``.
"""

from __future__ import annotations

import math
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from app.document import Document, load  # noqa: E402
from app.gl.context import create_headless_context  # noqa: E402
from app.render.frames import render_frames  # noqa: E402
from app.render.renderer import Renderer  # noqa: E402

SIZE = (1280, 720)
DEMOS = ("ball", "lamp", "pendulum")


class _Quiet:
    def write(self, _text):
        pass

    def flush(self):
        pass


def bench_demo(ctx, name: str, overlays) -> tuple[float, int]:
    doc = load(ROOT / "assets" / f"{name}.json")
    frames = range(math.ceil(doc.frame_start), math.floor(doc.frame_end) + 1)
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        render_frames(ctx, doc, ROOT / "assets", frames, SIZE, overlays, out=out,
                      progress_stream=_Quiet())
        elapsed = time.perf_counter() - start
    return len(frames) / elapsed, len(frames)


def heavy_document(n_curves: int = 1000, grid: int = 101, n_bones: int = 32) -> Document:
    rng = np.random.default_rng(3)
    paths = []
    for i in range(n_curves):
        start = rng.uniform([-8, -4.5], [8, 4.5])
        steps = rng.normal(scale=0.6, size=(6, 2))
        points = np.vstack([start, start + np.cumsum(steps, axis=0)])  # 2 Bézier segments
        paths.append({"name": f"curve{i}", "kind": "bezier", "points": points.tolist()})
    # A grid mesh across most of the screen, skinned to a chain of bones along x.
    xs = np.linspace(-7.0, 7.0, grid)
    ys = np.linspace(-3.5, 3.5, grid)
    vx, vy = np.meshgrid(xs, ys)
    vertices = np.stack([vx.ravel(), vy.ravel()], axis=1)
    idx = np.arange(grid * grid).reshape(grid, grid)
    a, b, c, d = idx[:-1, :-1], idx[:-1, 1:], idx[1:, :-1], idx[1:, 1:]
    triangles = np.concatenate([np.stack([a, b, d], -1).reshape(-1, 3),
                                np.stack([a, d, c], -1).reshape(-1, 3)])
    bone_length = 14.0 / n_bones
    bones = [{"name": "b0", "head": [-7.0, 0.0], "length": bone_length, "rotation": 1.5}]
    bones += [{"name": f"b{j}", "parent": f"b{j - 1}", "head": [bone_length, 0.0],
               "length": bone_length, "rotation": 1.5} for j in range(1, n_bones)]
    position = np.clip((vertices[:, 0] + 7.0) / bone_length, 0, n_bones - 1e-6)
    first = np.floor(position).astype(int)
    second = np.minimum(first + 1, n_bones - 1)
    t = position - first
    joints = np.stack([first, second, first, first], axis=1)
    weights = np.stack([1 - t, t, np.zeros_like(t), np.zeros_like(t)], axis=1)
    objects = [
        {"name": "rig", "kind": "armature", "bones": bones},
        {"name": "skin", "kind": "mesh", "color": [0.4, 0.6, 0.9], "opacity": 0.9,
         "vertices": vertices.tolist(), "triangles": triangles.tolist(),
         "skin": {"armature": "rig", "joints": joints.tolist(), "weights": weights.tolist()}},
    ]
    tracks = [{"target": "rig/b0/rotation",
               "keys": [{"frame": 1, "value": -10.0}, {"frame": 48, "value": 10.0}]}]
    return Document.from_dict({"format": "inbetween", "version": 1, "objects": objects,
                               "paths": paths, "tracks": tracks}), len(triangles)


def bench_heavy(ctx, repeats: int = 15) -> dict[str, float]:
    doc, n_triangles = heavy_document()
    framebuffer = ctx.framebuffer(color_attachments=[ctx.renderbuffer(SIZE, 4)])
    renderer = Renderer(ctx, doc)
    results = {"triangles": n_triangles}
    for label, overlays in (("paths + skinned mesh", {"paths"}), ("skinned mesh only", set())):
        renderer.render(1, framebuffer, SIZE, overlays)  # uploads happen here, not timed
        ctx.finish()
        times = []
        for i in range(repeats):
            start = time.perf_counter()
            renderer.render(1 + i, framebuffer, SIZE, overlays)
            ctx.finish()
            times.append(time.perf_counter() - start)
        results[label] = statistics.median(times) * 1000.0
    renderer.release()
    framebuffer.release()
    return results


def main() -> None:
    ctx = create_headless_context()
    print(f"GL: {ctx.info['GL_RENDERER']}, {SIZE[0]}x{SIZE[1]}, PNG compress_level 1")
    for name in DEMOS:
        for overlays in ((), ("paths", "ticks")):
            fps, count = bench_demo(ctx, name, overlays)
            label = "+".join(overlays) or "no overlays"
            print(f"inbetween render {name:9s} {label:12s} {count:4d} frames  {fps:6.1f} frames/s")
    heavy = bench_heavy(ctx)
    print(f"renderer frame, 1000 curves + {heavy['triangles']}-triangle skinned mesh "
          f"(32 bones): {heavy['paths + skinned mesh']:.1f} ms median")
    print(f"renderer frame, skinned mesh alone: {heavy['skinned mesh only']:.1f} ms median")
    ctx.release()


if __name__ == "__main__":
    main()
