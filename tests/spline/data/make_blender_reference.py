"""Build F-curves in Blender and record what it computes, as reference data for our engine.

Run with Blender as a Python module, in a separate virtual environment (never
the project's; bpy is not a test dependency)::

    python3.11 -m venv /tmp/bpyenv && /tmp/bpyenv/bin/pip install bpy==5.0.1
    /tmp/bpyenv/bin/python tests/spline/data/make_blender_reference.py

For every case the script builds one F-curve from a track dict in our JSON
format, calls ``fcurve.update()``, reads back the keys (sorted, merged, with
recalculated handles) and samples ``fcurve.evaluate`` at chosen frames.  It
writes ``blender_<group>.json`` next to itself; ``test_blender_reference.py``
replays the same inputs through our engine and compares.

Every input number is rounded to float32 first, because Blender stores
float32: both engines then start from the same values.  Numbers are written
as their shortest float32 decimal; round them to float32 when reading.

Blender API traps handled here: actions are layered (the F-curve lives in
``action.layers[0].strips[0].channelbag(slot).fcurves``); ``fcurve.update()``
re-allocates the key array, so keyframes are re-read after it;
``keyframe_points.add`` leaves back / amplitude / period at 0, so they are
always set; curves made this way start as CONT_ACCEL, so the smoothing is
always set explicitly.
"""

from __future__ import annotations

import json
import math
import random
import struct
from pathlib import Path

import bpy
import numpy as np  # comes with bpy

OUT_DIR = Path(__file__).resolve().parent

INTERPOLATIONS = ["constant", "linear", "bezier", "sine", "quad", "cubic", "quart", "quint",
                  "expo", "circ", "back", "bounce", "elastic"]
EASINGS = ["auto", "ease_in", "ease_out", "ease_in_out"]
HANDLE_TYPES = ["free", "aligned", "vector", "auto", "auto_clamped"]
CYCLE_MODES = ["none", "repeat", "repeat_offset", "mirror"]


