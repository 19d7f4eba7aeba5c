"""Inbetween's spline engine: pure numpy, no GL or UI imports.

Public API: :func:`evaluate` (a track at frames), :class:`Key` and
:class:`FCurve` (Blender-compatible F-curves), :class:`TrackSet` (many curves
evaluated together), and the sibling modules :mod:`spline.bases`,
:mod:`spline.path`, :mod:`spline.timing`, :mod:`spline.presets`.
"""

from . import bases, easing, handles
from .batch import TrackSet
from .fcurve import FCurve, Key, evaluate
from .timing import cubic_bezier, parse_timing_function

__all__ = ["evaluate", "Key", "FCurve", "TrackSet", "cubic_bezier", "parse_timing_function",
           "bases", "easing", "handles"]


def _optional(module: str, names: tuple[str, ...]) -> None:
    """Re-export names of a sibling module that may not be installed yet."""
    import importlib

    try:
        mod = importlib.import_module(f"{__name__}.{module}")
    except ModuleNotFoundError as exc:
        if exc.name != f"{__name__}.{module}":
            raise
        return
    for name in names:
        globals()[name] = getattr(mod, name)
        __all__.append(name)
    globals()[module] = mod
    __all__.append(module)


_optional("path", ("Path2D",))
_optional("presets", ("apply_preset", "list_presets"))
