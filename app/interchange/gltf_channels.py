"""What feeds a glTF channel, and its exact conversion where the tracks allow one.

A :class:`Channel` is one node property (translation, rotation or scale) with
the function that samples it and, when it is an affine function of tracks,
its :class:`Component` per dimension. :func:`exact_keys` writes such a channel
*exactly* when every track feeding it is piecewise cubic in time over the
range: bezier segments whose handles sit at 1/3 of the segment in time, linear
segments, flat stretches → CUBICSPLINE (keys at the union of the tracks' key
frames; a bezier split at another track's key frame is still a 1/3-handle
bezier); all linear → LINEAR; all constant → STEP. Everything else is left to
:mod:`app.interchange.gltf_resample`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

# Handles count as "at 1/3 of the segment" within this many frames per unit of
# frame magnitude: curves keep handles in float32 (as Blender does), which
# moves a handle typed at exactly 1/3 by up to ~6e-8 of its frame number.
THIRD_TOLERANCE = 1e-6
# A LINEAR rotation segment must turn less than 180° (slerp takes the short
# way round); longer ones are split into pieces of at most this many degrees.
MAX_SLERP_DEGREES = 120.0


class ExportError(ValueError):
    """The document cannot be exported (e.g. a missing texture)."""


@dataclass
class Component:
    """``scale · curve(frame) + offset`` (``offset`` alone when there is no curve)."""

    curve: object | None = None
    scale: float = 1.0
    offset: float = 0.0

    def evaluate(self, frames: np.ndarray) -> np.ndarray:
        if self.curve is None:
            return np.full(len(frames), self.offset)
        values = np.asarray(self.curve.evaluate(np.asarray(frames, dtype=np.float64)))
        return self.scale * values + self.offset


@dataclass
class Channel:
    """One glTF channel to write: its node, property and where its values come from.

    ``components`` is set when the channel is an affine function of tracks
    (the only case that can be written exactly); ``sample`` always gives the
    values: frames (n,) → (n, 3) for translation/scale, (n,) degrees for rotation.
    """

    node: int
    node_name: str
    path: str
    sample: Callable[[np.ndarray], np.ndarray]
    components: list[Component] | None
    curves: list = field(default_factory=list)  # every track curve involved (breakpoints)
    # A rotation that is a constant minus ``mirrors``'s (the inner node of an auto
    # stretch under its outer one): fitted alike, their errors cancel up to the
    # stretch's anisotropy (see gltf_tolerance).
    mirrors: Channel | None = None
    # Frames where the channel may kink besides its curves' keys (physics substeps).
    kinks: np.ndarray | None = None


# ----------------------------------------------------------------------------
# Exact conversion of piecewise-cubic tracks
# ----------------------------------------------------------------------------


def cycles_active(curve, side: str) -> bool:
    cycles = getattr(curve, "cycles", None)
    return bool(cycles) and cycles.get(side, "none") != "none"


def _segment_kind(curve, handles: np.ndarray, k: int, end_frame: float) -> str | None:
    """flat | linear | cubic | step for segment ``k`` of ``curve``; None if not cubic in time."""
    keys = curve.keys
    f0, f1 = keys[k].frame, keys[k + 1].frame
    v0, v1 = keys[k].value, keys[k + 1].value
    interpolation = keys[k].interpolation
    if interpolation == "constant":
        return "step" if v1 != v0 and f1 <= end_frame else "flat"
    if interpolation == "linear":
        return "linear" if v1 != v0 else "flat"
    if interpolation != "bezier":
        return "flat" if v1 == v0 else None  # an easing is b + c·f(t): flat when c = 0
    d = f1 - f0
    right, left = handles[k, 1], handles[k + 1, 0]
    tol = THIRD_TOLERANCE * max(1.0, abs(f0), abs(f1))
    if abs(right[0] - f0 - d / 3) > tol or abs(f1 - left[0] - d / 3) > tol:
        return None
    if right[1] == v0 and left[1] == v1 and v0 == v1:
        return "flat"
    return "cubic"


def _segment_slopes(curve, handles: np.ndarray, k: int) -> tuple[float, float]:
    """d value / d frame at the start and at the end of segment ``k`` (exact kinds only)."""
    keys = curve.keys
    f0, f1 = keys[k].frame, keys[k + 1].frame
    v0, v1 = keys[k].value, keys[k + 1].value
    interpolation = keys[k].interpolation
    if interpolation == "linear":
        slope = (v1 - v0) / (f1 - f0)
        return slope, slope
    if interpolation == "bezier":
        right, left = handles[k, 1], handles[k + 1, 0]
        return (right[1] - v0) / (right[0] - f0), (v1 - left[1]) / (f1 - left[0])
    return 0.0, 0.0


def _extrapolation_slope(curve, side: str) -> float:
    if getattr(curve, "extrapolation", "constant") != "linear":
        return 0.0
    keys = curve.keys
    probe = keys[0].frame - 1.0 if side == "before" else keys[-1].frame + 1.0
    return float(np.asarray(curve.derivative(np.array([probe])))[0])


@dataclass
class _CurveInfo:
    kinds: set[str]
    frames: np.ndarray  # key frames inside [start, end]
    constant_before: bool  # no change between start and its first key
    constant_after: bool


def _analyse(curve, start: float, end: float) -> _CurveInfo | None:
    """Piece kinds of ``curve`` over ``[start, end]``, or None if it is not exactly cubic."""
    keys = curve.keys
    frames = np.array([k.frame for k in keys], dtype=np.float64)
    handles = np.asarray(curve.handles(), dtype=np.float64)
    kinds: set[str] = set()
    for k in range(len(keys) - 1):
        if frames[k + 1] <= start or frames[k] >= end:
            continue
        kind = _segment_kind(curve, handles, k, end)
        if kind is None:
            return None
        kinds.add(kind)
    before = after = True
    if start < frames[0]:
        if cycles_active(curve, "before"):
            return None
        slope = _extrapolation_slope(curve, "before")
        kinds.add("linear" if slope else "flat")
        before = slope == 0
    if end > frames[-1]:
        if cycles_active(curve, "after"):
            return None
        slope = _extrapolation_slope(curve, "after")
        kinds.add("linear" if slope else "flat")
        after = slope == 0
    if frames[0] < start:
        before = False
    if frames[-1] > end:
        after = False
    inside = frames[(frames >= start) & (frames <= end)]
    return _CurveInfo(kinds, inside, before, after)


def _one_sided(curve, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exact left/right derivatives (per frame) of an exactly-cubic curve at ``times``."""
    keys = curve.keys
    frames = np.array([k.frame for k in keys], dtype=np.float64)
    handles = np.asarray(curve.handles(), dtype=np.float64)
    left = np.asarray(curve.derivative(times), dtype=np.float64).copy()
    right = left.copy()
    for i, t in enumerate(times):
        hit = np.nonzero(frames == t)[0]
        if len(hit) == 0:
            continue  # inside a segment or an extrapolated stretch: smooth there
        k = int(hit[0])
        left[i] = (
            _segment_slopes(curve, handles, k - 1)[1] if k > 0
            else _extrapolation_slope(curve, "before")
        )
        right[i] = (
            _segment_slopes(curve, handles, k)[0] if k < len(keys) - 1
            else _extrapolation_slope(curve, "after")
        )
    return left, right


