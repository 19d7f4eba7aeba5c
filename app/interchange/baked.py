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

FORMAT = "inbetween-baked"
VERSION = 1
# Frame numbers are rounded to this many decimals, so steps like 0.1 give
# 1.1 rather than 1.1000000000000001 in the file.
FRAME_DECIMALS = 9


def bake_frames(start: float, end: float, step: float = 1.0) -> np.ndarray:
    """Frames ``start, start + step, ...`` up to ``end`` (included when on the grid), (n,)."""
    if not step > 0:
        raise ValueError(f"step must be > 0 (got {step!r})")
    if end < start:
        raise ValueError(f"frame range {start:g}-{end:g} ends before it starts")
    count = int(np.floor((end - start) / step + 1e-9)) + 1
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
    det = a[:, 0, 0] * a[:, 1, 1] - a[:, 0, 1] * a[:, 1, 0]
    sy = np.where(sx > 0, det / np.where(sx > 0, sx, 1.0), np.hypot(a[:, 0, 1], a[:, 1, 1]))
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
    fps = float(doc.fps)

    poses = SceneEvaluator(doc).evaluate_poses(frames)  # one batch for every frame
    tracks = {t.target: [pose.values[t.target] for pose in poses] for t in doc.tracks}
    worlds = {obj.name: np.stack([pose.world[obj.name] for pose in poses])
              for obj in doc.objects}

    objects: dict[str, dict] = {}
    for obj in doc.objects:
        m = worlds[obj.name]
        location, rotation, scale = _decompose_many(m)
        objects[obj.name] = {
            "matrix": m[:, :2, :].reshape(len(frames), 6).tolist(),
            "location": location.tolist(),
            "rotation": rotation.tolist(),
            "scale": scale.tolist(),
            "opacity": [pose.opacity[obj.name] for pose in poses],
        }

    bones: dict[str, dict] = {}
    for obj in doc.objects:
        if obj.kind != "armature" or not obj.bones:
            continue
        bones[obj.name] = {}
        for bone in obj.bones:
            key = (obj.name, bone.name)
            mats = np.stack([pose.bones[key].matrix for pose in poses])
            bones[obj.name][bone.name] = {
                "head": np.stack([pose.bones[key].head for pose in poses]).tolist(),
                "tail": np.stack([pose.bones[key].tail for pose in poses]).tolist(),
                "rotation": _unwrapped_degrees(np.arctan2(mats[:, 1, 0], mats[:, 0, 0])).tolist(),
                "matrix": mats[:, :2, :].reshape(len(frames), 6).tolist(),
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


def write_baked(doc, out: str | Path, frames=None) -> dict:
    """Bake ``doc`` (see :func:`bake_document`) and write it to ``out`` as JSON."""
    from app.atomic import atomic_write_text

    data = bake_document(doc, frames)
    atomic_write_text(out, json.dumps(data, separators=(",", ":"), allow_nan=False) + "\n")
    return data
