"""Saving keeps what the user wrote (issue 9, item 2).

The engine stores handles as Blender's float32 numbers (1.1333 is held as
1.1332999467849731). A save without an edit writes every number as the file
had it; a handle the engine changed is written as the shortest text that reads
back to its float32 value (numpy's shortest float32 repr is the reference),
never as the 17-digit double.
"""

from __future__ import annotations

import copy
import json
import re
from pathlib import Path

import numpy as np
import pytest

from app.document import (
    Document,
    Track,
    _plain,
    canonical_text,
    dumps,
    load,
    loads,
    new_document,
)
from app.validation import parse_json
from spline.vocabulary import KEY_DEFAULTS

ROOT = Path(__file__).resolve().parents[2]
DEMOS = sorted((ROOT / "assets").glob("*.json"))
BLENDER_DATA = sorted((ROOT / "tests" / "spline" / "data").glob("blender_*.json"))

#: Decimals with no exact binary form, at several scales; 123456.789 and
#: 0.123456789 have more digits than float32 keeps (its shortest forms are
#: 123456.79 and 0.12345679), so only keeping the read text saves them as written.
DECIMALS = [0.1, 1.1333, 5.4, 2.675, 1e-7, 123456.789, 0.123456789, -9.36, 4.8333]


def _f32_text(x: float) -> str:
    """The reference: numpy's shortest text of x's float32 value."""
    return str(np.float32(x))


def _is_f32_text(written: float, stored: float) -> bool:
    """Whether ``written`` is the number numpy's shortest text of float32 ``stored`` names."""
    return written == float(_f32_text(stored))


def _numbers(text: str) -> list[float]:
    out = []

    def walk(value):
        if isinstance(value, dict):
            for v in value.values():
                walk(v)
        elif isinstance(value, list):
            for v in value:
                walk(v)
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            out.append(float(value))

    walk(json.loads(text))
    return out


# --- every demo and fixture document ---------------------------------------------


def _example() -> str:
    text = (ROOT / "docs" / "format.md").read_text(encoding="utf-8")
    return re.search(r"<!-- example: complete -->\s*```json\n(.*?)```", text, re.S).group(1)


def _documents() -> dict[str, str]:
    docs = {f"assets/{p.name}": p.read_text(encoding="utf-8") for p in DEMOS}
    docs["docs/format.md example"] = _example()
    docs["starter"] = dumps(new_document())
    docs["hand-written"] = json.dumps(_hand_written())
    return docs


def _hand_written() -> dict:
    """A document whose every kind of number is one of DECIMALS."""
    a, b, c, d, e, f, g, h, i = DECIMALS
    return {
        "format": "inbetween", "version": 1, "fps": 23.976, "frame_start": a,
        "frame_end": f, "background": [a, 0.2675, e],
        "camera": {"center": [b, c], "height": d},
        "objects": [
            {"name": "ball", "kind": "circle", "radius": b, "location.x": f, "z": e,
             "color": [a, e, 0.123456789]},
            {"name": "tri", "kind": "polygon", "points": [[a, b], [c, d], [-f, g]]},
        ],
        "paths": [{"name": "p", "kind": "catmull_rom", "points": [[a, b], [d, f]],
                   "tension": g}],
        "tracks": [
            {"target": "ball/location.y", "keys": [
                {"frame": 0, "value": a, "handle_left_type": "free",
                 "handle_right_type": "free", "handle_left": [-b, h],
                 "handle_right": [i, c]},
                {"frame": 10.5, "value": c, "interpolation": "back", "back": g,
                 "handle_left_type": "aligned", "handle_right_type": "aligned",
                 "handle_left": [9.5, 5.0], "handle_right": [11.5, 5.8]},
                {"frame": 20, "value": -e, "handle_left_type": "free",
                 "handle_right_type": "vector", "handle_left": [16.1667, d]},
                {"frame": 24, "value": f, "interpolation": "elastic", "amplitude": a,
                 "period": c, "handle_left_type": "vector", "handle_right_type": "free",
                 "handle_right": [24.5, f]},
            ]},
            {"target": "ball/rotation", "cycles": {"after": "mirror"}, "keys": [
                {"frame": a, "value": e}, {"frame": 7.3, "value": 2.675}]},
        ],
    }


DOCUMENTS = _documents()


@pytest.mark.parametrize("name", list(DOCUMENTS))
def test_open_and_save_without_an_edit_changes_nothing(name):
    text = DOCUMENTS[name]
    assert dumps(loads(text, name)) == canonical_text(parse_json(text, name), name)


