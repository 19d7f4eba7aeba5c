"""How document costs grow with size: load, validate, sample and pose per unit.

Each case generates a document of N units in a temporary folder and times
``load`` (parse, check, build the f-curves), ``validate_file`` (what
``inbetween validate`` does), ``inbetween sample`` (all of the document's
tracks at one frame) and a pose (``SceneEvaluator`` + ``inbetween pose``'s
report). The time per unit should stay about flat as N grows by 10×: a
column that grows with N is a superlinear pass. Times are this process's CPU
time unless ``--wall`` is given.

Cases (units): ``chain`` (objects, each the parent of the next), ``tracks``
(tracks, eight per object), ``keys`` (keys of one track), ``polygon``
(points of one polygon; ``polygon_worst``: a star, whose self-crossing check
tests about n²/4 pairs of edges), ``path`` (control points of a bezier path an object
follows), ``mesh`` (vertices of a skinned mesh).

Sizes double (``--factor 2``, the default) over each case's range: keys and
tracks 10 to 100k, objects (``chain``) 10 to 10k, mesh triangles 1k to 1M,
the others 1k to ``--max``. Each row ends with ``growth``: the time per unit
over that of the row before (the largest column). About 1.0 is linear; a
value that keeps rising with N (well above 1.0 for a doubling) marks a
superlinear pass. The ``mesh`` case also times the renderer's frame
(``render``, GPU finished) at 1280x720.

Run: ``.venv/bin/python bench/bench_scaling.py [--max 100000] [--factor 2] [--case chain ...]``.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.commands.pose import pose_report  # noqa: E402
from app.document import load, validate_file  # noqa: E402
from app.scene import SceneEvaluator  # noqa: E402
from app.validation import MAX_POLYGON_POINTS  # noqa: E402


def _doc(**parts) -> dict:
    return {"format": "inbetween", "version": 1, "objects": [], "paths": [], "tracks": [],
            **parts}


def chain(n: int) -> dict:
    objects = [{"name": f"o{i}", "parent": f"o{i - 1}" if i else None,
                "location.x": 0.001} for i in range(n)]
    return _doc(objects=objects)


_PROPS = ("location.x", "location.y", "rotation", "scale.x", "scale.y", "opacity",
          "squash", "path_offset")


def tracks(n: int) -> dict:
    objects = [{"name": f"o{i}", "kind": "circle"} for i in range(math.ceil(n / len(_PROPS)))]
    keys = [{"frame": 1, "value": 0.5}, {"frame": 24, "value": 1.0}]
    return _doc(objects=objects, tracks=[
        {"target": f"o{i // len(_PROPS)}/{_PROPS[i % len(_PROPS)]}", "keys": keys}
        for i in range(n)])


def keys(n: int) -> dict:
    return _doc(objects=[{"name": "o"}], tracks=[{"target": "o/location.x", "keys": [
        {"frame": i, "value": math.sin(i * 0.1)} for i in range(n)]}])


def _circle(n: int, radius: float = 5.0) -> list[list[float]]:
    return [[radius * math.cos(2 * math.pi * i / n), radius * math.sin(2 * math.pi * i / n)]
            for i in range(n)]


def polygon(n: int) -> dict:
    return _doc(objects=[{"name": "p", "kind": "polygon", "points": _circle(n)}])


def polygon_worst(n: int) -> dict:
    """A simple polygon whose edges' boxes overlap along both axes, the self-crossing
    check's worst case (about n²/4 candidate pairs): a star of n/2 thin spikes."""
    points = [[(10.0 if i % 2 else 0.01) * math.cos(math.pi * i / (n // 2)),
               (10.0 if i % 2 else 0.01) * math.sin(math.pi * i / (n // 2))]
              for i in range(2 * (n // 2))]
    return _doc(objects=[{"name": "p", "kind": "polygon", "points": points}])


def path(n: int) -> dict:
    n = 3 * ((n - 1) // 3) + 1
    points = [[i * 0.01, math.sin(i * 0.3)] for i in range(n)]
    return _doc(objects=[{"name": "rider", "follow_path": {"path": "p", "orient": True}}],
                paths=[{"name": "p", "kind": "bezier", "points": points}],
                tracks=[{"target": "rider/path_offset",
                         "keys": [{"frame": 1, "value": 0}, {"frame": 48, "value": 1}]}])


def mesh(n: int) -> dict:
    vertices = _circle(n, 1.0)
    triangles = [[0, i, i + 1] for i in range(1, n - 1)]
    bones = [{"name": "a", "length": 1}, {"name": "b", "parent": "a", "head": [1, 0]}]
    skin = {"armature": "rig", "joints": [[0, 1, 0, 0]] * n,
            "weights": [[0.5, 0.5, 0, 0]] * n}
    return _doc(objects=[{"name": "rig", "kind": "armature", "bones": bones},
                         {"name": "m", "kind": "mesh", "vertices": vertices,
                          "triangles": triangles, "skin": skin}],
                tracks=[{"target": "rig/b/rotation",
                         "keys": [{"frame": 1, "value": 0}, {"frame": 48, "value": 90}]}])


CASES = {"chain": chain, "tracks": tracks, "keys": keys, "polygon": polygon,
         "polygon_worst": polygon_worst, "path": path, "mesh": mesh}
#: Cases whose documents refuse larger sizes (a polygon has at most this many points).
CAPS = {"polygon": MAX_POLYGON_POINTS, "polygon_worst": MAX_POLYGON_POINTS}
#: (smallest, largest) N of each case; cases not named run from 1,000 to --max.
RANGES = {"keys": (10, 100_000), "tracks": (10, 100_000), "chain": (10, 10_000),
          "mesh": (1_000, 1_000_000)}


#: The clock: CPU time of this process by default (steady on a shared machine),
#: wall-clock time with --wall.
_clock = time.process_time


def _time(fn) -> float:
    t0 = _clock()
    fn()
    return _clock() - t0


def _sample(file: Path) -> None:
    from app.cli import main

    with contextlib.redirect_stdout(io.StringIO()):
        status = main(["sample", str(file), "--at", "12.5"])
    assert status == 0, status


def _pose(file: Path) -> None:
    pose_report(SceneEvaluator(load(file)), 12.5, vertices=True)


def measure(case: str, n: int, folder: Path) -> dict[str, float]:
    file = folder / f"{case}-{n}.json"
    file.write_text(json.dumps(CASES[case](n)), encoding="utf-8")
    out = {"load": _time(lambda: load(file))}
    errors = []
    out["validate"] = _time(lambda: errors.extend(validate_file(file)))
    assert not errors, errors[0]
    out["sample"] = _time(lambda: _sample(file))
    out["pose"] = _time(lambda: _pose(file))
    if case == "mesh":
        out["render"] = _render_frame(file)
    return out


_gl = {}


def _render_frame(file: Path) -> float:
    """The renderer's frame time for the document (uploads excluded), by the wall clock."""
    from app.render.renderer import Renderer

    if "ctx" not in _gl:
        from app.gl.context import create_headless_context

        _gl["ctx"] = create_headless_context()
    ctx = _gl["ctx"]
    size = (1280, 720)
    target = ctx.framebuffer(color_attachments=[ctx.renderbuffer(size, 4)])
    renderer = Renderer(ctx, load(file))
    renderer.render(1.0, target, size, set())
    ctx.finish()
    t0 = time.perf_counter()
    renderer.render(12.5, target, size, set())
    ctx.finish()
    elapsed = time.perf_counter() - t0
    renderer.release()
    target.release()
    return elapsed


def sizes_for(case: str, largest: int, factor: float) -> list[int]:
    """N for ``case``: from its smallest size, times ``factor`` each row, up to its largest."""
    low, high = RANGES.get(case, (1_000, largest))
    high = min(high, largest, CAPS.get(case, high))
    out, n = [], float(low)
    while round(n) <= high:
        out.append(round(n))
        n *= factor
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max", type=int, default=None,
                        help="largest N of any case (default: each case's range; others 100000)")
    parser.add_argument("--factor", type=float, default=2.0,
                        help="growth of N from row to row (default 2: doubling)")
    parser.add_argument("--case", action="append", choices=sorted(CASES),
                        help="cases to run (default all)")
    parser.add_argument("--wall", action="store_true",
                        help="time by the wall clock instead of this process's CPU time")
    args = parser.parse_args()
    global _clock
    if args.wall:
        _clock = time.perf_counter
    if args.factor <= 1.0:
        parser.error("--factor must be above 1")
    with tempfile.TemporaryDirectory() as tmp:
        for case in args.case or list(CASES):
            clock = "wall" if args.wall else "CPU"
            print(f"{case}: {clock} microseconds per unit (total seconds)")
            previous = None
            for n in sizes_for(case, args.max or (10**9 if case in RANGES else 100_000),
                               args.factor):
                times = measure(case, n, Path(tmp))
                cells = "  ".join(f"{k} {v / n * 1e6:8.2f} ({v:6.2f})" for k, v in times.items())
                per_unit = max(times.values()) / n
                growth = f"  growth {per_unit / previous:5.2f}" if previous else ""
                previous = per_unit
                print(f"  N={n:>9,}  {cells}{growth}", flush=True)


if __name__ == "__main__":
    main()
