"""Keyframed F-curves with Blender 5.0's semantics: ``Key``, ``FCurve``.

Keys go through Blender's ``fcurve.update()`` (sort, handle swap/clamp, merge
of keys closer than 0.01 frames, handle recalculation, see
:mod:`spline.fcurve_update` and :mod:`spline.handles`).  The result is
*prepared* once into flat per-segment arrays (:class:`CurvePack`, see
:mod:`spline.curve_pack`); evaluation is then pure array work
(:mod:`spline.fcurve_kernels`): the frame is rounded to float32 as in
Blender, the CYCLES time mapping is applied with per-curve mode arrays,
extrapolation and the interior segments are selected with masks, and the
Bézier x(t) = frame equation is solved in closed form; long sorted frame
arrays take :mod:`spline.fcurve_sorted`.

The same packed arrays and the same kernel serve one curve
(:meth:`FCurve.evaluate`) and many curves at once (:class:`spline.batch.TrackSet`),
so both give identical values.

This module holds the key model and the curve.  The names of the choices and
their defaults are :mod:`spline.vocabulary`'s; every name that was importable
from here before the engine was split into those modules still is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import curve_pack as _curve_pack
from . import fcurve_kernels as _fcurve_kernels
from . import fcurve_sorted as _fcurve_sorted
from . import fcurve_update as _fcurve_update
from .curve_pack import (  # noqa: F401 - re-exported: the pack's codes were defined here
    C_MIRROR,
    C_NONE,
    C_OFFSET,
    C_REPEAT,
    K_BEZIER,
    K_CONST,
    K_EASE0,
    K_LINEAR,
    S_CUBIC,
    S_LINEAR,
    S_QUADRATIC,
    CurvePack,
    _points,
    prepare_curves,
)
from .fcurve_kernels import (  # noqa: F401 - re-exported
    count_segments,
    evaluate_pack,
    find_segments,
    map_cycles,
)
from .fcurve_sorted import evaluate_sorted
from .fcurve_update import check_choice, update_keys
from .vocabulary import (
    AUTO_SMOOTHING,
    CYCLE_MODES,
    CYCLE_SIDES,
    CYCLIC_MODES,
    DEFAULT_AMPLITUDE,
    DEFAULT_AUTO_SMOOTHING,
    DEFAULT_BACK,
    DEFAULT_EASING,
    DEFAULT_EXTRAPOLATION,
    DEFAULT_HANDLE_TYPE,
    DEFAULT_INTERPOLATION,
    DEFAULT_KEY_TYPE,
    DEFAULT_PERIOD,
    EASINGS,
    EXTRAPOLATIONS,
    HANDLE_TYPES,
    INTERPOLATIONS,
    KEY_TYPES,
    cycle_modes,
)

#: The vocabulary's AUTO_SMOOTHING, under the name this module gave it.
SMOOTHING_MODES = AUTO_SMOOTHING


@dataclass
class Key:
    """One keyframe; field names are Blender's (and the track JSON's).

    ``interpolation``, ``easing``, ``back``, ``amplitude`` and ``period`` apply
    to the segment that starts at this key.  Handles are absolute
    ``(frame, value)`` points; ``None`` means "not given yet" (a new key gets
    flat handles one frame away, as Blender's key insertion does).  The
    defaults are :data:`spline.vocabulary.KEY_DEFAULTS`.
    """

    frame: float
    value: float
    interpolation: str = DEFAULT_INTERPOLATION
    easing: str = DEFAULT_EASING
    handle_left_type: str = DEFAULT_HANDLE_TYPE
    handle_right_type: str = DEFAULT_HANDLE_TYPE
    handle_left: tuple[float, float] | None = None
    handle_right: tuple[float, float] | None = None
    back: float = DEFAULT_BACK
    amplitude: float = DEFAULT_AMPLITUDE
    period: float = DEFAULT_PERIOD
    #: What the key is to the animator (one of KEY_TYPES; the track JSON's ``"type"``).
    #: Evaluation ignores it, as Blender's does.
    key_type: str = DEFAULT_KEY_TYPE
    # Blender's keys are created fully selected, so by default the left handle wins the
    # aligned + aligned tie-break (its right handle is turned to oppose the left one).
    select_left_handle: bool = True

    def to_dict(self) -> dict:
        """The key as a track-JSON dict (runtime selection is not saved)."""
        d = {"frame": self.frame, "value": self.value, "interpolation": self.interpolation,
             "easing": self.easing, "handle_left_type": self.handle_left_type,
             "handle_right_type": self.handle_right_type}
        if self.handle_left is not None:
            d["handle_left"] = [self.handle_left[0], self.handle_left[1]]
        if self.handle_right is not None:
            d["handle_right"] = [self.handle_right[0], self.handle_right[1]]
        d.update(back=self.back, amplitude=self.amplitude, period=self.period,
                 type=self.key_type)
        return d

    @classmethod
    def from_dict(cls, d: dict, where: str = "key") -> Key:
        """Build a key from a track-JSON dict; missing optional fields take Blender's defaults.

        Raises
        ------
        ValueError
            With ``where`` and the field name, when a field is missing or invalid.
        """
        if not isinstance(d, dict):
            raise ValueError(f"{where}: expected an object, got {type(d).__name__}")

        def num(name, default=None):
            v = d.get(name, default)
            if v is None or isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ValueError(f"{where}.{name}: expected a number, got {v!r}")
            if not math.isfinite(v):
                raise ValueError(f"{where}.{name}: must be finite, got {v!r}")
            return float(v)

        def choice(name, default, allowed):
            v = d.get(name, default)
            check_choice(f"{where}.{name}", v, allowed)
            return v

        def point(name):
            v = d.get(name)
            if v is None:
                return None
            if (not isinstance(v, (list, tuple)) or len(v) != 2
                    or any(isinstance(c, bool) or not isinstance(c, (int, float)) for c in v)
                    or not all(math.isfinite(c) for c in v)):
                raise ValueError(f"{where}.{name}: expected [frame, value], got {v!r}")
            return (float(v[0]), float(v[1]))

        return cls(
            frame=num("frame"), value=num("value"),
            interpolation=choice("interpolation", DEFAULT_INTERPOLATION, INTERPOLATIONS),
            easing=choice("easing", DEFAULT_EASING, EASINGS),
            handle_left_type=choice("handle_left_type", DEFAULT_HANDLE_TYPE, HANDLE_TYPES),
            handle_right_type=choice("handle_right_type", DEFAULT_HANDLE_TYPE, HANDLE_TYPES),
            handle_left=point("handle_left"), handle_right=point("handle_right"),
            back=num("back", DEFAULT_BACK), amplitude=num("amplitude", DEFAULT_AMPLITUDE),
            period=num("period", DEFAULT_PERIOD),
            key_type=choice("type", DEFAULT_KEY_TYPE, KEY_TYPES),
            # runtime selection state (not part of the document format), read when a caller
            # passes it so the aligned + aligned tie-break can follow Blender's selection
            select_left_handle=bool(d.get("select_left_handle", True)),
        )


class FCurve:
    """A keyframed F-curve with Blender's handle rules and evaluation.

    Parameters
    ----------
    keys : list of Key
    extrapolation : {"constant", "linear"}
    cycles : dict or None
        ``{"before": MODE, "after": MODE}`` with MODE none / repeat /
        repeat_offset / mirror (a CYCLES modifier with infinite counts); a
        missing side is ``repeat`` (:data:`spline.vocabulary.DEFAULT_CYCLE_MODE`,
        as in the document format).
    auto_smoothing : {"none", "cont_accel"}

    Mutate ``keys`` (or the settings) and call :meth:`update`, as after
    editing a curve in Blender; evaluation prepares lazily if needed.
    """

    def __init__(self, keys=None, extrapolation: str = DEFAULT_EXTRAPOLATION,
                 cycles: dict | None = None, auto_smoothing: str = DEFAULT_AUTO_SMOOTHING):
        self.keys: list[Key] = list(keys) if keys is not None else []
        self.extrapolation = extrapolation
        self.cycles = cycles
        self.auto_smoothing = auto_smoothing
        self._pack: CurvePack | None = None
        self._signature = None

    def __repr__(self) -> str:
        return (f"FCurve({len(self.keys)} keys, extrapolation={self.extrapolation!r}, "
                f"cycles={self.cycles!r}, auto_smoothing={self.auto_smoothing!r})")

    # --- settings checks ---------------------------------------------------

    def _check_settings(self):
        check_choice("extrapolation", self.extrapolation, EXTRAPOLATIONS)
        check_choice("auto_smoothing", self.auto_smoothing, AUTO_SMOOTHING)
        if self.cycles is not None:
            if not isinstance(self.cycles, dict):
                raise ValueError(f"cycles: expected null or an object, got {self.cycles!r}")
            for side in self.cycles:
                if side not in CYCLE_SIDES:
                    raise ValueError(f"cycles.{side}: unknown field (expected "
                                     f"{', '.join(CYCLE_SIDES)})")
            before, after = cycle_modes(self.cycles)
            check_choice("cycles.before", before, CYCLE_MODES)
            check_choice("cycles.after", after, CYCLE_MODES)

    def _settings_signature(self):
        cyc = None if self.cycles is None else cycle_modes(self.cycles)
        return (self.extrapolation, cyc, self.auto_smoothing, id(self.keys), len(self.keys))

    def is_cyclic(self) -> bool:
        """Blender's BKE_fcurve_is_cyclic: repeat / repeat_offset on both sides."""
        if self.cycles is None:
            return False
        before, after = cycle_modes(self.cycles)
        return before in CYCLIC_MODES and after in CYCLIC_MODES

    # --- Blender's fcurve.update() -------------------------------------------

    def update(self) -> None:
        """Sort keys, swap/clamp handles, merge near-duplicate keys, recalculate handles.

        Writes the recalculated handles into the keys (Blender's float32
        values, see :func:`spline.fcurve_update.update_keys`) and marks the
        evaluation arrays for rebuilding, which happens once, on the next
        evaluation (or for many curves at once in a
        :class:`spline.batch.TrackSet`).

        Raises
        ------
        ValueError
            For an unknown setting or key field, naming it.
        """
        self._check_settings()
        update_keys(self.keys, self.extrapolation, self.is_cyclic(), self.auto_smoothing)
        # the evaluation arrays are rebuilt on first use (TrackSet packs many at once)
        self._pack = None
        self._signature = self._settings_signature()

    def is_stale(self) -> bool:
        """True when the settings changed since the last update() (or there was none)."""
        return self._signature != self._settings_signature()

    def _prepared(self) -> CurvePack:
        if self.is_stale():
            self.update()
        if self._pack is None:
            self._pack = prepare_curves([self])
        return self._pack

    # --- evaluation -------------------------------------------------------

    def evaluate(self, frames) -> np.ndarray:
        """Values at ``frames`` (any shape), as Blender's ``fcurve.evaluate``.

        Parameters
        ----------
        frames : array_like
            Frames, any shape; rounded to float32 as in Blender.

        Returns
        -------
        ndarray of float64, same shape as ``frames``
        """
        return self._run(frames, derivative=False)

    def derivative(self, frames) -> np.ndarray:
        """d value / d frame at ``frames`` (same shape), for the speed graph.

        Analytic for constant, linear and Bézier segments and for
        extrapolation; a central difference inside the segment for easings.
        """
        return self._run(frames, derivative=True)

    def _run(self, frames, derivative):
        pack = self._prepared()
        arr = np.asarray(frames, dtype=np.float64)
        flat = arr.reshape(-1)
        kx = pack.kxf
        last_seg = max(kx.shape[0] - 2, 0)

        def search(_cc, t32):
            s = np.searchsorted(kx, t32, side="right") - 1
            return np.clip(s, 0, last_seg)

        if (not derivative and not pack.any_cycles and flat.shape[0] >= 4096
                and pack.nkeys[0] > 0 and bool(np.all(flat[1:] >= flat[:-1]))):
            return evaluate_sorted(pack, flat).reshape(arr.shape)
        c = np.zeros(flat.shape[0], dtype=np.intp)
        out = evaluate_pack(pack, c, flat, derivative=derivative, search=search)
        return out.reshape(arr.shape)

    def handles(self) -> np.ndarray:
        """Handles after recalculation, shape (n_keys, 2, 2): [[lx, ly], [rx, ry]] per key."""
        if self.is_stale():
            self.update()
        n = len(self.keys)
        out = np.empty((n, 2, 2))
        if n:
            out[:, 0] = _points([k.handle_left for k in self.keys])
            out[:, 1] = _points([k.handle_right for k in self.keys])
        return out

    # --- JSON ---------------------------------------------------------------

    def to_dict(self) -> dict:
        """The track JSON dict without ``target`` (keys with their stored handles)."""
        return {"keys": [k.to_dict() for k in self.keys], "extrapolation": self.extrapolation,
                "cycles": None if self.cycles is None else dict(self.cycles),
                "auto_smoothing": self.auto_smoothing}

    @classmethod
    def from_dict(cls, d: dict, where: str = "track") -> FCurve:
        """Build and update a curve from a track JSON dict (``target`` is ignored).

        Raises
        ------
        ValueError
            Naming the offending field (``where`` prefixes the path).
        """
        if not isinstance(d, dict):
            raise ValueError(f"{where}: expected an object, got {type(d).__name__}")
        raw_keys = d.get("keys")
        if not isinstance(raw_keys, list):
            raise ValueError(f"{where}.keys: expected a list of keys")
        keys = [Key.from_dict(k, f"{where}.keys[{i}]") for i, k in enumerate(raw_keys)]
        cycles = d.get("cycles")
        fc = cls(keys, extrapolation=d.get("extrapolation", DEFAULT_EXTRAPOLATION),
                 cycles=dict(cycles) if isinstance(cycles, dict) else cycles,
                 auto_smoothing=d.get("auto_smoothing", DEFAULT_AUTO_SMOOTHING))
        try:
            fc.update()
        except ValueError as exc:
            raise ValueError(f"{where}.{exc}") from None
        return fc


def evaluate(track, frames) -> np.ndarray:
    """Evaluate a track at ``frames``: an FCurve, an object with ``.fcurve``, or a track dict.

    Returns an array of the same shape as ``frames``.
    """
    if isinstance(track, FCurve):
        fc = track
    elif hasattr(track, "fcurve"):
        fc = track.fcurve
    elif isinstance(track, dict):
        fc = FCurve.from_dict(track)
    else:
        raise TypeError(f"cannot evaluate {type(track).__name__}: expected an FCurve, an object "
                        "with .fcurve or a track dict")
    return fc.evaluate(frames)


__all__ = ["Key", "FCurve", "CurvePack", "evaluate", "evaluate_pack", "prepare_curves",
           "INTERPOLATIONS", "EXTRAPOLATIONS", "CYCLE_MODES", "SMOOTHING_MODES"]


# Before the split, the engine's helpers (and the modules it imported) were
# reachable as attributes of this module; they still are, from where they live now.
_SPLIT_MODULES = (_fcurve_update, _curve_pack, _fcurve_kernels, _fcurve_sorted)


def __getattr__(name: str):
    for module in _SPLIT_MODULES:
        if name in vars(module):
            return vars(module)[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
