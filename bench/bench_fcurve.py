"""Speed of the F-curve engine; prints medians and ratios.

(a) one F-curve of 1,000 auto-clamped Bézier keys sampled at 1,000,000 sorted
    frames, against ``scipy.interpolate.CubicHermiteSpline`` on the same keys
    (slopes taken from our recalculated handles) and against the same samples
    through Blender's closed-form cubic solve (two ``np.cbrt`` per sample, the
    path before the certified inverse table), in the same run, interleaved,
    minimum of each, with the load average (the CPU may be shared);
(b) 10,000 tracks x 8 keys evaluated at one frame through ``TrackSet``
    (default keys, and a mix of interpolations, cycles and smoothing modes),
    frame after frame (playback) and at frames in random order (jumps);
    also baking them over 100 frames and packing them;
(u) ``FCurve.update()`` (sort, clamp, merge, handle recalculation) of one
    1,000-key curve, the editor's cost per mouse move while dragging a key, and
    of 10,000 curves of 8 keys one after the other.

Every time is process CPU time (``time.process_time``: numpy runs these on one
thread), and the figure compared with a goal is the minimum of many repeats: on
a machine shared with other jobs, wall-clock medians measure the neighbours.

Run: ``.venv/bin/python bench/bench_fcurve.py`` (scipy comes with the dev extras).
"""

from __future__ import annotations

import itertools
import os
import statistics
import time

import numpy as np

from spline import FCurve, Key, TrackSet
from spline.fcurve_sorted import evaluate_sorted


def _times(fn, repeat):
    """Process CPU times of ``repeat`` calls (not wall time: the machine may be shared)."""
    out = []
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        out.append(time.process_time() - t0)
    return out


def _median_time(fn, repeat):
    return statistics.median(_times(fn, repeat))


def _long_curve(n=1000, interpolation="bezier"):
    rng = np.random.default_rng(1)
    frames = np.cumsum(rng.uniform(0.5, 3.0, n))
    values = np.cumsum(rng.normal(0.0, 1.0, n))
    fc = FCurve([Key(float(f), float(v), interpolation=interpolation)
                 for f, v in zip(frames, values, strict=True)])
    fc.update()
    return fc


def _load() -> str:
    """The machine's load average, printed with the timings (the CPU is shared)."""
    try:
        return f"load average {os.getloadavg()[0]:.1f}"
    except OSError:  # pragma: no cover - not on every platform
        return "load average unknown"


def bench_one_curve(repeat=31):
    fc = _long_curve()
    kx = np.array([k.frame for k in fc.keys])
    samples = np.linspace(kx[0] - 5.0, kx[-1] + 5.0, 1_000_000)
    pack = fc._prepared()
    # warm-up: the first dense evaluation takes Blender's closed form, the second builds
    # the inverse table (kept with the curve until it changes)
    first, second = (_times(lambda: fc.evaluate(samples), 1)[0] for _ in range(2))

    def closed_form():  # the same values through Blender's closed form (np.cbrt per sample)
        return evaluate_sorted(pack, samples, closed_form=True)

    cases = {"ours": lambda: fc.evaluate(samples), "closed form": closed_form}
    try:
        from scipy.interpolate import CubicHermiteSpline
    except ImportError:  # pragma: no cover - scipy is a dev extra
        CubicHermiteSpline = None
    if CubicHermiteSpline is not None:
        h = fc.handles()
        ky = np.array([k.value for k in fc.keys])
        slope = (h[:, 1, 1] - ky) / (h[:, 1, 0] - kx)
        spline = CubicHermiteSpline(kx, ky, slope, extrapolate=True)
        cases["scipy"] = lambda: spline(samples)
    # interleaved, minimum of each: all see the same load on a shared machine
    best = dict.fromkeys(cases, np.inf)
    for _ in range(repeat):
        for name, fn in cases.items():
            best[name] = min(best[name], _times(fn, 1)[0])
    ours = best["ours"]
    line = (f"(a) 1 curve x 1000 auto-clamped keys at 1e6 sorted frames (CPU time, min of "
            f"{repeat}, {_load()}): ours {ours * 1e3:.1f} ms (first call {first * 1e3:.0f} ms, "
            f"second, building the table, {second * 1e3:.0f} ms), Blender's closed form "
            f"{best['closed form'] * 1e3:.1f} ms")
    if "scipy" in best:
        line += (f", scipy CubicHermiteSpline {best['scipy'] * 1e3:.1f} ms; ratio ours/scipy "
                 f"{ours / best['scipy']:.2f} (goal <= 1.0), closed form/scipy "
                 f"{best['closed form'] / best['scipy']:.2f}")
    else:  # pragma: no cover
        line += " (scipy not installed, no comparison)"
    print(line)


