"""The slider operators (Blender's Blend to Neighbor, Breakdown, Ease, Push Pull, Scale
Average, Blend Offset) as modal operators in the Graph Editor and the Dope Sheet.

The formulas are :mod:`spline.sliders` (pure functions that return a new curve); this
module only turns the mouse into a factor: dragging sideways moves it by 1 per
``PX_PER_UNIT`` pixels from the slider's start value, Ctrl rounds it to steps of 0.1, a
typed number is a percentage (Blender's), Esc cancels, Enter / a click applies. Every
preview starts again from a copy of the curves as they were, so nothing drifts.
"""

from __future__ import annotations

from imgui_bundle import imgui

from app.editor import modal_ops
from app.editor.cleanup_ops import property_default
from app.editor.panel_common import editable_keys
from app.editor.state import EditorState

PX_PER_UNIT = 250.0  # mouse pixels per 1.0 of factor (a -1..1 slider spans 500 px)
CTRL_STEP = 0.1
SLIDER_POPUP = "##slider_ops"


def sliders() -> dict:
    """Name -> spec of every slider operator (``spline.sliders.SLIDERS``)."""
    from spline.sliders import SLIDERS

    return SLIDERS


class SliderOperator:
    """One slider operator over the selected keys of every track."""

    def __init__(self, state: EditorState, name: str, keys, mouse: tuple[float, float]) -> None:
        from spline.curve_edit import copy_curve

        self.name = name
        self.spec = sliders()[name]
        self.label = self.spec.label
        self.state = state
        by_track: dict[int, list[int]] = {}
        for t, k in sorted(keys):
            by_track.setdefault(t, []).append(k)
        self.selected = by_track
        self.originals = {t: list(state.fcurve(t).keys) for t in by_track}
        self.sources = {t: copy_curve(state.fcurve(t)) for t in by_track}
        self.x0 = float(mouse[0])
        self.factor = float(self.spec.start)
        # Blend to Default blends toward each property's static default.
        self.options = {t: ({"default": property_default(state.doc.tracks[t].target) or 0.0}
                            if name == "blend_to_default" else {}) for t in by_track}

    @property
    def tracks(self) -> set[int]:
        return set(self.originals)

    def factor_for(self, mouse, ctrl: bool, typed: float | None) -> float:
        if typed is not None:
            factor = typed / 100.0
        else:
            factor = self.spec.start + (mouse[0] - self.x0) / PX_PER_UNIT
            if ctrl:
                factor = round(factor / CTRL_STEP) * CTRL_STEP
        if not self.spec.overshoot:
            factor = min(max(factor, self.spec.minimum), self.spec.maximum)
        return float(factor)

    def preview(self, mouse, ctrl: bool, typed: float | None) -> str:
        from spline.sliders import apply_slider

        self.factor = self.factor_for(mouse, ctrl, typed)
        for t, src in self.sources.items():
            new = apply_slider(self.name, src, self.selected[t], self.factor, **self.options[t])
            self.state.fcurve(t).keys[:] = new.keys
        return f"{self.label}: {self.factor * 100:.0f} %"

    def restore(self) -> None:
        for t, keys in self.originals.items():
            self.state.fcurve(t).keys[:] = keys

    def refusal(self, typed: float | None) -> str | None:
        return None


def begin(state: EditorState, panel: str, name: str, mouse: tuple[float, float]) -> bool:
    """Start the slider operator ``name`` on the selected keys in ``panel``."""
    keys = editable_keys(state)
    if not keys:
        state.notify("Select keys first: the slider operators change the selected keys")
        return False
    modal_ops.start(state, panel, SliderOperator(state, name, keys, mouse), mouse)
    return True


def menu_items(state: EditorState, panel: str) -> None:
    """One item per slider operator (a menu body: the Alt+D pop-up, the context menu)."""
    enabled = bool(editable_keys(state))
    for name, spec in sliders().items():
        if imgui.menu_item(spec.label, "", False, enabled)[0]:
            mouse = imgui.get_io().mouse_pos
            begin(state, panel, name, (mouse.x, mouse.y))
        state.record_item(f"menu:slider:{name}")


def popup(state: EditorState, panel: str) -> None:
    """The Alt+D pop-up, if open (opened with ``imgui.open_popup(SLIDER_POPUP)``)."""
    if imgui.begin_popup(SLIDER_POPUP):
        imgui.text_disabled("Blend")
        menu_items(state, panel)
        imgui.end_popup()
