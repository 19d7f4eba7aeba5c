"""Document keys from glTF sampler values: plain, 1/3-handle bezier, refitted cubic rotations.

* STEP / LINEAR values become ``constant`` / ``linear`` keys;
* a CUBICSPLINE component becomes ``bezier`` keys with free handles at 1/3 of each
  segment in time: exactly the same cubic (docs/interchange.md shows the algebra);
* a CUBICSPLINE rotation is a normalised cubic in quaternion space, not a cubic in
  the angle, so it is resampled into 1/3-handle bezier keys within the tolerance.
"""

from __future__ import annotations

import numpy as np

from app.interchange.resample import fit_keys, hermite
from app.limits import MAX_FRAMES_PER_COMMAND, LimitError
from spline.vocabulary import MERGE_THRESHOLD

# Samples per segment used to unwrap a cubic rotation's angle.
UNWRAP_SAMPLES = 64
# A cubic rotation is refitted to this share of the tolerance, so that an
# export (which uses up to 0.8 of it) followed by an import stays within it.
IMPORT_FIT_SHARE = 0.1
# The refit of a cubic rotation offers a key every ROTATION_FIT_GRID frames and
# checks ROTATION_FIT_CHECKS samples per grid step (fit_keys' defaults), 32
# samples a frame. Past MAX_FRAMES_PER_COMMAND samples (a span of 31,250
# frames) the grid widens so that the count stays there: a rotation over hours
# is checked a little less densely instead of costing minutes and gigabytes.
ROTATION_FIT_GRID = 0.25
ROTATION_FIT_CHECKS = 8
# Quaternion samples evaluated at once for the unwrapped angle reference, so
# its temporaries stay near 30 MB however many keys the rotation has.
UNWRAP_CHUNK = 1 << 18


# Keys closer than this (frames) are refitted: a document merges keys closer than
# MERGE_THRESHOLD (Blender's rule), and the exporter keeps its keys 1/64 frame apart.
MIN_KEY_GAP = 1.0 / 64.0
assert MIN_KEY_GAP > MERGE_THRESHOLD


def too_close(frames: np.ndarray) -> bool:
    """Whether a document would merge some of these key frames (see MIN_KEY_GAP)."""
    return len(frames) > 1 and float(np.min(np.diff(frames))) < MIN_KEY_GAP


def refitted_keys(importer, frames, times, kind, values, a_tan, b_tan, spath: str,
                  target: str, fit=fit_keys) -> list[dict]:
    """Keys of one LINEAR / CUBICSPLINE component whose keys lie closer than a document
    keeps them: the sampler is played exactly and refitted into bezier keys at least
    1/64 frame apart, within the tolerance × its range."""
    n_seg = len(times) - 1

    def played(frames_in: np.ndarray) -> np.ndarray:
        t = np.clip((np.asarray(frames_in) - importer.frame_start) / importer.fps,
                    times[0], times[-1])
        k = np.clip(np.searchsorted(times, t, side="right") - 1, 0, n_seg - 1)
        if kind == "LINEAR":
            u = (t - times[k]) / (times[k + 1] - times[k])
            return (values[k] + u * (values[k + 1] - values[k]))[:, None]
        return hermite(times[k], times[k + 1], values[k][:, None], values[k + 1][:, None],
                       b_tan[k][:, None], a_tan[k + 1][:, None], t)

    importer.count_items(len(frames), spath + ".input", "keys", charge=False)
    tol = max(importer.tolerance * float(np.ptp(values)), 1e-9)
    most_steps = (MAX_FRAMES_PER_COMMAND - 1 - ROTATION_FIT_CHECKS) / ROTATION_FIT_CHECKS
    grid = max(ROTATION_FIT_GRID, float(frames[-1] - frames[0]) / most_steps)
    try:
        fitted = fit(played, frames[0], frames[-1], IMPORT_FIT_SHARE * tol,
                     breakpoints=candidates(frames, grid), grid=grid,
                     checks=ROTATION_FIT_CHECKS, min_width=MIN_KEY_GAP)
    except LimitError as err:
        raise importer.asset.error(spath + ".input", str(err)) from None
    importer.count_items(len(fitted.frames), spath + ".input", "keys")
    report_refit(importer, played, fitted, frames, tol, spath, target)
    return bezier_keys(fitted.frames, (fitted.frames - importer.frame_start) / importer.fps,
                       fitted.values[:, 0], fitted.in_tangents[:, 0] * importer.fps,
                       fitted.out_tangents[:, 0] * importer.fps)


def candidates(frames: np.ndarray, grid: float) -> np.ndarray:
    """Key frames a refit may use: the source keys, and quarters of the source segments
    shorter than two grid steps (the grid alone offers no key inside them), spaced."""
    short = np.nonzero(np.diff(frames) < 2 * grid)[0]
    inner = (frames[short, None] + np.diff(frames)[short, None] * np.array([0.25, 0.5, 0.75]))
    return spaced(np.union1d(frames, inner.ravel()))


