"""S: scale the selected keys (Blender's Time Scale in the Dope Sheet, Resize in the
Graph Editor), as a modal operator (:mod:`app.editor.modal_ops`).

Dope Sheet: frames scale about the current frame, x' = (x - pivot) * s + pivot; handles
are translated with their keys, not scaled, and values stay (Blender's TIME_SCALE).
Graph Editor: frames and values scale about the pivot (the median of the selected keys,
or the 2-D cursor: current frame, cursor value); handles scale with them. The factor is
the mouse's distance from the pivot over its distance when S was pressed; Ctrl rounds it
to steps of 0.1; a typed number is the factor. The scaling itself is
:func:`spline.retime.scale_time`: a scaled key landing on an unselected one replaces it,
as in Blender.
"""

from __future__ import annotations

import numpy as np

from app.editor.panel_common import curves_of
from app.editor.state import EditorState

MIN_REFERENCE_PX = 10.0  # below this the start distance is too small to divide by
MIN_MOUSE_FACTOR = 0.01  # the mouse never scales keys onto one frame (or flips them)
CTRL_STEP = 0.1


def scaled(x: float, pivot: float, factor: float) -> float:
    """x scaled about pivot."""
    return (x - pivot) * factor + pivot


class ScaleKeys:
    """Scale keys (references ``(track, key)``) about ``pivot`` = (frame, value).

    ``axes``: "time" (Dope Sheet: frames only, handles translated), or "both" / "frame" /
    "value" (Graph Editor: handles scaled on the same axes). ``to_screen(frame, value)``
    gives the pivot's pixel, to measure the mouse against. The frames are scaled by
    :func:`spline.retime.scale_time` (a key landing on an unselected one replaces it,
    as Blender's); ``snap_frames`` then puts the scaled keys on whole frames.
    """

    label = "Scale keys"

    def __init__(self, state: EditorState, keys, pivot: tuple[float, float], axes: str,
                 to_screen, mouse: tuple[float, float], snap_frames: bool) -> None:
        from spline.curve_edit import copy_curve

        self.curves = curves_of(state)
        self.pivot = (float(pivot[0]), float(pivot[1]))
        self.axes = axes
        self.to_screen = to_screen
        self.snap_frames = snap_frames
        self.selected: dict[int, list[int]] = {}
        for t, k in sorted(keys):
            self.selected.setdefault(t, []).append(k)
        self.originals = {t: list(self.curves[t].keys) for t in self.selected}
        self.sources = {t: copy_curve(self.curves[t]) for t in self.selected}
        px, py = to_screen(*self.pivot)
        self.reference = self._distance(mouse, (px, py))
        self.factor = 1.0

    def _distance(self, mouse, pivot_px) -> float:
        if self.axes == "time":
            return abs(mouse[0] - pivot_px[0])
        return float(np.hypot(mouse[0] - pivot_px[0], mouse[1] - pivot_px[1]))

    @property
    def tracks(self) -> set[int]:
        return set(self.originals)

    def factor_for(self, mouse, ctrl: bool, typed: float | None) -> float:
        if typed is not None:
            return typed
        px, py = self.to_screen(*self.pivot)
        now = self._distance(mouse, (px, py))
        ref = self.reference if self.reference >= MIN_REFERENCE_PX else 100.0
        factor = max(now / ref, MIN_MOUSE_FACTOR)
        if ctrl:
            factor = max(round(factor / CTRL_STEP) * CTRL_STEP, CTRL_STEP)
        return factor

    def preview(self, mouse, ctrl: bool, typed: float | None) -> str:
        self._constrain()
        factor = self.factor_for(mouse, ctrl, typed)
        self.restore()
        if factor > 0:
            self.apply(factor)
        self.factor = factor
        return f"Scale: {factor:.3f}" + ("" if self.axes in ("time", "both") else
                                          f" along {self.axes}")

    def _constrain(self) -> None:
        """Graph Editor: X scales only frames, Y only values, pressed again both (Blender)."""
        if self.axes == "time":
            return
        from imgui_bundle import imgui

        for key, axis in ((imgui.Key.x, "frame"), (imgui.Key.y, "value")):
            if imgui.is_key_pressed(key, False):
                self.axes = "both" if self.axes == axis else axis

    def refusal(self, typed: float | None) -> str | None:
        if typed is not None and not typed > 0:
            return f"Scale keys: the factor must be greater than 0 (typed {typed:g}); " \
                   "nothing changed"
        return None

    def apply(self, factor: float) -> None:
        """Scale every selected key from its original place (the caller runs update())."""
        for t, src in self.sources.items():
            self.curves[t].keys[:] = self.scaled_curve(src, self.selected[t], factor).keys

    def scaled_curve(self, src, selected: list[int], factor: float):
        from spline.curve_edit import copy_curve, move_key_frame
        from spline.retime import scale_time

        pf, pv = self.pivot
        curve = copy_curve(src)
        if self.axes in ("both", "value"):  # values (and handle values) about the pivot value
            for i in selected:
                key = curve.keys[i]
                key.value = scaled(key.value, pv, factor)
                for side in ("handle_left", "handle_right"):
                    h = getattr(key, side)
                    if h is not None:
                        setattr(key, side, (h[0], scaled(h[1], pv, factor)))
        if self.axes == "value":
            curve.update()
            return curve
        mode = "translate" if self.axes == "time" else "scale"
        out = scale_time(curve, factor, pf, selected, handles=mode)
        if self.snap_frames:
            from app.editor.key_edit import find_key

            # The scaled keys sit at their scaled frames (scale_time removed any other key
            # there): find them by frame and put them on whole frames, handles along.
            targets = [scaled(src.keys[i].frame, pf, factor) for i in selected]
            found = [find_key(out, f) for f in targets]
            for k in {k for k in found if k is not None}:
                move_key_frame(out.keys[k], float(round(out.keys[k].frame)))
            out.update()
        return out

    def restore(self) -> None:
        for t, keys in self.originals.items():
            self.curves[t].keys[:] = keys


def median_pivot(state: EditorState, keys) -> tuple[float, float]:
    """Blender's "Median Point" pivot: the centroid (mean) of the keys."""
    pts = np.array([(state.fcurve(t).keys[k].frame, state.fcurve(t).keys[k].value)
                    for t, k in keys], dtype=float)
    return float(pts[:, 0].mean()), float(pts[:, 1].mean())
