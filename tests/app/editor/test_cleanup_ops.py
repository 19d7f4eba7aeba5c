"""The Clean Up menu (Alt+S) driven like a user: each tool gives what the pure function of
spline/ gives on the same keys, as one undo step; refused settings change nothing."""

from __future__ import annotations

import numpy as np
import pytest
from editor_helpers import open_tall

from app.document import Document
from app.editor import cleanup_ops
from spline.curve_edit import copy_curve


def noisy_doc() -> Document:
    rng = np.random.default_rng(7)
    frames = np.arange(1, 41)
    ys = np.sin(frames / 6.0) * 3 + rng.normal(0, 0.3, len(frames))
    rot = np.array([170, 175, -178, -170, 179, 160, -175], float)
    return Document.from_dict({
        "format": "inbetween", "version": 2, "fps": 24, "frame_start": 1, "frame_end": 40,
        "objects": [{"name": "ball", "kind": "circle", "radius": 0.5}],
        "tracks": [
            {"target": "ball/location.y",
             "keys": [{"frame": int(f), "value": float(v)}
                      for f, v in zip(frames, ys, strict=True)]},
            {"target": "ball/location.x",
             "keys": [{"frame": f, "value": 2.0} for f in (1, 10, 20, 30)]},
            {"target": "ball/rotation",
             "keys": [{"frame": 1 + 5 * i, "value": float(v)} for i, v in enumerate(rot)]},
        ]}, "<noisy>")


@pytest.fixture
def ui(open_editor):
    return open_tall(open_editor, noisy_doc())


def values(fc):
    return np.array([k.value for k in fc.keys])


def frames(fc):
    return np.array([k.frame for k in fc.keys])


def run_from_menu(ui, tool, settings=None):
    x0, y0, x1, y1 = ui.rect("graph:canvas")
    ui.move_mouse(round(x1 - 60), round(y1 - 30))
    ui.key("s", mods=("alt",))
    ui.click(f"menu:cleanup:{tool}")
    if cleanup_ops.TOOLS[tool].params:
        ui.frames(2)
        for name, text in (settings or {}).items():
            ui.double_click(f"cleanup:param:{name}")
            ui.key("a", mods=("ctrl",))
            ui.type_text(text)
        ui.click("cleanup:apply")


def test_smooth_gaussian_from_the_menu_is_the_pure_function(ui):
    from spline.smooth import smooth_gaussian

    state = ui.state
    state.selection.keys = {(0, k) for k in range(40)}
    want = smooth_gaussian(copy_curve(state.fcurve(0)), list(range(40)))
    before = values(state.fcurve(0))
    run_from_menu(ui, "smooth_gaussian")
    got = values(state.fcurve(0))
    assert np.allclose(got, values(want))
    assert np.abs(np.diff(got, 2)).mean() < np.abs(np.diff(before, 2)).mean()  # smoother
    state.undo()
    assert np.allclose(values(state.fcurve(0)), before)
    assert not state.history.can_undo


def test_decimate_by_ratio_with_a_typed_setting(ui):
    from spline.decimate import decimate

    state = ui.state
    state.selection.keys = {(0, k) for k in range(40)}
    want = decimate(copy_curve(state.fcurve(0)), list(range(40)), ratio=0.5)
    run_from_menu(ui, "decimate_ratio", {"ratio": "0.5"})
    assert np.allclose(frames(state.fcurve(0)), frames(want))
    assert len(state.fcurve(0).keys) < 40


def test_a_ratio_outside_0_to_1_changes_nothing(ui):
    state = ui.state
    state.selection.keys = {(0, k) for k in range(40)}
    before = state.text()
    assert cleanup_ops.run_tool(state, "decimate_ratio", {"ratio": 1.5}) == 0
    assert state.text() == before and not state.history.can_undo
    assert any("nothing changed" in m and "ratio" in m for m in state.message_log)


def test_clean_channels_drops_a_constant_channel_to_one_key(ui):
    state = ui.state
    state.selection.keys = {(1, 0)}
    run_from_menu(ui, "clean_channels")
    x = state.doc.track_for("ball/location.x")
    assert [k.value for k in x.fcurve.keys] == [2.0]  # 2.0 is not the default 0: kept
    assert len(state.doc.tracks) == 3


def test_angle_filter_unwraps_the_rotation(ui):
    state = ui.state
    rot_index = 2
    state.selection.keys = {(rot_index, 0)}
    raw = values(state.fcurve(rot_index))
    run_from_menu(ui, "angle_filter")
    got = values(state.fcurve(rot_index))
    assert np.allclose(got, np.rad2deg(np.unwrap(np.deg2rad(raw))))
    assert np.allclose(values(state.fcurve(0))[:3], values(noisy_doc().tracks[0].fcurve)[:3])


def test_bake_keys_from_the_timeline_makes_breakdowns(open_editor):
    from app.editor.key_types import key_type_of

    ui = open_editor(noisy_doc(), size=(1280, 1080))
    state = ui.state
    state.selection.keys = {(1, 1), (1, 2)}  # location.x keys at frames 10 and 20
    x0, y0, x1, y1 = ui.rect("timeline:keys")
    ui.move_mouse(round(x1 - 60), round(y1 - 10))
    ui.key("s", mods=("alt",))
    ui.click("menu:cleanup:bake_keys")
    keys = state.doc.track_for("ball/location.x").fcurve.keys
    assert [k.frame for k in keys] == [1, 10, *range(11, 20), 20, 30]
    assert {key_type_of(k) for k in keys if 10 < k.frame < 20} == {"breakdown"}
    assert state.history.labels == ["Bake Keys"]
