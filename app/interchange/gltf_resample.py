"""Resampling plans for the glTF channels that cannot be written exactly.

:func:`plan_keys` gives a channel's exact keys (:mod:`.gltf_channels`) where
its tracks allow them, else the :class:`Resampling` to run: the error-bounded
fit of :mod:`app.interchange.resample` over every sub-frame check sample, with
the tolerance, breakpoints (source key frames, repeated over cycles) and key
spacing that the channel needs. Rotations are fitted on quaternions with the
angle a player shows as the error.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.interchange.gltf_angles import (
    lerp_angle_columns,
    quaternion_angle_error,
    quaternions,
    slerp_nlerp_error,
)
from app.interchange.gltf_channels import (
    Channel,
    SampledKeys,
    cycles_active,
    exact_keys,
    split_for_slerp,
)
from app.interchange.resample import FitProblem, Keys, NonFiniteError, fit_many
from app.limits import LimitError, frame_count

# Float32 storage: a tolerance below a few units in the last place of the
# stored values cannot be met, so it is floored there.
FLOAT32_ULPS = 8 * float(np.finfo(np.float32).eps)
# Fitting aims at this fraction of the tolerance: the rest covers float32
# rounding of times, values and tangents and the motion between check samples.
FIT_SAFETY = 0.8
# Rotations are never held to less than this (degrees): float32 quaternions
# resolve angles to ~1e-5 degrees.
MIN_ANGLE_TOLERANCE = 1e-4
# Resampled keys are at least this many frames apart (and several float32 units of
# the time). Only a jump or a cluster of kinks needs keys this close: the scene's
# auto stretch gives way to a contact squash within a few hundredths of a frame.
# (A document merges keys closer than 0.01 frames, so an import resamples there.)
MIN_KEY_GAP = 1.0 / 256.0
# Rotations keep keys 0.01 frames apart (what a document holds): no rotation of the
# scene needs closer ones, and an import then keeps every rotation key.
MIN_ROTATION_KEY_GAP = 0.01
# Samples per frame used to measure a channel's value range.
RANGE_SAMPLES_PER_FRAME = 8
# Fastest rotation resampled: 180° between check samples.
MAX_TURN_PER_FRAME = 180.0 * 32
# Check samples per frame of the resampling (fit_keys' grid of 1/4 frame, 8 checks a step).
RESAMPLE_SAMPLES_PER_FRAME = 32


def _breakpoints(curves: list, start: float, end: float) -> np.ndarray:
    """Key frames of the curves inside the range, repeated over cycles."""
    points = []
    for curve in curves:
        frames = np.array([k.frame for k in curve.keys], dtype=np.float64)
        points.append(frames)
        period = frames[-1] - frames[0]
        cyclic = cycles_active(curve, "before") or cycles_active(curve, "after")
        if cyclic and period > 0:
            lo = int(np.floor((start - frames[-1]) / period))
            hi = int(np.ceil((end - frames[0]) / period))
            for m in range(lo, hi + 1):
                points.append(frames + m * period)
    if not points:
        return np.empty(0)
    allp = np.concatenate(points)
    return np.unique(allp[(allp > start) & (allp < end)])


#: Sampler kinds an export may write: "auto" = exact CUBICSPLINE / LINEAR / STEP
#: where the tracks allow, CUBICSPLINE resampling elsewhere; "linear" = LINEAR
#: (STEP where constant) only, for importers that drop CUBICSPLINE tangents.
INTERPOLATION_MODES = ("auto", "linear")
# Linear resampling: candidate keys every 1/16 frame, 2 checks a step (32 a frame,
# as the cubic fit's 1/4 frame × 8): linear keys are often closer than 1/4 frame.
LINEAR_GRID, LINEAR_CHECKS = 1.0 / 16.0, 2


@dataclass
class Resampling:
    """A channel that has to be resampled: the fit to run and the tolerance it holds."""

    problem: FitProblem
    tolerance: float  # absolute (degrees for rotation)
    floor: float = 0.0  # the least tolerance float32 keys can hold

    def hold(self, absolute: float) -> None:
        """Fit to ``absolute`` (floored) instead of the tolerance it was planned with."""
        absolute = float(absolute)
        # (A lever arm that overflows says nothing: the floor then holds.)
        self.tolerance = max(absolute, self.floor) if np.isfinite(absolute) else self.floor
        self.problem.tolerance = FIT_SAFETY * self.tolerance

    def keys(self, fitted: Keys) -> SampledKeys:
        if self.problem.tangents == "linear":
            values = fitted.values
            if self.problem.error is slerp_nlerp_error:
                values = values[:, :1]  # the angle column: written as quaternions
            return SampledKeys("LINEAR", fitted.frames, values, exact=False,
                               tolerance=self.tolerance)
        return SampledKeys("CUBICSPLINE", fitted.frames, fitted.values, fitted.in_tangents,
                           fitted.out_tangents, exact=False, tolerance=self.tolerance)


def exact_plan(channel: Channel, start: float, end: float,
               interpolation: str = "auto") -> SampledKeys | None:
    """The channel's exact keys if ``interpolation`` mode can write them, else None
    (then it is resampled, or constant)."""
    if channel.components is None:
        return None
    exact = exact_keys(channel.components, start, end)
    if exact is None or (interpolation == "linear" and exact.interpolation == "CUBICSPLINE"):
        return None
    if channel.path != "rotation" or exact.interpolation == "STEP":
        return exact
    if exact.interpolation == "LINEAR" and interpolation == "auto":
        return split_for_slerp(exact)
    # A cubic angle is not a cubic quaternion; a linear one plays as nlerp in
    # some importers, which only keys close enough together keep on the angle.
    return None


def plan_keys(channel: Channel, start: float, end: float, tolerance: float,
              fps: float = 24.0, interpolation: str = "auto",
              absolute: float | None = None) -> SampledKeys | Resampling | None:
    """Exact keys where possible, else the :class:`Resampling` to run; None if constant.

    ``tolerance`` is a fraction of the channel's value range, unless
    ``absolute`` gives the tolerance itself (in the channel's units, degrees for
    rotations). Resamplings of many channels are run together by
    :func:`fit_many` (see :meth:`_Exporter.plan_animation`); :func:`choose_keys`
    runs one at once.
    """
    exact = exact_plan(channel, start, end, interpolation)
    if exact is not None:
        return exact
    return resampling_plan(channel, start, end, tolerance, fps, interpolation, absolute)


def resampling_plan(channel: Channel, start: float, end: float, tolerance: float,
                    fps: float = 24.0, interpolation: str = "auto",
                    absolute: float | None = None) -> Resampling | None:
    """The :class:`Resampling` of a channel (see :func:`plan_keys`); None if constant."""
    if interpolation not in INTERPOLATION_MODES:
        raise ValueError(f"interpolation must be one of {', '.join(INTERPOLATION_MODES)} "
                         f"(got {interpolation!r})")
    is_rotation = channel.path == "rotation"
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
    wanted = tolerance * value_range if absolute is None else absolute
    if is_rotation:
        floor = MIN_ANGLE_TOLERANCE
        if value_range <= MIN_ANGLE_TOLERANCE * 1e-3:
            return None
    else:
        # float32 rounds the values, the tangents and the key times alike: a steep
        # channel cannot be held closer than its slope times the float32 step of the
        # time in seconds (in frames) plus a few float32 units of its slope × 1 frame.
        slope = float(np.max(np.abs(np.diff(probe, axis=0)))) * RANGE_SAMPLES_PER_FRAME
        time_step = float(np.spacing(np.float32((end - start) / fps))) * fps
        floor = max(FLOAT32_ULPS * magnitude, (FLOAT32_ULPS + time_step) * slope, 1e-12)
        if value_range <= FLOAT32_ULPS * max(magnitude, 1.0) * 1e-2:
            return None
    tol = max(wanted, floor)
    breakpoints = _breakpoints(channel.curves, start, end)
    if channel.kinks is not None:
        kinks = np.asarray(channel.kinks, dtype=np.float64)
        breakpoints = np.union1d(breakpoints, kinks[(kinks > start) & (kinks < end)])
    # Keys stay MIN_KEY_GAP (rotations MIN_ROTATION_KEY_GAP) apart and several
    # float32 units of the latest time in seconds.
    seconds_ulp = float(np.spacing(np.float32((end - start) / fps)))
    gap = max(MIN_ROTATION_KEY_GAP if is_rotation else MIN_KEY_GAP, 8.0 * seconds_ulp * fps)
    options = dict(breakpoints=breakpoints, min_width=gap)
    if interpolation == "linear":
        options.update(tangents="linear", grid=LINEAR_GRID, checks=LINEAR_CHECKS)
        if is_rotation:
            problem = FitProblem(lambda f: lerp_angle_columns(channel.sample(f)), start, end,
                                 FIT_SAFETY * tol, error=slerp_nlerp_error, **options)
            return Resampling(problem, tol, floor)
    if is_rotation:
        problem = FitProblem(lambda f: quaternions(channel.sample(f)), start, end,
                             FIT_SAFETY * tol, error=quaternion_angle_error, **options)
    else:
        problem = FitProblem(channel.sample, start, end, FIT_SAFETY * tol, **options)
    return Resampling(problem, tol, floor)


def choose_keys(channel: Channel, start: float, end: float, tolerance: float,
                fps: float = 24.0, interpolation: str = "auto") -> SampledKeys | None:
    """Exact keys where possible, else error-bounded resampled keys; None if constant."""
    plan = plan_keys(channel, start, end, tolerance, fps, interpolation)
    if isinstance(plan, Resampling):
        return plan.keys(fit_many([plan.problem])[0])
    return plan

