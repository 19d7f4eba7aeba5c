"""Inbetween's spline engine: pure numpy, no GL or UI imports.

Public API: :func:`evaluate` (a track at frames), :class:`Key` and
:class:`FCurve` (Blender-compatible F-curves), :class:`TrackSet` (many curves
evaluated together), :class:`Path2D` (motion paths), :func:`cubic_bezier`
and :func:`parse_timing_function` (CSS timing functions), easing presets
(:func:`apply_preset`, :func:`list_presets`), and the modules
:mod:`spline.bases`, :mod:`spline.easing`, :mod:`spline.handles`.
"""

from . import bases, easing, handles
from .batch import TrackSet
from .fcurve import FCurve, Key, evaluate
from .path import Path2D
from .presets import apply_preset, list_presets
from .timing import cubic_bezier, parse_timing_function

__all__ = [
    "evaluate", "Key", "FCurve", "TrackSet", "Path2D", "cubic_bezier", "parse_timing_function",
    "apply_preset", "list_presets", "bases", "easing", "handles",
]