@pytest.mark.parametrize("path", DEMOS, ids=lambda p: p.name)
def test_a_demo_file_saves_to_its_own_text(path):
    # the committed demos are written canonically: a save is byte for byte the file
    assert dumps(load(path)) == path.read_text(encoding="utf-8")


def test_the_reported_ball_handles():
    text = (ROOT / "assets" / "ball.json").read_text(encoding="utf-8")
    saved = dumps(loads(text))
    assert "1.1332999467849731" not in saved and "5.400000095367432" not in saved
    assert _numbers(saved) == _numbers(canonical_text(json.loads(text)))
    # while the engine does hold Blender's float32 numbers
    handles = loads(text).track_for("ball_rig/location.y").fcurve.handles()
    assert 1.1332999467849731 in handles.ravel().tolist()


def test_hand_written_decimals_are_saved_as_written():
    saved = dumps(loads(json.dumps(_hand_written())))
    for number in ("0.1", "1.1333", "5.4", "2.675", "1e-07", "123456.789", "0.123456789",
                   "-9.36", "4.8333", "5.8", "16.1667", "23.976"):
        assert re.search(rf"(?<![\d.]){re.escape(number)}(?![\d])", saved), number
    for float32_long in ("123456.79", "0.12345679", "1.13329994", "5.4000000"):
        assert float32_long not in saved


def test_a_copy_and_a_second_save_keep_the_numbers_too():
    doc = loads(json.dumps(_hand_written()))
    first = dumps(doc)
    for track in doc.tracks:
        track.fcurve.update()  # the editor updates curves after any edit
    assert dumps(doc) == first
    assert dumps(doc.copy()) == first
    assert dumps(loads(first)) == first


# --- edited handles ----------------------------------------------------------------


def _y_track(doc: Document) -> Track:
    return doc.track_for("ball/location.y")


def test_an_edited_handle_saves_as_its_float32_shortest_text():
    doc = loads(json.dumps(_hand_written()))
    curve = _y_track(doc).fcurve
    key = curve.keys[0]
    key.handle_right = (key.handle_right[0], 1.23456789)  # dragged in y only
    curve.update()
    stored = curve.keys[0].handle_right[1]
    assert stored == float(np.float32(1.23456789))  # the engine rounded it
    saved = json.loads(dumps(doc))
    saved_key = saved["tracks"][0]["keys"][0]
    assert repr(saved_key["handle_right"][1]) == _f32_text(stored) == "1.2345679"
    # the coordinate not dragged, the other side and the other keys: as written
    original = canonical_text(_hand_written())
    want = json.loads(original)["tracks"][0]["keys"]
    assert saved_key["handle_right"][0] == want[0]["handle_right"][0] == 4.8333
    assert saved_key["handle_left"] == want[0]["handle_left"] == [-1.1333, -9.36]
    assert saved["tracks"][0]["keys"][1:] == want[1:]


def test_a_moved_key_saves_its_shifted_handles_as_float32_text():
    # an aligned pair re-aimed by the engine after its neighbour moved
    doc = loads(json.dumps(_hand_written()))
    curve = _y_track(doc).fcurve
    curve.keys[1].handle_left = (9.0, 2.0)  # the left handle wins the aligned tie-break
    curve.update()
    saved = json.loads(dumps(doc))["tracks"][0]["keys"][1]
    for x, stored in zip(saved["handle_left"] + saved["handle_right"],
                         [*curve.keys[1].handle_left, *curve.keys[1].handle_right],
                         strict=True):
        assert _is_f32_text(x, stored)
        assert np.float32(x) == np.float32(stored)


def test_an_aligned_pair_the_engine_realigns_saves_what_the_engine_holds():
    # 4.2667 / 6.5333 are not exactly opposite in float32: the engine turns the right
    # handle (Blender does too), so the stored number changed and is written as such
    data = {"format": "inbetween", "version": 1, "objects": [{"name": "b"}], "tracks": [
        {"target": "b/location.x", "keys": [
            {"frame": 0, "value": 0},
            {"frame": 10.5, "value": 5.4, "handle_left_type": "aligned",
             "handle_right_type": "aligned", "handle_left": [8.6667, 4.2667],
             "handle_right": [12.3333, 6.5333]},
            {"frame": 20, "value": 0}]}]}
    doc = loads(json.dumps(data))
    stored = doc.tracks[0].fcurve.keys[1].handle_right
    saved = json.loads(dumps(doc))["tracks"][0]["keys"][1]
    assert saved["handle_left"] == [8.6667, 4.2667]
    assert saved["handle_right"][0] == 12.3333
    assert np.float32(stored[1]) != np.float32(6.5333)
    assert _is_f32_text(saved["handle_right"][1], stored[1])
    again = loads(dumps(doc))
    np.testing.assert_array_equal(again.tracks[0].fcurve.handles(),
                                  doc.tracks[0].fcurve.handles())


