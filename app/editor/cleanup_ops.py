"""The Clean Up menu of the Graph Editor and the Dope Sheet: Smooth (Gaussian,
Butterworth), Decimate (ratio, allowed error), Clean Channels, Bake (keys, channels),
Angle Filter. Each entry opens a small pop-up with the tool's settings (Blender's
defaults); Apply runs the pure function of ``spline/`` on every affected track as one
undo step. A refused setting (a ratio outside 0..1, a cutoff past Nyquist ...) is one
status-bar line and nothing changes.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from imgui_bundle import imgui

from app.editor import key_edit as ke
from app.editor import panel_common as pc
from app.editor.panel_common import editable_keys
from app.editor.state import EditorState
from app.vocabulary import BONE_PROPERTIES, OBJECT_PROPERTIES, parse_target

PARAMS_POPUP = "##cleanup_params"


@dataclass(frozen=True)
class Param:
    name: str
    label: str
    default: float
    minimum: float
    maximum: float
    integer: bool = False


@dataclass(frozen=True)
class CleanupTool:
    """``run(curve, selected, settings, context) -> FCurve | None`` (None: channel emptied).
    ``channels``: the tool works on whole channels, not on the selected keys only."""

    label: str
    params: tuple[Param, ...]
    run: Callable
    channels: bool = False
    only_rotation: bool = False


def _smooth_gaussian(curve, sel, p, ctx):
    from spline.smooth import smooth_gaussian

    return smooth_gaussian(curve, sel, factor=p["factor"], sigma=p["sigma"],
                           filter_width=int(p["filter_width"]))


def _smooth_butterworth(curve, sel, p, ctx):
    from spline.smooth import smooth_butterworth

    return smooth_butterworth(curve, sel, fps=ctx["fps"], cutoff=p["cutoff"],
                              order=int(p["order"]),
                              samples_per_frame=int(p["samples_per_frame"]), blend=p["blend"],
                              blend_in_out=int(p["blend_in_out"]))


def _decimate_ratio(curve, sel, p, ctx):
    from spline.decimate import decimate

    return decimate(curve, sel, ratio=p["ratio"])


def _decimate_error(curve, sel, p, ctx):
    from spline.decimate import decimate

    return decimate(curve, sel, error=p["error"])


def _clean_channel(curve, sel, p, ctx):
    from spline.clean import clean_channel

    return clean_channel(curve, threshold=p["threshold"], default=ctx["default"])


def _bake_keys(curve, sel, p, ctx):
    from spline.bake import bake_keys

    return bake_keys(curve, sel)


def _bake_channel(curve, sel, p, ctx):
    from spline.bake import bake_channel

    return bake_channel(curve, ctx["frame_start"], ctx["frame_end"], step=int(p["step"]))


def _angle_filter(curve, sel, p, ctx):
    from spline.angle_filter import filter_angles

    return filter_angles(curve)


TOOLS: dict[str, CleanupTool] = {
    "smooth_gaussian": CleanupTool("Smooth (Gaussian)", (
        Param("factor", "Factor", 1.0, 0.0, 1.0), Param("sigma", "Sigma", 0.33, 0.001, 10.0),
        Param("filter_width", "Filter Width", 6, 1, 64, True)), _smooth_gaussian),
    "smooth_butterworth": CleanupTool("Smooth (Butterworth)", (
        Param("cutoff", "Frequency Cutoff (Hz)", 3.0, 0.01, 1000.0),
        Param("order", "Filter Order", 4, 1, 32, True),
        Param("samples_per_frame", "Samples per Frame", 1, 1, 64, True),
        Param("blend", "Blend", 1.0, 0.0, 1.0),
        Param("blend_in_out", "Blend In/Out", 1, 0, 128, True)), _smooth_butterworth),
    "decimate_ratio": CleanupTool("Decimate (Ratio)", (
        Param("ratio", "Remove", 1 / 3, 0.0, 1.0),), _decimate_ratio),
    "decimate_error": CleanupTool("Decimate (Allowed Change)", (
        Param("error", "Max Error Margin", 0.01, 0.0, 1e6),), _decimate_error),
    "clean_channels": CleanupTool("Clean Channels", (
        Param("threshold", "Threshold", 0.001, 0.0, 1e6),), _clean_channel, channels=True),
    "bake_keys": CleanupTool("Bake Keys", (), _bake_keys),
    "bake_channels": CleanupTool("Bake Channels", (
        Param("step", "Step", 1, 1, 1000, True),), _bake_channel, channels=True),
    "angle_filter": CleanupTool("Angle Filter", (), _angle_filter, channels=True,
                                only_rotation=True),
}


@dataclass
class _Pending:
    tool: str = ""
    values: dict = field(default_factory=dict)
    shown: bool = False  # the pop-up has been open (closing it by a click outside cancels)
    panel: str = ""  # the panel whose window shows the pop-up


_pending = pc.PerEditor(lambda: [None])


def property_default(target: str) -> float | None:
    """The static default of a track's property (what Clean Channels drops a lone key at)."""
    try:
        _, bone, prop = parse_target(target)
    except ValueError:
        return None
    table = BONE_PROPERTIES if bone is not None else OBJECT_PROPERTIES
    value = table.get(prop)
    return float(value) if isinstance(value, (int, float)) else None


