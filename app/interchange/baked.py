"""Baked keyframe JSON: every track and every world transform, sampled per frame.

For engines that want plain numbers rather than curves. The format
(``"format": "inbetween-baked"``) is documented in docs/interchange.md; in
short, it is column-oriented: one array of frames, and for each track, each
object and each bone one array per quantity with one entry per frame.

All curves are evaluated together by the document's ``TrackSet`` and all
world matrices by ``SceneEvaluator.world_many`` (array work over the frames);
only bone heads/tails and opacities come from per-frame poses.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from app.interchange import as_document, frame_range
from app.limits import MAX_FRAMES_PER_COMMAND, LimitError, frame_count

FORMAT = "inbetween-baked"
VERSION = 1
# Frame numbers are rounded to this many decimals, so steps like 0.1 give
# 1.1 rather than 1.1000000000000001 in the file.
FRAME_DECIMALS = 9


def bake_frames(start: float, end: float, step: float = 1.0) -> np.ndarray:
    """Frames ``start, start + step, ...`` up to ``end`` (included when on the grid), (n,).

    The count is checked against :data:`app.limits.MAX_FRAMES_PER_COMMAND`
    before anything is allocated (``--frames 1-100000000`` or ``--step 1e-9``
    is refused at once); raises :class:`app.limits.LimitError`.
    """
    what = "frames"
    try:
        count = frame_count(start, end, step, what)
    except OverflowError:  # a step so small that the count is not even a float
        raise LimitError(f"{what}: more frames than the limit of "
                         f"{MAX_FRAMES_PER_COMMAND:,} per command") from None
    return np.round(start + step * np.arange(count), FRAME_DECIMALS)


def _unwrapped_degrees(radians: np.ndarray) -> np.ndarray:
    return np.degrees(np.unwrap(radians))


def _decompose_many(m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Location (n, 2), rotation (n,) degrees, scale (n, 2) of world matrices (n, 3, 3).

    The same convention as :func:`app.scene.decompose`: rotation is the angle
    of the transformed x axis (unwrapped over the frames), ``scale.x`` its
    length, ``scale.y`` signed so that the product is the determinant.
    """
    a = m[:, :2, :2]
    sx = np.hypot(a[:, 0, 0], a[:, 1, 0])
    rot = _unwrapped_degrees(np.arctan2(a[:, 1, 0], a[:, 0, 0]))
    # det / sx, as cos·a11 − sin·a01: the determinant itself would overflow for
    # matrices whose entries are merely huge (a chain of large scales).
    safe = np.where(sx > 0, sx, 1.0)
    signed = (a[:, 0, 0] / safe) * a[:, 1, 1] - (a[:, 1, 0] / safe) * a[:, 0, 1]
    sy = np.where(sx > 0, signed, np.hypot(a[:, 0, 1], a[:, 1, 1]))
    return m[:, :2, 2], rot, np.column_stack([sx, sy])


def bake_document(doc, frames=None) -> dict:
    """Sample ``doc`` at ``frames`` into the baked JSON structure.

    Parameters
    ----------
    doc : Document or document dict
    frames : (n,) array-like of frame numbers, optional
        Default: every whole frame of the document's range.

    Returns
    -------
    dict
        JSON-ready (plain lists and floats); see docs/interchange.md.
    """
    from app.scene import SceneEvaluator

    doc = as_document(doc)
    if frames is None:
        frames = bake_frames(*frame_range(doc, None))
    frames = np.asarray(frames, dtype=np.float64).reshape(-1)
    if frames.size == 0:
        raise ValueError("no frames to bake")
    if not np.all(np.isfinite(frames)):
        raise ValueError("frames must be finite numbers")
    if frames.size > MAX_FRAMES_PER_COMMAND:
        raise LimitError(f"{frames.size:,} frames exceed the limit of "
                         f"{MAX_FRAMES_PER_COMMAND:,} per command")
    fps = float(doc.fps)

    # Overflow (a deep chain of huge scales) is reported by _finite with the name
    # and frame, not as numpy's warnings on stderr.
    with np.errstate(all="ignore"):
        poses = SceneEvaluator(doc).evaluate_poses(frames)  # one batch for every frame
        return _baked(doc, frames, fps, poses)


def _baked(doc, frames: np.ndarray, fps: float, poses: list) -> dict:
    tracks = {}
    for t in doc.tracks:
        tracks[t.target] = _finite([pose.values[t.target] for pose in poses], frames,
                                   f"track {t.target!r}")
    worlds = {obj.name: np.stack([pose.world[obj.name] for pose in poses])
              for obj in doc.objects}

    objects: dict[str, dict] = {}
    for obj in doc.objects:
        m = worlds[obj.name]
        location, rotation, scale = _decompose_many(m)
        where = f"object {obj.name!r}"
        objects[obj.name] = {
            "matrix": _finite(m[:, :2, :].reshape(len(frames), 6), frames, where),
            "location": _finite(location, frames, where),
            "rotation": _finite(rotation, frames, where),
            "scale": _finite(scale, frames, where),
            "opacity": _finite([pose.opacity[obj.name] for pose in poses], frames, where),
        }

    bones: dict[str, dict] = {}
    for obj in doc.objects:
        if obj.kind != "armature" or not obj.bones:
            continue
        bones[obj.name] = {}
        for bone in obj.bones:
            key = (obj.name, bone.name)
            mats = np.stack([pose.bones[key].matrix for pose in poses])
            where = f"bone {obj.name}/{bone.name}"
            angles = _unwrapped_degrees(np.arctan2(mats[:, 1, 0], mats[:, 0, 0]))
            bones[obj.name][bone.name] = {
                "head": _finite(np.stack([pose.bones[key].head for pose in poses]), frames,
                                where),
                "tail": _finite(np.stack([pose.bones[key].tail for pose in poses]), frames,
                                where),
                "rotation": _finite(angles, frames, where),
                "matrix": _finite(mats[:, :2, :].reshape(len(frames), 6), frames, where),
            }

    start = float(frames[0])  # time 0 is the first baked frame, as in the glTF export
    return {
        "format": FORMAT,
        "version": VERSION,
        "fps": fps,
        "frame_start": start,
        "frame_count": int(len(frames)),
        "frames": frames.tolist(),
        "times": ((frames - start) / fps).tolist(),
        "tracks": tracks,
        "objects": objects,
        "bones": bones,
    }


def _finite(values, frames: np.ndarray, where: str) -> list:
    """``values`` (one row per frame) as JSON-ready lists, or a ValueError naming
    ``where`` and the first frame whose value overflowed (JSON has no infinity)."""
    array = np.asarray(values, dtype=np.float64)
    bad = ~np.isfinite(array.reshape(len(frames), -1)).all(axis=1)
    if bad.any():
        frame = float(frames[int(np.argmax(bad))])
        raise ValueError(f"{where}: is not a finite number at frame {frame:g} (the values "
                         "overflow); JSON cannot hold it")
    return array.tolist()


def write_baked(doc, out: str | Path, frames=None) -> dict:
    """Bake ``doc`` (see :func:`bake_document`) and write it to ``out`` as JSON."""
    from app.atomic import atomic_write_text

    data = bake_document(doc, frames)
    atomic_write_text(out, json.dumps(data, separators=(",", ":"), allow_nan=False) + "\n")
    return data