def test_handles_made_by_a_program_save_as_float32_text():
    from spline import FCurve, Key

    fcurve = FCurve([Key(0.0, 0.0, handle_right_type="free", handle_right=(3.4, 1.1333)),
                     Key(10.0, 5.4, handle_left_type="free", handle_left=(6.6, 5.4))])
    fcurve.update()
    doc = new_document()
    doc.tracks.append(Track("ball/rotation", fcurve))
    saved = json.loads(dumps(doc))["tracks"][-1]["keys"]
    assert saved[0]["handle_right"] == [3.4, 1.1333]
    assert saved[1]["handle_left"] == [6.6, 5.4]


def test_a_key_replaced_by_an_equal_one_saves_the_same():
    # keys are matched by identity: a new Key object has no text read for it, and
    # writes its float32 shortest text (the same here: 1.1333 is its own shortest)
    from spline import Key

    doc = loads(json.dumps(_hand_written()))
    before = json.loads(dumps(doc))["tracks"][0]["keys"][0]
    curve = _y_track(doc).fcurve
    old = curve.keys[0]
    curve.keys[0] = Key(**{**old.__dict__})
    curve.update()
    after = json.loads(dumps(doc))["tracks"][0]["keys"][0]
    assert after == before


# --- Blender's reference curves ----------------------------------------------------


def _blender_documents():
    fields = {"frame", "value", *KEY_DEFAULTS}  # (not the runtime selection state)
    for path in BLENDER_DATA:
        for case in json.loads(path.read_text(encoding="utf-8"))["cases"]:
            track = copy.deepcopy(case["track"])
            track["keys"] = [{k: v for k, v in key.items() if k in fields}
                             for key in track["keys"]]
            yield f"{path.stem}:{case['name']}", track


@pytest.mark.parametrize(("name", "track"), list(_blender_documents()),
                         ids=lambda v: v if isinstance(v, str) else "")
def test_blender_reference_curves_keep_their_numbers(name, track):
    data = {"format": "inbetween", "version": 1, "objects": [{"name": "o"}],
            "tracks": [dict(copy.deepcopy(track), target="o/location.x")]}
    try:
        doc = loads(json.dumps(data), name)
    except ValueError:
        pytest.skip("outside the document's limits")
    given = {float(x) for k in track["keys"] for side in ("handle_left", "handle_right")
             if k.get(side) is not None for x in k[side]}
    saved = json.loads(dumps(doc))["tracks"][0]["keys"]
    for key in saved:
        for side in ("handle_left", "handle_right"):
            for x in key[side] or ():
                # as the file wrote it, or the shortest text of a float32 the engine made
                assert x in given or _is_f32_text(x, x), (side, x)
    # and the engine reads the saved text as it reads its own numbers written in
    # full (not always bit for bit what it held: re-aiming an aligned pair is not
    # idempotent in float32, in Blender either)
    full = dict(_plain(doc.tracks[0].fcurve.to_dict()), target="o/location.x")
    in_full = loads(json.dumps(dict(data, version=2, tracks=[full])))  # (keys with a "type")
    np.testing.assert_array_equal(loads(dumps(doc)).tracks[0].fcurve.handles(),
                                  in_full.tracks[0].fcurve.handles())


# --- the number helper -------------------------------------------------------------


def test_shortest_float32_matches_numpy_and_reads_back():
    from app.document import _shortest_float32

    rng = np.random.default_rng(9)
    values = np.concatenate([rng.standard_normal(20000) * 10.0 ** rng.integers(-8, 9, 20000),
                             np.ldexp(1.0, np.arange(-40, 30)), [1e9, -1e9, 0.0]])
    for v in values.astype(np.float32):
        x = float(v)
        short = _shortest_float32(x)
        assert repr(short) == str(v) or float(str(v)) == short, x
        assert np.float32(short) == v  # the engine's read path: double, then float32
    assert _shortest_float32(0.1) == 0.1  # not a float32 value: left as it is
    assert _shortest_float32(123456.789) == 123456.789
