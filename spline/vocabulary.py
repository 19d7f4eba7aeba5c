"""The F-curve vocabulary, defined once: names of the choices and their defaults.

Every part of Inbetween that spells a curve term (the engine, the document
checker, the editor's menus and panels) takes it from here, so a name or a
default cannot differ between them.  Names and defaults are Blender's (its
RNA enum identifiers, lower case; its defaults for a key inserted from the
UI and for a new Cycles modifier).

This module imports only the standard library, and :mod:`spline` loads its
other modules on first use, so ``from spline.vocabulary import ...`` stays
cheap (no numpy) for the document checker and the command line.
"""

from __future__ import annotations

from types import MappingProxyType

# --- key choices ---------------------------------------------------------------

#: Interpolations that are not Penner easings.
BASIC_INTERPOLATIONS = ("constant", "linear", "bezier")
#: Interpolations that use Penner easing (Blender's easing BEZT_IPO_* modes), in Blender's order.
EASING_TYPES = ("sine", "quad", "cubic", "quart", "quint", "expo", "circ", "back", "bounce",
                "elastic")
#: Every interpolation of the segment that starts at a key.
INTERPOLATIONS = BASIC_INTERPOLATIONS + EASING_TYPES
#: Easing directions as stored on a key (``auto``: ease-out for back, bounce, elastic, else in).
EASINGS = ("auto", "ease_in", "ease_out", "ease_in_out")
#: Key fields that parametrise an easing (BACK's overshoot, ELASTIC's amplitude and period).
EASING_PARAMETERS = ("back", "amplitude", "period")
#: Handle types, in the order of Blender's menu.
HANDLE_TYPES = ("free", "aligned", "vector", "auto", "auto_clamped")
#: Handle types whose position is computed from the keys (a given position is ignored).
DERIVED_HANDLE_TYPES = ("vector", "auto", "auto_clamped")
#: Handle types whose position is stored (required in the document).
STORED_HANDLE_TYPES = ("free", "aligned")
#: The automatic handle types (smoothed by ``auto_smoothing``).
AUTO_HANDLE_TYPES = ("auto", "auto_clamped")

#: What a key is to the animator (Blender's keyframe types, lower case; Blender's
#: ``generated`` is its ``GENERATED``).  Evaluation ignores it, as Blender's does.
KEY_TYPES = ("keyframe", "breakdown", "moving_hold", "extreme", "jitter", "generated")

# --- track choices -------------------------------------------------------------

EXTRAPOLATIONS = ("constant", "linear")
#: Modes of a Cycles modifier side (infinite counts).
CYCLE_MODES = ("none", "repeat", "repeat_offset", "mirror")
#: The sides of a ``cycles`` dict.
CYCLE_SIDES = ("before", "after")
#: Cycle modes that make a curve cyclic for handle calculation (BKE_fcurve_is_cyclic).
CYCLIC_MODES = ("repeat", "repeat_offset")
#: How automatic handles are computed (Blender's F-curve "Auto Handle Smoothing").
AUTO_SMOOTHING = ("none", "cont_accel")

# --- defaults ------------------------------------------------------------------

DEFAULT_INTERPOLATION = "bezier"
DEFAULT_EASING = "auto"
DEFAULT_HANDLE_TYPE = "auto_clamped"
DEFAULT_BACK = 1.70158
DEFAULT_AMPLITUDE = 0.8
DEFAULT_PERIOD = 4.1
DEFAULT_EXTRAPOLATION = "constant"
DEFAULT_AUTO_SMOOTHING = "none"
#: The mode of a side missing from a ``cycles`` dict: a new Cycles modifier's
#: (FCM_EXTRAPOLATE_CYCLIC on both sides).
DEFAULT_CYCLE_MODE = "repeat"
#: A key's type where none is given (written as the key's ``"type"``, after its other fields).
DEFAULT_KEY_TYPE = "keyframe"

#: Blender's defaults for a key inserted from the UI, in the document's field order
#: (``None`` handles: not given yet).  Read-only.  The key's ``"type"`` (version 2,
#: :data:`DEFAULT_KEY_TYPE`) follows these fields; it is not among them because the
#: engine's :class:`spline.fcurve.Key` calls it ``key_type`` (``type`` is a builtin).
KEY_DEFAULTS = MappingProxyType({
    "interpolation": DEFAULT_INTERPOLATION,
    "easing": DEFAULT_EASING,
    "handle_left_type": DEFAULT_HANDLE_TYPE,
    "handle_right_type": DEFAULT_HANDLE_TYPE,
    "handle_left": None,
    "handle_right": None,
    "back": DEFAULT_BACK,
    "amplitude": DEFAULT_AMPLITUDE,
    "period": DEFAULT_PERIOD,
})
#: Defaults of a track's curve settings (``cycles`` None: no Cycles modifier).  Read-only.
TRACK_DEFAULTS = MappingProxyType({
    "extrapolation": DEFAULT_EXTRAPOLATION,
    "cycles": None,
    "auto_smoothing": DEFAULT_AUTO_SMOOTHING,
})

#: Keys closer than this many frames are one key (Blender's BEZT_BINARYSEARCH_THRESH).
MERGE_THRESHOLD = 0.01


def cycle_modes(cycles) -> tuple[str, str]:
    """The ``(before, after)`` modes of a track's ``cycles`` setting.

    ``None`` is no Cycles modifier (``none`` on both sides); a dict's missing
    side takes :data:`DEFAULT_CYCLE_MODE`, as in the document format.  The
    modes are returned as found: checking them is the caller's job.
    """
    if cycles is None:
        return ("none", "none")
    return (cycles.get("before", DEFAULT_CYCLE_MODE), cycles.get("after", DEFAULT_CYCLE_MODE))


# --- motion paths -------------------------------------------------------------------

#: The kinds of 2-D motion path (:class:`spline.path.Path2D`).
PATH_KINDS = ("bezier", "hermite", "catmull_rom")
#: How a bezier path's interior anchor joins its two segments.
JOINT_TYPES = ("corner", "aligned", "smooth")


__all__ = [
    "BASIC_INTERPOLATIONS", "EASING_TYPES", "INTERPOLATIONS", "EASINGS", "EASING_PARAMETERS",
    "HANDLE_TYPES", "DERIVED_HANDLE_TYPES", "STORED_HANDLE_TYPES", "AUTO_HANDLE_TYPES",
    "EXTRAPOLATIONS", "CYCLE_MODES", "CYCLE_SIDES", "CYCLIC_MODES", "AUTO_SMOOTHING",
    "DEFAULT_INTERPOLATION", "DEFAULT_EASING", "DEFAULT_HANDLE_TYPE", "DEFAULT_BACK",
    "DEFAULT_AMPLITUDE", "DEFAULT_PERIOD", "DEFAULT_EXTRAPOLATION", "DEFAULT_AUTO_SMOOTHING",
    "DEFAULT_CYCLE_MODE", "KEY_TYPES", "DEFAULT_KEY_TYPE", "KEY_DEFAULTS", "TRACK_DEFAULTS",
    "MERGE_THRESHOLD", "PATH_KINDS", "JOINT_TYPES", "cycle_modes",
]
