"""Left/right names and flipped poses (Blender's Paste X-Flipped Pose, for a 2-D rig).

:func:`flip_side_name` follows Blender's ``BLI_string_flip_side_name``
(``blenlib/intern/string_utils.cc``) rule for rule:

* names shorter than 3 characters stay as they are;
* a trailing ``.digits`` number (``.001``) is set aside and put back at the end;
* (1) a separator (``.`` space ``-`` ``_``) and ``l``/``r``/``L``/``R`` at the end flip,
  keeping the case: ``arm.L.001`` → ``arm.R.001``;
* (2) else ``l``/``r``/``L``/``R`` and a separator at the start: ``L_hand`` → ``R_hand``;
* (3) else, for names longer than 5 characters, the first ``right`` (or, failing
  that, the first ``left``), in any case, flips when it is at the very start or the
  very end; the new word is lower case when the old one began lower case, ALL CAPS
  when its second letter was upper case, else Capitalised (``HandLeft`` →
  ``HandRight``).  A word in the middle never flips.

:func:`flip_pose` maps a pose (track target → value) onto the other side: bone
targets flip the bone's name, object targets the object's name, and the mirror
about the vertical axis negates ``location.x`` and ``rotation`` (a 2-D rotation
about the view axis); y, scale and the rest stay.
"""

from __future__ import annotations

from app.vocabulary import parse_target

#: Characters that separate a side letter from the rest of a name.
SEPARATORS = ".- _"
#: Properties whose value changes sign in a pose flipped left to right.
FLIP_NEGATED_PROPERTIES = ("location.x", "rotation")

_SIDE_LETTER = {"l": "r", "r": "l", "L": "R", "R": "L"}


def _split_number(name: str) -> tuple[str, str]:
    """``("arm.L", ".001")`` for ``"arm.L.001"``: a last ``.`` followed by a digit, when
    the name ends in a digit (Blender's check, which takes ``bone.1abc2`` whole too)."""
    if name and name[-1].isdigit():
        dot = name.rfind(".")
        if dot != -1 and dot + 1 < len(name) and name[dot + 1].isdigit():
            return name[:dot], name[dot:]
    return name, ""


def _word_case(found: str, lower: str, upper: str, title: str) -> str:
    if found[0].islower():
        return lower
    return upper if found[1].isupper() else title


def flip_side_name(name: str) -> str:
    """The name of the other side (``hand.L`` → ``hand.R``), or ``name`` unchanged."""
    if len(name) < 3:
        return name
    base, number = _split_number(name)
    n = len(base)
    if n > 1 and base[n - 2] in SEPARATORS and base[n - 1] in _SIDE_LETTER:
        return base[:-1] + _SIDE_LETTER[base[-1]] + number
    if n > 1 and base[1] in SEPARATORS and base[0] in _SIDE_LETTER:
        return _SIDE_LETTER[base[0]] + base[1:] + number
    if n > 5:
        folded = base.lower()
        for word, other in (("right", "left"), ("left", "right")):
            at = folded.find(word)
            if at != -1 and (at == 0 or at == n - len(word)):
                found = base[at:at + len(word)]
                new = _word_case(found, other, other.upper(), other.capitalize())
                return base[:at] + new + base[at + len(word):] + number
    return name


def flip_target(target: str) -> str:
    """A track target on the other side: the bone's name flipped for a bone target
    (same armature), the object's name for an object target."""
    obj, bone, prop = parse_target(target)
    if bone is not None:
        return f"{obj}/{flip_side_name(bone)}/{prop}"
    return f"{flip_side_name(obj)}/{prop}"


def flip_value(target: str, value: float) -> float:
    """``value`` mirrored left to right: negated for ``location.x`` and ``rotation``."""
    return -value if parse_target(target)[2] in FLIP_NEGATED_PROPERTIES else value


def flip_pose(pose: dict[str, float]) -> dict[str, float]:
    """The pose mirrored left to right: ``{flip_target(t): flip_value(t, v)}``.

    A part whose name has no side (``spine``) maps onto itself, mirrored; when two
    targets flip onto each other (``arm.L`` and ``arm.R``) they swap values.
    """
    return {flip_target(t): flip_value(t, float(v)) for t, v in pose.items()}


__all__ = ["SEPARATORS", "FLIP_NEGATED_PROPERTIES", "flip_side_name", "flip_target",
           "flip_value", "flip_pose"]