def f32(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", float(x)))[0]


def compact(obj):
    """Floats (all float32 values here) written as their shortest float32 decimal.

    Readers round them back to float32 to get the exact values; the files
    stay about half as large as with 17-digit doubles.
    """
    if isinstance(obj, float):
        return float(str(np.float32(obj)))
    if isinstance(obj, list):
        return [compact(v) for v in obj]
    if isinstance(obj, dict):
        return {k: compact(v) for k, v in obj.items()}
    return obj


# --------------------------------------------------------------------------
# case construction (our track-JSON format plus the runtime selection flag)
# --------------------------------------------------------------------------


def key(frame, value, ipo="bezier", easing="auto", hl_type="auto_clamped", hr_type="auto_clamped",
        hl=None, hr=None, back=1.70158, amplitude=0.8, period=4.1, select_left=False):
    if hl is None:
        hl = (frame - 1.25, value + 0.375)
    if hr is None:
        hr = (frame + 1.75, value - 0.625)
    return {"frame": f32(frame), "value": f32(value), "interpolation": ipo, "easing": easing,
            "handle_left_type": hl_type, "handle_right_type": hr_type,
            "handle_left": [f32(hl[0]), f32(hl[1])], "handle_right": [f32(hr[0]), f32(hr[1])],
            "back": f32(back), "amplitude": f32(amplitude), "period": f32(period),
            "select_left_handle": bool(select_left)}


def track(keys, extrapolation="constant", cycles=None, smoothing="none"):
    return {"keys": keys, "extrapolation": extrapolation, "cycles": cycles,
            "auto_smoothing": smoothing}


def frames_for(tr, rng, extra=()):
    xs = sorted(k["frame"] for k in tr["keys"])
    x0, x1 = xs[0], xs[-1]
    fr = set()
    for x in xs:
        for d in (0.0, 5e-5, -5e-5, 3e-4, -3e-4, 0.01, -0.01):
            fr.add(f32(x + d))
    for a, b in zip(xs, xs[1:], strict=False):
        for u in (0.1, 0.25, 0.5, 0.75, 0.9):
            fr.add(f32(a + (b - a) * u))
        for _ in range(3):
            fr.add(f32(rng.uniform(a, b)))
    span = max(x1 - x0, 1.0)
    for d in (0.5, 3.25, 11.75):
        fr.add(f32(x0 - d))
        fr.add(f32(x1 + d))
    if tr.get("cycles"):
        p = x1 - x0
        for k in range(1, 4):
            for base in (x0 - k * p, x1 + k * p):
                for d in (0.0, 0.25 * p, -0.25 * p, 0.5 * p, 1e-3):
                    fr.add(f32(base + d))
        for _ in range(12):
            fr.add(f32(rng.uniform(x0 - 3.5 * span, x1 + 3.5 * span)))
    for e in extra:
        fr.add(f32(e))
    return sorted(fr)


# --------------------------------------------------------------------------
# Blender side
# --------------------------------------------------------------------------

_state = {"n": 0}


def _new_fcurve():
    act = bpy.data.actions.new("ref")
    slot = act.slots.new(id_type="OBJECT", name="obj")
    layer = act.layers.new("layer")
    strip = layer.strips.new(type="KEYFRAME")
    bag = strip.channelbag(slot, ensure=True)
    _state["n"] += 1
    return bag.fcurves.new(f'["c{_state["n"]}"]', index=0)


def run_blender(tr, frames):
    fc = _new_fcurve()
    fc.auto_smoothing = tr["auto_smoothing"].upper()
    fc.extrapolation = tr["extrapolation"].upper()
    if tr["cycles"]:
        mod = fc.modifiers.new("CYCLES")
        mod.mode_before = tr["cycles"]["before"].upper()
        mod.mode_after = tr["cycles"]["after"].upper()
        mod.cycles_before = 0
        mod.cycles_after = 0
    keys = tr["keys"]
    fc.keyframe_points.add(len(keys))
    for kp, k in zip(fc.keyframe_points, keys, strict=True):
        kp.co = (k["frame"], k["value"])
        kp.interpolation = k["interpolation"].upper()
        kp.easing = k["easing"].upper()
        kp.handle_left_type = k["handle_left_type"].upper()
        kp.handle_right_type = k["handle_right_type"].upper()
        kp.handle_left = k["handle_left"]
        kp.handle_right = k["handle_right"]
        kp.back = k["back"]
        kp.amplitude = k["amplitude"]
        kp.period = k["period"]
        kp.select_control_point = True
        kp.select_right_handle = True
        kp.select_left_handle = k["select_left_handle"]
    fc.update()
    after = []
    for kp in fc.keyframe_points:  # re-read: update() re-allocated the keys
        after.append({"frame": kp.co[0], "value": kp.co[1],
                      "handle_left": [kp.handle_left[0], kp.handle_left[1]],
                      "handle_right": [kp.handle_right[0], kp.handle_right[1]],
                      "handle_left_type": kp.handle_left_type.lower(),
                      "handle_right_type": kp.handle_right_type.lower()})
    values = [fc.evaluate(f) for f in frames]
    return after, values


# --------------------------------------------------------------------------
# case groups
# --------------------------------------------------------------------------


def rand_value(rng, scale=4.0):
    return f32(rng.uniform(-scale, scale))


def group_easing(rng):
    cases = []
    for ipo in INTERPOLATIONS:
        eas = EASINGS if ipo not in ("constant", "linear", "bezier") else ["auto"]
        for easing in eas:
            for variant in range(3):
                back = (1.70158, 0.0, 2.5)[variant]
                amplitude = (0.8, 0.0, 6.0)[variant]  # below, zero, above |change|
                period = (4.1, 0.0, 1.3)[variant]
                xs = [1.0, 9.0, 13.5, 30.0]
                ys = [rand_value(rng), rand_value(rng), rand_value(rng), rand_value(rng)]
                keys = [key(x, y, ipo=ipo, easing=easing, back=back, amplitude=amplitude,
                            period=period) for x, y in zip(xs, ys, strict=True)]
                extrap = "linear" if variant == 1 else "constant"
                cases.append((f"{ipo}-{easing}-{variant}", track(keys, extrap)))
    # last key's interpolation drives extrapolation; mixed interpolations per key
    for ipo in INTERPOLATIONS:
        keys = [key(0, 0, ipo="linear"), key(5, 2, ipo="bezier"), key(10, -1, ipo=ipo)]
        keys[0]["interpolation"] = ipo
        cases.append((f"extrap-{ipo}", track(keys, "linear")))
    return cases


def group_handles(rng):
    cases = []
    for smoothing in ("none", "cont_accel"):
        for extrap in ("constant", "linear"):
            for lt in HANDLE_TYPES:
                for rt in HANDLE_TYPES:
                    for sel in (False, True) if (lt, rt) == ("aligned", "aligned") else (False,):
                        xs = [0.0, 4.0, 11.0, 14.0, 25.0]
                        ys = [rand_value(rng) for _ in xs]
                        keys = []
                        for i, (x, y) in enumerate(zip(xs, ys, strict=True)):
                            a = rng.uniform(0.3, 3.0)
                            b = rng.uniform(0.3, 3.0)
                            hl = (x - a, y + rng.uniform(-2, 2))
                            hr = (x + b, y + rng.uniform(-2, 2))
                            if i in (0, 2, 4):
                                keys.append(key(x, y, hl_type=lt, hr_type=rt, hl=hl, hr=hr,
                                                select_left=sel))
                            else:
                                keys.append(key(x, y, hl=hl, hr=hr,
                                                hl_type=rng.choice(["auto", "auto_clamped"]),
                                                hr_type=rng.choice(["auto", "auto_clamped"])))
                        name = f"{smoothing}-{extrap}-{lt}-{rt}{'-sel' if sel else ''}"
                        cases.append((name, track(keys, extrap, smoothing=smoothing)))
    # auto-clamped extremum / equal neighbours / overshoot / 5x length caps
    shapes = {
        "extremum": [(0, 0), (10, 5), (20, 0), (30, 5)],
        "plateau": [(0, 0), (10, 5), (20, 5), (30, 0)],
        "overshoot": [(0, 0), (1, 4.9), (20, 5), (21, 10), (40, 10.5)],
        "caps": [(0, 0), (0.5, 1), (30, 3), (31, 2), (80, 7)],
        "steep": [(0, 0), (1, 100), (2, 100.5), (50, -20)],
    }
    for smoothing in ("none", "cont_accel"):
        for extrap in ("constant", "linear"):
            for ht in ("auto", "auto_clamped"):
                for name, pts in shapes.items():
                    keys = [key(x, y, hl_type=ht, hr_type=ht) for x, y in pts]
                    cases.append((f"{name}-{ht}-{smoothing}-{extrap}",
                                  track(keys, extrap, smoothing=smoothing)))
    # cont_accel runs broken by non-auto keys; mixed auto/vector
    for smoothing in ("none", "cont_accel"):
        for trial in range(24):
            n = rng.randint(2, 9)
            xs = sorted(rng.sample(range(0, 60), n))
            keys = []
            for x in xs:
                y = rand_value(rng, 6)
                lt = rng.choice(HANDLE_TYPES + ["auto", "auto_clamped"] * 2)
                rt = rng.choice(HANDLE_TYPES + ["auto", "auto_clamped"] * 2)
                hl = (x - rng.uniform(0.2, 4), y + rng.uniform(-3, 3))
                hr = (x + rng.uniform(0.2, 4), y + rng.uniform(-3, 3))
                keys.append(key(x + rng.choice([0, 0.5, 0.25]), y, hl_type=lt, hr_type=rt,
                                hl=hl, hr=hr, select_left=rng.random() < 0.5))
            extrap = rng.choice(["constant", "linear"])
            cases.append((f"random-{smoothing}-{trial}", track(keys, extrap, smoothing=smoothing)))
    # aligned with a zero-length handle, aligned + vector, aligned + auto
    keys = [key(0, 0), key(10, 3, hl_type="aligned", hr_type="aligned", hl=(10, 3), hr=(13, 5)),
            key(20, 1)]
    cases.append(("aligned-zero-length", track(keys)))
    for other in ("vector", "auto", "auto_clamped"):
        for smoothing in ("none", "cont_accel"):
            keys = [key(0, 0), key(10, 3, hl_type="aligned", hr_type=other, hl=(7, 1)),
                    key(20, 1), key(26, 4, hl_type=other, hr_type="aligned", hr=(29, 9)),
                    key(30, 0)]
            cases.append((f"aligned-{other}-{smoothing}", track(keys, smoothing=smoothing)))
    # fewer than two keys
    cases.append(("single-key", track([key(3, 2, hl=(1, 1), hr=(5, 4))], "linear")))
    cases.append(("single-key-const", track([key(3, 2)], "constant")))
    cases.append(("two-keys", track([key(0, 1), key(10, 4)])))
    cases.append(("two-keys-linear", track([key(0, 1), key(10, 4)], "linear", smoothing="none")))
    cases.append(("two-keys-cont", track([key(0, 1), key(10, 4)], "linear",
                                         smoothing="cont_accel")))
    return cases


def group_order(rng):
    """Unsorted keys, swapped handles, near-duplicate keys, overlapping handles."""
    cases = []
    keys = [key(20, 1), key(0, 0), key(10, 4), key(5, -2), key(30, 3)]
    cases.append(("unsorted", track(keys)))
    keys = [key(0, 0), key(10, 4, hl_type="free", hr_type="free", hl=(13, 5), hr=(7, 2)),
            key(20, 1)]
    cases.append(("swapped-handles", track(keys)))
    keys = [key(0, 0), key(10, 4, hl_type="free", hr_type="free", hl=(12, 5), hr=(14, 2)),
            key(20, 1, hl_type="free", hr_type="free", hl=(15, 0), hr=(19, 3))]
    cases.append(("clamped-handles", track(keys)))
    for dup in ([(10, 4), (10.004, 6)], [(10.003, 4), (10.008, 6)], [(9.995, 4), (10.0, 6)],
                [(10.2, 4), (10.205, 6), (10.211, 8), (10.2149, 9)], [(10, 4), (10.02, 6)]):
        keys = [key(0, 0)] + [key(x, y) for x, y in dup] + [key(20, 1)]
        cases.append((f"duplicates-{dup[0][0]}-{len(dup)}", track(keys, smoothing="cont_accel")))
        cases.append((f"duplicates-none-{dup[0][0]}-{len(dup)}", track(keys)))
    # free handles reaching past the neighbouring key (corrected at evaluation only)
    for hr_x, hl_x in ((25, -5), (15, 2), (9, 1), (30, 30), (8, 3)):
        keys = [key(0, 0, hr_type="free", hl_type="free", hr=(hr_x, 6), hl=(-1, 0)),
                key(10, 2, hl_type="free", hr_type="free", hl=(hl_x, -4), hr=(11, 2))]
        for extrap in ("constant", "linear"):
            cases.append((f"overlap-{hr_x}-{hl_x}-{extrap}", track(keys, extrap)))
    for trial in range(12):
        keys = []
        xs = sorted(rng.sample(range(0, 40), 4))
        for x in xs:
            y = rand_value(rng)
            keys.append(key(x, y, hl_type="free", hr_type="free",
                            hl=(x - rng.uniform(0.1, 25), y + rng.uniform(-5, 5)),
                            hr=(x + rng.uniform(0.1, 25), y + rng.uniform(-5, 5))))
        cases.append((f"overlap-random-{trial}", track(keys, rng.choice(["constant", "linear"]))))
    return cases


def group_cycles(rng):
    cases = []
    base_pts = [(1, 0), (5, 3), (12, -1), (17, 2)]
    for before in CYCLE_MODES:
        for after in CYCLE_MODES:
            for ht in ("auto_clamped", "auto", "vector"):
                for smoothing in ("none", "cont_accel"):
                    keys = [key(x, y, hl_type=ht, hr_type=ht) for x, y in base_pts]
                    extrap = "linear" if (before, after, ht) == ("none", "mirror", "auto") else (
                        "constant")
                    cases.append((f"cyc-{before}-{after}-{ht}-{smoothing}",
                                  track(keys, extrap, {"before": before, "after": after},
                                        smoothing)))
    # cycle-aware handles with auto-clamped flattening at one end only
    for smoothing in ("none", "cont_accel"):
        for pts in ([(0, 0), (4, 2), (8, 5), (12, 1)], [(0, 1), (3, 0), (9, 4), (12, 3)],
                    [(0, 2), (6, 2.5), (10, 0)], [(0, 0), (10, 5)]):
            for mode in ("repeat", "repeat_offset"):
                keys = [key(x, y) for x, y in pts]
                cases.append((f"cyc-aware-{mode}-{smoothing}-{len(pts)}-{pts[1][1]}",
                              track(keys, "constant", {"before": mode, "after": mode}, smoothing)))
                cases.append((f"cyc-mixed-{mode}-{smoothing}-{len(pts)}-{pts[1][1]}",
                              track(keys, "linear", {"before": mode, "after": "repeat_offset"},
                                    smoothing)))
    # cycles with easing and constant segments, odd periods
    for trial in range(10):
        n = rng.randint(2, 6)
        xs = sorted(f32(v) for v in rng.sample([i * 0.75 for i in range(60)], n))
        keys = [key(x, rand_value(rng), ipo=rng.choice(INTERPOLATIONS), easing=rng.choice(EASINGS))
                for x in xs]
        cyc = {"before": rng.choice(CYCLE_MODES), "after": rng.choice(CYCLE_MODES)}
        cases.append((f"cyc-random-{trial}", track(keys, rng.choice(["constant", "linear"]), cyc,
                                                   rng.choice(["none", "cont_accel"]))))
    return cases


def group_stress(rng):
    cases = []
    for trial in range(40):
        n = rng.randint(2, 12)
        x = rng.uniform(-20, 20)
        keys = []
        for _ in range(n):
            y = rand_value(rng, 10 ** rng.uniform(-1, 2))
            lt = rng.choice(HANDLE_TYPES)
            rt = rng.choice(HANDLE_TYPES)
            ipo = rng.choice(INTERPOLATIONS + ["bezier"] * 6)
            keys.append(key(x, y, ipo=ipo, easing=rng.choice(EASINGS), hl_type=lt, hr_type=rt,
                            hl=(x - rng.uniform(0.05, 6), y + rng.uniform(-4, 4)),
                            hr=(x + rng.uniform(0.05, 6), y + rng.uniform(-4, 4)),
                            back=rng.uniform(0, 3), amplitude=rng.uniform(0, 8),
                            period=rng.choice([0.0, rng.uniform(0.5, 8)]),
                            select_left=rng.random() < 0.5))
            x += rng.choice([rng.uniform(0.02, 1.5), rng.uniform(1.5, 15), 1.0, 2.0])
        rng.shuffle(keys)
        cyc = None
        if rng.random() < 0.4:
            cyc = {"before": rng.choice(CYCLE_MODES), "after": rng.choice(CYCLE_MODES)}
        cases.append((f"stress-{trial}", track(keys, rng.choice(["constant", "linear"]), cyc,
                                               rng.choice(["none", "cont_accel"]))))
    return cases


def group_edge(rng):
    """Boundaries of the rules: thresholds, tiny and huge numbers, degenerate handles."""
    cases = []
    for a, b in ((10.0, 10.01), (10.5, 10.51), (10.51, 10.5), (3.0, 3.0099), (7.25, 7.2601)):
        keys = [key(0, 0), key(a, 4), key(b, 6), key(20, 1)]
        cases.append((f"merge-threshold-{a}-{b}", track(keys)))
    for scale in (1000.0, 25000.0):
        keys = [key(scale + 0.5 * i * i, (-1) ** i * scale / 7 + i) for i in range(6)]
        for smoothing in ("none", "cont_accel"):
            cases.append((f"large-{scale}-{smoothing}", track(keys, "linear", smoothing=smoothing)))
    keys = [key(0, 0), key(0.02, 1), key(0.05, -1), key(0.09, 0.5)]
    cases.append(("tiny-intervals", track(keys, "linear")))
    cases.append(("tiny-intervals-cont", track(keys, "linear", smoothing="cont_accel")))
    keys = [key(0, 0, hl_type="free", hr_type="free", hl=(0, 0), hr=(0, 3)),
            key(10, 2, hl_type="free", hr_type="free", hl=(10, -2), hr=(10, 2))]
    cases.append(("free-zero-length", track(keys, "linear")))
    keys = [key(0, 0), key(10, 3, hl_type="aligned", hr_type="aligned", hl=(10, 3), hr=(10, 3)),
            key(20, 0)]
    cases.append(("aligned-both-zero", track(keys)))
    for before in CYCLE_MODES:
        for after in CYCLE_MODES:
            cyc = {"before": before, "after": after}
            cases.append((f"single-key-cycles-{before}-{after}",
                          track([key(4, 2, hl=(3, 1), hr=(6, 2.5))], "linear", cyc)))
            for smoothing in ("none", "cont_accel"):
                cases.append((f"two-keys-cycles-{before}-{after}-{smoothing}",
                              track([key(1, 0), key(9, 3)], "linear", cyc, smoothing)))
    cases.append(("all-flat", track([key(0, 2), key(5, 2), key(9, 2), key(20, 2)], "linear")))
    cases.append(("partly-flat", track([key(0, 2), key(5, 2), key(9, 4), key(20, 4)])))
    for ipo in INTERPOLATIONS[3:]:
        for easing in EASINGS:
            keys = [key(0, 3, ipo=ipo, easing=easing, amplitude=2.0, period=0.0),
                    key(6, 1, ipo=ipo, easing=easing, amplitude=2.0),  # amplitude == |change|
                    key(9, 1, ipo=ipo, easing=easing),  # no change
                    key(14, 6, ipo=ipo, easing=easing, back=0.0, amplitude=0.0, period=0.0),
                    key(15.5, 5.5)]
            cases.append((f"edge-easing-{ipo}-{easing}", track(keys, "linear")))
    cases.append(("all-constant", track([key(0, 1, ipo="constant"), key(4, 3, ipo="constant"),
                                        key(9, 0, ipo="constant")], "linear")))
    # cont_accel next to fixed handles whose x size is not 1/3 (and longer than the interval)
    for hx in (0.5, 3.0, 9.0, 30.0):
        keys = [key(0, 0), key(5, 2), key(10, 4, hl_type="free", hr_type="free", hl=(10 - hx, 1),
                                             hr=(10 + hx, 7)), key(15, 3), key(22, 6)]
        for extrap in ("constant", "linear"):
            cases.append((f"cont-fixed-{hx}-{extrap}",
                          track(keys, extrap, smoothing="cont_accel")))
    # cyclic cont_accel: full cycle and cycles broken by a fixed key
    for n in (2, 3, 4, 6):
        pts = [(i * 3.0 + (i % 2), math.sin(i * 1.7) * 4) for i in range(n)]
        for ht in ("auto", "auto_clamped"):
            for mode in ("repeat", "repeat_offset"):
                keys = [key(x, y, hl_type=ht, hr_type=ht) for x, y in pts]
                cases.append((f"cyc-cont-{n}-{ht}-{mode}",
                              track(keys, "constant", {"before": mode, "after": mode},
                                    "cont_accel")))
        keys = [key(x, y, hl_type="auto", hr_type="auto") for x, y in pts]
        if n >= 3:
            keys[n // 2]["handle_left_type"] = "vector"
            cases.append((f"cyc-cont-broken-{n}", track(keys, "constant",
                                                       {"before": "repeat", "after": "repeat"},
                                                       "cont_accel")))
    keys = [key(0, 0, hl_type="auto", hr_type="auto"), key(4, 3), key(9, 1),
            key(12, 5, hl_type="auto", hr_type="auto")]
    cases.append(("cont-linear-ends", track(keys, "linear", smoothing="cont_accel")))
    return cases


def group_stress2(rng):
    cases = group_stress(rng) + group_stress(rng) + group_stress(rng)
    return [(f"stress2-{i}", tr) for i, (_, tr) in enumerate(cases)]


GROUPS = {"easing": group_easing, "handles": group_handles, "order": group_order,
          "cycles": group_cycles, "stress": group_stress, "edge": group_edge,
          "stress2": group_stress2}
# groups sampled at fewer frames to keep the files small
SPARSE = {"stress2"}


def main() -> None:
    for group, build in GROUPS.items():
        rng = random.Random(f"inbetween-{group}")
        out = []
        for name, tr in build(rng):
            frames = frames_for(tr, rng)
            if group in SPARSE:
                frames = sorted(rng.sample(frames, min(len(frames), 40)))
            after, values = run_blender(tr, frames)
            bad = [v for v in values if not math.isfinite(v)]
            if bad:
                raise SystemExit(f"{group}/{name}: Blender returned non-finite values")
            out.append({"name": name, "track": tr, "frames": frames, "values": values,
                        "keys_after": after})
        path = OUT_DIR / f"blender_{group}.json"
        doc = {"generator": "make_blender_reference.py", "blender": bpy.app.version_string,
               "cases": out}
        path.write_text(json.dumps(compact(doc), separators=(",", ":")) + "\n")
        print(f"{path.name}: {len(out)} cases")


if __name__ == "__main__":
    main()
