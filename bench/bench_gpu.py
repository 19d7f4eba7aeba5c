"""Frames per second on whatever OpenGL the machine has: made to be run on a real GPU.

Two scenes at 1920x1080, each drawn by the renderer every ``inbetween render``
and the editor's viewport use (evaluation, skinning upload, draw, ``finish``):

* a skinned mesh of about 1,000,000 vertices (a 1000 x 1000 grid, ~2M
  triangles) bound to a 32-bone chain whose root is animated;
* 10,000 objects (circles, rectangles and polygons), each with its own
  location and rotation keys, so every frame re-evaluates 20,000 tracks.

Prints the GL renderer's name, then the median frame time and frames/s of
each scene, plus the part spent outside the draw (pose evaluation). On Mesa's
llvmpipe pass ``--scale 0.1`` (10x fewer vertices and objects) to check that the
script runs; the figures that matter come from a GPU.

Run: ``.venv/bin/python bench/bench_gpu.py [--scale 1.0] [--frames 30]``.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from bench_render import heavy_document  # noqa: E402

from app.document import Document  # noqa: E402
from app.gl.context import create_headless_context  # noqa: E402
from app.render.renderer import Renderer  # noqa: E402
from app.scene import SceneEvaluator  # noqa: E402

SIZE = (1920, 1080)


def many_objects(count: int) -> Document:
    """``count`` shapes on a grid, each keyed on location.x and rotation over 48 frames."""
    rng = np.random.default_rng(7)
    side = math.ceil(math.sqrt(count))
    cell = 16.0 / side
    kinds = ("circle", "rectangle", "polygon")
    objects, tracks = [], []
    for i in range(count):
        x, y = -8.0 + cell * (i % side + 0.5), -4.5 + cell * (i // side + 0.5)
        kind = kinds[i % 3]
        obj = {"name": f"o{i}", "kind": kind, "location.y": y, "z": float(i % 7),
               "color": rng.uniform(0.2, 1.0, 3).round(3).tolist()}
        if kind == "circle":
            obj["radius"] = cell * 0.35
        elif kind == "rectangle":
            obj["width"], obj["height"] = cell * 0.6, cell * 0.4
        else:
            r = cell * 0.4
            obj["points"] = [[r * math.cos(a), r * math.sin(a)]
                             for a in np.linspace(0, 2 * math.pi, 6, endpoint=False)]
        objects.append(obj)
        tracks.append({"target": f"o{i}/location.x", "keys": [
            {"frame": 1, "value": x}, {"frame": 48, "value": x + cell * 0.5}]})
        tracks.append({"target": f"o{i}/rotation", "keys": [
            {"frame": 1, "value": 0.0}, {"frame": 48, "value": 90.0 + i % 90}]})
    return Document.from_dict({"format": "inbetween", "version": 1, "objects": objects,
                               "tracks": tracks})


def time_frames(ctx, doc: Document, frames: int) -> tuple[float, float]:
    """(median ms per rendered frame, median ms of the pose evaluation alone)."""
    target = ctx.framebuffer(color_attachments=[ctx.renderbuffer(SIZE, 4)])
    renderer = Renderer(ctx, doc)
    renderer.render(1.0, target, SIZE, set())  # uploads and shader compiles are not timed
    ctx.finish()
    draw, pose = [], []
    evaluator = SceneEvaluator(doc)
    for i in range(frames):
        frame = 1.0 + 47.0 * i / max(1, frames - 1)
        start = time.perf_counter()
        renderer.render(frame, target, SIZE, set())
        ctx.finish()
        draw.append(time.perf_counter() - start)
        start = time.perf_counter()
        evaluator.evaluate(frame)
        pose.append(time.perf_counter() - start)
    renderer.release()
    target.release()
    return statistics.median(draw) * 1e3, statistics.median(pose) * 1e3


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scale", type=float, default=1.0,
                        help="fraction of the full scenes (0.1 on a software renderer)")
    parser.add_argument("--frames", type=int, default=30)
    args = parser.parse_args()

    ctx = create_headless_context()
    print(f"GL: {ctx.info['GL_RENDERER']} ({ctx.info['GL_VERSION']}), "
          f"{SIZE[0]}x{SIZE[1]}, scale {args.scale:g}")
    grid = max(2, round(1000 * math.sqrt(args.scale)))
    mesh_doc, triangles = heavy_document(n_curves=0, grid=grid)
    ms, pose_ms = time_frames(ctx, mesh_doc, args.frames)
    print(f"skinned mesh, {grid * grid:,} vertices / {triangles:,} triangles, 32 bones: "
          f"{ms:7.2f} ms/frame = {1e3 / ms:7.1f} frames/s  (pose {pose_ms:.2f} ms)")
    count = max(1, round(10_000 * args.scale))
    ms, pose_ms = time_frames(ctx, many_objects(count), args.frames)
    print(f"{count:,} objects, {2 * count:,} tracks: "
          f"{ms:7.2f} ms/frame = {1e3 / ms:7.1f} frames/s  (pose {pose_ms:.2f} ms)")
    ctx.release()
    return 0


if __name__ == "__main__":
    sys.exit(main())
