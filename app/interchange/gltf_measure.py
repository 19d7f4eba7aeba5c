"""How far a written channel is from the document: its keys played as glTF players do.

Used by ``inbetween export --verbose``: every channel's keys are rounded to
float32 (as stored), played at :data:`MEASURE_SAMPLES_PER_FRAME` points a
frame with the glTF 2.0 interpolation (Appendix C; LINEAR rotations both as
slerp and as nlerp, the worse counting) and compared with the channel's own
values. Translations and scales: the largest component difference; rotations:
degrees.
"""

from __future__ import annotations

import numpy as np

from app.interchange.gltf_angles import quaternions
from app.interchange.gltf_channels import Channel, SampledKeys

MEASURE_SAMPLES_PER_FRAME = 8


def _play(interpolation: str, times, values, in_t, out_t, t, rotation: bool) -> list:
    """The sampler at times ``t``: one array, or [slerp, nlerp] for LINEAR rotations."""
    t = np.clip(t, times[0], times[-1])
    if len(times) == 1:
        return [np.repeat(values[:1], len(t), axis=0)]
    k = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2)
    s = ((t - times[k]) / (times[k + 1] - times[k]))[:, None]
    if interpolation == "STEP":
        return [values[k + (t >= times[k + 1])]]
    if interpolation == "LINEAR":
        linear = (1 - s) * values[k] + s * values[k + 1]
        if not rotation:
            return [linear]
        a, b = values[k], values[k + 1].copy()
        dot = np.sum(a * b, axis=1)
        b[dot < 0] *= -1  # the short way, as the specification's slerp
        omega = np.arccos(np.clip(np.abs(dot), -1.0, 1.0))[:, None]
        sin = np.sin(omega)
        safe = sin > 1e-12
        wa = np.where(safe, np.sin((1 - s) * omega) / np.where(safe, sin, 1.0), 1 - s)
        wb = np.where(safe, np.sin(s * omega) / np.where(safe, sin, 1.0), s)
        return [wa * a + wb * b, linear]
    td = (times[k + 1] - times[k])[:, None]
    s2, s3 = s * s, s * s * s
    return [(2 * s3 - 3 * s2 + 1) * values[k] + td * (s3 - 2 * s2 + s) * out_t[k]
            + (-2 * s3 + 3 * s2) * values[k + 1] + td * (s3 - s2) * in_t[k + 1]]


def worst_error(channel: Channel, keys: SampledKeys, output: np.ndarray, start: float,
                end: float, fps: float) -> float:
    """The largest error of the written ``output`` (the sampler's values) against the
    channel, over [start, end] at 8 points a frame."""
    n = max(2, int(np.ceil((end - start) * MEASURE_SAMPLES_PER_FRAME)) + 1)
    frames = np.linspace(start, end, n)
    seconds = ((keys.frames - start) / fps).astype(np.float32).astype(np.float64)
    stored = output.astype(np.float32).astype(np.float64)
    width = stored.shape[1]
    in_t = out_t = None
    if keys.interpolation == "CUBICSPLINE":
        triples = stored.reshape(len(seconds), 3, width)
        in_t, stored, out_t = triples[:, 0], triples[:, 1], triples[:, 2]
    t = (frames - start) / fps
    rotation = channel.path == "rotation"
    played = _play(keys.interpolation, seconds, stored, in_t, out_t, t, rotation)
    want = np.asarray(channel.sample(frames), dtype=np.float64)
    if not rotation:
        return float(max(np.max(np.abs(p - want.reshape(n, -1))) for p in played))
    true = quaternions(want.reshape(n))
    worst = 0.0
    for q in played:
        shown = 2.0 * np.arctan2(q[:, 2], q[:, 3])  # the norm cancels
        diff = np.angle(np.exp(1j * (2.0 * np.arctan2(true[:, 2], true[:, 3]) - shown)))
        worst = max(worst, float(np.degrees(np.max(np.abs(diff)))))
    return worst
