"""Export a document as glTF 2.0: node hierarchy, meshes, skins and one animation.

Mapping (docs/interchange.md has the full table): every object is a node
(z = 0; translation (x, y, 0), rotation about +z as a quaternion, scale
(sx, sy, 1), squash folded into the scale), every bone a node under its
armature, shapes become triangle meshes with an unlit material of the
object's colour. Time in seconds is ``(frame − start) / fps``.

Sampling, per channel (one node property, x and y tracks combined):

* written **exactly** when every track feeding it is piecewise cubic in time
  over the range: bezier segments whose handles sit at 1/3 of the segment in
  time, linear segments, flat stretches → CUBICSPLINE (keys at the union of
  the tracks' key frames; a bezier split at another track's key frame is
  still a 1/3-handle bezier); all linear → LINEAR; all constant → STEP.
  Rotation angles linear in time are exact as LINEAR (slerp about one axis
  is linear in the angle; segments are split below 180°).
* **resampled** otherwise (easings, other handles, cycles or extrapolation
  past the keys, follow-path, animated squash, auto stretch, rotations that
  are not linear): :func:`app.interchange.resample.fit_many` places as few
  CUBICSPLINE keys as keep every sub-frame sample within the tolerance, for
  all such channels of the document together.

Textures are read through :mod:`app.images` (inside the document's folder or
the bundled assets only, size-checked before decoding) and embedded as PNG
encoded again from the decoded pixels, never as the file's own bytes.

Degenerate but valid documents: a shape scaled to 0 (statically or passing
through 0) is written as the zero scale it is; its auto stretch, which only
depends on how its origin moves, is measured as if it were unscaled; a path
rider's matrix is taken from the scene without inverting its parent. What
glTF cannot hold (an auto stretch under a sheared parent scaled to 0, a
rotation faster than 180° per check sample, an overflowing value, a range too
long to resample) is an :class:`ExportError` naming the object and the reason.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from app.interchange import DEFAULT_TOLERANCE, as_document, frame_range
from app.interchange.gltf_io import (
    ARRAY_BUFFER,
    ELEMENT_ARRAY_BUFFER,
    FLOAT,
    UNSIGNED_BYTE,
    UNSIGNED_INT,
    UNSIGNED_SHORT,
    GltfBuilder,
    write_gltf,
)
from app.interchange.resample import FitProblem, Keys, NonFiniteError, fit_many
from app.limits import MAX_FRAMES_PER_COMMAND, LimitError, frame_count
from app.render.geometry import shape_geometry  # numpy only: the renderer's own tessellation

# Handles count as "at 1/3 of the segment" within this many frames per unit of
# frame magnitude: curves keep handles in float32 (as Blender does), which
# moves a handle typed at exactly 1/3 by up to ~6e-8 of its frame number.
THIRD_TOLERANCE = 1e-6
# Float32 storage: a tolerance below a few units in the last place of the
# stored values cannot be met, so it is floored there.
FLOAT32_ULPS = 8 * float(np.finfo(np.float32).eps)
# Fitting aims at this fraction of the tolerance: the rest covers float32
# rounding of times, values and tangents and the motion between check samples.
FIT_SAFETY = 0.8
# Rotations are never held to less than this (degrees): float32 quaternions
# resolve angles to ~1e-5 degrees.
MIN_ANGLE_TOLERANCE = 1e-4
# A LINEAR rotation segment must turn less than 180° (slerp takes the short
# way round); longer ones are split into pieces of at most this many degrees.
MAX_SLERP_DEGREES = 120.0
# Resampled keys are at least this many frames apart: a document merges keys
# closer than 0.01 frames (Blender's rule), so closer ones would not survive an
# import. Only a jump ever needs keys this close (it then ramps over 1/64 frame).
MIN_KEY_GAP = 1.0 / 64.0
# Samples per frame used to measure a channel's value range.
RANGE_SAMPLES_PER_FRAME = 8
# Fastest rotation resampled: 180° between check samples.
MAX_TURN_PER_FRAME = 180.0 * 32
# Check samples per frame of the resampling (fit_keys' grid of 1/4 frame, 8 checks a step).
RESAMPLE_SAMPLES_PER_FRAME = 32

# Tracks evaluated together by one TrackSet pass (see _Exporter.prefetch).
PREFETCH_TRACKS = 1024
# Longest range probe evaluated ahead (the range a resampling accepts, at 8 samples a frame).
MAX_PROBE = MAX_FRAMES_PER_COMMAND // 4
# World matrices of this many recent sample sets are kept (see _Exporter.world_many).
WORLD_CACHE_SIZE = 16

GENERATOR = "Inbetween"


# ----------------------------------------------------------------------------
# Results
# ----------------------------------------------------------------------------


@dataclass
class ChannelReport:
    """How one animation channel was written."""

    node: str
    path: str  # translation | rotation | scale
    interpolation: str  # STEP | LINEAR | CUBICSPLINE
    keys: int
    exact: bool
    tolerance: float  # absolute (degrees for rotation); 0 for exact channels


@dataclass
class ExportResult:
    """What :func:`export_gltf` wrote: the files and how each channel was sampled."""

    files: list[Path]
    channels: list[ChannelReport]
    frame_start: float
    frame_end: float
    fps: float

    @property
    def frame_count(self) -> int:
        return int(round(self.frame_end - self.frame_start)) + 1


# ----------------------------------------------------------------------------
# Value sources: what feeds a channel
# ----------------------------------------------------------------------------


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


def quaternions(degrees: np.ndarray) -> np.ndarray:
    """Unit quaternions (x, y, z, w) of rotations about +z, (n,) degrees → (n, 4)."""
    half = np.radians(np.asarray(degrees, dtype=np.float64)) / 2
    zeros = np.zeros_like(half)
    return np.stack([zeros, zeros, np.sin(half), np.cos(half)], axis=-1)


def quaternion_angle_error(true: np.ndarray, approx: np.ndarray) -> np.ndarray:
    """Angle in degrees between rotations about z, as a player shows them (normalised)."""
    a_true = np.arctan2(true[:, 2], true[:, 3])
    a_approx = np.arctan2(approx[:, 2], approx[:, 3])
    diff = np.angle(np.exp(2j * (a_true - a_approx)))  # wrap the full angle to ±π
    return np.abs(np.degrees(diff))


# ----------------------------------------------------------------------------
# Exact conversion of piecewise-cubic tracks
# ----------------------------------------------------------------------------


def _cycles_active(curve, side: str) -> bool:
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
        if _cycles_active(curve, "before"):
            return None
        slope = _extrapolation_slope(curve, "before")
        kinds.add("linear" if slope else "flat")
        before = slope == 0
    if end > frames[-1]:
        if _cycles_active(curve, "after"):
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


def _split_for_slerp(keys: SampledKeys) -> SampledKeys:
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


# ----------------------------------------------------------------------------
# Choosing keys for a channel
# ----------------------------------------------------------------------------


def _breakpoints(curves: list, start: float, end: float) -> np.ndarray:
    """Key frames of the curves inside the range, repeated over cycles."""
    points = []
    for curve in curves:
        frames = np.array([k.frame for k in curve.keys], dtype=np.float64)
        points.append(frames)
        period = frames[-1] - frames[0]
        cyclic = _cycles_active(curve, "before") or _cycles_active(curve, "after")
        if cyclic and period > 0:
            lo = int(np.floor((start - frames[-1]) / period))
            hi = int(np.ceil((end - frames[0]) / period))
            for m in range(lo, hi + 1):
                points.append(frames + m * period)
    if not points:
        return np.empty(0)
    allp = np.concatenate(points)
    return np.unique(allp[(allp > start) & (allp < end)])


@dataclass
class Resampling:
    """A channel that has to be resampled: the fit to run and the tolerance it holds."""

    problem: FitProblem
    tolerance: float  # absolute (degrees for rotation)

    def keys(self, fitted: Keys) -> SampledKeys:
        return SampledKeys("CUBICSPLINE", fitted.frames, fitted.values, fitted.in_tangents,
                           fitted.out_tangents, exact=False, tolerance=self.tolerance)


def plan_keys(channel: Channel, start: float, end: float, tolerance: float,
              fps: float = 24.0) -> SampledKeys | Resampling | None:
    """Exact keys where possible, else the :class:`Resampling` to run; None if constant.

    Resamplings of many channels are run together by :func:`fit_many` (see
    :meth:`_Exporter.animation`); :func:`choose_keys` runs one at once.
    """
    is_rotation = channel.path == "rotation"
    if channel.components is not None:
        exact = exact_keys(channel.components, start, end)
        if exact is not None:
            if not is_rotation:
                return exact
            if exact.interpolation == "STEP":
                return exact
            if exact.interpolation == "LINEAR":
                return _split_for_slerp(exact)
    # Resampling looks at 32 samples a frame: refuse a range too long for that
    # before the first sample is taken.
    frame_count(start, end, 1.0 / RESAMPLE_SAMPLES_PER_FRAME, f"resampling frames "
                f"{start:g}-{end:g} ({RESAMPLE_SAMPLES_PER_FRAME} samples a frame)")
    n_range = max(2, int(np.ceil((end - start) * RANGE_SAMPLES_PER_FRAME)) + 1)
    probe = np.asarray(channel.sample(np.linspace(start, end, n_range)), dtype=np.float64)
    probe = probe.reshape(n_range, -1)
    finite = np.isfinite(probe).all(axis=1)
    if not finite.all():
        frame = float(np.linspace(start, end, n_range)[int(np.argmin(finite))])
        raise NonFiniteError(frame)
    value_range = float(np.max(np.ptp(probe, axis=0)))
    magnitude = float(np.max(np.abs(probe)))
    if is_rotation and len(probe) > 1:
        # Quaternion keys cannot follow a turn of 180° or more between two check
        # samples (1/32 frame): that is noise to any player, not motion.
        speed = float(np.max(np.abs(np.diff(probe[:, 0])))) * RANGE_SAMPLES_PER_FRAME
        if speed >= MAX_TURN_PER_FRAME:
            raise LimitError(f"turns up to {speed:,.0f}° a frame, faster than glTF keys "
                             f"can follow (the limit is {MAX_TURN_PER_FRAME:,.0f}° a frame)")
    if is_rotation:
        tol = max(tolerance * value_range, MIN_ANGLE_TOLERANCE)
        if value_range <= MIN_ANGLE_TOLERANCE * 1e-3:
            return None
    else:
        tol = max(tolerance * value_range, FLOAT32_ULPS * magnitude, 1e-12)
        if value_range <= FLOAT32_ULPS * max(magnitude, 1.0) * 1e-2:
            return None
    breakpoints = _breakpoints(channel.curves, start, end)
    # Keys stay MIN_KEY_GAP apart (documents merge closer keys, so an import could
    # not hold them) and several float32 units of the latest time in seconds.
    seconds_ulp = float(np.spacing(np.float32((end - start) / fps)))
    gap = max(MIN_KEY_GAP, 8.0 * seconds_ulp * fps)
    if is_rotation:
        problem = FitProblem(lambda f: quaternions(channel.sample(f)), start, end,
                             FIT_SAFETY * tol, error=quaternion_angle_error,
                             breakpoints=breakpoints, min_width=gap)
    else:
        problem = FitProblem(channel.sample, start, end, FIT_SAFETY * tol,
                             breakpoints=breakpoints, min_width=gap)
    return Resampling(problem, tol)


def choose_keys(channel: Channel, start: float, end: float, tolerance: float,
                fps: float = 24.0) -> SampledKeys | None:
    """Exact keys where possible, else error-bounded resampled keys; None if constant."""
    plan = plan_keys(channel, start, end, tolerance, fps)
    if isinstance(plan, Resampling):
        return plan.keys(fit_many([plan.problem])[0])
    return plan


# ----------------------------------------------------------------------------
# Geometry and materials
# ----------------------------------------------------------------------------


def srgb_to_linear(c: np.ndarray) -> np.ndarray:
    """Document colours are sRGB (drawn as is); glTF's baseColorFactor is linear."""
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