def _tracks(n_tracks=10_000, n_keys=8, mixed=False, seed=2):
    """Tracks of 8 keys: default keys (Bézier, auto-clamped) or a mix of everything."""
    rng = np.random.default_rng(seed)
    interps = ["bezier"] * 6 + ["linear", "constant", "sine", "back", "elastic", "bounce"]
    curves = []
    for i in range(n_tracks):
        frames = np.cumsum(rng.uniform(1.0, 12.0, n_keys))
        values = rng.normal(0.0, 3.0, n_keys)
        if not mixed:
            curves.append(FCurve([Key(float(f), float(v))
                                  for f, v in zip(frames, values, strict=True)]))
            continue
        keys = [Key(float(f), float(v), interpolation=interps[(i + j) % len(interps)])
                for j, (f, v) in enumerate(zip(frames, values, strict=True))]
        cycles = {"before": "repeat", "after": "mirror"} if i % 5 == 0 else None
        curves.append(FCurve(keys, extrapolation="linear" if i % 3 == 0 else "constant",
                             cycles=cycles, auto_smoothing="cont_accel" if i % 2 else "none"))
    return curves


def bench_trackset(mixed, repeat=301):
    curves = _tracks(mixed=mixed)
    t_update = _median_time(lambda: [c.update() for c in curves], 3)
    t0 = time.process_time()
    ts = TrackSet(curves)
    t_pack = time.process_time() - t0
    # frames inside (nearly) every track, the costly case: all tracks start before
    # frame 12 and 99 % end after frame 30.  Playback: successive frames 0.18 apart (a few
    # hundred tracks change segment per call); jumps: the same frames in random order (no
    # locality between calls)
    steps = np.linspace(12.0, 30.0, 101)
    kind = ("mixed interpolations, cycles, both smoothing modes" if mixed
            else "default keys: Bezier, auto-clamped")
    for label, frames in (("playback", steps),
                          ("jumps", np.random.default_rng(3).permutation(steps))):
        frames = itertools.cycle(frames.tolist())
        ts.evaluate_at(next(frames))  # warm-up
        times = _times(lambda frames=frames: ts.evaluate_at(next(frames)), repeat)
        at = min(times)
        print(f"(b) {len(curves)} tracks x 8 keys at one frame, {kind}, {label} (CPU time, "
              f"{_load()}): min {at * 1e3:.3f} ms (median {statistics.median(times) * 1e3:.3f}), "
              f"ratio to the 1 ms goal {at / 1e-3:.2f}")
    bake_frames = np.arange(0.0, 100.0)
    bake = _median_time(lambda: ts.bake(bake_frames), 3)
    print(f"    bake x {bake_frames.size} frames: {bake * 1e3:.0f} ms; packing into the TrackSet "
          f"{t_pack * 1e3:.0f} ms")
    print(f"(u) update() of the {len(curves)} curves of 8 keys, one by one: "
          f"{t_update * 1e3:.0f} ms ({t_update / len(curves) * 1e6:.0f} us per curve)")


def bench_update(repeat=31):
    for smoothing in ("none", "cont_accel"):
        fc = _long_curve()
        fc.auto_smoothing = smoothing
        fc.update()
        key = fc.keys[500]

        def drag(key=key, fc=fc):  # what the editor does per mouse move
            key.value += 0.01
            fc.update()

        t = _median_time(drag, repeat)
        goal = f", ratio to the 1 ms goal {t / 1e-3:.2f}" if smoothing == "none" else ""
        print(f"(u) update() of 1 curve x 1000 keys, auto_smoothing={smoothing}: "
              f"{t * 1e3:.2f} ms{goal}")


if __name__ == "__main__":
    bench_one_curve()
    bench_update()
    bench_trackset(mixed=False)
    bench_trackset(mixed=True)