@dataclass
class SampledKeys:
    """Keys of one channel in frame units, ready to be written."""

    interpolation: str
    frames: np.ndarray  # (n,)
    values: np.ndarray  # (n, d)
    in_tangents: np.ndarray | None = None  # (n, d) per frame, CUBICSPLINE only
    out_tangents: np.ndarray | None = None
    exact: bool = True
    tolerance: float = 0.0


def exact_keys(components: list[Component], start: float, end: float) -> SampledKeys | None:
    """Keys reproducing ``components`` exactly on ``[start, end]``, or None.

    Returns None when a track is not piecewise cubic in time there, or when
    the channel does not change at all (then the node's static value suffices).
    """
    infos = []
    for comp in components:
        if comp.curve is None:
            continue
        info = _analyse(comp.curve, start, end)
        if info is None:
            return None
        infos.append((comp, info))
    kinds = set().union(*(info.kinds for _, info in infos)) if infos else set()
    if kinds <= {"flat"}:
        return None
    if "step" in kinds:
        if not kinds <= {"flat", "step"}:
            return None
        interpolation = "STEP"
    elif kinds <= {"flat", "linear"}:
        interpolation = "LINEAR"
    else:
        interpolation = "CUBICSPLINE"
    times = np.unique(np.concatenate([info.frames for _, info in infos] + [np.empty(0)]))
    if len(times) == 0 or times[0] > start:
        first = times[0] if len(times) else end
        if len(times) == 0 or not all(info.constant_before and info.frames.size and
                                      info.frames[0] >= first for _, info in infos):
            times = np.concatenate([[start], times])
    if times[-1] < end:
        last = times[-1]
        if not all(info.constant_after and info.frames.size and info.frames[-1] <= last
                   for _, info in infos):
            times = np.concatenate([times, [end]])
    if len(times) > 1 and np.min(np.diff(times)) < 1e-4:
        return None  # keys closer than float32 seconds can separate: resample instead
    values = np.stack([c.evaluate(times) for c in components], axis=1)
    if interpolation != "CUBICSPLINE":
        return SampledKeys(interpolation, times, values)
    d_in = np.zeros_like(values)
    d_out = np.zeros_like(values)
    for j, comp in enumerate(components):
        if comp.curve is not None:
            left, right = _one_sided(comp.curve, times)
            d_in[:, j], d_out[:, j] = comp.scale * left, comp.scale * right
    if len(times) < 2:
        return None
    return SampledKeys(interpolation, times, values, d_in, d_out)


def split_for_slerp(keys: SampledKeys) -> SampledKeys:
    """Insert keys so that no LINEAR rotation segment turns by 180° or more."""
    frames, angles = [keys.frames[0]], [keys.values[0, 0]]
    for k in range(len(keys.frames) - 1):
        turn = keys.values[k + 1, 0] - keys.values[k, 0]
        pieces = max(1, int(np.ceil(abs(turn) / MAX_SLERP_DEGREES)))
        for p in range(1, pieces + 1):
            s = p / pieces
            frames.append(keys.frames[k] + s * (keys.frames[k + 1] - keys.frames[k]))
            angles.append(keys.values[k, 0] + s * turn)
    return SampledKeys("LINEAR", np.array(frames), np.array(angles)[:, None])

