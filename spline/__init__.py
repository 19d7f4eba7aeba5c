"""Inbetween's spline engine: pure numpy, no GL or UI imports.

Public API: :func:`evaluate` (a track at frames), :class:`Key` and
:class:`FCurve` (Blender-compatible F-curves), :class:`TrackSet` (many curves
evaluated together), :class:`Path2D` (motion paths), :func:`cubic_bezier`
and :func:`parse_timing_function` (CSS timing functions), easing presets
(:func:`apply_preset`, :func:`list_presets`), and the modules
:mod:`spline.bases`, :mod:`spline.easing`, :mod:`spline.handles`.  The names
and defaults of the curve terms are :mod:`spline.vocabulary`'s.

Importing the package is light: the names above load their module (and
numpy) on first use, so ``from spline.vocabulary import ...`` costs no more
than that small module.
"""

import importlib

# Public name -> the submodule that defines it.
_LAZY = {
    "evaluate": "fcurve",
    "Key": "fcurve",
    "FCurve": "fcurve",
    "TrackSet": "batch",
    "Path2D": "path",
    "cubic_bezier": "timing",
    "parse_timing_function": "timing",
    "apply_preset": "presets",
    "list_presets": "presets",
}
# Submodules reachable as attributes of the package (``spline.bases`` after ``import spline``).
_SUBMODULES = ("angle_filter", "bake", "ballistic", "bases", "batch", "clean", "curve_edit",
               "curve_pack", "decimate", "easing", "fcurve", "fcurve_kernels", "fcurve_sorted",
               "fcurve_update", "handles", "path", "presets", "retime", "sliders", "smooth",
               "timing", "vocabulary")

__all__ = [
    "evaluate", "Key", "FCurve", "TrackSet", "Path2D", "cubic_bezier", "parse_timing_function",
    "apply_preset", "list_presets", "bases", "easing", "handles",
]


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
    elif name in _SUBMODULES:
        value = importlib.import_module(f"{__name__}.{name}")
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value  # found once: later lookups are plain attributes
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY, *_SUBMODULES})
