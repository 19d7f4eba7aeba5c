"""Export a document as a Lottie (Bodymovin JSON) animation.

The layer tree is the glTF exporter's node tree (:mod:`app.interchange.gltf_export`
builds it, and its channel sources say what each node property is at any
frame), so both formats agree on what an object's transform is: one layer
per object, auto-stretched objects as two (the stretch, then the rest),
squash folded into the scale. Each node becomes a Lottie layer under a
``camera`` null that maps world units to pixels:

* Lottie is y-down in pixels. The camera null scales by the pixels per unit
  (positively), and every layer below it is the document's transform
  conjugated by the flip ``F = diag(1, −1)``: position ``(x, −y)``, rotation
  ``−θ`` (Lottie turns clockwise on screen), scale ``100 · (sx, sy)`` %,
  shape points ``(x, −y)``. ``CTM = camera · F L₁ F · F L₂ F ⋯ = camera · F · L₁ L₂ ⋯ · F``.
* Curves are written exactly where Lottie's per-key cubic-bezier easing can
  hold them (:mod:`.lottie_keys`), else resampled by
  :func:`app.interchange.resample.fit_many` within the tolerance (× the
  property's value range) into cubic keys whose time handles sit at 1/3 and
  2/3 — exactly the resampler's Hermite segments.
* Position is always split into x and y (Lottie's combined position eases
  along the path's arc length, which no per-axis curve survives).

What cannot be represented is named in ``LottieResult.warnings`` (one line
each); with ``strict=True`` the first is a :class:`LottieError`.
"""

from __future__ import annotations

import base64
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from app.interchange import DEFAULT_TOLERANCE, as_document, frame_range
from app.interchange.lottie_keys import (
    Point,
    curve_points,
    hermite_points,
    lottie_keys,
    merge_points,
)
from app.interchange.lottie_layers import LayerBuilder

#: Lottie version string written (lottie-web treats older ones with legacy fixes).
BODYMOVIN_VERSION = "5.12.0"
#: The output suffix that selects a dotLottie archive instead of plain JSON.
DOTLOTTIE_SUFFIX = ".lottie"
#: Default composition size: the renderer's default (``inbetween render``).
DEFAULT_SIZE = (1280, 720)
# Samples per frame when checking that an opacity curve stays inside 0..1
# (the scene clips it, a Lottie key would not).
OPACITY_CHECKS_PER_FRAME = 8


class LottieError(ValueError):
    """The document cannot be written as Lottie (with ``strict``: not exactly)."""


@dataclass
class LottieResult:
    """What :func:`build_lottie` / :func:`export_lottie` made."""

    animation: dict
    warnings: list[str] = field(default_factory=list)
    layers: int = 0
    keys: int = 0
    exact: int = 0  # animated properties written exactly
    resampled: int = 0  # animated properties resampled


@dataclass
class _Prop:
    """One animated Lottie property before fitting: a target dict slot to fill."""

    slot: tuple[dict, str]  # (dict, key) receiving {"a": .., "k": ..}
    scale: np.ndarray
    offset: np.ndarray
    points: list[Point] | None = None
    resampling: object | None = None  # gltf_export.Resampling
    static: np.ndarray | None = None


def build_lottie(doc, *, base_dir: Path | None = None, strict: bool = False,
                 size: tuple[int, int] = DEFAULT_SIZE, tolerance: float = DEFAULT_TOLERANCE,
                 frames: tuple[float, float] | None = None) -> LottieResult:
    """The Lottie animation of ``doc`` (a Document or its dict) as a JSON-ready dict.

    Raises
    ------
    LottieError
        when the document cannot be exported, or (``strict``) would lose anything.
    """
    from app.interchange.gltf_channels import ExportError
    from app.interchange.resample import NonFiniteError
    from app.limits import LimitError

    doc = as_document(doc)
    try:
        start, end = frame_range(doc, frames)
        builder = LayerBuilder(doc, start, end, tolerance, base_dir, size)
        builder.build()
        props = [_plan(builder, spec, start, end, tolerance) for spec in builder.animated]
        _fit(props)
    except (ExportError, LimitError, NonFiniteError) as err:
        raise LottieError(str(err)) from None
    keys, exact, resampled = builder.baked_keys + builder.spatial_keys, builder.spatial_props, 0
    for prop in props:
        keys += _write(prop, start)
        if prop.resampling is not None:
            resampled += 1
        elif prop.points is not None:
            exact += 1
    markers = timeline_markers(doc, start, end)
    if getattr(doc, "sound", None) is not None:
        builder.warnings.append(f"sound {doc.sound.path!r}: not exported (Lottie players "
                                "play no audio; play it beside the animation from frame "
                                f"{doc.sound.offset:g})")
    if strict and builder.warnings:
        more = len(builder.warnings) - 1
        raise LottieError(builder.warnings[0] + (f" (and {more} more)" if more else ""))
    op = end - start + 1.0
    animation = {
        "v": BODYMOVIN_VERSION, "nm": "Inbetween", "ddd": 0,
        "fr": float(doc.fps), "ip": 0, "op": _num(op),
        "w": int(size[0]), "h": int(size[1]),
        "assets": builder.assets, "layers": builder.layers, "markers": markers,
    }
    for layer in builder.layers:
        layer["op"] = _num(op)
    return LottieResult(animation, list(builder.warnings), len(builder.layers), keys,
                        exact, resampled)


