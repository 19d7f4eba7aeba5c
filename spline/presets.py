"""Named easing presets and applying them to a key's segment as free Bézier handles.

A preset is a CSS ``cubic-bezier(x1, y1, x2, y2)`` in the unit square. On the
segment from key i (frame f_i, value v_i) to key i + 1 it becomes

    right handle of key i     = (f_i + x1·Δf, v_i + y1·Δv)
    left handle of key i + 1  = (f_i + x2·Δf, v_i + y2·Δv)

with Δf = f_{i+1} − f_i and Δv = v_{i+1} − v_i, so that the segment's value is
v_i + Δv·css((f − f_i)/Δf): the f-curve Bézier is the CSS curve scaled by
(Δf, Δv).

Sources: the CSS keywords (CSS Easing Functions Level 1); the cubic-bezier
approximations of Penner's easings published on easings.net; After Effects'
keyframe assistants (Easy Ease = speed 0 at 33.33 % influence; a linear key
there has average speed at 16.67 % influence).
"""

from __future__ import annotations

from dataclasses import dataclass

from .timing import KEYWORDS, CubicBezier, TimingFunction, parse_timing_function

__all__ = [
    "Preset",
    "PRESETS",
    "list_presets",
    "get_preset",
    "preset_timing",
    "apply_preset",
    "segment_timing",
]


@dataclass(frozen=True)
class Preset:
    """A named cubic-bezier easing for the editor's picker."""

    name: str  # lookup key, e.g. "easeInOutBack"
    label: str  # display name
    group: str  # heading in the picker
    x1: float
    y1: float
    x2: float
    y2: float
    description: str = ""

    @property
    def control_points(self) -> tuple[float, float, float, float]:
        return (self.x1, self.y1, self.x2, self.y2)

    def timing(self) -> CubicBezier:
        """The CSS timing function of this preset."""
        return CubicBezier(*self.control_points, name=self.name if self.group == "CSS" else None)


def _css_presets() -> list[Preset]:
    labels = {
        "linear": ("Linear", "constant speed"),
        "ease": ("Ease", "CSS default: quick start, long slow end"),
        "ease-in": ("Ease In", "starts slowly, ends at full speed"),
        "ease-out": ("Ease Out", "starts at full speed, ends slowly"),
        "ease-in-out": ("Ease In Out", "slow at both ends"),
    }
    return [Preset(k, labels[k][0], "CSS", *KEYWORDS[k], labels[k][1]) for k in KEYWORDS]


# easings.net cubic-bezier approximations of Penner's equations.
_PENNER = {
    "Sine": ((0.12, 0, 0.39, 0), (0.61, 1, 0.88, 1), (0.37, 0, 0.63, 1)),
    "Quad": ((0.11, 0, 0.5, 0), (0.5, 1, 0.89, 1), (0.45, 0, 0.55, 1)),
    "Cubic": ((0.32, 0, 0.67, 0), (0.33, 1, 0.68, 1), (0.65, 0, 0.35, 1)),
    "Quart": ((0.5, 0, 0.75, 0), (0.25, 1, 0.5, 1), (0.76, 0, 0.24, 1)),
    "Quint": ((0.64, 0, 0.78, 0), (0.22, 1, 0.36, 1), (0.83, 0, 0.17, 1)),
    "Expo": ((0.7, 0, 0.84, 0), (0.16, 1, 0.3, 1), (0.87, 0, 0.13, 1)),
    "Circ": ((0.55, 0, 1, 0.45), (0, 0.55, 0.45, 1), (0.85, 0, 0.15, 1)),
    "Back": ((0.36, 0, 0.66, -0.56), (0.34, 1.56, 0.64, 1), (0.68, -0.6, 0.32, 1.6)),
}


def _penner_presets() -> list[Preset]:
    out = []
    for family, (p_in, p_out, p_in_out) in _PENNER.items():
        for mode, label, pts in (
            ("In", "In", p_in),
            ("Out", "Out", p_out),
            ("InOut", "In Out", p_in_out),
        ):
            out.append(
                Preset(
                    f"ease{mode}{family}",
                    f"{family} {label}",
                    family,
                    *(float(v) for v in pts),
                    f"easings.net approximation of Penner's {family.lower()} ease {label.lower()}",
                )
            )
    return out


# After Effects: Easy Ease = 33.33 % influence at speed 0; the other side of the
# one-sided assistants keeps a linear key (average speed, 16.67 % influence).
_AE_EASE = 0.3333
_AE_LINEAR = 0.1667


def _after_effects_presets() -> list[Preset]:
    return [
        Preset(
            "easyEase",
            "Easy Ease",
            "After Effects",
            _AE_EASE,
            0.0,
            1.0 - _AE_EASE,
            1.0,
            "speed 0 at both keys, 33.33 % influence (F9)",
        ),
        Preset(
            "easyEaseOut",
            "Easy Ease Out",
            "After Effects",
            _AE_EASE,
            0.0,
            1.0 - _AE_LINEAR,
            1.0 - _AE_LINEAR,
            "leaves the first key from rest, arrives at the second linearly",
        ),
        Preset(
            "easyEaseIn",
            "Easy Ease In",
            "After Effects",
            _AE_LINEAR,
            _AE_LINEAR,
            1.0 - _AE_EASE,
            1.0,
            "leaves the first key linearly, comes to rest at the second",
        ),
    ]


