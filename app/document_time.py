"""Retiming a whole document: a new frame rate, time inserted or removed at a frame.

The curve arithmetic is :mod:`spline.retime`'s; this module applies it to every
track of a :class:`app.document.Document` and to what else lives on the timeline
(the frame range, markers, the sound's start), IN PLACE, for the editor's FPS
dialog and ``inbetween tracks retime / insert-time``.  Arguments are checked
before anything changes, so a refusal (ValueError) leaves the document as it was.
"""

from __future__ import annotations

import math

from spline.retime import FPS_KEEP, change_fps, insert_time, remove_time


def _check_positive(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{name} must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v) or v <= 0.0:
        raise ValueError(f"{name} must be a finite number greater than 0, got {value!r}")
    return v


def change_document_fps(doc, new_fps: float, *, keep: str = "seconds") -> None:
    """Give ``doc`` the frame rate ``new_fps``.

    ``keep="seconds"``: every key and handle, the end frame, the markers and the
    sound's offset are rescaled about ``frame_start`` (time 0 s) so that everything
    happens at the same time in seconds.  ``keep="frames"``: only ``fps`` changes (the
    animation plays faster or slower).
    """
    new = _check_positive("fps", new_fps)
    if keep not in FPS_KEEP:
        raise ValueError(f"keep must be one of {', '.join(FPS_KEEP)}, got {keep!r}")
    old, start = float(doc.fps), float(doc.frame_start)
    if keep == "seconds" and new != old:
        curves = [change_fps(t.fcurve, old, new, keep="seconds", origin=start)
                  for t in doc.tracks]
        ratio = new / old

        def rescale(frame: float) -> float:
            return start + (frame - start) * ratio

        for track, curve in zip(doc.tracks, curves, strict=True):
            track.fcurve = curve
        doc.frame_end = rescale(doc.frame_end)
        for marker in doc.markers:
            marker.frame = rescale(marker.frame)
        if doc.sound is not None:
            doc.sound.offset = rescale(doc.sound.offset)
    doc.fps = new


def insert_document_time(doc, frame: float, amount: float, tracks=None) -> None:
    """Insert ``amount`` frames at ``frame``: keys, markers and the end frame at or after
    it move later.  ``tracks``: the tracks to change (None: all of them; the markers and
    the end frame move only then)."""
    chosen = doc.tracks if tracks is None else tracks
    curves = [insert_time(t.fcurve, frame, amount) for t in chosen]  # checks the numbers
    for track, curve in zip(chosen, curves, strict=True):
        track.fcurve = curve
    if tracks is None:
        for marker in doc.markers:
            if marker.frame >= frame:
                marker.frame += amount
        if doc.frame_end >= frame:
            doc.frame_end += amount


def remove_document_time(doc, frame: float, amount: float, tracks=None) -> None:
    """Cut the frames [frame, frame + amount) out: keys and markers inside are deleted,
    later ones move earlier, the end frame too (never before ``frame_start``).  A track
    left without keys is removed (a track has at least one key).  ``tracks`` as for
    :func:`insert_document_time`."""
    chosen = list(doc.tracks if tracks is None else tracks)
    curves = [remove_time(t.fcurve, frame, amount) for t in chosen]
    emptied = set()
    for track, curve in zip(chosen, curves, strict=True):
        track.fcurve = curve
        if not curve.keys:
            emptied.add(id(track))
    if emptied:
        doc.tracks[:] = [t for t in doc.tracks if id(t) not in emptied]
    if tracks is None:
        end = frame + amount
        doc.markers[:] = [m for m in doc.markers if not frame <= m.frame < end]
        for marker in doc.markers:
            if marker.frame >= end:
                marker.frame -= amount
        if doc.frame_end >= end:
            doc.frame_end -= amount
        elif doc.frame_end >= frame:
            doc.frame_end = frame
        doc.frame_end = max(doc.frame_end, doc.frame_start)


__all__ = ["change_document_fps", "insert_document_time", "remove_document_time"]
