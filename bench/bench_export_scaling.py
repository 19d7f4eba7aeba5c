"""How glTF export time grows with the document; prints the time per object.

Cases (each generated in a temporary folder and exported as ``inbetween export
FILE --gltf OUT.glb`` would, in-process):

* ``objects``: N circles, each with one two-key track on ``location.x`` that
  has to be resampled (a sine ease; a different end value per object, so no
  two channels are alike). The time per object should stay about flat from 1k
  to 10k objects: a column that grows with N is a superlinear pass.
* ``elastic``: the pendulum demo with every key eased ``elastic`` (ease out),
  the case with the most bisections: cycles, auto stretch and an easing that
  wiggles between grid points.

Both rows report load (parse, check, build curves) and export separately, as
wall-clock and CPU seconds (on a shared machine the CPU time is the steadier
figure), and the channels and keys written.

Run: ``.venv/bin/python bench/bench_export_scaling.py [--max 10000] [--case objects ...]``.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.document import load  # noqa: E402
from app.interchange.gltf_export import export_gltf  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def objects(n: int) -> dict:
    return {
        "format": "inbetween", "version": 1, "fps": 24, "frame_start": 1, "frame_end": 48,
        "objects": [{"name": f"o{i}", "kind": "circle", "radius": 0.1} for i in range(n)],
        "tracks": [{"target": f"o{i}/location.x",
                    "keys": [{"frame": 1, "value": 0.0, "interpolation": "sine"},
                             {"frame": 48, "value": 1.0 + i / n}]} for i in range(n)],
    }


def elastic(_: int) -> dict:
    doc = json.loads((ROOT / "assets" / "pendulum.json").read_text())
    for track in doc["tracks"]:
        for key in track["keys"]:
            key["interpolation"], key["easing"] = "elastic", "ease_out"
    return doc


def measure(doc: dict, folder: Path) -> tuple[float, float, float, int, int]:
    """(load s, export s, export CPU s, channels, keys) of one document."""
    path = folder / "doc.json"
    path.write_text(json.dumps(doc))
    start = time.perf_counter()
    loaded = load(path)
    loaded_at, cpu = time.perf_counter(), time.process_time()
    result = export_gltf(loaded, folder / "out.glb", base_dir=folder)
    done, cpu = time.perf_counter(), time.process_time() - cpu
    keys = sum(c.keys for c in result.channels)
    return loaded_at - start, done - loaded_at, cpu, len(result.channels), keys


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max", type=int, default=10_000, help="largest object count")
    parser.add_argument("--case", action="append", choices=("objects", "elastic"))
    args = parser.parse_args(argv)
    cases = args.case or ["objects", "elastic"]
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        if "objects" in cases:
            print(f"{'objects':>8} {'load s':>8} {'export s':>9} {'CPU s':>7} "
                  f"{'ms/object':>10} {'CPU ms/obj':>11} {'channels':>9} {'keys':>7}")
            n = 1000
            while n <= args.max:
                load_s, export_s, cpu, channels, keys = measure(objects(n), folder)
                print(f"{n:>8,} {load_s:>8.2f} {export_s:>9.2f} {cpu:>7.2f} "
                      f"{1e3 * export_s / n:>10.3f} {1e3 * cpu / n:>11.3f} {channels:>9,} "
                      f"{keys:>7,}", flush=True)
                n *= 10
        if "elastic" in cases:
            load_s, export_s, cpu, channels, keys = measure(elastic(0), folder)
            print(f"elastic pendulum: load {load_s:.2f} s, export {export_s:.2f} s "
                  f"({cpu:.2f} s CPU), {channels} channels, {keys:,} keys")
    return 0


if __name__ == "__main__":
    sys.exit(main())
