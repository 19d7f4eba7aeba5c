"""Our F-curve engine against Blender 5.0.1 itself.

The JSON files next to this test were written by ``data/make_blender_reference.py``
running Blender as a Python module: for each case the track as given to
Blender (unsorted keys, near duplicates, every handle type, smoothing mode,
extrapolation, cycles...), the keys Blender keeps after ``fcurve.update()``
with their recalculated handles, and ``fcurve.evaluate`` at many frames
(keys, next to keys, between keys, outside the range, period boundaries).

Every handle and every value must agree to 1e-5 relative, with an absolute
floor of 1e-6 times the curve's value scale for values near zero (Blender
works in float32, so values that cancel to ~0 carry noise of that size).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from spline import FCurve, Key, TrackSet

DATA = Path(__file__).parent / "data"
GROUPS = ("easing", "handles", "order", "cycles", "stress", "edge", "stress2")
RTOL = 1e-5


def _as_float32(obj):
    """The files hold float32 values as short decimals: round them back to float32."""
    if isinstance(obj, float):
        return float(np.float32(obj))
    if isinstance(obj, list):
        return [_as_float32(v) for v in obj]
    if isinstance(obj, dict):
        return {k: _as_float32(v) for k, v in obj.items()}
    return obj


_CACHE: dict[str, list] = {}


def _load(group):
    if group not in _CACHE:
        raw = json.loads((DATA / f"blender_{group}.json").read_text())["cases"]
        _CACHE[group] = _as_float32(raw)
    return _CACHE[group]


def _build(track: dict) -> FCurve:
    keys = []
    for raw in track["keys"]:
        key = Key.from_dict(raw)
        key.select_left_handle = raw["select_left_handle"]  # runtime flag, not in the format
        keys.append(key)
    fc = FCurve(keys, track["extrapolation"], track["cycles"], track["auto_smoothing"])
    fc.update()
    return fc


def _scale(case) -> float:
    ys = [abs(k["value"]) for k in case["keys_after"]]
    ys += [abs(k["handle_left"][1]) for k in case["keys_after"]]
    ys += [abs(k["handle_right"][1]) for k in case["keys_after"]]
    return max([1.0] + ys)


def _close(ours, theirs, scale):
    ours = np.asarray(ours, dtype=np.float64)
    theirs = np.asarray(theirs, dtype=np.float64)
    return np.abs(ours - theirs) <= RTOL * np.abs(theirs) + 1e-6 * scale


@pytest.mark.parametrize("group", GROUPS)
def test_handles_match_blender(group):
    failures = []
    for case in _load(group):
        fc = _build(case["track"])
        after = case["keys_after"]
        if len(fc.keys) != len(after):
            failures.append(f"{case['name']}: {len(fc.keys)} keys, Blender keeps {len(after)}")
            continue
        ours = fc.handles()
        theirs = np.array([[k["handle_left"], k["handle_right"]] for k in after])
        keys = np.array([[k.frame, k.value] for k in fc.keys])
        their_keys = np.array([[k["frame"], k["value"]] for k in after])
        types = [(k.handle_left_type, k.handle_right_type) for k in fc.keys]
        their_types = [(k["handle_left_type"], k["handle_right_type"]) for k in after]
        scale = _scale(case)
        if not (_close(ours, theirs, scale).all() and _close(keys, their_keys, scale).all()):
            worst = int(np.abs(ours - theirs).reshape(len(after), -1).max(axis=1).argmax())
            failures.append(f"{case['name']}: key {worst} handles {ours[worst].tolist()} "
                            f"!= Blender {theirs[worst].tolist()}")
        if types != their_types:
            failures.append(f"{case['name']}: handle types {types} != {their_types}")
    assert not failures, "\n".join(failures[:20])


@pytest.mark.parametrize("group", GROUPS)
def test_values_match_blender(group):
    failures = []
    for case in _load(group):
        fc = _build(case["track"])
        frames = np.array(case["frames"])
        theirs = np.array(case["values"])
        ours = fc.evaluate(frames)
        ok = _close(ours, theirs, _scale(case))
        if not ok.all():
            i = int(np.argmin(ok))
            failures.append(f"{case['name']}: {int((~ok).sum())} of {ok.size} frames differ, "
                            f"e.g. f={frames[i]!r}: {ours[i]!r} != Blender {theirs[i]!r}")
    assert not failures, "\n".join(failures[:20])


def test_most_values_are_bit_identical_to_blender():
    """Following Blender's float32 arithmetic step by step reproduces its bits almost always."""
    same = total = 0
    for group in GROUPS:
        for case in _load(group):
            ours = _build(case["track"]).evaluate(np.array(case["frames"]))
            same += int((ours == np.array(case["values"])).sum())
            total += ours.size
    assert same / total > 0.99


@pytest.mark.parametrize("group", ("cycles", "stress"))
def test_trackset_matches_blender(group):
    """All cases of a group packed into one TrackSet give Blender's values too."""
    cases = _load(group)
    curves = [_build(case["track"]) for case in cases]
    ts = TrackSet(curves)
    frames = sorted({f for case in cases for f in case["frames"][::4]})
    baked = ts.bake(frames)
    for i, (case, fc) in enumerate(zip(cases, curves, strict=True)):
        np.testing.assert_array_equal(baked[i], fc.evaluate(np.array(frames)), err_msg=case["name"])
        lookup = dict(zip(case["frames"], case["values"], strict=True))
        for j, f in enumerate(frames):
            if f in lookup:
                assert _close(baked[i, j], lookup[f], _scale(case)), (case["name"], f)