def export_lottie(doc, out, *, base_dir: Path | None = None, strict: bool = False,
                  size: tuple[int, int] = DEFAULT_SIZE, tolerance: float = DEFAULT_TOLERANCE,
                  frames: tuple[float, float] | None = None) -> LottieResult:
    """Write ``doc`` as Lottie JSON to ``out`` (``-`` for standard output), atomically;
    an ``out`` ending in ``.lottie`` gets a dotLottie archive (:mod:`.dotlottie`).

    ``base_dir`` is the document's folder (textures are looked up only there
    and in the bundled assets). See :func:`build_lottie` for the rest.
    """
    from app.atomic import STDOUT, atomic_write_text
    from app.interchange.dotlottie import write_dotlottie

    result = build_lottie(doc, base_dir=base_dir, strict=strict, size=size,
                          tolerance=tolerance, frames=frames)
    dotlottie = out != STDOUT and Path(out).suffix.lower() == DOTLOTTIE_SUFFIX
    try:
        if dotlottie:
            write_dotlottie(result.animation, out)
            return result
        text = json.dumps(result.animation, separators=(",", ":"), allow_nan=False)
    except ValueError:
        raise LottieError("a value is not a finite number (the transforms overflow)") from None
    atomic_write_text(out, text)
    return result


def timeline_markers(doc, start: float, end: float) -> list[dict]:
    """The document's markers inside the exported frames as Lottie markers (``tm`` in
    composition frames, ``cm`` the name, ``dr`` 0: a marker names a frame, not a span)."""
    return [{"tm": _num(m.frame - start), "cm": m.name, "dr": 0}
            for m in getattr(doc, "markers", []) if start <= m.frame <= end]


def image_data_url(png: bytes) -> str:
    """An embedded image's ``p`` (with ``e: 1``)."""
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


# ----------------------------------------------------------------------------
# Properties
# ----------------------------------------------------------------------------


def _plan(builder, spec, start: float, end: float, tolerance: float) -> _Prop:
    """Exact points for a property where its curves allow, else its resampling."""
    from app.interchange.gltf_channels import Channel
    from app.interchange.gltf_resample import plan_keys

    prop = _Prop(spec.slot, np.asarray(spec.scale, dtype=np.float64),
                 np.asarray(spec.offset, dtype=np.float64))
    if spec.components is not None and all(c.curve is None for c in spec.components):
        prop.static = np.array([c.offset for c in spec.components])  # not animated after all
        return prop
    if spec.components is not None and all(spec.exact_ok):
        parts = []
        for comp in spec.components:
            if comp.curve is None:
                parts.append(0.0)
            else:
                points = curve_points(comp.curve, start, end)
                if points is None:
                    parts = None
                    break
                parts.append(points)
        if parts is not None:
            merged = merge_points(parts)
            if merged is not None:
                comp_scale = np.array([c.scale for c in spec.components])
                comp_offset = np.array([c.offset for c in spec.components])
                prop.offset = prop.scale * comp_offset + prop.offset
                prop.scale = prop.scale * comp_scale
                prop.points = merged
                return prop
    channel = Channel(0, spec.name, "value", spec.sample, None, spec.curves)
    plan = plan_keys(channel, start, end, tolerance, builder.fps)
    if plan is None:  # constant over the range
        prop.static = np.asarray(spec.sample(np.array([start])), dtype=np.float64).reshape(-1)
    else:
        prop.resampling = plan
    return prop


def _fit(props: list[_Prop]) -> None:
    """Run every resampling of the document together (fit_many's lockstep sweeps)."""
    from app.interchange.resample import fit_many

    pending = [p for p in props if p.resampling is not None]
    if not pending:
        return
    fitted = fit_many([p.resampling.problem for p in pending])
    for prop, keys in zip(pending, fitted, strict=True):
        prop.points = hermite_points(keys)


def _write(prop: _Prop, start: float) -> int:
    """Fill the property's slot; the number of keys written."""
    target, name = prop.slot
    scalar = prop.scale.shape == () or prop.scale.size == 1
    if prop.points is None or len(prop.points) < 2:
        value = prop.static if prop.points is None else prop.points[0].values
        value = prop.scale * np.asarray(value, dtype=np.float64) + prop.offset
        value = np.asarray(value).reshape(-1)
        target[name] = {"a": 0, "k": float(value[0]) if scalar else [float(v) for v in value]}
        return 0
    keys = lottie_keys(prop.points, start, prop.scale.reshape(-1), prop.offset.reshape(-1))
    target[name] = {"a": 1, "k": keys}
    return len(keys)


def _num(value: float):
    """Whole numbers as ints (as After Effects writes frame counts)."""
    return int(value) if float(value).is_integer() else float(value)
