"""Lottie, dotLottie and Spine export time per bundled demo (the target: at most 0.5 s each).

Two figures per demo and format:

* ``export s`` / ``cpu s``: the export call in-process on a loaded document
  (best of ``--repeat``; wall-clock and process CPU time: on a shared machine
  the CPU time is the steadier one);
* ``command s``: ``inbetween export FILE --lottie|--spine OUT`` as a user runs
  it (a fresh process: interpreter start, imports, loading, export, writing),
  best of ``--repeat``, with a bytecode cache as an installed package has one
  (a private ``PYTHONPYCACHEPREFIX``, filled by one warm-up run, so that a
  ``PYTHONDONTWRITEBYTECODE`` environment does not make every run compile
  every module).

Run: ``.venv/bin/python bench/bench_export_2d.py [--repeat 5]``.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from app.document import load  # noqa: E402
from app.interchange.lottie import export_lottie  # noqa: E402
from app.interchange.spine import export_spine  # noqa: E402

DEMOS = ("ball", "lamp", "pendulum", "tail")
BUDGET_S = 0.5
FORMATS = (("lottie", ".json"), ("dotlottie", ".lottie"), ("spine", ".json"))


def _in_process(kind: str, doc, out: Path, repeat: int) -> tuple[float, float]:
    export = export_spine if kind == "spine" else export_lottie
    wall = cpu = float("inf")
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        export(doc, out, base_dir=ROOT / "assets")
        wall = min(wall, time.perf_counter() - t0)
        cpu = min(cpu, time.process_time() - c0)
    return wall, cpu


def _command(kind: str, source: Path, out: Path, env: dict, repeat: int) -> tuple[float, float]:
    """Best wall-clock and CPU seconds (user + system of the child) of the command."""
    flag = "--spine" if kind == "spine" else "--lottie"
    argv = [str(ROOT / ".venv" / "bin" / "inbetween"), "export", str(source), flag, str(out)]
    wall = cpu = float("inf")
    for _ in range(repeat):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run(argv, env=env, check=True, stdout=subprocess.DEVNULL,
                       stderr=subprocess.DEVNULL)
        wall = min(wall, time.perf_counter() - t0)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = min(cpu, after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
    return wall, cpu


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    over = 0
    with tempfile.TemporaryDirectory() as tmp:
        env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        env["PYTHONPYCACHEPREFIX"] = str(Path(tmp) / "pycache")
        warm = Path(tmp) / "warm.json"
        _command("lottie", ROOT / "assets" / "ball.json", warm, env, 1)
        _command("spine", ROOT / "assets" / "ball.json", warm, env, 1)
        print(f"{'demo':10} {'format':10} {'export s':>9} {'cpu s':>7} {'command s':>10} "
              f"{'cpu s':>7}")
        for name in DEMOS:
            source = ROOT / "assets" / f"{name}.json"
            doc = load(source)
            for kind, suffix in FORMATS:
                out = Path(tmp) / f"{name}.{kind}{suffix}"
                wall, cpu = _in_process(kind, doc, out, args.repeat)
                command, command_cpu = _command(kind, source, out, env, args.repeat)
                flag = "  over budget" if command > BUDGET_S else ""
                over += command > BUDGET_S
                print(f"{name:10} {kind:10} {wall:9.3f} {cpu:7.3f} {command:10.3f} "
                      f"{command_cpu:7.3f}{flag}")
    print(f"budget {BUDGET_S} s per demo and format (command, wall clock): {over} over; "
          "on a shared machine the CPU columns are the steadier figures")
    return 0


if __name__ == "__main__":
    sys.exit(main())
