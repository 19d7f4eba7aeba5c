"""Key operations of the Graph Editor and Dope Sheet, on real f-curves."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from app.editor import key_edit as ke
from app.editor.state import CopiedKey
from spline.fcurve import FCurve


def curve(points, **key_fields) -> FCurve:
    """An updated f-curve through (frame, value) points."""
    fc = FCurve.from_dict(
        {"keys": [{"frame": float(f), "value": float(v), **key_fields} for f, v in points]}
    )
    fc.update()
    return fc


def frames_of(fc) -> list[float]:
    return [k.frame for k in fc.keys]


def values_of(fc) -> list[float]:
    return [k.value for k in fc.keys]


# -- selection --------------------------------------------------------------------------
def test_keys_in_box_selects_exactly_the_keys_inside():
    rng = np.random.default_rng(4)
    pts = np.column_stack([np.arange(60) * 1.5, rng.uniform(-5, 5, 60)])
    fc = curve(pts)
    box = (12.2, 61.0, 2.0, -1.5)  # corners in any order
    got = set(ke.keys_in_box(fc, *box).tolist())
    want = {
        i for i, (f, v) in enumerate(pts) if 12.2 <= f <= 61.0 and -1.5 <= v <= 2.0
    }
    assert got == want and len(want) > 3


def test_handles_in_box_uses_recalculated_handle_positions():
    fc = curve([(0, 0), (10, 5), (20, 0)])
    h = fc.handles()
    lx, ly = h[1, 0]
    found = ke.handles_in_box(fc, lx - 0.01, lx + 0.01, ly - 0.01, ly + 0.01)
    assert found == [(1, "left")]


def test_shift_click_toggle_adds_then_removes():
    sel = {(0, 1)}
    sel = ke.toggle(sel, [(0, 2)])
    assert sel == {(0, 1), (0, 2)}
    assert ke.toggle(sel, [(0, 2)]) == {(0, 1)}


# -- dragging keys ------------------------------------------------------------------------
def test_drag_moves_selected_keys_by_the_offset():
    fc = curve([(0, 0), (10, 1), (20, 0), (30, 2)])
    drag = ke.KeyDrag([fc], keys={(0, 1), (0, 2)})
    drag.apply(3.0, 2.5, snap=False)
    fc.update()
    assert frames_of(fc) == [0, 13, 23, 30]
    assert values_of(fc) == [0, 3.5, 2.5, 2]
    assert drag.selection() == ({(0, 1), (0, 2)}, set())


def test_drag_restarts_from_the_original_positions_each_time():
    fc = curve([(0, 0), (10, 1), (20, 0)])
    drag = ke.KeyDrag([fc], keys={(0, 1)})
    for d in (1.0, 4.0, 2.0):
        drag.apply(d, 0.0, snap=False)
        fc.update()
    assert frames_of(fc) == [0, 12, 20]


def test_key_passing_over_another_comes_back():
    fc = curve([(0, 0), (10, 1), (20, 5), (30, 0)])
    other = fc.keys[2]
    drag = ke.KeyDrag([fc], keys={(0, 1)})
    drag.apply(10.0, 0.0)  # lands on the key at 20: update() merges them
    fc.update()
    assert len(fc.keys) == 3
    drag.apply(5.0, 0.0)
    fc.update()
    assert frames_of(fc) == [0, 15, 20, 30]
    assert other in fc.keys and other.value == 5


def test_snapping_rounds_to_whole_frames_and_ignores_dragged_keys():
    fc = curve([(0, 0), (10.4, 1), (20.3, 2), (30.3, 3)])
    drag = ke.KeyDrag([fc], keys={(0, 1), (0, 2)})
    drag.apply(9.9, 0.0, snap=True, snap_reach=0.45)
    fc.update()
    # 10.4 + 9.9 = 20.3 is where a *dragged* key was: no snapping there, it rounds;
    # 20.3 + 9.9 = 30.2 is 0.1 from the still key at 30.3, which it snaps to
    # (merging onto it, the later key winning as update() does).
    assert frames_of(fc)[:2] == [0, 20]
    assert fc.keys[-1].frame == pytest.approx(30.3)
    drag.apply(0.2, 0.0, snap=True, snap_reach=0.45)
    fc.update()
    # 10.6 rounds to 11 although its own start (10.4) is nearer: it is ignored.
    assert frames_of(fc) == [0, 11, 20, 30.3]


def test_snap_frames_prefers_whole_frames_unless_a_target_is_nearer():
    out = ke.snap_frames(np.array([4.4, 7.9, 2.2]), np.array([4.3, 12.0]), reach=0.3)
    assert out.tolist() == [4.3, 8.0, 2.0]


def test_drag_cancel_restores_everything():
    fc = curve([(0, 0), (10, 1), (20, 0)])
    before = copy.deepcopy(fc.keys)
    drag = ke.KeyDrag([fc], keys={(0, 0)}, handles={(0, 1, "right")})
    drag.apply(7.0, 3.0)
    fc.update()
    drag.cancel()
    fc.update()
    assert [(k.frame, k.value, k.handle_left_type, k.handle_right_type) for k in fc.keys] == [
        (k.frame, k.value, k.handle_left_type, k.handle_right_type) for k in before
    ]


def test_ripple_shifts_every_later_key_of_the_channel():
    a = curve([(0, 0), (10, 1), (20, 2), (30, 3)])
    b = curve([(0, 0), (25, 1)])
    drag = ke.KeyDrag([a, b], keys={(0, 1)}, ripple=True)
    drag.apply(5.0, 0.0)
    a.update()
    b.update()
    assert frames_of(a) == [0, 15, 25, 35]
    assert values_of(a) == [0, 1, 2, 3]
    assert frames_of(b) == [0, 25]  # other channels keep their timing


def test_move_without_ripple_leaves_later_keys():
    a = curve([(0, 0), (10, 1), (20, 2), (30, 3)])
    ke.move_keys([a], {(0, 1)}, 5.0)
    a.update()
    assert frames_of(a) == [0, 15, 20, 30]


def test_keys_move_their_free_handles_along():
    fc = curve([(0, 0), (10, 1), (20, 0)])
    ke.set_handle_type([fc], {(0, 1)}, (), "free")
    fc.update()
    left0 = np.array(fc.keys[1].handle_left)
    ke.move_keys([fc], {(0, 1)}, 2.0, 0.5)
    fc.update()
    assert np.allclose(fc.keys[1].handle_left, left0 + [2.0, 0.5])


# -- dragging handles ---------------------------------------------------------------------
def test_moving_an_auto_handle_makes_both_sides_aligned():
    fc = curve([(0, 0), (10, 4), (20, 2)], handle_left_type="auto", handle_right_type="auto")
    start = fc.handles()[1, 1].copy()
    drag = ke.KeyDrag([fc], handles={(0, 1, "right")})
    drag.apply(1.0, 2.0, snap=True)  # handles are never snapped
    fc.update()
    key = fc.keys[1]
    assert (key.handle_left_type, key.handle_right_type) == ("aligned", "aligned")
    assert np.allclose(key.handle_right, start + [1.0, 2.0])
    # The left handle turned to stay opposite the dragged one.
    right = np.array(key.handle_right) - [key.frame, key.value]
    left = np.array(key.handle_left) - [key.frame, key.value]
    # Opposite directions (sine of the angle ~ 0 to float32 precision, as Blender stores).
    sine = (right[0] * left[1] - right[1] * left[0]) / np.linalg.norm(right) / np.linalg.norm(left)
    assert abs(sine) < 1e-6 and np.dot(right, left) < 0


def test_moving_an_auto_clamped_handle_of_a_mixed_key_converts_that_side():
    fc = curve([(0, 0), (10, 4), (20, 2)])
    fc.keys[1].handle_left_type = "vector"
    fc.update()
    drag = ke.KeyDrag([fc], handles={(0, 1, "right")})
    drag.apply(0.5, 0.5)
    fc.update()
    assert (fc.keys[1].handle_left_type, fc.keys[1].handle_right_type) == ("vector", "aligned")


def test_moving_a_vector_handle_makes_it_free():
    fc = curve([(0, 0), (10, 4), (20, 2)], handle_left_type="vector", handle_right_type="vector")
    drag = ke.KeyDrag([fc], handles={(0, 1, "left")})
    drag.apply(-1.0, 1.0)
    fc.update()
    assert (fc.keys[1].handle_left_type, fc.keys[1].handle_right_type) == ("free", "vector")


# -- insert, delete, duplicate --------------------------------------------------------------
def test_insert_key_takes_the_curve_value():
    fc = curve([(0, 0), (10, 10)], interpolation="linear")
    expected = float(fc.evaluate(np.array([4.0]))[0])
    ke.insert_key(fc, 4.0)
    fc.update()
    assert frames_of(fc) == [0, 4, 10]
    assert fc.keys[1].value == pytest.approx(expected)
    assert fc.keys[1].interpolation == "linear"


def test_insert_key_on_an_existing_key_sets_its_value():
    fc = curve([(0, 0), (10, 10)])
    ke.insert_key(fc, 10.004, 3.0)
    fc.update()
    assert frames_of(fc) == [0, 10] and fc.keys[1].value == 3.0


def test_delete_keys_reports_emptied_tracks():
    a = curve([(0, 0), (10, 1), (20, 2)])
    b = curve([(5, 1)])
    changed, emptied = ke.delete_keys([a, b], {(0, 0), (0, 2), (1, 0)})
    assert changed == {0, 1} and emptied == [1]
    assert frames_of(a) == [10]


def test_duplicate_places_copies_after_the_originals():
    fc = curve([(0, 0), (10, 1), (20, 2)])
    refs = ke.duplicate_keys([fc], {(0, 1), (0, 2)}, dframe=4.0)
    fc.update()
    assert frames_of(fc) == [0, 10, 14, 20, 24]
    assert values_of(fc) == [0, 1, 1, 2, 2]
    assert refs.resolve([fc])[0] == {(0, 2), (0, 4)}


def test_duplicate_then_drag_keeps_both():
    fc = curve([(0, 0), (10, 1), (20, 2)])
    refs = ke.duplicate_keys([fc], {(0, 1)})
    keys, _ = refs.resolve([fc])
    drag = ke.KeyDrag([fc], keys=keys)
    drag.apply(3.0)
    fc.update()
    assert frames_of(fc) == [0, 10, 13, 20]


# -- settings ------------------------------------------------------------------------------
def test_set_interpolation_easing_and_parameters():
    fc = curve([(0, 0), (10, 1), (20, 2)])
    assert ke.set_interpolation([fc], {(0, 0)}, "back") == {0}
    ke.set_easing([fc], {(0, 0)}, "ease_in_out", back=2.5)
    k = fc.keys[0]
    assert (k.interpolation, k.easing, k.back) == ("back", "ease_in_out", 2.5)
    assert fc.keys[1].interpolation == "bezier"
    with pytest.raises(ValueError, match="unknown interpolation"):
        ke.set_interpolation([fc], {(0, 0)}, "wobble")


def test_set_handle_type_free_keeps_the_drawn_handles():
    fc = curve([(0, 0), (10, 4), (20, 2)])
    before = fc.handles().copy()
    ke.set_handle_type([fc], {(0, 1)}, (), "free")
    fc.update()
    assert fc.keys[1].handle_left_type == fc.keys[1].handle_right_type == "free"
    assert np.allclose(fc.handles()[1], before[1])


def test_extrapolation_and_cycles():
    fc = curve([(0, 0), (10, 1)])
    ke.set_extrapolation([fc], [0], "linear")
    ke.set_cycles([fc], [0], "repeat", "mirror")
    assert fc.extrapolation == "linear"
    assert fc.cycles == {"before": "repeat", "after": "mirror"}
    ke.set_cycles([fc], [0], "none", "none")
    assert fc.cycles is None


# -- clipboard -------------------------------------------------------------------------------
def clip(curves, targets, refs):
    return [CopiedKey(t, targets[t], copy.deepcopy(curves[t].keys[k])) for t, k in sorted(refs)]


def test_paste_onto_another_channel_at_the_current_frame():
    a = curve([(10, 1), (14, 3), (30, 0)])
    b = curve([(0, 7), (40, 7)])
    targets = ["ball/location.x", "ball/location.y"]
    board = clip([a, b], targets, {(0, 0), (0, 1)})
    refs = ke.paste_keys([a, b], targets, board, frame=30.0, destinations=[1])
    b.update()
    assert frames_of(b) == [0, 30, 34, 40]
    assert values_of(b) == [7, 1, 3, 7]
    assert frames_of(a) == [10, 14, 30]
    assert refs.resolve([a, b])[0] == {(1, 1), (1, 2)}


def test_paste_without_destinations_goes_back_to_its_channels_and_replaces():
    a = curve([(10, 1), (14, 3), (30, 0)])
    targets = ["ball/rotation"]
    board = clip([a], targets, {(0, 0), (0, 1)})
    ke.paste_keys([a], targets, board, frame=26.0)
    a.update()
    # 14 + 16 = 30: the pasted key replaces the key there.
    assert frames_of(a) == [10, 14, 26, 30]
    assert values_of(a) == [1, 3, 1, 3]


def test_paste_several_channels_pairs_them_in_order():
    a, b, c, d = (curve([(0, i)]) for i in range(4))
    targets = ["o/a", "o/b", "o/c", "o/d"]
    board = clip([a, b, c, d], targets, {(0, 0), (1, 0)})
    ke.paste_keys([a, b, c, d], targets, board, frame=5.0, destinations=[3, 2])
    assert [(k.frame, k.value) for k in c.keys] == [(0, 2), (5, 0)]
    assert [(k.frame, k.value) for k in d.keys] == [(0, 3), (5, 1)]


def test_bounds_cover_keys_and_handles():
    fc = curve([(0, 0), (10, 4), (20, 2)])
    f0, f1, v0, v1 = ke.bounds([fc], [0])
    h = fc.handles()
    assert f0 <= 0 and f1 >= 20
    assert v0 == pytest.approx(min(0, h[..., 1].min()))
    assert v1 == pytest.approx(max(4, h[..., 1].max()))
    assert ke.bounds([fc], [0], keys={(0, 1)}, with_handles=False) == (10, 10, 4, 4)
