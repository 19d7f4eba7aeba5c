"""Helpers for the editor tests that drive the Timeline / Dope Sheet: the editor opened
tall enough for every row, whole-pixel key positions, the pointer over the keys, typed
numbers. (Clicks at world points are :mod:`authoring_helpers`'.)"""

from __future__ import annotations

from app.editor import dope_sheet as ds


def open_tall(open_editor, doc, collapsed=()):
    """The editor on ``doc`` at 1280×1080 (the Timeline shows every row of a small
    document), the objects named in ``collapsed`` folded in the Dope Sheet, settled."""
    ui = open_editor(doc, size=(1280, 1080))
    ds.ui_for(ui.state).collapsed.update(collapsed)
    ui.frames(2)
    return ui


def whole(x: float) -> float:
    """ImGui floors mouse positions to whole pixels: aim at whole pixels."""
    return float(round(x))


def key_px(ui, t, k):
    """The whole-pixel screen point of key ``k`` of track ``t`` in the Dope Sheet."""
    x, y = ds.key_screen_pos(ui.state, t, k)
    return whole(x), whole(y)


def frames_of(ui, t):
    return [k.frame for k in ui.state.fcurve(t).keys]


def hover_sheet(ui):
    """The pointer over the Dope Sheet's keys area, away from any key."""
    x0, y0, x1, y1 = ui.rect("timeline:keys")
    ui.move_mouse(whole(x1 - 40), whole(y1 - 20))


def type_number(ui, text):
    """Type ``text`` (digits, ``-``, ``.``) as a modal operator's numeric input."""
    for ch in text:
        ui.key({"-": "minus", ".": "period"}.get(ch, f"_{ch}"))
