"""One colour per animation channel, shared by the Graph Editor and the Dope Sheet.

The property picks the starting hue, as in Blender (X reddish, Y greenish,
rotation blue, ...). Several channels of the same property (the rotations of
four bones) would then look alike, so each channel takes the first variant of
its property's colour (hue shifted, lighter, darker) that stands clearly apart
from every channel before it. The colours are worked out over all tracks of the
document in document order, so hiding, showing or filtering channels never
recolours the others.
"""

from __future__ import annotations

import colorsys
import weakref
import zlib
from collections.abc import Sequence

import numpy as np

from app.editor.state import EditorState
from app.vocabulary import parse_target

RGB = tuple[float, float, float]

# Starting hues (0..1 around the colour wheel) per property.
PROPERTY_HUES = {
    "location.x": 0.0, "location.y": 0.33, "rotation": 0.60, "scale.x": 0.07,
    "scale.y": 0.42, "opacity": 0.15, "squash": 0.80, "path_offset": 0.50,
}  # fmt: skip

# A new channel's colour keeps at least this RGB distance (0..sqrt 3) to all earlier ones
# when any variant of its property allows it.
MIN_DISTANCE = 0.3

# Variants tried in order: hue shifts growing away from the property's hue, each in a
# normal, a lighter and a darker version (saturation, value).
_HUE_SHIFTS = (0.0, 0.05, -0.05, 0.10, -0.10, 0.15, -0.15, 0.20, -0.20, 0.25, -0.25)
_TONES = ((0.65, 0.95), (0.35, 1.0), (0.85, 0.70))


def property_hue(prop: str) -> float:
    """The starting hue of a property; unknown ones get a stable hue from their name."""
    hue = PROPERTY_HUES.get(prop)
    if hue is None:
        hue = (zlib.crc32(prop.encode("utf-8")) % 1000) / 1000.0
    return hue


def _variants(prop: str) -> np.ndarray:
    """(n, 3) RGB candidates for a channel of ``prop``, most preferred first."""
    base = property_hue(prop)
    return np.array([colorsys.hsv_to_rgb((base + shift) % 1.0, sat, val)
                     for shift in _HUE_SHIFTS for sat, val in _TONES])


def palette(targets: Sequence[str]) -> list[RGB]:
    """RGB (0..1) per target, pairwise distinct where the variants allow it.

    Parameters
    ----------
    targets : sequence of str
        Track targets (``object/property`` or ``armature/bone/property``), in
        document order.

    Returns
    -------
    list of (r, g, b)
        One colour per target, in the same order.
    """
    candidates: dict[str, np.ndarray] = {}
    # Per property: each candidate's distance to the nearest colour handed out so far,
    # updated as colours are handed out (linear in the number of tracks).
    nearest: dict[str, np.ndarray] = {}
    handed: list[np.ndarray] = []
    out: list[RGB] = []
    for target in targets:
        prop = parse_target(target)[2]
        if prop not in candidates:
            cands = candidates[prop] = _variants(prop)
            nearest[prop] = np.full(len(cands), np.inf)
            for c in handed:
                np.minimum(nearest[prop], np.linalg.norm(cands - c, axis=1), out=nearest[prop])
        ok = np.flatnonzero(nearest[prop] >= MIN_DISTANCE)
        # No variant far enough (a crowded document): the one farthest from the rest.
        pick = int(ok[0]) if len(ok) else int(np.argmax(nearest[prop]))
        color = candidates[prop][pick]
        handed.append(color)
        for name, cands in candidates.items():
            np.minimum(nearest[name], np.linalg.norm(cands - color, axis=1), out=nearest[name])
        out.append(tuple(float(c) for c in color))
    return out


_CACHE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def channel_colors(state: EditorState) -> list[RGB]:
    """The palette of ``state.doc``'s tracks, recomputed only when the targets change."""
    targets = tuple(t.target for t in state.doc.tracks)
    held = _CACHE.get(state)
    if held is None or held[0] != targets:
        held = _CACHE[state] = (targets, palette(targets))
    return held[1]
