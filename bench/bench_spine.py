"""Spine export speed: each demo exported as ``inbetween export FILE --spine OUT.json`` would.

Prints, per demo, the load time, the export time (wall-clock and CPU: on a
shared machine the CPU time is the steadier figure; best of ``--repeat``), and
what was written: bones, slots, timelines (exact / resampled) and keys. The
target is an export of at most 0.5 s per demo.

Run: ``.venv/bin/python bench/bench_spine.py [--repeat 3]``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from app.document import load  # noqa: E402
from app.interchange.spine import export_spine  # noqa: E402

DEMOS = ("ball", "lamp", "pendulum")
TARGET_S = 0.5


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="exports per demo (best kept)")
    args = parser.parse_args(argv)
    print(f"{'demo':>9} {'load s':>7} {'export s':>9} {'CPU s':>6} {'bones':>6} {'slots':>6} "
          f"{'timelines':>10} {'exact':>6} {'keys':>6}")
    slow = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in DEMOS:
            path = ROOT / "assets" / f"{name}.json"
            begin = time.perf_counter()
            doc = load(path)
            loaded = time.perf_counter() - begin
            best = best_cpu = float("inf")
            for _ in range(max(1, args.repeat)):
                wall, cpu = time.perf_counter(), time.process_time()
                result = export_spine(doc, Path(tmp) / f"{name}.json", base_dir=path.parent)
                best = min(best, time.perf_counter() - wall)
                best_cpu = min(best_cpu, time.process_time() - cpu)
            print(f"{name:>9} {loaded:7.3f} {best:9.3f} {best_cpu:6.3f} {result.bones:6d} "
                  f"{result.slots:6d} {result.timelines:10d} {result.exact_timelines:6d} "
                  f"{result.keys:6d}")
            if best_cpu > TARGET_S:
                slow.append(name)
    if slow:
        print(f"over {TARGET_S} s of CPU: {', '.join(slow)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
