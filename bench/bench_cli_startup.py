"""Start-up time of ``inbetween sample`` on a small document (goal: median <= 0.3 s).

Runs the installed console script as a user would (a fresh interpreter each
time) on the starter document, sampling every frame of its range, and prints
the median and spread of the wall time over the runs.

    python bench/bench_cli_startup.py [--runs N]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

GOAL_S = 0.3


def _script() -> list[str]:
    exe = Path(sys.executable).with_name("inbetween")
    if exe.exists():
        return [str(exe)]
    return [sys.executable, "-m", "app.cli"]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10)
    args = parser.parse_args()

    from app.document import new_document, save

    with tempfile.TemporaryDirectory() as tmp:
        doc_path = Path(tmp) / "small.json"
        save(new_document(), doc_path)
        command = [*_script(), "sample", str(doc_path), "--frames", "1:48"]
        subprocess.run(command, check=True, capture_output=True)  # warm the disk cache
        times = []
        for _ in range(args.runs):
            start = time.perf_counter()
            subprocess.run(command, check=True, capture_output=True)
            times.append(time.perf_counter() - start)

    median = statistics.median(times)
    verdict = "meets" if median <= GOAL_S else "MISSES"
    print(f"inbetween sample start-up: median {median * 1000:.0f} ms over {args.runs} runs "
          f"(min {min(times) * 1000:.0f} ms, max {max(times) * 1000:.0f} ms); "
          f"{verdict} the goal of {GOAL_S * 1000:.0f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
