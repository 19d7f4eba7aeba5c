"""Hostile and extreme documents: every one is refused in one line naming the file,
the JSON path and the limit, or loads and saves; nothing hangs, nothing tracebacks,
and checking stays linear in the size of the document.

Large inputs are generated here, at test time. Timings are not tested (see
``bench/bench_scaling.py``); the sizes are chosen so that a quadratic or cubic
pass would take minutes.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from app import cli
from app.document import (
    Document,
    DocumentError,
    Track,
    dumps,
    load,
    loads,
    validate_file,
)
from app.limits import MAX_BONES, MAX_INT_DIGITS, MAX_JSON_DEPTH, MAX_MAGNITUDE
from app.scene import SceneEvaluator
from app.validation import MAX_POLYGON_POINTS, _first_crossing, validate_all

ROOT = Path(__file__).resolve().parents[2]


def document(**parts) -> dict:
    return {"format": "inbetween", "version": 1, "objects": [], "paths": [], "tracks": [],
            **parts}


def refusal(text: str, source: str = "x.json") -> str:
    """The one-line message ``loads`` refuses ``text`` with (checked to be the same one
    the collecting checker of ``inbetween validate`` lists first)."""
    with pytest.raises(DocumentError) as info:
        loads(text, source)
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"{source}: ")
    return message


def write(tmp_path: Path, data: dict | str, name: str = "doc.json") -> Path:
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else json.dumps(data), encoding="utf-8")
    return path


def validate_cli(capsys, path) -> tuple[int, list[str]]:
    status = cli.main(["validate", str(path)])
    out, err = capsys.readouterr()
    return status, err.splitlines() or out.splitlines()


# -- reading: only regular files, never waiting ------------------------------------------


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
@pytest.mark.parametrize("command", ["validate", "sample", "pose"])
def test_a_fifo_as_document_is_refused_at_once(tmp_path, command):
    fifo = tmp_path / "doc.json"
    os.mkfifo(fifo)  # nobody ever writes to it: opening it for reading would block
    extra = {"sample": ["--at", "1"], "pose": ["--frame", "1"]}.get(command, [])
    proc = subprocess.run([sys.executable, "-m", "app.cli", command, str(fifo), *extra],
                          cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    # validate lists problems as they are; the other commands print one error
    prefix = "" if command == "validate" else "inbetween: error: "
    assert proc.stderr == f"{prefix}{fifo}: is not a regular file\n"


def test_a_folder_or_a_device_is_refused(tmp_path):
    for path in (tmp_path, Path("/dev/zero")):
        with pytest.raises(DocumentError, match=r": is not a regular file$") as info:
            load(path)
        assert info.value.source == str(path)
        assert [str(e) for e in validate_file(path)] == [str(info.value)]


def test_a_file_over_the_size_limit_is_refused_before_reading(tmp_path, monkeypatch):
    import app.document

    path = write(tmp_path, document())
    monkeypatch.setattr(app.document, "MAX_DOCUMENT_BYTES", 20)
    size = path.stat().st_size
    with pytest.raises(DocumentError) as info:
        load(path)
    assert str(info.value) == (f"{path}: is {size:,} bytes, more than the limit of 20 "
                               f"for a file")


def test_a_missing_file_is_one_line():
    with pytest.raises(DocumentError, match=r"^nowhere\.json: cannot read: No such file"):
        load("nowhere.json")


# -- parsing: huge integers, deep nesting, overflowing floats ----------------------------


def test_a_5000_digit_integer_is_refused_at_its_path(capsys, tmp_path):
    text = '{"format": "inbetween", "version": 1, "fps": 2' + "9" * 4999 + "}"
    message = refusal(text)
    assert message == ("x.json: fps: must be a finite number within ±1e+09 "
                       "(got an integer of 5000 digits)")
    status, lines = validate_cli(capsys, write(tmp_path, text))
    assert status == 2 and len(lines) == 1 and "fps: must be a finite number" in lines[0]


@pytest.mark.parametrize("where, literal, expected", [
    ("frame", "-" + "1" * (MAX_INT_DIGITS + 1),
     f"tracks[0].keys[0].frame: must be a finite number within ±1e+09 "
     f"(got an integer of {MAX_INT_DIGITS + 1} digits)"),
    ("index", "1" * 5000, "objects[0].triangles[0][2]: must be a non-negative integer"),
    ("name", "1" * 5000, "objects[0].name: must be a string (got number)"),
])
def test_long_integers_anywhere_are_refused_by_the_field_check(where, literal, expected):
    mesh = {"name": "m", "kind": "mesh", "vertices": [[0, 0], [1, 0], [0, 1]],
            "triangles": [[0, 1, "INDEX"]]}
    track = {"target": "m/rotation", "keys": [{"frame": "FRAME", "value": 0}]}
    text = json.dumps(document(objects=[mesh], tracks=[track]))
    text = text.replace('"INDEX"', literal if where == "index" else "2")
    text = text.replace('"FRAME"', literal if where == "frame" else "1")
    if where == "name":
        text = text.replace('"m"', literal, 1)
    assert refusal(text).startswith(f"x.json: {expected}")


def test_integers_up_to_the_limit_still_read_exactly():
    index = "9" * MAX_INT_DIGITS
    text = json.dumps(document(objects=[{"name": "m", "kind": "mesh",
                                         "vertices": [[0, 0], [1, 0], [0, 1]],
                                         "triangles": [[0, 1, "INDEX"]]}]))
    assert refusal(text.replace('"INDEX"', index)) == (
        f"x.json: objects[0].triangles[0][2]: vertex index {index} out of range "
        "(the mesh has 3 vertices)")


def test_nesting_deeper_than_the_limit_is_refused(capsys, tmp_path):
    deep = "[" * (MAX_JSON_DEPTH + 1) + "]" * (MAX_JSON_DEPTH + 1)
    text = '{"format": "inbetween", "version": 1, "extra": ' + deep + "}"
    assert refusal(text) == (f"x.json: invalid JSON: nested {MAX_JSON_DEPTH + 2} levels deep, "
                             f"more than the limit of {MAX_JSON_DEPTH}")
    path = write(tmp_path, "[" * 200_000)  # never closed: refused before parsing
    status, lines = validate_cli(capsys, path)
    assert (status, lines) == (2, [f"{path}: invalid JSON: nested 200000 levels deep, more "
                                   f"than the limit of {MAX_JSON_DEPTH}"])


def test_brackets_inside_strings_do_not_count_as_nesting():
    name = '[{"\\"\\\\' * 500  # brackets, quotes and backslashes: escaped in the JSON
    doc = loads(json.dumps(document(objects=[{"name": name}])))
    assert doc.objects[0].name == name
    deep_enough = "[" * (MAX_JSON_DEPTH - 1) + "]" * (MAX_JSON_DEPTH - 1)
    message = refusal('{"format": "inbetween", "version": 1, "extra": ' + deep_enough + "}")
    assert message == "x.json: extra: unknown field of the document (allowed: format, " \
                      "version, fps, frame_start, frame_end, background, camera, objects, " \
                      "paths, tracks, markers, sound, onion)"


def test_a_float_that_overflows_is_refused_at_its_path():
    text = json.dumps(document(objects=[{"name": "a", "kind": "circle", "radius": 1}]))
    message = refusal(text.replace('"radius": 1', '"radius": 1e400'))
    assert message == "x.json: objects[0].radius: must be a finite number"


# -- every number within ±MAX_MAGNITUDE ---------------------------------------------------


def _full() -> dict:
    """A document with a number in every kind of place."""
    return document(
        fps=24, frame_start=1, frame_end=48, camera={"center": [0, 0], "height": 10},
        objects=[
            {"name": "c", "kind": "circle", "radius": 1, "z": 0, "location.x": 0,
             "auto_stretch": 0},
            {"name": "r", "kind": "rectangle", "width": 1, "height": 1},
            {"name": "p", "kind": "polygon", "points": [[0, 0], [1, 0], [0, 1]]},
            {"name": "m", "kind": "mesh", "vertices": [[0, 0], [1, 0], [0, 1]],
             "triangles": [[0, 1, 2]], "uvs": [[0, 0], [1, 0], [0, 1]]},
            {"name": "rig", "kind": "armature",
             "bones": [{"name": "b", "head": [0, 0], "length": 1, "rest_rotation": 0}]},
        ],
        paths=[{"name": "h", "kind": "hermite", "points": [[0, 0], [1, 1]],
                "tangents": [[1, 0], [1, 0]]},
               {"name": "cr", "kind": "catmull_rom", "points": [[0, 0], [1, 1]],
                "tension": 0.5}],
        tracks=[{"target": "c/rotation", "keys": [
            {"frame": 1, "value": 0, "handle_right_type": "free", "handle_right": [2, 0],
             "back": 1.7, "amplitude": 0.8, "period": 4.1},
            {"frame": 10, "value": 1}]}],
    )


NUMBER_PLACES = [
    ("fps", ["fps"]), ("frame_start", ["frame_start"]), ("frame_end", ["frame_end"]),
    ("camera.center[0]", ["camera", "center", 0]), ("camera.height", ["camera", "height"]),
    ("objects[0].radius", ["objects", 0, "radius"]), ("objects[0].z", ["objects", 0, "z"]),
    ("objects[0].location.x", ["objects", 0, "location.x"]),
    ("objects[0].auto_stretch", ["objects", 0, "auto_stretch"]),
    ("objects[1].width", ["objects", 1, "width"]),
    ("objects[2].points[1][0]", ["objects", 2, "points", 1, 0]),
    ("objects[3].vertices[2][1]", ["objects", 3, "vertices", 2, 1]),
    ("objects[3].uvs[1][0]", ["objects", 3, "uvs", 1, 0]),
    ("objects[4].bones[0].head[0]", ["objects", 4, "bones", 0, "head", 0]),
    ("objects[4].bones[0].length", ["objects", 4, "bones", 0, "length"]),
    ("objects[4].bones[0].rest_rotation", ["objects", 4, "bones", 0, "rest_rotation"]),
    ("paths[0].points[1][1]", ["paths", 0, "points", 1, 1]),
    ("paths[0].tangents[0][0]", ["paths", 0, "tangents", 0, 0]),
    ("paths[1].tension", ["paths", 1, "tension"]),
    ("tracks[0].keys[1].frame", ["tracks", 0, "keys", 1, "frame"]),
    ("tracks[0].keys[0].value", ["tracks", 0, "keys", 0, "value"]),
    ("tracks[0].keys[0].handle_right[1]", ["tracks", 0, "keys", 0, "handle_right", 1]),
    ("tracks[0].keys[0].back", ["tracks", 0, "keys", 0, "back"]),
    ("tracks[0].keys[0].amplitude", ["tracks", 0, "keys", 0, "amplitude"]),
    ("tracks[0].keys[0].period", ["tracks", 0, "keys", 0, "period"]),
]


def _put(data: dict, place: list, value) -> None:
    node = data
    for step in place[:-1]:
        node = node[step]
    node[place[-1]] = value


def test_the_document_with_every_kind_of_number_is_valid():
    assert validate_all(_full()) == []


@pytest.mark.parametrize("value", [1e200, -1.5e9, 10**15])
@pytest.mark.parametrize("where, place", NUMBER_PLACES, ids=[p[0] for p in NUMBER_PLACES])
def test_every_number_beyond_the_magnitude_limit_is_refused_with_its_path(where, place, value):
    data = _full()
    _put(data, place, value)
    message = refusal(json.dumps(data))
    assert message == f"x.json: {where}: must be a finite number within ±1e+09 (got {value:g})"
    assert [str(e) for e in validate_all(data, "x.json")] == [message]


def test_numbers_at_the_limit_are_accepted_and_saved():
    data = document(objects=[{"name": "a", "location.x": MAX_MAGNITUDE,
                              "location.y": -MAX_MAGNITUDE, "z": 1e9}],
                    tracks=[{"target": "a/rotation",
                             "keys": [{"frame": -1e9, "value": 1e9}, {"frame": 1e9,
                                                                       "value": -1e9}]}])
    doc = loads(json.dumps(data))
    assert doc.object("a").props["location.x"] == 1e9
    assert dumps(loads(dumps(doc))) == dumps(doc)


def test_polygons_and_paths_with_1e200_coordinates_are_refused_not_crashed(capsys, tmp_path):
    data = document(
        objects=[{"name": "p", "kind": "polygon", "points": [[0, 0], [1e200, 0], [0, 1e200],
                                                               [1e200, 1e200]]}],
        paths=[{"name": "b", "kind": "bezier",
                "points": [[0, 0], [1e200, 0], [0, 1e200], [1e200, 1e200]]}])
    path = write(tmp_path, data)
    status, lines = validate_cli(capsys, path)
    assert status == 2
    assert lines == [
        f"{path}: objects[0].points[1][0]: must be a finite number within ±1e+09 (got 1e+200)",
        f"{path}: paths[0].points[1][0]: must be a finite number within ±1e+09 (got 1e+200)",
    ]


# -- validate and save agree ----------------------------------------------------------------


def test_extreme_keys_with_derived_handles_load_and_save():
    # The auto / vector handles of keys 2e9 apart lie beyond ±1e9 (and in float32):
    # they are derived, written as null, and recomputed identically.
    data = document(objects=[{"name": "a"}], tracks=[{"target": "a/location.x", "keys": [
        {"frame": -1e9, "value": -1e9, "handle_left_type": "vector",
         "handle_right_type": "vector"},
        {"frame": 0, "value": 1e9, "handle_left_type": "auto", "handle_right_type": "auto"},
        {"frame": 1e9, "value": -1e9}]}])
    doc = loads(json.dumps(data))
    handles = doc.tracks[0].fcurve.handles()
    assert np.abs(handles).max() > MAX_MAGNITUDE  # derived, so this is fine
    text = dumps(doc)
    keys = json.loads(text)["tracks"][0]["keys"]
    assert all(k["handle_left"] is None and k["handle_right"] is None for k in keys)
    again = loads(text)
    assert np.array_equal(again.tracks[0].fcurve.handles(), handles)
    assert dumps(again) == text


def test_an_aligned_handle_turned_out_of_range_is_refused_up_front(tmp_path):
    # The aligned left handle (length 1e9) is turned to oppose the steep auto right
    # handle: it would end near value 1.9e9, which the file could not hold.
    data = document(objects=[{"name": "a"}], tracks=[{"target": "a/rotation", "keys": [
        {"frame": 0, "value": 9e8, "handle_left_type": "aligned", "handle_left": [-1e9, 9e8],
         "handle_right_type": "auto"},
        {"frame": 1, "value": -1e9}]}])
    message = refusal(json.dumps(data))
    assert message.startswith("x.json: tracks[0].keys[0].handle_left: must be a finite number "
                              "within ±1e+09 once the handles are recalculated")
    path = write(tmp_path, data)
    assert [e.path for e in validate_file(path)] == ["tracks[0].keys[0].handle_left"]
    # with the same handle half as long, it fits: loads, saves, reloads
    data["tracks"][0]["keys"][0]["handle_left"] = [-5e7, 9e8]
    doc = loads(json.dumps(data))
    assert dumps(loads(dumps(doc))) == dumps(doc)


_extreme = st.sampled_from([-1e9, -999_999_999.5, -1.0, -1e-300, 0.0, 5e-324, 0.5, 1.0,
                            999_999_999.0, 1e9]) | st.floats(-1e9, 1e9)
_point = st.tuples(_extreme, _extreme).map(list)
_key = st.fixed_dictionaries({
    "frame": _extreme, "value": _extreme,
    "interpolation": st.sampled_from(["bezier", "linear", "constant", "elastic", "back"]),
    "handle_left_type": st.sampled_from(["free", "aligned", "vector", "auto", "auto_clamped"]),
    "handle_right_type": st.sampled_from(["free", "aligned", "vector", "auto", "auto_clamped"]),
    "handle_left": _point, "handle_right": _point,
    "back": _extreme, "amplitude": _extreme, "period": _extreme,
})


def _k(frame, value, left="free", right="free", handle_left=(-1e9, -1e9),
       handle_right=(-1e9, -1e9)) -> dict:
    return {"frame": frame, "value": value, "interpolation": "bezier",
            "handle_left_type": left, "handle_right_type": right,
            "handle_left": list(handle_left), "handle_right": list(handle_right),
            "back": -1e9, "amplitude": -1e9, "period": -1e9}


_EDGE = [[-1e9, -1e9], [-1e9, -999_999_999.5], [-1.0, -1e9]]


@settings(max_examples=150, deadline=None)
# found by this test: a zero pivot in the cont_accel solve (a ZeroDivisionError) ...
@example(keys=[_k(-1e9, -1e9)] * 3 + [_k(-1.0, -1e9), _k(-2.0, -1e9, right="vector")],
         smoothing="cont_accel", cycles=None, points=_EDGE, location=-1e9)
# ... and an aligned handle that rounding carries just past -1e9 on the second load
@example(keys=[_k(-1e9, -1.0, left="aligned", right="vector", handle_left=(-1e9, -1.0)),
               _k(-422_649_776.0, -1e9)],
         smoothing="none", cycles=None, points=_EDGE, location=-1e9)
@given(keys=st.lists(_key, min_size=1, max_size=5),
       smoothing=st.sampled_from(["none", "cont_accel"]),
       cycles=st.sampled_from([None, {"before": "repeat", "after": "mirror"}]),
       points=st.lists(_point, min_size=3, max_size=6), location=_extreme)
def test_whatever_validates_also_saves_and_reads_back(keys, smoothing, cycles, points,
                                                       location):
    data = document(
        objects=[{"name": "a", "kind": "polygon", "points": points, "location.x": location}],
        paths=[{"name": "p", "kind": "catmull_rom", "points": points}],
        tracks=[{"target": "a/rotation", "keys": keys, "auto_smoothing": smoothing,
                 "cycles": cycles}])
    text = json.dumps(data)
    problems = validate_all(json.loads(text), "f.json")
    try:
        doc = loads(text, "f.json")
    except DocumentError as err:
        # the checker's problems come first; the engine's only when the checker has none
        assert problems[:1] in ([], [err]) or str(err) == str(problems[0])
        return
    assert problems == []
    again = loads(dumps(doc), "saved.json")  # what loads saves, and what is saved loads
    twice = loads(dumps(again), "twice.json")
    # Nothing is lost on the way: keys, shapes and paths come back exactly. (The
    # free / aligned handles are the engine's to correct, and it does so again
    # on every load, so they are not compared.)
    def kept(d: Document):
        track = d.to_dict()["tracks"][0]
        return (d.to_dict()["objects"], d.to_dict()["paths"],
                [(k["frame"], k["value"], k["handle_left_type"], k["handle_right_type"])
                 for k in track["keys"]])

    assert kept(again) == kept(doc) == kept(twice)


# -- superlinear passes -------------------------------------------------------------------


def _chain(n: int) -> dict:
    return document(objects=[{"name": f"o{i}", "parent": f"o{i - 1}" if i else None,
                              "location.x": 1, "rotation": 90 if i % 4 == 0 else 0}
                             for i in range(n)])


def test_a_2000_object_parent_chain_loads_and_poses_correctly():
    n = 2000
    doc = loads(json.dumps(_chain(n)))
    pose = SceneEvaluator(doc).evaluate(1.0)
    # by hand: each object moves 1 along its parent's x axis, turning 90° every 4th one
    x = y = angle = 0.0
    for i in range(n):
        x += math.cos(math.radians(angle))
        y += math.sin(math.radians(angle))
        angle += 90 if i % 4 == 0 else 0
    assert pose.world[f"o{n - 1}"][:2, 2] == pytest.approx([x, y], abs=1e-6)


def test_a_cycle_in_a_2000_object_chain_is_found_with_its_path():
    data = _chain(2000)
    data["objects"][1500]["parent"] = "o1800"  # o1500 -> o1800 -> o1799 -> ... -> o1500
    errors = [str(e) for e in validate_all(data, "c.json")]
    cycle = ["o1500"] + [f"o{i}" for i in range(1800, 1499, -1)]
    assert errors == ["c.json: objects[1500].parent: parent cycle: " + " -> ".join(cycle)]
    with pytest.raises(DocumentError, match=r"^c\.json: objects\[1500\]\.parent: parent cycle"):
        loads(json.dumps(data), "c.json")


def test_two_cycles_and_a_tail_are_each_reported_once():
    objects = [{"name": "a", "parent": "b"}, {"name": "b", "parent": "a"},
               {"name": "tail", "parent": "a"}, {"name": "c", "parent": "c"}]
    assert [str(e) for e in validate_all(document(objects=objects), "t.json")] == [
        "t.json: objects[0].parent: parent cycle: a -> b -> a",
        "t.json: objects[3].parent: parent cycle: c -> c",
    ]


def _many_tracks(n: int) -> Document:
    props = ("location.x", "location.y", "rotation", "scale.x", "scale.y", "opacity")
    objects = [{"name": f"o{i}"} for i in range(n // len(props) + 1)]
    tracks = [{"target": f"o{i // len(props)}/{props[i % len(props)]}",
               "keys": [{"frame": 1, "value": i}]} for i in range(n)]
    return loads(json.dumps(document(objects=objects, tracks=tracks)))


def test_track_for_finds_every_one_of_20000_tracks():
    doc = _many_tracks(20_000)
    for i in (0, 1, 9_999, 19_999):
        track = doc.track_for(doc.tracks[i].target)
        assert track is doc.tracks[i] and track.fcurve.evaluate([1.0])[0] == i
    assert all(doc.track_for(t.target) is t for t in doc.tracks)
    assert doc.track_for("o0/squash") is None and doc.track_for("nobody/rotation") is None


def test_track_for_follows_every_way_the_editor_changes_the_tracks():
    doc = _many_tracks(12)
    first, last = doc.tracks[0], doc.tracks[-1]
    assert doc.track_for(first.target) is first
    extra = Track.from_dict({"target": "o0/squash", "keys": [{"frame": 1, "value": 2}]})
    doc.tracks.append(extra)                      # the editor adds a track
    assert doc.track_for("o0/squash") is extra
    del doc.tracks[0]                             # ... deletes one
    assert doc.track_for(first.target) is None
    extra.target = "o1/squash"                    # ... renames an object's tracks
    assert doc.track_for("o0/squash") is None and doc.track_for("o1/squash") is extra
    doc.tracks[0] = first                         # same length, another track
    assert doc.track_for(first.target) is first
    doc.tracks.remove(last)
    assert doc.track_for(last.target) is None
    doc.tracks = [last]                           # a whole new list
    assert doc.track_for(last.target) is last and doc.track_for(first.target) is None
    doc.tracks += [first]
    assert doc.track_for(first.target) is first
    doc.tracks.clear()
    assert doc.track_for(last.target) is None
    assert doc.copy().track_for(last.target) is None


def test_a_long_track_validates_and_round_trips():
    keys = [{"frame": i, "value": math.sin(i / 7)} for i in range(50_000)]
    keys[123]["handle_left_type"] = "free"
    keys[123]["handle_left"] = [122.5, 2.0]
    data = document(objects=[{"name": "a"}], tracks=[{"target": "a/rotation", "keys": keys}])
    text = json.dumps(data)
    doc = loads(text)
    curve = doc.tracks[0].fcurve
    assert len(curve.keys) == 50_000
    assert curve.evaluate([0.0, 700.0]).tolist() == pytest.approx([0.0, math.sin(100)], abs=1e-6)
    assert curve.keys[123].handle_left == (122.5, 2.0)
    assert dumps(loads(dumps(doc))) == dumps(doc)
    # one bad key among them is still found, by the full check, with its path
    keys[40_000]["value"] = "x"
    assert [str(e) for e in validate_all(data, "l.json")] == [
        "l.json: tracks[0].keys[40000].value: must be a finite number (got string)"]


# -- polygons: the self-crossing check at every size -----------------------------------------


def _star(n: int, inner: float = 0.3) -> list[list[float]]:
    return [[(1.0 if i % 2 else inner) * math.cos(2 * math.pi * i / n),
             (1.0 if i % 2 else inner) * math.sin(2 * math.pi * i / n)] for i in range(n)]


def _polygon(points) -> str:
    return json.dumps(document(objects=[{"name": "p", "kind": "polygon", "points": points}]))


def test_a_300_point_simple_polygon_is_accepted():
    assert loads(_polygon(_star(300))).object("p").points[0] == (0.3, 0.0)


def test_a_300_point_self_crossing_polygon_is_refused():
    points = _star(300)
    points[100], points[200] = points[200], points[100]  # two spikes swap places
    message = refusal(_polygon(points))
    assert message.startswith("x.json: objects[0].points: the polygon crosses itself (edges 99")


def _crossing_reference(points) -> tuple[int, int] | None:
    """The first (i, j) of non-adjacent edges crossing strictly, by the O(n²) definition."""
    n = len(points)

    def orient(p, q, r):
        return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])

    for i in range(n):
        a, b = points[i], points[(i + 1) % n]
        for j in range(i + 2, n):
            if i == 0 and j == n - 1:
                continue
            c, d = points[j], points[(j + 1) % n]
            d1, d2, d3, d4 = orient(c, d, a), orient(c, d, b), orient(a, b, c), orient(a, b, d)
            if d1 * d2 < 0 and d3 * d4 < 0:
                return i, j
    return None


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.integers(-6, 6), st.integers(-6, 6)), min_size=3, max_size=40))
def test_the_vectorized_crossing_check_equals_the_definition(points):
    # small integer grids make many touching, collinear and crossing cases
    a = np.asarray(points, dtype=float)
    assert _first_crossing(a, np.roll(a, -1, axis=0)) == _crossing_reference(points)


def test_polygon_size_limit():
    square = [[0, 0], [1, 0], [1, 1], [0, 1]]
    big = [[math.cos(t), math.sin(t)] for t in np.linspace(0, 2 * math.pi, MAX_POLYGON_POINTS,
                                                          endpoint=False)]
    assert loads(_polygon(big)).object("p").points[1] == tuple(big[1])
    message = refusal(_polygon(big + [[0.0, 0.0]] + square[:0]))
    assert message == (f"x.json: objects[0].points: has {MAX_POLYGON_POINTS + 1:,} points, more "
                       f"than the limit of {MAX_POLYGON_POINTS:,} for a polygon")


# -- armatures, strings, messages -------------------------------------------------------------


def _armature(n_bones: int) -> str:
    bones = [{"name": f"b{i}", "parent": f"b{i - 1}" if i else None, "head": [1, 0]}
             for i in range(n_bones)]
    return json.dumps(document(objects=[{"name": "rig", "kind": "armature", "bones": bones}]))


def test_an_armature_of_max_bones_loads_and_one_more_is_refused():
    doc = loads(_armature(MAX_BONES))
    pose = SceneEvaluator(doc).evaluate(1.0)
    # each bone's head is 1 along its parent's: the last one is MAX_BONES from the origin
    assert pose.bones[("rig", f"b{MAX_BONES - 1}")].head == pytest.approx([MAX_BONES, 0])
    assert refusal(_armature(MAX_BONES + 1)) == (
        f"x.json: objects[0].bones: has {MAX_BONES + 1} bones, more than the limit of "
        f"{MAX_BONES} per armature (the skinning shader's)")


LONE = "\ud800"


@pytest.mark.parametrize("where, make", [
    ("objects[0].name", lambda: document(objects=[{"name": "a" + LONE}])),
    ("objects[0].parent", lambda: document(objects=[{"name": "a", "parent": LONE}])),
    ("objects[0].bones[0].name", lambda: document(objects=[
        {"name": "a", "kind": "armature", "bones": [{"name": LONE}]}])),
    ("objects[0].texture", lambda: document(objects=[
        {"name": "m", "kind": "mesh", "vertices": [[0, 0], [1, 0], [0, 1]],
         "triangles": [[0, 1, 2]], "texture": LONE + ".png"}])),
    ("paths[0].name", lambda: document(paths=[
        {"name": LONE, "kind": "catmull_rom", "points": [[0, 0], [1, 1]]}])),
    ("tracks[0].target", lambda: document(objects=[{"name": "a"}], tracks=[
        {"target": "a/" + LONE, "keys": [{"frame": 1, "value": 0}]}])),
    ("tracks[0].keys[0].interpolation", lambda: document(objects=[{"name": "a"}], tracks=[
        {"target": "a/rotation", "keys": [{"frame": 1, "value": 0, "interpolation": LONE}]}])),
    ("objects[0].\\ud800", lambda: document(objects=[{"name": "a", LONE: 1}])),
])
def test_a_lone_surrogate_is_refused_wherever_it_is(where, make, tmp_path, capsys):
    text = json.dumps(make())  # ensure_ascii: the surrogate travels as the escape \ud800
    assert "\\ud800" in text
    message = refusal(text)
    assert message.startswith(f"x.json: {where}: ")
    status, lines = validate_cli(capsys, write(tmp_path, text))
    assert status == 2 and lines[0].endswith(message[len("x.json"):])
    lines[0].encode("utf-8")  # printable


def test_a_surrogate_pair_is_ordinary_text_and_saves():
    doc = loads(json.dumps(document(objects=[{"name": "\U0001f600"}])))  # "\ud83d\ude00"
    assert doc.objects[0].name == "\U0001f600"
    assert loads(dumps(doc).encode("utf-8")).objects[0].name == "\U0001f600"


def test_loads_names_the_source_it_is_given():
    text = json.dumps(document(fps=0))
    assert refusal(text, "recovery.json") == "recovery.json: fps: must be > 0 (got 0.0)"
    assert refusal("{", "recovery.json").startswith("recovery.json: invalid JSON at line 1")
    assert refusal(b"\xff", "recovery.json") == "recovery.json: not UTF-8 text (byte 0)"


def test_the_schema_states_the_same_limits():
    import app.validation

    schema = json.loads(Path(app.validation.__file__).with_name("schema.json").read_text("utf-8"))
    kinds = {rule["if"]["properties"]["kind"]["const"]: rule["then"]["properties"]
             for rule in schema["$defs"]["object"]["allOf"] if "if" in rule}
    assert kinds["polygon"]["points"]["maxItems"] == MAX_POLYGON_POINTS
    assert kinds["armature"]["bones"]["maxItems"] == MAX_BONES
    number = schema["$defs"]["vec2"]["items"]
    assert (number["minimum"], number["maximum"]) == (-MAX_MAGNITUDE, MAX_MAGNITUDE)
