"""One vocabulary for the curve terms: every user spells them from spline.vocabulary.

Also the rule the vocabulary fixes for ``cycles``: a missing side is
``repeat`` whether the track comes through the document loader or straight
into the engine.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import spline
from app.document import loads
from spline import FCurve, Key, easing, handles, vocabulary
from spline.vocabulary import cycle_modes

# keys (0, 0) and (10, 1); with cycles on both sides, frame -5 is frame 5 of the period
KEYS = [{"frame": 0.0, "value": 0.0}, {"frame": 10.0, "value": 1.0}]
FRAMES = np.array([-25.0, -12.5, -5.0, -0.25, 0.0, 3.0, 5.0, 10.0, 12.5, 15.0, 27.0])


def _loaded(track: dict):
    """The track as the document loader gives it (through JSON text, as from a file)."""
    doc = {"format": "inbetween", "version": 1, "objects": [{"name": "ball", "kind": "circle"}],
           "tracks": [dict(track, target="ball/location.x")]}
    return loads(json.dumps(doc)).track_for("ball/location.x")


@pytest.mark.parametrize("cycles", [{"after": "repeat"}, {"before": "mirror"},
                                    {"after": "none"}, {"before": "repeat_offset"}, {}])
def test_a_missing_cycles_side_means_repeat_through_every_path(cycles):
    track = {"keys": copy.deepcopy(KEYS), "cycles": cycles}
    filled = {side: cycles.get(side, "repeat") for side in ("before", "after")}
    expected = FCurve.from_dict({"keys": copy.deepcopy(KEYS), "cycles": filled})
    want = expected.evaluate(FRAMES)
    loaded = _loaded(track)
    assert loaded.fcurve.cycles == filled  # the loader fills the missing side
    by_api = spline.evaluate(copy.deepcopy(track), FRAMES)
    direct = FCurve([Key(0.0, 0.0), Key(10.0, 1.0)], cycles=dict(cycles))
    for got in (loaded.fcurve.evaluate(FRAMES), by_api, direct.evaluate(FRAMES)):
        np.testing.assert_array_equal(got, want)
    # cyclic handles too: repeat on both sides makes the end handles wrap
    np.testing.assert_array_equal(direct.handles(), loaded.fcurve.handles())
    assert direct.is_cyclic() == expected.is_cyclic()


def test_the_reported_case():
    # issue 9: 0.0 through the API and 0.5 after load, before the engine took the default
    track = {"keys": copy.deepcopy(KEYS), "cycles": {"after": "repeat"}}
    assert spline.evaluate(track, [-5.0])[0] == pytest.approx(0.5, abs=1e-6)
    assert _loaded(track).fcurve.evaluate([-5.0])[0] == spline.evaluate(track, [-5.0])[0]
    assert FCurve([Key(0.0, 0.0), Key(10.0, 1.0)], cycles={"after": "repeat"}).is_cyclic()


def test_no_cycles_is_none_on_both_sides():
    assert cycle_modes(None) == ("none", "none")
    assert cycle_modes({}) == ("repeat", "repeat")
    assert cycle_modes({"before": "mirror"}) == ("mirror", "repeat")
    plain = FCurve.from_dict({"keys": copy.deepcopy(KEYS)})
    assert plain.cycles is None and not plain.is_cyclic()
    np.testing.assert_array_equal(plain.evaluate([-5.0, 15.0]), [0.0, 1.0])


# --- one definition ------------------------------------------------------------


def test_the_engine_and_the_editor_use_the_vocabulary_objects():
    import spline.fcurve as fcurve
    import spline.fcurve_update as fcurve_update
    from app.editor import key_edit, properties

    v = vocabulary
    assert fcurve.INTERPOLATIONS is v.INTERPOLATIONS
    assert fcurve.EXTRAPOLATIONS is v.EXTRAPOLATIONS
    assert fcurve.CYCLE_MODES is v.CYCLE_MODES
    assert fcurve.SMOOTHING_MODES is v.AUTO_SMOOTHING
    assert {name for name, _ in fcurve_update._KEY_CHOICES} == {
        "interpolation", "easing", "handle_left_type", "handle_right_type"}
    for module in (key_edit, properties):
        assert module.INTERPOLATIONS is v.INTERPOLATIONS
        assert module.EASINGS is v.EASINGS
        assert module.HANDLE_TYPES is v.HANDLE_TYPES
        assert module.EXTRAPOLATIONS is v.EXTRAPOLATIONS
        assert module.CYCLE_MODES is v.CYCLE_MODES
    assert properties.AUTO_SMOOTHING is v.AUTO_SMOOTHING


def test_key_and_curve_defaults_are_the_vocabulary_defaults():
    fields = {f.name: f.default for f in dataclasses.fields(Key)}
    assert {name: fields[name] for name in vocabulary.KEY_DEFAULTS} == dict(vocabulary.KEY_DEFAULTS)
    parsed = Key.from_dict({"frame": 1.0, "value": 2.0})
    assert {name: getattr(parsed, name) for name in vocabulary.KEY_DEFAULTS} == \
        dict(vocabulary.KEY_DEFAULTS)
    fc = FCurve()
    assert {name: getattr(fc, name) for name in vocabulary.TRACK_DEFAULTS} == \
        dict(vocabulary.TRACK_DEFAULTS)
    loaded = FCurve.from_dict({"keys": [{"frame": 0.0, "value": 0.0}]})
    assert {name: getattr(loaded, name) for name in vocabulary.TRACK_DEFAULTS} == \
        dict(vocabulary.TRACK_DEFAULTS)


def test_the_vocabulary_is_read_only():
    with pytest.raises(TypeError):
        vocabulary.KEY_DEFAULTS["interpolation"] = "linear"
    with pytest.raises(TypeError):
        vocabulary.TRACK_DEFAULTS["cycles"] = {}


def test_the_name_groups_are_consistent():
    v = vocabulary
    assert v.INTERPOLATIONS == v.BASIC_INTERPOLATIONS + v.EASING_TYPES
    assert set(v.DERIVED_HANDLE_TYPES) | set(v.STORED_HANDLE_TYPES) == set(v.HANDLE_TYPES)
    assert not set(v.DERIVED_HANDLE_TYPES) & set(v.STORED_HANDLE_TYPES)
    assert set(v.AUTO_HANDLE_TYPES) <= set(v.DERIVED_HANDLE_TYPES)
    assert set(v.CYCLIC_MODES) <= set(v.CYCLE_MODES) and v.DEFAULT_CYCLE_MODE in v.CYCLE_MODES
    for name, allowed in (("interpolation", v.INTERPOLATIONS), ("easing", v.EASINGS),
                          ("handle_left_type", v.HANDLE_TYPES),
                          ("handle_right_type", v.HANDLE_TYPES)):
        assert v.KEY_DEFAULTS[name] in allowed
    assert v.TRACK_DEFAULTS["extrapolation"] in v.EXTRAPOLATIONS
    assert v.TRACK_DEFAULTS["auto_smoothing"] in v.AUTO_SMOOTHING
    assert tuple(v.KEY_DEFAULTS)[-3:] == v.EASING_PARAMETERS


# Copies in modules not yet switched over: they must say the same until they import.


def test_remaining_copies_agree_with_the_vocabulary():
    from app import validation

    v = vocabulary
    assert easing.EASING_TYPES == v.EASING_TYPES
    assert easing.EASING_MODES == v.EASINGS
    assert set(handles.HANDLE_TYPES) == set(v.HANDLE_TYPES)
    for name in ("INTERPOLATIONS", "EASINGS", "HANDLE_TYPES", "DERIVED_HANDLE_TYPES",
                 "EXTRAPOLATIONS", "CYCLE_MODES", "AUTO_SMOOTHING", "DEFAULT_CYCLE_MODE"):
        assert getattr(validation, name) == getattr(v, name), name
    assert dict(validation.KEY_DEFAULTS) == dict(v.KEY_DEFAULTS)
    assert list(validation.KEY_DEFAULTS) == list(v.KEY_DEFAULTS)  # the document's field order
    assert dict(validation.TRACK_DEFAULTS) == dict(v.TRACK_DEFAULTS)


def test_property_speeds_name_animatable_properties():
    from app.editor import properties
    from app.validation import BONE_PROPERTIES, JOINT_TYPES, OBJECT_PROPERTIES

    assert set(properties.PROPERTY_SPEED) <= set(OBJECT_PROPERTIES) | set(BONE_PROPERTIES)
    assert properties.JOINT_TYPES is JOINT_TYPES


def test_importing_the_vocabulary_loads_no_numpy():
    # the document checker imports it: it must stay as light as the checker
    root = Path(__file__).resolve().parents[2]
    probe = ("import sys, spline.vocabulary; "
             "print(sorted(m for m in sys.modules if m.split('.')[0] == 'numpy'))")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         cwd=root, check=True)
    assert out.stdout.strip() == "[]"