def affected(state: EditorState, tool: CleanupTool) -> dict[int, list[int] | None]:
    """Track -> selected key indices (None: the whole channel) the tool works on: the
    tracks with selected keys, plus (channel tools) the channels picked in a list."""
    out: dict[int, list[int] | None] = {}
    for t, k in sorted(editable_keys(state)):
        out.setdefault(t, []).append(k)
    if tool.channels:
        chosen = ke.selected_channels(state)
        for t, track in enumerate(state.doc.tracks):
            if (t in out or track.target in chosen) and not state.is_locked(t):
                out[t] = None
    if tool.only_rotation:
        out = {t: s for t, s in out.items()
               if parse_target(state.doc.tracks[t].target)[2] == "rotation"}
    return out


def run_tool(state: EditorState, name: str, values: dict | None = None) -> int:
    """Run a clean-up tool with ``values`` (default: its defaults) as one undo step.
    Returns the number of tracks changed; a refused setting posts one message and
    changes nothing (returns 0)."""
    tool = TOOLS[name]
    settings = {p.name: p.default for p in tool.params}
    settings.update(values or {})
    todo = affected(state, tool)
    if not todo:
        state.notify(f"{tool.label}: select keys (or channels) first")
        return 0
    doc = state.doc
    results = {}
    try:
        for t, sel in todo.items():
            ctx = {"fps": float(doc.fps), "frame_start": float(doc.frame_start),
                   "frame_end": float(doc.frame_end),
                   "default": property_default(doc.tracks[t].target)}
            results[t] = tool.run(state.fcurve(t), sel, settings, ctx)
    except ValueError as exc:
        state.notify(f"{tool.label}: {exc}; nothing changed")
        return 0
    with state.edit(tool.label):
        emptied = []
        for t, new in results.items():
            if new is None:
                emptied.append(t)
            else:
                state.fcurve(t).keys[:] = new.keys
        for t in sorted(emptied, reverse=True):
            del doc.tracks[t]
        state.touch(None if emptied else sorted(results))
    state.selection.clear_keys()
    if emptied:
        state.selection.active_track = None
    return len(results)


def menu_items(state: EditorState, panel: str) -> None:
    """The Clean Up menu's body: each item opens its settings pop-up in ``panel``."""
    for name, tool in TOOLS.items():
        if imgui.menu_item(tool.label + ("..." if tool.params else ""), "", False)[0]:
            if tool.params:
                _pending(state)[0] = _Pending(name, {p.name: p.default for p in tool.params},
                                              panel=panel)
            else:
                run_tool(state, name)
        state.record_item(f"menu:cleanup:{name}")


def popups(state: EditorState, panel: str) -> None:
    """Open and draw the settings pop-up of a tool chosen in ``panel`` (call once per
    frame in that panel's window)."""
    slot = _pending(state)
    pending = slot[0]
    if pending is None or pending.panel != panel:
        return
    if not imgui.is_popup_open(PARAMS_POPUP):
        if pending.shown:  # closed by a click outside or Esc: cancelled
            slot[0] = None
            return
        imgui.open_popup(PARAMS_POPUP)
    if not imgui.begin_popup(PARAMS_POPUP):
        return
    pending.shown = True
    tool = TOOLS[pending.tool]
    imgui.text(tool.label)
    for p in tool.params:
        imgui.set_next_item_width(120)
        if p.integer:
            _, v = imgui.input_int(p.label, int(pending.values[p.name]), 0, 0)
        else:
            _, v = imgui.input_float(p.label, float(pending.values[p.name]), 0.0, 0.0, "%.4g")
        pending.values[p.name] = v
        state.record_item(f"cleanup:param:{p.name}")
    if imgui.button("Apply"):
        values = dict(pending.values)
        slot[0] = None
        imgui.close_current_popup()
        run_tool(state, pending.tool, values)
    state.record_item("cleanup:apply")
    imgui.same_line()
    if imgui.button("Cancel"):
        slot[0] = None
        imgui.close_current_popup()
    state.record_item("cleanup:cancel")
    imgui.end_popup()
