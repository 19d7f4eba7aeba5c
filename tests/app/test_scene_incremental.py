"""SceneEvaluator.tracks_changed and EditorState.touch: re-packing only the edited
tracks gives exactly the poses of a freshly built evaluator."""

from pathlib import Path

import numpy as np
import pytest

from app.document import load
from app.editor.state import EditorState
from app.scene import SceneEvaluator
from spline.fcurve import Key

ASSETS_DIR = Path(__file__).resolve().parents[2] / "assets"
FRAMES = (-4.0, 1.0, 7.5, 13.25, 30.0, 47.9, 120.0)


def assert_same_pose(a, b):
    assert a.values == b.values
    assert a.world.keys() == b.world.keys()
    for name in a.world:
        assert np.array_equal(a.world[name], b.world[name]), name
    assert a.opacity == b.opacity
    assert a.bones.keys() == b.bones.keys()
    for ref, bone in a.bones.items():
        other = b.bones[ref]
        assert np.array_equal(bone.head, other.head), ref
        assert np.array_equal(bone.tail, other.tail), ref
        assert np.array_equal(bone.matrix, other.matrix), ref
    assert a.skin_matrices.keys() == b.skin_matrices.keys()
    for mesh in a.skin_matrices:
        assert np.array_equal(a.skin_matrices[mesh], b.skin_matrices[mesh]), mesh


def assert_matches_fresh(scene, doc):
    fresh = SceneEvaluator(doc)
    for f in FRAMES:
        assert_same_pose(scene.evaluate(f), fresh.evaluate(f))
    many = np.linspace(-2.0, 60.0, 45)
    got, want = scene.world_many(many), fresh.world_many(many)
    assert got.keys() == want.keys()
    for name in got:
        assert np.array_equal(got[name], want[name]), name


def edit_keys(rng, fc):
    """Move a key (sometimes onto another), change a value, add or delete a key."""
    keys = fc.keys
    k = keys[int(rng.integers(len(keys)))]
    what = rng.choice(["move", "onto", "value", "add", "delete"])
    if what == "move":
        k.frame += float(rng.uniform(-4, 4))
    elif what == "onto":
        k.frame = keys[int(rng.integers(len(keys)))].frame
    elif what == "value":
        k.value += float(rng.uniform(-2, 2))
    elif what == "add":
        keys.append(Key(frame=float(rng.uniform(0, 50)), value=float(rng.uniform(-3, 3))))
    elif len(keys) > 2:
        keys.remove(k)


@pytest.mark.parametrize("asset", ["ball.json", "lamp.json"])
def test_random_key_edits_match_a_fresh_evaluator(asset):
    doc = load(ASSETS_DIR / asset)
    scene = SceneEvaluator(doc)
    trackset = scene._trackset
    rng = np.random.default_rng(len(asset))
    for _ in range(12):
        picked = sorted({int(i) for i in rng.integers(len(doc.tracks), size=2)})
        for i in picked:
            edit_keys(rng, doc.tracks[i].fcurve)
            doc.tracks[i].fcurve.update()
        scene.tracks_changed(picked)
        assert scene._trackset is trackset  # re-packed in place, not rebuilt
        assert_matches_fresh(scene, doc)


def test_static_values_are_followed_without_a_rebuild():
    doc = load(ASSETS_DIR / "ball.json")
    scene = SceneEvaluator(doc)
    # a static property of an object changes along with a track's keys
    doc.objects[0].props["location.x"] += 3.0
    doc.tracks[0].fcurve.keys[0].value += 1.0
    doc.tracks[0].fcurve.update()
    before = scene._trackset
    scene.tracks_changed([0])
    assert scene._trackset is before
    assert_matches_fresh(scene, doc)
    # and a bone's static rotation, with no key edited at all
    lamp = load(ASSETS_DIR / "lamp.json")
    rig = SceneEvaluator(lamp)
    arm = next(o for o in lamp.objects if o.kind == "armature")
    arm.bones[-1].props["rotation"] += 20.0
    rig.sync()
    assert_matches_fresh(rig, lamp)


def test_structural_changes_fall_back_to_a_rebuild():
    doc = load(ASSETS_DIR / "ball.json")
    scene = SceneEvaluator(doc)
    before = scene._trackset
    doc.objects[0].auto_stretch = 0.5
    scene.sync()
    assert scene._trackset is not before
    assert_matches_fresh(scene, doc)
    # a track goes: the remaining rows must follow
    del doc.tracks[1]
    scene.tracks_changed([0])
    assert_matches_fresh(scene, doc)
    # an object replaced by an equal one: its props are read from the new one
    doc.objects[0] = doc.copy().objects[0]
    doc.objects[0].props["location.y"] -= 2.0
    scene.sync()
    assert_matches_fresh(scene, doc)


def test_touch_with_tracks_is_incremental_and_exact():
    state = EditorState(load(ASSETS_DIR / "lamp.json"))
    trackset = state.scene._trackset
    fc = state.fcurve(3)
    fc.keys[1].frame += 2.5
    fc.keys[1].value -= 0.4
    state.touch([3])
    assert state.scene._trackset is trackset
    assert_matches_fresh(state.scene, state.doc)
    del fc.keys[0]  # a key count change: the set is spliced
    state.touch({3})
    assert state.scene._trackset is trackset
    assert_matches_fresh(state.scene, state.doc)
    # the empty list is the convention for edits outside the tracks: a static value
    # is re-read in place, a structural edit rebuilds
    state.doc.objects[0].props["opacity"] = 0.25
    state.touch([])
    assert state.scene._trackset is trackset
    assert_matches_fresh(state.scene, state.doc)
    state.doc.objects[0].z += 1.0
    state.doc.objects[0].parent = None
    state.doc.objects[0].auto_stretch = 0.1
    state.touch([])
    assert state.scene._trackset is not trackset
    assert_matches_fresh(state.scene, state.doc)
