"""Keys → glTF animation samplers: float32 seconds, quaternions, tangents per second.

Time in seconds is ``(frame − start) / fps``. Channels whose keys fall on the
same times share one input accessor. Exact STEP / LINEAR rotations arrive as
angles and are written as quaternions; CUBICSPLINE outputs are (in-tangent,
value, out-tangent) triples with the tangents scaled from per frame to per
second. Whatever float32 cannot hold (keys that merge into one time, values
that overflow) is an :class:`ExportError` naming the channel.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.interchange.gltf_angles import quaternions
from app.interchange.gltf_channels import Channel, ExportError, SampledKeys
from app.interchange.gltf_io import FLOAT, GltfBuilder
from app.interchange.gltf_measure import worst_error


@dataclass
class ChannelReport:
    """How one animation channel was written."""

    node: str
    path: str  # translation | rotation | scale
    interpolation: str  # STEP | LINEAR | CUBICSPLINE
    keys: int
    exact: bool
    tolerance: float  # absolute (degrees for rotation); 0 for exact channels
    worst: float | None = None  # measured error of the written keys (when asked), same units


def channel_error(channel: Channel, reason) -> ExportError:
    """``reason`` as one line about ``channel`` ("bone 'rig/arm': rotation: …")."""
    what = "bone" if "/" in channel.node_name else "object"  # object names have no "/"
    return ExportError(f"{what} {channel.node_name!r}: {channel.path}: {reason}")


def output_values(channel: Channel, keys: SampledKeys, fps: float) -> np.ndarray:
    """The sampler output of ``keys``: values, quaternions or CUBICSPLINE triples."""
    values = keys.values
    if channel.path == "rotation" and values.shape[1] == 1:
        return quaternions(values[:, 0])  # exact STEP / LINEAR angles (cubic ones are
        # fitted on quaternions and arrive with four components)
    if keys.interpolation != "CUBICSPLINE":
        return values
    # Tangents are per second in glTF: d/dt = fps · d/dframe.
    a = keys.in_tangents * fps
    b = keys.out_tangents * fps
    return np.stack([a, values, b], axis=1).reshape(-1, values.shape[1])


def write_animation(builder: GltfBuilder, channels: list[Channel],
                    keys: list[SampledKeys | None], start: float, end: float,
                    fps: float, measure: bool = False) -> list[ChannelReport]:
    """One animation with a sampler per channel that has keys; how each was written
    (with ``measure``, also the worst error of each as played, see :mod:`.gltf_measure`)."""
    samplers, targets, reports = [], [], []
    input_cache: dict[bytes, int] = {}
    for channel, ks in zip(channels, keys, strict=True):
        if ks is None:
            continue
        seconds = ((ks.frames - start) / fps).astype(np.float32)
        if np.any(np.diff(seconds) <= 0):
            k = int(np.argmax(np.diff(seconds) <= 0))
            raise channel_error(
                channel, f"keys at frames {ks.frames[k]:g} and {ks.frames[k + 1]:g} are "
                f"the same time in glTF's float32 seconds ({seconds[k]:g} s); export a "
                "shorter range (--frames) or fewer frames per second")
        key = seconds.tobytes()
        if key not in input_cache:
            input_cache[key] = builder.add_accessor(seconds, FLOAT, "SCALAR", bounds=True)
        output = output_values(channel, ks, fps)
        with np.errstate(over="ignore", invalid="ignore"):
            stored = output.astype(np.float32)
        if not np.isfinite(stored).all():
            raise channel_error(channel, "has values beyond float32 (glTF's numbers)")
        out_type = "VEC4" if channel.path == "rotation" else "VEC3"
        samplers.append({
            "input": input_cache[key],
            "output": builder.add_accessor(output, FLOAT, out_type),
            "interpolation": ks.interpolation,
        })
        targets.append({"sampler": len(samplers) - 1,
                        "target": {"node": channel.node, "path": channel.path}})
        worst = worst_error(channel, ks, output, start, end, fps) if measure else None
        reports.append(ChannelReport(channel.node_name, channel.path, ks.interpolation,
                                     len(ks.frames), ks.exact, ks.tolerance, worst))
    if targets:
        builder.append("animations", {"name": "animation", "samplers": samplers,
                                      "channels": targets})
    return reports


def channel_lines(reports: list[ChannelReport]) -> list[str]:
    """One line per channel for ``--verbose``: sampler, keys, tolerance, worst error."""
    lines = []
    for r in reports:
        unit = "°" if r.path == "rotation" else ""
        how = "exact" if r.exact else f"tolerance {r.tolerance:.3g}{unit}"
        worst = "" if r.worst is None else f", worst error {r.worst:.3g}{unit}"
        lines.append(f"  {r.node} {r.path}: {r.interpolation}, {r.keys} keys, {how}{worst}")
    return lines