# ----------------------------------------------------------------------------
# The exporter
# ----------------------------------------------------------------------------


# ----------------------------------------------------------------------------
# Continuous angles from matrices
# ----------------------------------------------------------------------------


def inverse_2x2(m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inverses of the (n, 2, 2) matrices ``m`` and which of them exist.

    A matrix is singular here when its determinant is below 1e-12 of its
    squared size (a scale of 0, or nearly): its inverse is returned as the
    identity, and ``ok`` is False for it, so that callers decide what a
    collapsed transform means instead of failing on ``Singular matrix``.
    """
    a, b, c, d = m[:, 0, 0], m[:, 0, 1], m[:, 1, 0], m[:, 1, 1]
    det = a * d - b * c
    size2 = a * a + b * b + c * c + d * d
    ok = np.abs(det) > 1e-12 * size2
    safe = np.where(ok, det, 1.0)
    inv = np.empty_like(m)
    inv[:, 0, 0], inv[:, 0, 1] = np.where(ok, d / safe, 1.0), np.where(ok, -b / safe, 0.0)
    inv[:, 1, 0], inv[:, 1, 1] = np.where(ok, -c / safe, 0.0), np.where(ok, a / safe, 1.0)
    return inv, ok


# Samples per frame of the dense references that pick an angle's branch.
REFERENCE_SAMPLES_PER_FRAME = 16


@dataclass
class BranchReference:
    """A densely sampled, unwrapped angle that picks the branch (mod ``period``) of
    angles computed at any frames, so a channel's angle function is continuous
    however the resampler calls it (quaternions of θ and θ + 360° differ in sign)."""

    frames: np.ndarray
    angles: np.ndarray
    period: float

    @classmethod
    def build(cls, raw: Callable[[np.ndarray], np.ndarray], start: float, end: float,
              period: float, valid: Callable[[np.ndarray], np.ndarray] | None = None):
        # Checked before allocating (the range, not the frame either side of it).
        frame_count(start, end, 1.0 / REFERENCE_SAMPLES_PER_FRAME,
                    f"the angle reference over frames {start:g}-{end:g}")
        n = int(np.ceil((end - start + 2) * REFERENCE_SAMPLES_PER_FRAME)) + 1
        frames = np.linspace(start - 1.0, end + 1.0, n)
        angles = np.asarray(raw(frames), dtype=np.float64)
        if valid is not None:
            # Where the angle means nothing (an isotropic stretch), hold the last good one.
            ok = np.asarray(valid(frames), dtype=bool)
            if ok.any():
                idx = np.where(ok, np.arange(n), 0)
                idx = np.maximum.accumulate(idx)
                idx[: int(np.argmax(ok))] = int(np.argmax(ok))
                angles = angles[idx]
            else:  # meaningless throughout (a shape scaled to nothing): any angle will do
                angles = np.zeros(n)
        return cls(frames, np.unwrap(angles, period=period), period)

    def reference(self, frames: np.ndarray) -> np.ndarray:
        return np.interp(frames, self.frames, self.angles)

    def align(self, frames: np.ndarray, raw: np.ndarray) -> np.ndarray:
        ref = self.reference(frames)
        return raw + self.period * np.round((ref - raw) / self.period)


class StretchSplit:
    """Local matrices with auto stretch (a general 2×2, shear included) as two TRS nodes.

    ``M = R(ω) · K`` (polar decomposition, det > 0) and ``K = R(γ) · diag(k_γ, k_⊥)
    · R(−γ)``; the outer node gets rotation ω + γ and scale (k_γ, k_⊥), the inner
    one rotation −γ. γ is continued through isotropic moments (Rellich's
    choice: eigenvalues keep their eigenvectors rather than their order).
    """

    def __init__(self, local: Callable[[np.ndarray], np.ndarray], start: float, end: float):
        self.local = local
        self.omega_ref = BranchReference.build(lambda f: self._parts(f)[0], start, end, 360.0)
        self.gamma_ref = BranchReference.build(lambda f: self._parts(f)[1], start, end, 90.0,
                                               valid=lambda f: self._parts(f)[4])

    def _parts(self, frames: np.ndarray):
        m = self.local(frames)[:, :2, :2]
        a, b, c, d = m[:, 0, 0], m[:, 0, 1], m[:, 1, 0], m[:, 1, 1]
        omega = np.arctan2(c - b, a + d)
        co, so = np.cos(omega), np.sin(omega)
        # K = R(−ω) · M, symmetric positive definite for det M > 0.
        p = co * a + so * c
        r = 0.5 * ((co * b + so * d) + (-so * a + co * c))
        q = -so * b + co * d
        gamma = 0.5 * np.arctan2(2 * r, p - q)
        mean, radius = 0.5 * (p + q), np.hypot(0.5 * (p - q), r)
        anisotropic = radius > 1e-9 * np.maximum(np.abs(mean), 1e-300)
        return np.degrees(omega), np.degrees(gamma), mean + radius, mean - radius, anisotropic

    def __call__(self, frames: np.ndarray):
        """(outer rotation °, outer scale (n, 3), inner rotation °, inner scale) at ``frames``."""
        omega, gamma_raw, k_big, k_small, ok = self._parts(frames)
        omega = self.omega_ref.align(frames, omega)
        ref = self.gamma_ref.reference(frames)
        # γ is defined mod 90° once the eigenvalues may swap: an odd number of
        # quarter turns from the larger eigenvector puts the smaller one along γ.
        quarter = np.round((ref - gamma_raw) / 90.0)
        gamma = np.where(ok, gamma_raw + 90.0 * quarter, ref)
        odd = (np.abs(quarter) % 2 == 1) & ok
        along = np.where(odd, k_small, k_big)
        across = np.where(odd, k_big, k_small)
        scale = np.column_stack([along, across, np.ones(len(frames))])
        return omega + gamma, scale, -gamma, np.ones((len(frames), 3))


class VelocityStretch:
    """Auto stretch under a parent that only rotates and scales uniformly (or none).

    The world stretch ``S = R(ψ) · diag(a, 1/a) · R(−ψ)`` (a along the velocity)
    then reads in the parent's frame as the same stretch turned by the parent's
    angle ρ, so the chain is: outer node rotation ψ − ρ and scale (a, 1/a), inner
    node rotation θ − (ψ − ρ) and the object's own scale. Every channel stays as
    smooth as the motion (unlike a polar decomposition, which kinks where the
    combined matrix is nearly isotropic). ψ is taken from the matrices, not
    recomputed from velocities, so it is whatever the scene applied.
    """

    def __init__(self, world, own, start: float, end: float):
        # frames → (W, P): the object's world matrix as if its own scale were 1 (the
        # stretch depends only on how its origin moves, and so stays measurable when
        # the object is scaled to 0), and its parent's; frames → (θ °, scale (n, 3)).
        self.world, self.own = world, own
        self.ref = BranchReference.build(lambda f: self._parts(f)[0], start, end, 180.0,
                                         valid=lambda f: self._parts(f)[3])

    @staticmethod
    def applies(parent_world: np.ndarray) -> bool:
        """True when the parent's linear parts (n, 3, 3) are all similarities."""
        a = parent_world[:, :2, :2]
        gram = np.einsum("nki,nkj->nij", a, a)
        scale2 = 0.5 * (gram[:, 0, 0] + gram[:, 1, 1])
        off = np.abs(gram[:, 0, 1]) + np.abs(gram[:, 0, 0] - gram[:, 1, 1])
        return bool(np.all(off <= 1e-9 * np.maximum(scale2, 1e-300)))

    def _parts(self, frames: np.ndarray):
        world, parent = self.world(frames)
        theta, scale = self.own(frames)
        r = np.radians(theta)
        turn = np.zeros((len(frames), 2, 2))
        turn[:, 0, 0], turn[:, 0, 1] = np.cos(r), -np.sin(r)
        turn[:, 1, 0], turn[:, 1, 1] = np.sin(r), np.cos(r)
        inverse, regular = inverse_2x2(parent[:, :2, :2] @ turn)
        # Under a parent scaled to nothing the object is a point: no stretch shows.
        stretch = np.where(regular[:, None, None], world[:, :2, :2] @ inverse, np.eye(2))
        p, q = stretch[:, 0, 0], stretch[:, 1, 1]
        sym = 0.5 * (stretch[:, 0, 1] + stretch[:, 1, 0])
        mean, radius = 0.5 * (p + q), np.hypot(0.5 * (p - q), sym)
        psi = np.degrees(0.5 * np.arctan2(2 * sym, p - q))
        rho = np.degrees(np.arctan2(parent[:, 1, 0], parent[:, 0, 0]))
        valid = regular & (radius > 1e-9 * np.maximum(np.abs(mean), 1e-300))
        return psi - rho, mean + radius, mean - radius, valid, theta, scale

    def __call__(self, frames: np.ndarray):
        """(outer rotation °, outer scale (n, 3), inner rotation °, inner scale (n, 3))."""
        phi_raw, along, across, valid, theta, scale = self._parts(frames)
        ref = self.ref.reference(frames)
        phi = np.where(valid, self.ref.align(frames, phi_raw), ref)
        outer_scale = np.column_stack([along, across, np.ones(len(frames))])
        return phi, outer_scale, theta - phi, scale


class ExportError(ValueError):
    """The document cannot be exported (e.g. a missing texture)."""


class _Exporter:
    def __init__(self, doc, start: float, end: float, tolerance: float, base_dir: Path | None):
        from app.scene import MIN_SQUASH, SceneEvaluator

        self.doc = doc
        self.start, self.end = start, end
        self.tolerance = tolerance
        self.base_dir = base_dir
        self.fps = float(doc.fps)
        self.min_squash = MIN_SQUASH
        self.evaluator = SceneEvaluator(doc)
        self.pose = self.evaluator.evaluate(start)
        self.b = GltfBuilder(generator=GENERATOR)
        self.curves = {t.target: t.fcurve for t in doc.tracks}
        self.target_of = {id(curve): target for target, curve in self.curves.items()}
        # Track values evaluated ahead for many channels: frames bytes → target → values.
        self.prefetched: dict[bytes, dict[str, np.ndarray]] = {}
        self.objects = {o.name: o for o in doc.objects}
        self.node_of: dict[str, int] = {}  # object name → node carrying its children
        self.bone_node: dict[tuple[str, str], int] = {}
        self.roots: list[int] = []
        self.textures: dict[Path, int] = {}
        self.geometry_accessors: dict[tuple, int] = {}
        self.channels: list[Channel] = []
        self.reports: list[ChannelReport] = []
        self.used_unlit = False
        self.references: dict[tuple[str, str], BranchReference] = {}
        self.world_cache: dict[tuple[str, str, bytes], dict[str, np.ndarray]] = {}
        self.chain_evaluators: dict[tuple[str, str], object] = {}

    # -- values ----------------------------------------------------------------

    def component(self, target: str, static: float, scale: float = 1.0, offset: float = 0.0):
        curve = self.curves.get(target)
        if curve is None:
            return Component(None, 1.0, scale * static + offset)
        return Component(curve, scale, offset)

    def values(self, target: str, static: float, frames: np.ndarray) -> np.ndarray:
        curve = self.curves.get(target)
        if curve is None:
            return np.full(len(frames), float(static))
        frames = np.asarray(frames, dtype=np.float64)
        if self.prefetched:
            known = self.prefetched.get(frames.tobytes())
            if known is not None and target in known:
                return known[target]
        return np.asarray(curve.evaluate(frames), dtype=np.float64)

    def prefetch(self, frames: np.ndarray, targets) -> None:
        """Evaluate the tracks of ``targets`` at ``frames`` in one pass, for :meth:`values`.

        Every channel samples its tracks at the same frames (the start, the range
        probe, the fit's check times): one TrackSet pass over thousands of tracks
        costs what a few single evaluations do. The same kernel gives the same values.
        """
        from spline.batch import TrackSet

        frames = np.asarray(frames, dtype=np.float64)
        known = self.prefetched.setdefault(frames.tobytes(), {})
        targets = [t for t in dict.fromkeys(targets) if t in self.curves and t not in known]
        for begin in range(0, len(targets), PREFETCH_TRACKS):
            part = targets[begin:begin + PREFETCH_TRACKS]
            baked = TrackSet([self.curves[t] for t in part]).bake(frames)
            known.update(zip(part, baked, strict=True))

    def channel_targets(self, channels) -> list[str]:
        return [self.target_of[id(c)] for ch in channels for c in ch.curves]

    def animated(self, *targets: str) -> bool:
        return any(t in self.curves for t in targets)

    # -- nodes -----------------------------------------------------------------

    def add_node(self, name: str, parent: int | None, trs: tuple, extras: dict | None = None):
        t, angle, s = trs
        if not np.isfinite([*t, angle, *s]).all():  # JSON (and glTF) have no infinity
            raise ExportError(f"node {name!r}: its transform at frame {self.start:g} is not "
                              "a finite number (the values overflow)")
        node: dict = {"name": name}
        if any(abs(v) > 0 for v in t):
            node["translation"] = [float(t[0]), float(t[1]), 0.0]
        if angle % 360.0 != 0.0:
            node["rotation"] = [float(v) for v in quaternions(np.array([angle]))[0]]
        if s[0] != 1.0 or s[1] != 1.0:
            node["scale"] = [float(s[0]), float(s[1]), 1.0]
        if extras:
            node["extras"] = extras
        index = self.b.append("nodes", node)
        if parent is None:
            self.roots.append(index)
        else:
            self.b.gltf["nodes"][parent].setdefault("children", []).append(index)
        return index

    def object_nodes(self) -> None:
        for name in self.evaluator.object_order:  # parents first
            obj = self.objects[name]
            parent = self.node_of[obj.parent] if obj.parent else None
            node = self.add_object_node(obj, parent)
            self.node_of[name] = node
            if obj.kind == "armature":
                self.bone_nodes(obj, node)

    def add_object_node(self, obj, parent: int | None) -> int:
        try:
            return self._add_object_node(obj, parent)
        except (LimitError, NonFiniteError) as err:
            raise ExportError(f"object {obj.name!r}: {err}") from None

    def _add_object_node(self, obj, parent: int | None) -> int:
        if obj.auto_stretch > 0:
            return self.add_stretched_nodes(obj, parent)
        name = obj.name
        p = obj.props
        x, y = self.object_translation(obj, np.array([self.start]))[0, :2]
        angle = float(self.object_rotation(obj, np.array([self.start]))[0])
        sx, sy = self.object_scale(obj, np.array([self.start]))[0, :2]
        node = self.add_node(name, parent, ((x, y), angle, (sx, sy)),
                             {"inbetween": {"object": name, "kind": obj.kind}})
        follow = obj.follow_path is not None
        orient = follow and obj.follow_path.orient
        base = f"{name}/"
        # translation
        moves = follow and self.animated(base + "path_offset")
        if moves or (not follow and self.animated(base + "location.x", base + "location.y")):
            comps = None if follow else [
                self.component(base + "location.x", p["location.x"]),
                self.component(base + "location.y", p["location.y"]),
                Component(None, 1.0, 0.0),
            ]
            self.channels.append(Channel(
                node, name, "translation", lambda f, o=obj: self.object_translation(o, f), comps,
                self.curves_of(base, ("location.x", "location.y", "path_offset")),
            ))
        # rotation
        turns = orient and self.animated(base + "path_offset")
        if turns or self.animated(base + "rotation"):
            comps = None if orient else [self.component(base + "rotation", p["rotation"])]
            self.channels.append(Channel(
                node, name, "rotation", lambda f, o=obj: self.object_rotation(o, f), comps,
                self.curves_of(base, ("rotation", "path_offset")),
            ))
        # scale (squash folded in: scale.x / q, scale.y · q)
        if self.animated(base + "scale.x", base + "scale.y", base + "squash"):
            comps = None
            if not self.animated(base + "squash"):
                q = self.clamp_squash(float(p["squash"]))
                comps = [self.component(base + "scale.x", p["scale.x"], 1.0 / q),
                         self.component(base + "scale.y", p["scale.y"], q),
                         Component(None, 1.0, 1.0)]
            self.channels.append(Channel(
                node, name, "scale", lambda f, o=obj: self.object_scale(o, f), comps,
                self.curves_of(base, ("scale.x", "scale.y", "squash")),
            ))
        return node

    def add_stretched_nodes(self, obj, parent: int | None) -> int:
        """Auto stretch deforms along the world velocity, which no single TRS node can
        hold: an outer node (translation, stretch rotation and scale) and an inner
        one (the rest of the rotation, the object's own scale) reproduce it."""
        name, base = obj.name, f"{obj.name}/"
        frame_count(self.start, self.end, 1.0 / REFERENCE_SAMPLES_PER_FRAME,
                    f"auto stretch over frames {self.start:g}-{self.end:g}")
        frames = np.linspace(self.start - 1, self.end + 1,
                             int((self.end - self.start + 2) * REFERENCE_SAMPLES_PER_FRAME) + 1)
        if not obj.parent or VelocityStretch.applies(self.world_many(frames, name)[obj.parent]):
            def world(f, o=obj):
                unscaled = self.world_many(f, o.name, "unscaled")[o.name]
                parent_world = (self.world_many(f, o.name)[o.parent] if o.parent
                                else np.broadcast_to(np.eye(3), (len(f), 3, 3)))
                return unscaled, parent_world

            def own(f, o=obj):
                return self.object_rotation(o, f), self.object_scale(o, f)

            split = VelocityStretch(world, own, self.start, self.end)
        else:
            split = StretchSplit(lambda f, o=obj: self.stretched_local(o, f), self.start,
                                 self.end)
        f0 = np.array([self.start])
        outer_rot, outer_scale, inner_rot, inner_scale = split(f0)
        x, y = self.object_translation(obj, f0)[0, :2]
        outer = self.add_node(name, parent, ((x, y), float(outer_rot[0]), tuple(outer_scale[0])),
                              {"inbetween": {"object": name, "kind": obj.kind}})
        inner = self.add_node(f"{name}.stretch", outer,
                              ((0.0, 0.0), float(inner_rot[0]), tuple(inner_scale[0])),
                              {"inbetween": {"stretch_of": name}})
        p = obj.props
        follow = obj.follow_path is not None
        comps = None if follow else [
            self.component(base + "location.x", p["location.x"]),
            self.component(base + "location.y", p["location.y"]),
            Component(None, 1.0, 0.0),
        ]
        curves = self.curves_of(base, tuple(p for p in obj.props))
        self.channels.append(Channel(outer, name, "translation",
                                     lambda f, o=obj: self.object_translation(o, f), comps,
                                     curves))
        if self.evaluator.is_moving(name):
            inner_name = f"{name}.stretch"
            self.channels += [
                Channel(outer, name, "rotation", lambda f: split(f)[0], None, curves),
                Channel(outer, name, "scale", lambda f: split(f)[1], None, curves),
                Channel(inner, inner_name, "rotation", lambda f: split(f)[2], None, curves),
                Channel(inner, inner_name, "scale", lambda f: split(f)[3], None, curves),
            ]
        return inner

    def curves_of(self, base: str, props: tuple[str, ...]) -> list:
        return [self.curves[base + p] for p in props if base + p in self.curves]

    def clamp_squash(self, q):
        q = np.asarray(q, dtype=np.float64)
        return np.where(np.abs(q) < self.min_squash, np.copysign(self.min_squash, q), q)

    def world_many(self, frames: np.ndarray, name: str,
                   variant: str = "chain") -> dict[str, np.ndarray]:
        """World matrices of object ``name`` and its ancestors at ``frames`` (see
        :meth:`chain_evaluator` for ``variant``), remembering the last few calls:
        the channels of one node are fitted on the same sample times."""
        frames = np.asarray(frames, dtype=np.float64)
        key = (name, variant, frames.tobytes())
        cache = self.world_cache
        if key not in cache:
            if len(cache) >= WORLD_CACHE_SIZE:
                cache.pop(next(iter(cache)))
            cache[key] = self.chain_evaluator(name, variant).world_many(frames)
        return cache[key]

    def chain_evaluator(self, name: str, variant: str = "chain"):
        """A scene evaluator of ``name`` and its ancestors only.

        An object's world matrix depends on nothing else, and the resampler asks
        for it thousands of times (every bisection of a stretch channel): over
        the chain alone, each ask costs one object's work instead of the scene's.

        ``variant`` ``"unscaled"``: the object's own scale and squash are 1 (its auto
        stretch, which depends only on how its origin moves, can then be read off
        even while it is scaled to 0); ``"rooted"``: the object alone, without
        parent or auto stretch, so that its world matrix is its matrix relative to
        its parent (a path rider's), found without inverting a parent that may
        be scaled to 0.
        """
        evaluator = self.chain_evaluators.get((name, variant))
        if evaluator is None:
            from dataclasses import replace

            from app.scene import SceneEvaluator

            chain, parent = set(), name
            while parent is not None and variant != "rooted":
                chain.add(parent)
                parent = self.objects[parent].parent
            chain.add(name)
            dropped = {"scale.x", "scale.y", "squash"} if variant == "unscaled" else set()
            objects = []
            for o in self.doc.objects:
                if o.name not in chain:
                    continue
                # Only what world matrices read: no bones, skins or shapes.
                o = replace(o, kind="empty", skin=None, bones=[])
                if o.name == name and variant == "unscaled":
                    o = replace(o, props={**o.props, **dict.fromkeys(dropped, 1.0)})
                if variant == "rooted":
                    o = replace(o, parent=None, auto_stretch=0.0)
                objects.append(o)
            tracks = [t for t in self.doc.tracks if t.target.count("/") == 1
                      and t.target.split("/")[0] in chain
                      and not (t.target.startswith(name + "/")
                               and t.target.split("/")[1] in dropped)]
            evaluator = SceneEvaluator(replace(self.doc, objects=objects, tracks=tracks))
            self.chain_evaluators[(name, variant)] = evaluator
        return evaluator

    def local_matrices(self, obj, frames: np.ndarray) -> np.ndarray:
        """(n, 3, 3) object matrices relative to the parent (follow-path objects),
        without auto stretch."""
        return self.world_many(frames, obj.name, "rooted")[obj.name]

    def stretched_local(self, obj, frames: np.ndarray) -> np.ndarray:
        """(n, 3, 3) matrices of an auto-stretched object relative to its parent.

        The stretch is applied in world space, so this needs the parent's inverse:
        where the parent is scaled to 0 no local matrix gives the object's world
        one, and the export says so rather than failing on a singular matrix.
        """
        worlds = self.world_many(frames, obj.name)
        own = worlds[obj.name]
        if not obj.parent:
            return own
        parent = worlds[obj.parent]
        inverse, regular = inverse_2x2(parent[:, :2, :2])
        if not regular.all():
            bad = int(np.argmin(regular))
            frame = float(np.asarray(frames)[bad])
            why = ("whose world transform overflows" if not np.isfinite(parent[bad]).all()
                   else "which is scaled to 0")
            raise ExportError(
                f"object {obj.name!r}: auto stretch under {obj.parent!r}, {why} at frame "
                f"{frame:g}, cannot be written as glTF nodes (no local transform under it "
                "gives the stretched shape)")
        local = np.zeros_like(own)
        local[:, :2, :2] = inverse @ own[:, :2, :2]
        local[:, :2, 2] = np.einsum("nij,nj->ni", inverse, own[:, :2, 2] - parent[:, :2, 2])
        local[:, 2, 2] = 1.0
        return local

    def object_translation(self, obj, frames: np.ndarray) -> np.ndarray:
        base, p = f"{obj.name}/", obj.props
        if obj.follow_path is not None:
            xy = self.local_matrices(obj, frames)[:, :2, 2]
        else:
            xy = np.stack([self.values(base + "location.x", p["location.x"], frames),
                           self.values(base + "location.y", p["location.y"], frames)], axis=1)
        return np.column_stack([xy, np.zeros(len(frames))])

    def object_rotation(self, obj, frames: np.ndarray) -> np.ndarray:
        base, p = f"{obj.name}/", obj.props
        angle = self.values(base + "rotation", p["rotation"], frames)
        if obj.follow_path is not None and obj.follow_path.orient:
            angle = angle + self.tangent_angle(obj, frames)
        return angle

    def tangent_angle(self, obj, frames: np.ndarray) -> np.ndarray:
        """What orienting along the path adds to the rotation, continuous over time."""
        def raw(f):
            scale = self.object_scale(obj, f)
            lin = self.local_matrices(obj, f)[:, :2, :2]
            sx, sy = scale[:, 0], scale[:, 1]
            with np.errstate(divide="ignore", invalid="ignore"):
                # The turned x axis gives the angle; with scale.x at 0, the y axis does;
                # scaled to nothing, the object has no angle (NaN, filled in below).
                by_x = np.arctan2(lin[:, 1, 0] / sx, lin[:, 0, 0] / sx)
                by_y = np.arctan2(-lin[:, 0, 1] / sy, lin[:, 1, 1] / sy)
            angle = np.where(sx != 0, by_x, np.where(sy != 0, by_y, np.nan))
            own = self.values(f"{obj.name}/rotation", obj.props["rotation"], f)
            return np.degrees(angle) - own

        ref = self.references.get(("tangent", obj.name))
        if ref is None:
            ref = self.references[("tangent", obj.name)] = BranchReference.build(
                raw, self.start, self.end, 360.0, valid=lambda f: np.isfinite(raw(f)))
        angle = ref.align(frames, raw(frames))
        return np.where(np.isfinite(angle), angle, ref.reference(frames))

    def object_scale(self, obj, frames: np.ndarray) -> np.ndarray:
        base, p = f"{obj.name}/", obj.props
        q = self.clamp_squash(self.values(base + "squash", p["squash"], frames))
        sx = self.values(base + "scale.x", p["scale.x"], frames) / q
        sy = self.values(base + "scale.y", p["scale.y"], frames) * q
        return np.column_stack([sx, sy, np.ones(len(frames))])

    def bone_nodes(self, arm, arm_node: int) -> None:
        for bone in arm.bones:  # parent-before-child order
            parent = arm_node if bone.parent is None else self.bone_node[(arm.name, bone.parent)]
            base = f"{arm.name}/{bone.name}/"
            p = bone.props
            hx, hy = bone.head
            rest = float(bone.rest_rotation)
            f0 = np.array([self.start])
            trs = ((hx + self.values(base + "location.x", p["location.x"], f0)[0],
                    hy + self.values(base + "location.y", p["location.y"], f0)[0]),
                   rest + self.values(base + "rotation", p["rotation"], f0)[0],
                   (self.values(base + "scale.x", p["scale.x"], f0)[0],
                    self.values(base + "scale.y", p["scale.y"], f0)[0]))
            name = f"{arm.name}/{bone.name}"
            node = self.add_node(name, parent, trs,
                                 {"inbetween": {"armature": arm.name, "bone": bone.name}})
            self.bone_node[(arm.name, bone.name)] = node
            specs = {
                "translation": ([base + "location.x", base + "location.y"],
                                [self.component(base + "location.x", p["location.x"], 1.0, hx),
                                 self.component(base + "location.y", p["location.y"], 1.0, hy),
                                 Component(None, 1.0, 0.0)]),
                "rotation": ([base + "rotation"],
                             [self.component(base + "rotation", p["rotation"], 1.0, rest)]),
                "scale": ([base + "scale.x", base + "scale.y"],
                          [self.component(base + "scale.x", p["scale.x"]),
                           self.component(base + "scale.y", p["scale.y"]),
                           Component(None, 1.0, 1.0)]),
            }
            for path, (targets, comps) in specs.items():
                if not self.animated(*targets):
                    continue
                if path == "rotation":
                    sample = lambda f, c=comps[0]: c.evaluate(f)  # noqa: E731
                else:
                    sample = lambda f, cs=comps: np.stack(  # noqa: E731
                        [c.evaluate(f) for c in cs], axis=1)
                self.channels.append(Channel(node, name, path, sample, comps,
                                             [self.curves[t] for t in targets if t in self.curves]))

    # -- meshes, materials, skins ---------------------------------------------

    def meshes(self) -> None:
        shapes: dict[tuple, tuple | None] = {}  # circles and rectangles by their sizes
        for obj in self.doc.objects:
            key = {"circle": (obj.radius,), "rectangle": (obj.width, obj.height)}.get(obj.kind)
            if key is not None and (obj.kind, *key) in shapes:
                geometry = shapes[(obj.kind, *key)]
            else:
                geometry = shape_geometry(obj)
                if geometry is not None:
                    vertices, triangles, uvs = geometry
                    triangles = triangles[self.non_degenerate(vertices, triangles)]
                    geometry = (vertices, triangles, uvs) if len(triangles) else None
                if key is not None:
                    shapes[(obj.kind, *key)] = geometry
            if geometry is None:
                continue
            vertices, triangles, uvs = geometry
            skin = getattr(obj, "skin", None) if obj.kind == "mesh" else None
            mesh = self.add_mesh(obj, vertices, triangles, uvs, skin)
            if skin is None:
                self.b.gltf["nodes"][self.node_of[obj.name]]["mesh"] = mesh
            else:
                # A skinned mesh node's own transform is ignored by glTF (and must
                # sit at the root): its vertices are posed by the joints alone.
                node = self.add_node(f"{obj.name}.skinned", None, ((0, 0), 0.0, (1, 1)),
                                     {"inbetween": {"skinned_mesh": obj.name}})
                self.b.gltf["nodes"][node]["mesh"] = mesh
                self.b.gltf["nodes"][node]["skin"] = self.add_skin(obj, skin)

    @staticmethod
    def non_degenerate(vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
        p = vertices[triangles]
        cross = ((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
                 - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0]))
        scale = float(np.ptp(vertices, axis=0).max()) or 1.0
        distinct = ((triangles[:, 0] != triangles[:, 1]) & (triangles[:, 1] != triangles[:, 2])
                    & (triangles[:, 0] != triangles[:, 2]))
        return distinct & (np.abs(cross) > 1e-12 * scale * scale)

    def add_mesh(self, obj, vertices, triangles, uvs, skin) -> int:
        positions = np.column_stack([vertices, np.zeros(len(vertices))])
        attributes = {"POSITION": self.accessor(positions, FLOAT, "VEC3",
                                                target=ARRAY_BUFFER, bounds=True)}
        texture = self.add_texture(obj) if obj.kind == "mesh" and obj.texture else None
        if texture is not None and uvs is None:
            raise ExportError(f"object {obj.name!r}: a texture needs 'uvs'")
        if texture is not None:
            # Document UVs have v = 0 at the bottom of the image, glTF at the top.
            tex = np.column_stack([uvs[:, 0], 1.0 - uvs[:, 1]])
            attributes["TEXCOORD_0"] = self.accessor(tex, FLOAT, "VEC2", target=ARRAY_BUFFER)
        if skin is not None:
            joints, weights = self.skin_attributes(skin)
            ctype = UNSIGNED_BYTE if joints.max(initial=0) < 256 else UNSIGNED_SHORT
            attributes["JOINTS_0"] = self.accessor(joints, ctype, "VEC4", target=ARRAY_BUFFER)
            attributes["WEIGHTS_0"] = self.accessor(weights, FLOAT, "VEC4", target=ARRAY_BUFFER)
        index_type = UNSIGNED_SHORT if len(vertices) < 65535 else UNSIGNED_INT
        indices = self.accessor(triangles.reshape(-1), index_type, "SCALAR",
                                target=ELEMENT_ARRAY_BUFFER)
        material = self.add_material(obj, texture)
        return self.b.append("meshes", {
            "name": obj.name,
            "primitives": [{"attributes": attributes, "indices": indices,
                            "material": material, "mode": 4}],
        })

    def accessor(self, values: np.ndarray, component_type: int, accessor_type: str,
                 **options) -> int:
        """A geometry accessor, shared by every mesh with the same data: ten thousand
        circles of one radius store their vertices once (meshes differ only in
        their materials)."""
        values = np.ascontiguousarray(values)
        key = (values.tobytes(), values.dtype.str, values.shape, component_type, accessor_type,
               tuple(sorted(options.items())))
        index = self.geometry_accessors.get(key)
        if index is None:
            index = self.b.add_accessor(values, component_type, accessor_type, **options)
            self.geometry_accessors[key] = index
        return index

    @staticmethod
    def skin_attributes(skin) -> tuple[np.ndarray, np.ndarray]:
        """JOINTS_0 / WEIGHTS_0: duplicate joints merged, unused slots zeroed, sums of 1."""
        joints = np.asarray(skin.joints, dtype=np.int64).reshape(-1, 4).copy()
        weights = np.asarray(skin.weights, dtype=np.float64).reshape(-1, 4).copy()
        for slot in range(1, 4):
            for other in range(slot):
                same = (joints[:, slot] == joints[:, other]) & (weights[:, other] > 0)
                weights[same, other] += weights[same, slot]
                weights[same, slot] = 0.0
        weights[weights < 0] = 0.0
        joints[weights == 0] = 0
        total = weights.sum(axis=1, keepdims=True)
        weights = np.where(total > 0, weights / np.where(total > 0, total, 1.0), [1.0, 0, 0, 0])
        w32 = weights.astype(np.float32)
        # Put the float32 rounding residue on the largest weight so each row sums to 1.
        big = np.argmax(w32, axis=1)
        rows = np.arange(len(w32))
        w32[rows, big] += np.float32(1.0) - w32.sum(axis=1, dtype=np.float32)
        return joints, w32

    def add_skin(self, obj, skin) -> int:
        from app.scene import trs_matrices

        arm = self.objects[skin.armature]
        rest = np.zeros((len(arm.bones), 3, 3))
        index = {b.name: i for i, b in enumerate(arm.bones)}
        for i, bone in enumerate(arm.bones):
            local = trs_matrices(bone.head[0], bone.head[1], bone.rest_rotation, 1.0, 1.0)
            rest[i] = local if bone.parent is None else rest[index[bone.parent]] @ local
        inverse = np.linalg.inv(rest)
        ibm = np.zeros((len(arm.bones), 4, 4))
        ibm[:, :2, :2] = inverse[:, :2, :2]
        ibm[:, :2, 3] = inverse[:, :2, 2]
        ibm[:, 2, 2] = ibm[:, 3, 3] = 1.0
        columns = np.transpose(ibm, (0, 2, 1)).reshape(len(arm.bones), 16)  # column-major
        accessor = self.b.add_accessor(columns, FLOAT, "MAT4")
        joints = [self.bone_node[(arm.name, b.name)] for b in arm.bones]
        return self.b.append("skins", {
            "name": obj.name,
            "joints": joints,
            "inverseBindMatrices": accessor,
            "skeleton": self.node_of[arm.name],
        })

    def add_texture(self, obj) -> int:
        from app.images import TextureError, decode_image, encode_png, texture_path

        try:
            path = texture_path(obj.texture, self.base_dir, obj.name)
            if path not in self.textures:
                # Decoded, checked and encoded again: only pixels leave in the file,
                # never the bytes of whatever the name pointed at.
                rgba = decode_image(path, f"object {obj.name!r}: texture {obj.texture!r}")
                image = self.b.add_image(encode_png(rgba), "image/png")
                self.textures[path] = self.b.append("textures", {"source": image})
        except TextureError as err:
            raise ExportError(str(err)) from None
        return self.textures[path]

    def add_material(self, obj, texture: int | None) -> int:
        self.used_unlit = True
        opacity = float(self.pose.opacity.get(obj.name, 1.0))
        color = [float(c) for c in srgb_to_linear(obj.color)] + [opacity]
        pbr: dict = {"baseColorFactor": color, "metallicFactor": 0.0, "roughnessFactor": 1.0}
        if texture is not None:
            pbr["baseColorTexture"] = {"index": texture}
        material = {
            "name": obj.name,
            "pbrMetallicRoughness": pbr,
            "doubleSided": True,
            "extensions": {"KHR_materials_unlit": {}},
        }
        if opacity < 1.0 or texture is not None:
            material["alphaMode"] = "BLEND"
        return self.b.append("materials", material)

    # -- animation ---------------------------------------------------------------

    def animation(self) -> None:
        samplers, channels = [], []
        input_cache: dict[bytes, int] = {}
        # Exact keys, or what to resample; the range probes of a block of channels
        # share their frames, so their tracks are evaluated in one pass first.
        n_range = max(2, int(np.ceil((self.end - self.start) * RANGE_SAMPLES_PER_FRAME)) + 1)
        # (A range too long to resample is refused by plan_keys, channel by channel.)
        probe = np.linspace(self.start, self.end, n_range) if n_range <= MAX_PROBE else None
        plans = []
        for begin in range(0, len(self.channels), PREFETCH_TRACKS):
            block = self.channels[begin:begin + PREFETCH_TRACKS]
            if probe is not None:
                self.prefetch(probe, self.channel_targets(block))
            plans += [self.guarded(channel, plan_keys, channel, self.start, self.end,
                                   self.tolerance, self.fps) for channel in block]
            self.prefetched.clear()
        # Every channel to resample, fitted together (one sweep for thousands of them).
        jobs = [k for k, plan in enumerate(plans) if isinstance(plan, Resampling)]

        def prepare(window: list[tuple[int, np.ndarray]]) -> None:
            self.prefetched.clear()
            by_times: dict[bytes, tuple[np.ndarray, list]] = {}
            for index, times in window:
                entry = by_times.setdefault(times.tobytes(), (times, []))
                entry[1].append(self.channels[jobs[index]])
            for times, channels in by_times.values():
                self.prefetch(times, self.channel_targets(channels))

        try:
            fitted = fit_many([plans[k].problem for k in jobs], prepare)
        except NonFiniteError as err:
            raise self.channel_error(self.channels[jobs[err.problem]], err) from None
        finally:
            self.prefetched.clear()
        for k, keys in zip(jobs, fitted, strict=True):
            plans[k] = plans[k].keys(keys)
        for channel, keys in zip(self.channels, plans, strict=True):
            if keys is None:
                continue
            seconds = ((keys.frames - self.start) / self.fps).astype(np.float32)
            if np.any(np.diff(seconds) <= 0):
                k = int(np.argmax(np.diff(seconds) <= 0))
                raise self.channel_error(
                    channel, f"keys at frames {keys.frames[k]:g} and {keys.frames[k + 1]:g} are "
                    f"the same time in glTF's float32 seconds ({seconds[k]:g} s); export a "
                    "shorter range (--frames) or fewer frames per second")
            key = seconds.tobytes()
            if key not in input_cache:
                input_cache[key] = self.b.add_accessor(seconds, FLOAT, "SCALAR", bounds=True)
            output = self.output_values(channel, keys)
            with np.errstate(over="ignore", invalid="ignore"):
                stored = output.astype(np.float32)
            if not np.isfinite(stored).all():
                raise self.channel_error(channel, "has values beyond float32 (glTF's numbers)")
            out_type = "VEC4" if channel.path == "rotation" else "VEC3"
            samplers.append({
                "input": input_cache[key],
                "output": self.b.add_accessor(output, FLOAT, out_type),
                "interpolation": keys.interpolation,
            })
            channels.append({"sampler": len(samplers) - 1,
                             "target": {"node": channel.node, "path": channel.path}})
            self.reports.append(ChannelReport(channel.node_name, channel.path,
                                              keys.interpolation, len(keys.frames), keys.exact,
                                              keys.tolerance))
        if channels:
            self.b.append("animations", {"name": "animation", "samplers": samplers,
                                         "channels": channels})

    @staticmethod
    def channel_error(channel: Channel, reason) -> ExportError:
        what = "bone" if "/" in channel.node_name else "object"  # object names have no "/"
        return ExportError(f"{what} {channel.node_name!r}: {channel.path}: {reason}")

    def guarded(self, channel: Channel, fn, *args):
        """``fn(*args)`` with what goes wrong said as one line about ``channel``."""
        try:
            return fn(*args)
        except (NonFiniteError, LimitError) as err:
            raise self.channel_error(channel, err) from None

    def output_values(self, channel: Channel, keys: SampledKeys) -> np.ndarray:
        values = keys.values
        if channel.path == "rotation" and values.shape[1] == 1:
            return quaternions(values[:, 0])  # exact STEP / LINEAR angles (cubic ones are
            # fitted on quaternions and arrive with four components)
        if keys.interpolation != "CUBICSPLINE":
            return values
        # Tangents are per second in glTF: d/dt = fps · d/dframe.
        a = keys.in_tangents * self.fps
        b = keys.out_tangents * self.fps
        return np.stack([a, values, b], axis=1).reshape(-1, values.shape[1])

    # -- the camera and the scene ----------------------------------------------------

    def camera(self) -> None:
        cam = self.doc.camera
        half = float(cam.height) / 2
        aspect = 16.0 / 9.0  # documents store only the view's height
        index = self.b.append("cameras", {
            "name": "camera",
            "type": "orthographic",
            "orthographic": {"xmag": half * aspect, "ymag": half, "znear": 0.01, "zfar": 100.0},
        })
        node = {"name": "camera", "camera": index,
                "translation": [float(cam.center[0]), float(cam.center[1]), 10.0],
                "extras": {"inbetween": {"camera": True}}}
        self.roots.append(self.b.append("nodes", node))

    def build(self) -> GltfBuilder:
        # The nodes' static transforms are every track at the first frame.
        self.prefetch(np.array([self.start]), list(self.curves))
        self.object_nodes()
        self.prefetched.clear()
        self.meshes()
        self.camera()
        if self.end > self.start:
            self.animation()
        if self.used_unlit:
            self.b.gltf["extensionsUsed"] = ["KHR_materials_unlit"]
        self.b.gltf["scenes"] = [{"name": "scene", "nodes": self.roots}]
        self.b.gltf["scene"] = 0
        # Lets an import restore the timing: time 0 s is frame_start.
        self.b.gltf["asset"]["extras"] = {"inbetween": {
            "fps": self.fps, "frame_start": self.start, "frame_end": self.end}}
        return self.b


def build_gltf(
    doc, *, tolerance: float = DEFAULT_TOLERANCE,
    frames: tuple[float, float] | None = None, base_dir: str | Path | None = None,
) -> tuple[GltfBuilder, list[ChannelReport], tuple[float, float]]:
    """Build the glTF asset of ``doc`` in memory (see :func:`export_gltf`)."""
    doc = as_document(doc)
    start, end = frame_range(doc, frames)
    if not tolerance > 0:
        raise ValueError(f"tolerance must be > 0 (got {tolerance!r})")
    # Degenerate documents (scales of 0, overflowing hierarchies) make numpy warn on
    # stderr; every value written is checked for being finite instead, and what is
    # not is reported as one line naming the object.
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        exporter = _Exporter(doc, start, end, float(tolerance),
                             None if base_dir is None else Path(base_dir))
        return exporter.build(), exporter.reports, (start, end)


def export_gltf(
    doc, out: str | Path, *, tolerance: float = DEFAULT_TOLERANCE,
    frames: tuple[float, float] | None = None, separate_bin: bool = False,
    base_dir: str | Path | None = None,
) -> ExportResult:
    """Write ``doc`` as ``out`` (``.gltf`` or ``.glb``).

    Parameters
    ----------
    doc : Document or document dict
    out : path ending in ``.gltf`` (buffer embedded as a data URI, or in
        ``<stem>.bin`` with ``separate_bin``) or ``.glb``
    tolerance : float
        Resampled channels stay within ``tolerance × value range`` of the
        document at every sub-frame sample (rotations: of the angle range).
    frames : (start, end), optional
        Frame range; default the document's. Time 0 s is ``start``.
    base_dir : directory where textures are looked up first (the document's)
    """
    builder, reports, (start, end) = build_gltf(doc, tolerance=tolerance, frames=frames,
                                                base_dir=base_dir)
    files = write_gltf(builder, out, separate_bin=separate_bin)
    return ExportResult(files, reports, start, end, float(as_document(doc).fps))