def spaced(frames: np.ndarray) -> np.ndarray:
    """The frames with each one pushed to at least MIN_KEY_GAP after the one before (a
    ramp shorter than that keeps its start and becomes that long); the end stays."""
    kept = [float(frames[0])]
    for f in frames[1:-1]:
        f = max(float(f), kept[-1] + MIN_KEY_GAP)
        if frames[-1] - f >= MIN_KEY_GAP:
            kept.append(f)
    return np.asarray(kept + [float(frames[-1])])


def report_refit(importer, played, fitted, frames, tol: float, spath: str, what: str) -> None:
    """A loss when keys too close for a document could not be refitted within ``tol``."""
    worst = _fit_error(played, fitted, max(MIN_KEY_GAP / 8, float(frames[-1] - frames[0])
                                           / MAX_FRAMES_PER_COMMAND))
    if worst > tol:
        importer.lose(spath + ".input", f"keys {float(np.min(np.diff(frames))):.3g} frames "
                      "apart, closer than a document keeps them (it merges keys within 0.01 "
                      f"frames): {what} refitted, off by up to {worst:.3g}")


def _fit_error(played, fitted, step: float) -> float:
    """The largest difference between ``played`` and the fitted keys' cubic, every ``step``."""
    frames = np.arange(fitted.frames[0], fitted.frames[-1], step)
    k = np.clip(np.searchsorted(fitted.frames, frames, side="right") - 1, 0,
                len(fitted.frames) - 2)
    approx = hermite(fitted.frames[k], fitted.frames[k + 1], fitted.values[k],
                     fitted.values[k + 1], fitted.out_tangents[k], fitted.in_tangents[k + 1],
                     frames)
    return float(np.abs(approx - played(frames)).max(initial=0.0))


def wrap180(a: np.ndarray) -> np.ndarray:
    """Angles in degrees wrapped to [-180, 180)."""
    return (np.asarray(a) + 180.0) % 360.0 - 180.0


def unwrapped_degrees(wrapped: np.ndarray) -> np.ndarray:
    """Consecutive keys turn the short way (as slerp does): a continuous angle track."""
    return np.concatenate([[wrapped[0]], wrapped[0] + np.cumsum(wrap180(np.diff(wrapped)))])


def plain_keys(frames, values, interpolation: str) -> list[dict]:
    """Keys of one interpolation (``constant`` / ``linear``) at ``frames`` with ``values``."""
    return [{"frame": f, "value": v, "interpolation": interpolation}
            for f, v in zip(np.asarray(frames, dtype=np.float64).tolist(),
                            np.asarray(values, dtype=np.float64).tolist(), strict=True)]


def bezier_keys(frames, times, values, a_tan, b_tan) -> list[dict]:
    """Bezier keys with free handles at 1/3 reproducing a cubic Hermite spline exactly.

    ``a_tan`` / ``b_tan`` are the in/out tangents per second at ``times``: the
    right handle of key k is ``(f_k + Δf/3, v_k + b_k·Δt/3)``, the left handle
    of key k+1 is ``(f_{k+1} − Δf/3, v_{k+1} − a_{k+1}·Δt/3)``. Needs two keys
    or more; computed for all keys at once.
    """
    frames, times, values, a_tan, b_tan = (np.asarray(a, dtype=np.float64) for a in
                                           (frames, times, values, a_tan, b_tan))
    df, dt = np.diff(frames), np.diff(times)
    # The outer handles of the end keys mirror the neighbouring segment's third.
    df_l, dt_l = np.concatenate([df[:1], df]), np.concatenate([dt[:1], dt])
    df_r, dt_r = np.concatenate([df, df[-1:]]), np.concatenate([dt, dt[-1:]])
    columns = (frames, values, frames - df_l / 3, values - a_tan * dt_l / 3,
               frames + df_r / 3, values + b_tan * dt_r / 3)
    return [{"frame": f, "value": v, "interpolation": "bezier",
             "handle_left_type": "free", "handle_right_type": "free",
             "handle_left": [lf, lv], "handle_right": [rf, rv]}
            for f, v, lf, lv, rf, rv in zip(*(c.tolist() for c in columns), strict=True)]


