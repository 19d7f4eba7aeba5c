"""Lottie export time per bundled demo (the target: at most 0.5 s each).

Each demo is loaded once, then exported as ``inbetween export FILE --lottie
OUT.json`` would, in-process, into a temporary folder: the best of
``--repeat`` runs (wall-clock and CPU seconds; on a shared machine the CPU
time is the steadier figure), with the layers, keys and properties written
exactly or resampled. The first run of the process also pays the imports,
and is shown apart.

Run: ``.venv/bin/python bench/bench_lottie.py [--repeat 5]``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.document import load  # noqa: E402
from app.interchange.lottie import export_lottie  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DEMOS = ("ball", "lamp", "pendulum")
BUDGET_S = 0.5


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    over = 0
    with tempfile.TemporaryDirectory() as tmp:
        print(f"{'demo':10} {'first s':>8} {'best s':>8} {'cpu s':>8} {'layers':>7} "
              f"{'keys':>6} {'exact':>6} {'resampled':>9}  warnings")
        for name in DEMOS:
            source = ROOT / "assets" / f"{name}.json"
            doc = load(source)
            out = Path(tmp) / f"{name}.lottie.json"
            times, cpus = [], []
            for _ in range(max(1, args.repeat)):
                wall, cpu = time.perf_counter(), time.process_time()
                result = export_lottie(doc, out, base_dir=source.parent)
                times.append(time.perf_counter() - wall)
                cpus.append(time.process_time() - cpu)
            best = min(times)
            over += best > BUDGET_S
            print(f"{name:10} {times[0]:8.3f} {best:8.3f} {min(cpus):8.3f} {result.layers:7d} "
                  f"{result.keys:6d} {result.exact:6d} {result.resampled:9d}  "
                  f"{len(result.warnings)}")
    print(f"budget {BUDGET_S} s per demo: {'met' if not over else f'{over} over'}")
    return 1 if over else 0


if __name__ == "__main__":
    raise SystemExit(main())
