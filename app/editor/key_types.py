"""Key types (Blender's keyframe / breakdown / moving hold / extreme / jitter / generated):
how each is drawn in the Dope Sheet, and R, which sets the type of the selected keys.

The type is a label for the animator (evaluation ignores it, as Blender's does): the
Dope Sheet draws each type as a diamond of its own size and colour, with Blender's
theme colours and size ratios (reference: animator-tools.md §1).
"""

from __future__ import annotations

from dataclasses import dataclass

from imgui_bundle import imgui

from app.editor.panel_common import editable_keys
from app.editor.playback import rgba
from app.editor.state import EditorState
from spline.curve_edit import key_type_of
from spline.vocabulary import DEFAULT_KEY_TYPE, KEY_TYPES

KEY_TYPE_POPUP = "##key_type"

LABELS = {"keyframe": "Keyframe", "breakdown": "Breakdown", "moving_hold": "Moving Hold",
          "extreme": "Extreme", "jitter": "Jitter", "generated": "Generated"}


def _hex(code: str, alpha: float = 1.0) -> int:
    return rgba(int(code[0:2], 16) / 255, int(code[2:4], 16) / 255, int(code[4:6], 16) / 255,
                alpha)


@dataclass(frozen=True)
class KeyTypeStyle:
    """A key type's diamond: size relative to a keyframe's, fill unselected / selected."""

    size: float
    fill: int
    fill_selected: int


# Blender's ratios (keyframes_draw.cc) and default theme fills. Blender's theme value of
# "generated" is not documented; a dim grey (unselected) / dull orange (selected) keeps
# it quieter than the keys an animator set by hand.
STYLES: dict[str, KeyTypeStyle] = {
    "keyframe": KeyTypeStyle(1.0, _hex("E8E8E8"), _hex("FFBE33")),
    "breakdown": KeyTypeStyle(0.85, _hex("B3DBE8"), _hex("54BFED")),
    "moving_hold": KeyTypeStyle(0.925, _hex("5C5656"), _hex("FFAF23")),
    "extreme": KeyTypeStyle(1.2, _hex("E8B3CC"), _hex("F28080")),
    "jitter": KeyTypeStyle(0.8, _hex("94E575"), _hex("61C042")),
    "generated": KeyTypeStyle(0.75, _hex("8C8C8C"), _hex("A28962")),
}


def style_of(key_type: str) -> KeyTypeStyle:
    return STYLES.get(key_type, STYLES[DEFAULT_KEY_TYPE])


def set_key_type(state: EditorState, key_type: str) -> int:
    """Give every selected key of an unlocked track ``key_type``: one undo step.
    Returns how many keys changed (0: nothing recorded)."""
    if key_type not in KEY_TYPES:
        raise ValueError(f"unknown key type {key_type!r}")
    refs = sorted(editable_keys(state))
    change = [(t, k) for t, k in refs
              if k < len(state.fcurve(t).keys) and key_type_of(state.fcurve(t).keys[k]) != key_type]
    if not change:
        return 0
    with state.edit(f"Set key type: {LABELS[key_type]}"):
        for t, k in change:
            state.fcurve(t).keys[k].key_type = key_type
        state.touch(sorted({t for t, _ in change}))
    return len(change)


def menu_key_type(state: EditorState) -> None:
    """The R menu's body: one item per type (a diamond of its colour before the name)."""
    imgui.text_disabled("Set Keyframe Type")
    enabled = bool(editable_keys(state))
    for kind in KEY_TYPES:
        if imgui.menu_item(LABELS[kind], "", False, enabled)[0]:
            set_key_type(state, kind)
        state.record_item(f"menu:key_type:{kind}")
        lo, hi = imgui.get_item_rect_min(), imgui.get_item_rect_max()
        r = 4.0 * style_of(kind).size
        cx, cy = hi.x - 10.0, (lo.y + hi.y) / 2
        dl = imgui.get_window_draw_list()
        dl.add_quad_filled((cx - r, cy), (cx, cy - r), (cx + r, cy), (cx, cy + r),
                           style_of(kind).fill)


def popup(state: EditorState) -> None:
    """Draw the R pop-up if it is open (opened with ``imgui.open_popup(KEY_TYPE_POPUP)``)."""
    if imgui.begin_popup(KEY_TYPE_POPUP):
        menu_key_type(state)
        imgui.end_popup()