#: Every preset in picker order.
PRESETS: tuple[Preset, ...] = tuple(_css_presets() + _penner_presets() + _after_effects_presets())


def _normalise(name: str) -> str:
    """Lookup key: case, '-', '_' and spaces do not matter ("ease-in-out" = "easeInOut")."""
    return "".join(ch for ch in name.lower() if ch not in "-_ ")


_BY_KEY = {_normalise(p.name): p for p in PRESETS}


def list_presets() -> list[Preset]:
    """All presets in picker order (CSS, the Penner families, After Effects)."""
    return list(PRESETS)


def get_preset(name: str) -> Preset:
    """The preset called ``name`` (case, '-', '_' and spaces ignored).

    Raises
    ------
    KeyError
        With the list of known names.
    """
    if isinstance(name, str):
        preset = _BY_KEY.get(_normalise(name))
        if preset is not None:
            return preset
    known = ", ".join(p.name for p in PRESETS)
    raise KeyError(f"unknown easing preset {name!r} (known: {known})")


def preset_timing(preset: str | Preset | TimingFunction) -> CubicBezier:
    """Resolve a preset name, a `Preset`, CSS text or a `CubicBezier` to a `CubicBezier`.

    Raises
    ------
    ValueError
        If it names nothing known, or is a timing function that Bézier handles
        cannot express (``steps()``).
    """
    if isinstance(preset, CubicBezier):
        return preset
    if isinstance(preset, Preset):
        return preset.timing()
    if isinstance(preset, TimingFunction):
        raise ValueError(
            f"{preset.to_css()} cannot be expressed with Bézier handles; "
            "use constant interpolation for stepped motion"
        )
    if isinstance(preset, str):
        key = _normalise(preset)
        if key in _BY_KEY:
            return _BY_KEY[key].timing()
        if "(" in preset:
            return preset_timing(parse_timing_function(preset))
    known = ", ".join(p.name for p in PRESETS)
    raise ValueError(f"unknown easing preset {preset!r} (known: {known}, or cubic-bezier(...))")


def _segment(curve, key_index: int):
    keys = curve.keys
    if isinstance(key_index, bool) or not isinstance(key_index, int):
        raise ValueError(f"key index must be an integer, got {key_index!r}")
    if not 0 <= key_index < len(keys) - 1:
        raise ValueError(
            f"key {key_index} starts no segment: the curve has {len(keys)} key(s), "
            f"segments start at keys 0..{len(keys) - 2}"
        )
    a, b = keys[key_index], keys[key_index + 1]
    df = float(b.frame) - float(a.frame)
    if not df > 0.0:
        raise ValueError(
            f"keys {key_index} and {key_index + 1} are not in increasing frame order "
            f"({a.frame} then {b.frame}); call update() first"
        )
    return a, b, df, float(b.value) - float(a.value)


def apply_preset(curve, key_index: int, name: str | Preset | TimingFunction) -> None:
    """Shape the segment that starts at key ``key_index`` with an easing preset.

    Sets key i's interpolation to ``bezier`` and its right handle, and key
    i + 1's left handle, to ``free`` handles at the places given in the
    module docstring, then calls ``curve.update()``. Identity curves
    (x1 = y1 and x2 = y2, e.g. ``linear``) are placed at thirds of the
    segment, which is the same straight line but leaves no handle on a key's
    own frame (where the f-curve's time clamp would nudge it).

    Parameters
    ----------
    curve : FCurve
        Keys sorted by frame (as after ``update()``).
    key_index : int
        0 ≤ key_index ≤ len(curve.keys) − 2.
    name : str, Preset or CubicBezier
        A preset name (see `list_presets`), CSS text such as
        ``"cubic-bezier(.2, .8, .2, 1)"``, or a timing function.
    """
    timing = preset_timing(name)
    a, b, df, dv = _segment(curve, key_index)
    x1, y1, x2, y2 = timing.control_points
    if timing.is_identity:
        x1 = y1 = 1.0 / 3.0
        x2 = y2 = 2.0 / 3.0
    f0, v0 = float(a.frame), float(a.value)
    a.interpolation = "bezier"
    a.handle_right_type = "free"
    a.handle_right = (f0 + x1 * df, v0 + y1 * dv)
    b.handle_left_type = "free"
    b.handle_left = (f0 + x2 * df, v0 + y2 * dv)
    curve.update()


def segment_timing(curve, key_index: int) -> CubicBezier | None:
    """The CSS cubic-bezier equivalent to the bezier segment starting at key ``key_index``.

    Reads the handles (after ``update()``) back into the unit square. Returns
    None where no cubic-bezier describes the segment: a flat segment
    (Δv = 0), a handle outside the segment's frame range, or a segment that is
    not bezier-interpolated.
    """
    a, b, df, dv = _segment(curve, key_index)
    if a.interpolation != "bezier" or dv == 0.0:
        return None
    if a.handle_right is None or b.handle_left is None:
        return None
    f0, v0 = float(a.frame), float(a.value)
    x1 = (a.handle_right[0] - f0) / df
    y1 = (a.handle_right[1] - v0) / dv
    x2 = (b.handle_left[0] - f0) / df
    y2 = (b.handle_left[1] - v0) / dv
    if not (0.0 <= x1 <= 1.0 and 0.0 <= x2 <= 1.0):
        return None
    return CubicBezier(x1, y1, x2, y2)
