"""Where the onion-skin ghosts are and how strongly they show (GL-free).

From the document's :class:`~app.document.OnionSettings`: ``before`` / ``after`` ghosts
either every ``step`` frames ("frames" mode) or at the neighbouring keyframes of the
ghosted objects ("keyframes" mode, Blender's and Spine's "Keyframes"), tinted in the
before / after colour; the nearest ghost has ``opacity`` and, with ``falloff``, the k-th
ghost ``opacity / k`` (Blender's fade), else every ghost ``opacity``. Ghosts outside the
scene's frame range are left out.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SAME_FRAME = 1e-6


@dataclass(frozen=True)
class Ghost:
    frame: float
    color: tuple[float, float, float]
    alpha: float
    side: int  # -1 before, +1 after
    order: int  # 1 = nearest


def ghost_frames(settings, frame: float, key_frames=()) -> tuple[list[float], list[float]]:
    """(frames before, frames after) the ghosts stand at, nearest first."""
    frame = float(frame)
    if settings.mode == "keyframes":
        keys = np.unique(np.asarray(list(key_frames), dtype=float))
        earlier = keys[keys < frame - SAME_FRAME][::-1][: settings.before]
        later = keys[keys > frame + SAME_FRAME][: settings.after]
        return earlier.tolist(), later.tolist()
    step = float(settings.step)
    return ([frame - k * step for k in range(1, settings.before + 1)],
            [frame + k * step for k in range(1, settings.after + 1)])


def ghost_alpha(settings, order: int) -> float:
    """Opacity of the ``order``-th ghost from the current frame (1 = nearest)."""
    return float(settings.opacity) / order if settings.falloff else float(settings.opacity)


def ghosts(settings, frame: float, start: float, end: float, key_frames=()) -> list[Ghost]:
    """Every ghost to draw at ``frame``, farthest first (so nearer ones end up on top)."""
    before, after = ghost_frames(settings, frame, key_frames)
    out = []
    for side, frames, color in ((-1, before, settings.before_color),
                                (1, after, settings.after_color)):
        for order, f in enumerate(frames, start=1):
            if start - SAME_FRAME <= f <= end + SAME_FRAME:
                out.append(Ghost(f, tuple(float(c) for c in color), ghost_alpha(settings, order),
                                 side, order))
    out.sort(key=lambda g: -g.order)
    return out
