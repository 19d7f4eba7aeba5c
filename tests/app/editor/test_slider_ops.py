"""The slider operators (Alt+D) in the Graph Editor and the Dope Sheet, driven like a user:
values checked against Blender's formulas (animator-tools.md §2) computed here."""

from __future__ import annotations

import pytest
from editor_helpers import open_tall, type_number

from app.editor import modal_ops, slider_ops


@pytest.fixture
def ui(open_editor, panel_doc):
    return open_tall(open_editor, panel_doc, collapsed=["box"])


def values(ui, t=0):
    return [k.value for k in ui.state.fcurve(t).keys]


def hover(ui, panel):
    x0, y0, x1, y1 = ui.rect("timeline:keys" if panel == "timeline" else "graph:canvas")
    ui.move_mouse(round(x1 - 60), round(y1 - 30))


def start_from_menu(ui, panel, name):
    hover(ui, panel)
    ui.key("d", mods=("alt",))
    ui.click(f"menu:slider:{name}")
    assert modal_ops.active(ui.state, panel) is not None


# key 2 of track 0 is (24, 0); its neighbours are L = (12, 4) and R = (36, 2).
VL, VR, V, TL, TR, T = 4.0, 2.0, 0.0, 12.0, 36.0, 24.0


def breakdown(f):
    return VL + (VR - VL) * (f + 1) / 2


def blend_to_neighbor(f):
    return V + (VL - V) * abs(f) if f < 0 else V + (VR - V) * f


def push_pull(f):
    lin = VL + (VR - VL) * (T - TL) / (TR - TL)
    return lin + (V - lin) * f


@pytest.mark.parametrize("panel", ["timeline", "graph"])
@pytest.mark.parametrize("name,typed,formula", [
    ("breakdown", "50", breakdown), ("blend_to_neighbor", "-50", blend_to_neighbor),
    ("push_pull", "200", push_pull)])
def test_typed_percentage_applies_blenders_formula_in_one_undo_step(ui, panel, name, typed,
                                                                    formula):
    state = ui.state
    state.selection.keys = {(0, 2)}
    start_from_menu(ui, panel, name)
    type_number(ui, typed)
    ui.key("enter")
    assert modal_ops.active(state) is None
    want = formula(float(typed) / 100)
    assert values(ui) == pytest.approx([0, 4, want, 2])
    assert [k.frame for k in state.fcurve(0).keys] == [1, 12, 24, 36]  # times stay
    state.undo()
    assert values(ui) == [0, 4, 0, 2]
    assert not state.history.can_undo


def test_live_preview_follows_the_mouse_and_escape_cancels(ui):
    state = ui.state
    original = state.text()
    state.selection.keys = {(0, 2)}
    start_from_menu(ui, "timeline", "breakdown")
    x, y = ui.mouse
    ui.move_mouse(x + slider_ops.PX_PER_UNIT * 0.5, y)
    assert values(ui)[2] == pytest.approx(breakdown(0.5))
    ui.move_mouse(x - slider_ops.PX_PER_UNIT * 0.5, y)
    assert values(ui)[2] == pytest.approx(breakdown(-0.5))
    ui.key("escape")
    assert state.text() == original
    assert not state.history.can_undo


def test_a_drag_is_one_undo_step(ui):
    state = ui.state
    state.selection.keys = {(0, 1), (0, 2)}  # one run: L = key 0 (0), R = key 3 (2)
    start_from_menu(ui, "graph", "scale_average")
    x, y = ui.mouse
    for dx in (20, 60, 125):  # factor 1 + 125/250 = 1.5
        ui.move_mouse(x + dx, y)
    ui.key("enter")
    mean = (4 + 0) / 2
    assert values(ui) == pytest.approx([0, mean + (4 - mean) * 1.5, mean + (0 - mean) * 1.5, 2])
    state.undo()
    assert values(ui) == [0, 4, 0, 2]
    assert not state.history.can_undo


def test_ease_never_overshoots(ui):
    state = ui.state
    state.selection.keys = {(0, 2)}
    start_from_menu(ui, "timeline", "ease")
    type_number(ui, "300")
    ui.key("enter")
    v = values(ui)[2]
    assert min(VL, VR) - 1e-9 <= v <= max(VL, VR) + 1e-9


def test_without_selected_keys_nothing_starts(ui):
    state = ui.state
    state.selection.keys = set()
    assert not slider_ops.begin(state, "timeline", "breakdown", (0, 0))
    assert modal_ops.active(state) is None
