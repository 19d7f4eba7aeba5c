"""Speed of the clean-up tools on one 10,000-key track; prints medians against the goal.

Goal (issue 11): Smooth and Decimate of a 10,000-key track in at most 50 ms each.
Each figure is the whole call as the editor or the CLI makes it: copying the curve,
the tool's work, and the ``update()`` (handle recalculation) of the result.  That
floor, copy + update alone, is printed too, with the load average.  On a shared
machine the wall-clock median swings with the load, so the process's CPU time
(best of the runs) is printed beside it: that is what the call costs on a quiet
machine, and what the goal is judged on.

Run: ``.venv/bin/python bench/bench_cleanup.py``
"""

from __future__ import annotations

import os
import statistics
import time

import numpy as np

from spline import FCurve, Key
from spline.curve_edit import copy_curve
from spline.decimate import decimate
from spline.smooth import smooth_butterworth, smooth_gaussian

GOAL_MS = 50.0


def _track(n=10_000):
    """Motion-capture-like data: a slow wave plus a random walk, a key on every frame."""
    rng = np.random.default_rng(1)
    frames = np.arange(1, n + 1, dtype=np.float64)
    values = np.sin(frames * 0.05) * 3 + np.cumsum(rng.normal(size=n)) * 0.05
    fc = FCurve([Key(float(f), float(v)) for f, v in zip(frames, values, strict=True)])
    fc.update()
    return fc


def _timings_ms(fn, repeat=9):
    """(wall-clock median, CPU time best) of ``repeat`` calls, in milliseconds."""
    wall, cpu = [], []
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return statistics.median(wall) * 1000.0, min(cpu) * 1000.0


def _floor(fc):
    out = copy_curve(fc)
    out.update()
    return out


def main() -> None:
    fc = _track()
    try:
        load = f"load average {os.getloadavg()[0]:.1f}"
    except OSError:  # pragma: no cover
        load = "load average unknown"
    print(f"one track of {len(fc.keys):,} keys ({load})")
    cases = [
        ("copy + update() alone (the floor)", lambda: _floor(fc), None),
        ("Smooth, Gaussian (defaults)", lambda: smooth_gaussian(fc), GOAL_MS),
        ("Smooth, Butterworth (defaults, 24 fps)", lambda: smooth_butterworth(fc, fps=24),
         GOAL_MS),
        ("Decimate, ratio 1/3", lambda: decimate(fc, ratio=1 / 3), GOAL_MS),
        ("Decimate, error 0.05", lambda: decimate(fc, error=0.05), GOAL_MS),
        ("Decimate, ratio 1/3, exact heap order", lambda: decimate(fc, ratio=1 / 3, exact=True),
         None),
    ]
    for label, fn, goal in cases:
        median, cpu = _timings_ms(fn)
        verdict = "" if goal is None else (
            f"  goal <= {goal:.0f} ms CPU: {'met' if cpu <= goal else 'NOT met'}")
        print(f"  {label:<42} {cpu:6.1f} ms CPU, {median:6.1f} ms wall median{verdict}")
    kept = len(decimate(fc, error=0.05).keys)
    print(f"  (error 0.05 keeps {kept:,} of {len(fc.keys):,} keys)")


if __name__ == "__main__":
    main()
