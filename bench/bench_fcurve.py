"""Speed of the F-curve engine; prints median timings.

(a) one F-curve of 1,000 auto-clamped Bézier keys sampled at 1,000,000 sorted
    frames, against ``scipy.interpolate.CubicHermiteSpline`` on the same keys
    (slopes taken from our recalculated handles) in the same run;
(b) 10,000 tracks x 8 keys evaluated at one frame through ``TrackSet``;
    (default keys, and a mix of interpolations, cycles and smoothing modes);
    also baking them over 100 frames, updating and packing them.

Run: ``.venv/bin/python bench/bench_fcurve.py`` (scipy comes with the dev extras).
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from spline import FCurve, Key, TrackSet


def _median_time(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def bench_one_curve(repeat=7):
    rng = np.random.default_rng(1)
    n = 1000
    frames = np.cumsum(rng.uniform(0.5, 3.0, n))
    values = np.cumsum(rng.normal(0.0, 1.0, n))
    fc = FCurve([Key(float(f), float(v)) for f, v in zip(frames, values, strict=True)])
    fc.update()
    samples = np.linspace(frames[0] - 5.0, frames[-1] + 5.0, 1_000_000)
    ours = _median_time(lambda: fc.evaluate(samples), repeat)

    try:
        from scipy.interpolate import CubicHermiteSpline
    except ImportError:  # pragma: no cover - scipy is a dev extra
        print(f"(a) 1 curve x 1000 keys at 1e6 sorted frames: ours {ours * 1e3:.1f} ms "
              "(scipy not installed, no comparison)")
        return
    h = fc.handles()
    kx = np.array([k.frame for k in fc.keys])
    ky = np.array([k.value for k in fc.keys])
    slope = (h[:, 1, 1] - ky) / (h[:, 1, 0] - kx)
    spline = CubicHermiteSpline(kx, ky, slope, extrapolate=True)
    theirs = _median_time(lambda: spline(samples), repeat)
    print(f"(a) 1 curve x 1000 auto-clamped keys at 1e6 sorted frames: ours {ours * 1e3:.1f} ms, "
          f"scipy CubicHermiteSpline {theirs * 1e3:.1f} ms, ratio ours/scipy {ours / theirs:.2f} "
          "(goal <= 1.0)")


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


def bench_trackset(mixed, repeat=51):
    curves = _tracks(mixed=mixed)
    t0 = time.perf_counter()
    for c in curves:
        c.update()
    t_update = time.perf_counter() - t0
    t0 = time.perf_counter()
    ts = TrackSet(curves)
    t_pack = time.perf_counter() - t0
    # frames inside (nearly) every track, the costly case: all tracks start before
    # frame 12 and 99 % end after frame 30
    frames = iter(np.linspace(12.0, 30.0, repeat * 2))
    ts.evaluate_at(next(frames))  # warm-up
    at = _median_time(lambda: ts.evaluate_at(next(frames)), repeat)
    kind = ("mixed interpolations, cycles, both smoothing modes" if mixed
            else "default keys: Bezier, auto-clamped")
    print(f"(b) {len(curves)} tracks x 8 keys at one frame, {kind}: {at * 1e3:.3f} ms "
          "(goal <= 1 ms)")
    bake_frames = np.arange(0.0, 100.0)
    bake = _median_time(lambda: ts.bake(bake_frames), 3)
    print(f"    bake x {bake_frames.size} frames: {bake * 1e3:.0f} ms; update() of every curve "
          f"{t_update * 1e3:.0f} ms; packing into the TrackSet {t_pack * 1e3:.0f} ms")


if __name__ == "__main__":
    bench_one_curve()
    bench_trackset(mixed=False)
    bench_trackset(mixed=True)
