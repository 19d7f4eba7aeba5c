"""A bone's physics in a Spine export: its simulated rotation as exact Bézier keys.

The scene integrates bone physics on a fixed substep grid from ``frame_start``
(:mod:`app.rig.physics`) and holds the spring's angle offsets *linear* between
substeps; a physics bone's rotation relative to its parent is then its
driven rotation (rest + its rotation track) plus its mixed offset. Over each
substep interval that is the track's cubic Bézier plus a linear function of
time, which is again a cubic Bézier (adding ``L(x)`` to every control point's
value adds ``L(x(u))`` to the curve, since ``x(u)`` is the same Bernstein
combination of the control points' times). So the rotate timeline is written
exactly: the track's pieces cut at every substep time, each given the
offset's line through the scene's own values at the two substeps around it.

Exact while the bone's ``physics_mix`` is static and its rotation track is
Bézier or linear pieces (:func:`spine_curves.track_pieces`); else (an easing, a
step, an animated mix) the rotation is written as lines through the scene's
values at every substep (the simulation's own resolution): :func:`with_offsets`
returns None for a step.
"""

from __future__ import annotations

import numpy as np

from app.interchange.spine_curves import cut_bezier, parameters_at, piece_end, piece_start


def substep_frames(evaluator, start: float, end: float) -> np.ndarray:
    """The physics substep times within [start, end], with both ends."""
    # (the scene's one substep grid: the finest step of any physics in the document)
    rate = float(evaluator.physics_rate)
    doc = evaluator.doc
    if not rate > 0:
        return np.array([start, end])
    from app.limits import frame_count

    per_frame = rate / float(doc.fps)
    frame_count(start, end, 1.0 / per_frame, "physics substeps")  # refused before allocating
    k0 = int(np.ceil((start - doc.frame_start) * per_frame))
    k1 = int(np.floor((end - doc.frame_start) * per_frame))
    inner = doc.frame_start + np.arange(k0, k1 + 1, dtype=np.float64) / per_frame
    inner = inner[(inner > start) & (inner < end)]
    return np.concatenate([[start], inner, [end]])


def _bezier(piece) -> np.ndarray | None:
    if piece[0] == "bezier":
        return np.asarray(piece[1], dtype=np.float64)
    if piece[0] == "linear":
        f0, v0, f1, v1 = piece[1:]
        return np.array([[f0 + (f1 - f0) * i / 3, v0 + (v1 - v0) * i / 3] for i in range(4)])
    return None


def with_offsets(pieces: list, knots: np.ndarray, residual: np.ndarray) -> list | None:
    """``pieces`` (frames, degrees) cut at every knot, each plus the line through the
    ``residual`` values at the knots around it; None if a piece is a step."""
    out = []
    for piece in pieces:
        P = _bezier(piece)
        if P is None:
            return None
        f0, f1 = piece_start(piece)[0], piece_end(piece)[0]
        cuts = knots[(knots > f0) & (knots < f1)]
        us = np.concatenate([[0.0], parameters_at(P, cuts), [1.0]])
        times = np.concatenate([[f0], cuts, [f1]])
        parts = []
        for k in range(len(us) - 1):
            part = cut_bezier(P, us[k], us[k + 1])
            part[0, 0], part[3, 0] = times[k], times[k + 1]  # on the knots exactly
            parts.append(part)
        for part in parts:
            mid = 0.5 * (part[0, 0] + part[3, 0])
            k = int(np.clip(np.searchsorted(knots, mid) - 1, 0, len(knots) - 2))
            t0, t1 = knots[k], knots[k + 1]
            slope = (residual[k + 1] - residual[k]) / (t1 - t0)
            moved = part.copy()
            moved[:, 1] += residual[k] + slope * (part[:, 0] - t0)
            out.append(("bezier", moved))
    return out