def cubic_rotation_keys(importer, frames, times, values, a_tan, b_tan, angles,
                        spath: str, target: str, fit=fit_keys) -> list[dict]:
    """A CUBICSPLINE rotation, resampled to angle keys within the tolerance.

    ``importer`` gives the timing (``frame_start``, ``fps``), the ``tolerance``, the
    item count (``count_items``) and the errors (``asset.error``); ``values`` and the
    tangents are quaternions turning about z; ``fit`` is the key fitter
    (:func:`app.interchange.resample.fit_keys`; the hostile tests count its samples).

    Costs are bounded first: the dense reference holds UNWRAP_SAMPLES
    samples per key (so the keys are counted against MAX_IMPORTED_ITEMS
    before it is built) and the refit's grid samples at most
    MAX_FRAMES_PER_COMMAND times over the whole span.
    """
    importer.count_items(len(frames), spath + ".input", "keys", charge=False)
    # Room for the end sample and the rounding up of span / grid to whole steps.
    most_steps = (MAX_FRAMES_PER_COMMAND - 1 - ROTATION_FIT_CHECKS) / ROTATION_FIT_CHECKS
    grid = max(ROTATION_FIT_GRID, float(frames[-1] - frames[0]) / most_steps)

    # Only the z and w parts matter for the angle (x and y are ~0, checked at the keys).
    zw, a_zw, b_zw = values[:, 2:], a_tan[:, 2:], b_tan[:, 2:]
    n_seg = len(times) - 1

    def segment_of(t: np.ndarray) -> np.ndarray:
        return np.clip(np.searchsorted(times, t, side="right") - 1, 0, n_seg - 1)

    def raw_angles(t: np.ndarray) -> np.ndarray:
        """Wrapped angles (radians) of the spline at times ``t`` (within the keys)."""
        k = segment_of(t)
        q = hermite(times[k], times[k + 1], zw[k], zw[k + 1], b_zw[k], a_zw[k + 1], t)
        return 2.0 * np.arctan2(q[:, 0], q[:, 1])

    # A dense, unwrapped reference, so any sample time gets the angle on the
    # right turn: UNWRAP_SAMPLES per segment (then the last key), built and
    # unwrapped a chunk of segments at a time to keep temporaries small.
    steps = np.arange(UNWRAP_SAMPLES) / UNWRAP_SAMPLES
    dense = np.empty(n_seg * UNWRAP_SAMPLES + 1)
    per_chunk = max(1, UNWRAP_CHUNK // UNWRAP_SAMPLES)
    carry = None  # (raw, unwrapped) angle of the last sample so far
    for lo in range(0, n_seg, per_chunk):
        hi = min(lo + per_chunk, n_seg)
        t = (times[lo:hi, None] + np.diff(times[lo:hi + 1])[:, None] * steps).ravel()
        if hi == n_seg:
            t = np.append(t, times[-1])
        raw = raw_angles(t)
        if carry is None:
            part = np.unwrap(raw)
        else:  # continue from the last sample of the previous chunk
            part = np.unwrap(np.concatenate([[carry[0]], raw]))[1:] + (carry[1] - carry[0])
        dense[lo * UNWRAP_SAMPLES:lo * UNWRAP_SAMPLES + len(part)] = part
        carry = (raw[-1], part[-1])
    dense = np.degrees(dense, out=dense)
    dense += angles[0] - dense[0]

    def reference(t: np.ndarray) -> np.ndarray:
        """The dense reference at ``t``, linear between its samples."""
        k = segment_of(t)
        pos = (t - times[k]) / (times[k + 1] - times[k]) * UNWRAP_SAMPLES
        j = np.clip(np.floor(pos).astype(np.int64), 0, UNWRAP_SAMPLES - 1)
        i = k * UNWRAP_SAMPLES + j
        return dense[i] + (dense[i + 1] - dense[i]) * (pos - j)

    def angle_at(frames_in: np.ndarray) -> np.ndarray:
        t_sec = np.clip((np.asarray(frames_in) - importer.frame_start) / importer.fps,
                        times[0], times[-1])
        out = np.empty(len(t_sec))
        for lo in range(0, len(t_sec), UNWRAP_CHUNK):
            t = t_sec[lo:lo + UNWRAP_CHUNK]
            ref = reference(t)
            out[lo:lo + UNWRAP_CHUNK] = ref + wrap180(np.degrees(raw_angles(t)) - ref)
        return out[:, None]

    span = float(np.ptp(dense))
    tol = max(importer.tolerance * span, 1e-6)
    try:
        fitted = fit(angle_at, frames[0], frames[-1], IMPORT_FIT_SHARE * tol,
                     breakpoints=candidates(frames, grid), grid=grid,
                     checks=ROTATION_FIT_CHECKS, min_width=MIN_KEY_GAP)
    except LimitError as err:  # not expected with the grid above; one line if it happens
        raise importer.asset.error(spath + ".input", str(err)) from None
    importer.count_items(len(fitted.frames), spath + ".input", "keys")
    if too_close(frames):
        report_refit(importer, angle_at, fitted, frames, tol, spath, target)
    return bezier_keys(fitted.frames, (fitted.frames - importer.frame_start) / importer.fps,
                       fitted.values[:, 0], fitted.in_tangents[:, 0] * importer.fps,
                       fitted.out_tangents[:, 0] * importer.fps)

# -- the document --------------------------------------------------------------
