"""The scene vocabulary of the document format, defined once: names, defaults, targets.

The curve terms (interpolations, handle types, cycle modes, key and track
defaults...) are :mod:`spline.vocabulary`'s, because the engine is used
without a document. This module holds what only a scene has: object and
path kinds, animatable properties with their static defaults, overlay names,
the document's own defaults, and the grammar of a track target. The checker
(:mod:`app.validation`), the dataclasses (:mod:`app.document`), the schema
generator (:mod:`app.schema_gen`), the renderer and the editor import these
objects rather than spelling the names again.

It is a module of its own, not part of the checker, so that the renderer's
and the editor's light imports (``app.render`` is "names only") need nothing
but the standard library. Mappings are read-only: a default cannot be
changed for one importer and not the others.
"""

from __future__ import annotations

from types import MappingProxyType

from spline.vocabulary import JOINT_TYPES, PATH_KINDS

#: The document's ``format`` and the newest ``version`` this Inbetween reads and writes.
FORMAT = "inbetween"
VERSION = 2
#: Every ``version`` this Inbetween reads (an older file is read as the newest with
#: every field it lacks at its default; saving always writes :data:`VERSION`).
READ_VERSIONS = (1, 2)

# --- kinds -----------------------------------------------------------------------

OBJECT_KINDS = ("empty", "circle", "rectangle", "polygon", "mesh", "armature")
# Path kinds and joint types are curve terms (the engine's Path2D checks them):
# defined in spline.vocabulary, imported at the top of this module.

# --- animatable properties ---------------------------------------------------------

#: Animatable properties of every object, in the document's field order, with the
#: static value an object has where no track animates it.  Read-only.
OBJECT_PROPERTIES = MappingProxyType({
    "location.x": 0.0,
    "location.y": 0.0,
    "rotation": 0.0,
    "scale.x": 1.0,
    "scale.y": 1.0,
    "opacity": 1.0,
    "squash": 1.0,
    "path_offset": 0.0,
    # (version 2) how much of the object's physics (secondary motion) applies: 0 none, 1 all
    "physics_mix": 1.0,
})
#: Animatable properties of every bone, with their static defaults.  Read-only.
BONE_PROPERTIES = MappingProxyType({
    "location.x": 0.0,
    "location.y": 0.0,
    "rotation": 0.0,
    "scale.x": 1.0,
    "scale.y": 1.0,
    # (version 2) IK against FK (0 = FK pose only, 1 = the IK solution) and the physics mix
    "ik_mix": 1.0,
    "physics_mix": 1.0,
})
#: Animatable properties that version 2 added (a version 1 file cannot name them).
VERSION_2_PROPERTIES = ("physics_mix", "ik_mix")
#: An object's (and a bone's) transform: Blender's "Location, Rotation & Scale" keying set.
TRANSFORM_PROPERTIES = ("location.x", "location.y", "rotation", "scale.x", "scale.y")
#: Object properties whose keys move or deform the object on screen (all but
#: opacity): the ones the spacing chart marks with key ticks.
MOTION_PROPERTIES = tuple(p for p in OBJECT_PROPERTIES if p != "opacity")

# --- overlays ----------------------------------------------------------------------

#: Overlays drawn from the document's contents, each of which the editor shows or hides.
DOCUMENT_OVERLAYS = ("paths", "handles", "bones", "ticks", "onion")
#: Every overlay a render can ask for: the document's, and the world grid (drawn
#: from the camera alone; the editor's viewport always shows it).
OVERLAY_NAMES = (*DOCUMENT_OVERLAYS, "grid")

# --- defaults of the document and its objects ------------------------------------

DEFAULT_FPS = 24.0
DEFAULT_FRAME_START = 1.0
DEFAULT_FRAME_END = 48.0
DEFAULT_BACKGROUND = (0.12, 0.12, 0.14)
DEFAULT_CAMERA_CENTER = (0.0, 0.0)
DEFAULT_CAMERA_HEIGHT = 10.0
DEFAULT_COLOR = (0.8, 0.8, 0.8)
DEFAULT_RADIUS = 0.5
#: A rectangle's width and height.
DEFAULT_SIZE = 1.0
DEFAULT_BONE_LENGTH = 1.0
#: A catmull_rom path's tension.
DEFAULT_TENSION = 0.5

# --- version 2: pivots, physics, IK, markers, sound, onion skins -------------------

#: An object's pivot, in its own unrotated, unscaled coordinates (``location`` places it).
DEFAULT_ANCHOR = (0.0, 0.0)
#: A PhysicsSettings dict's fields, in the document's order, with their defaults.  Read-only.
DEFAULT_PHYSICS = MappingProxyType({
    "inertia": 0.5,
    "strength": 100.0,
    "damping": 0.85,
    "mass": 1.0,
    "gravity": 0.0,
    "wind": 0.0,
    "step": 60.0,
})
#: Substeps per second of the physics integration (``step``): at least / at most.
MIN_PHYSICS_STEP = 1.0
MAX_PHYSICS_STEP = 1000.0
#: What an IK target or pole names: an object (its world location) or a bone of the
#: same armature (its world head).
TARGET_REF_KINDS = ("object", "bone")
#: The elbow's side: +1 counter-clockwise (Spine's bendPositive), -1 clockwise.
IK_BENDS = (1, -1)
#: An IK constraint's fields after its (required) ``target``, with their defaults.  Read-only.
DEFAULT_IK = MappingProxyType({"chain": 1, "bend": 1, "pole": None, "stretch": False})
#: A sound's volume where the file gives none (its ``offset`` defaults to ``frame_start``).
DEFAULT_SOUND_VOLUME = 1.0
#: Where onion-skin ghosts are: every ``step`` frames, or at the neighbouring keyframes.
ONION_MODES = ("frames", "keyframes")
#: The most ghosts on either side (``before`` / ``after``).
MAX_ONION_GHOSTS = 50
#: The document's onion-skin settings, in the document's order, with their defaults.  Read-only.
DEFAULT_ONION = MappingProxyType({
    "before": 2,
    "after": 2,
    "step": 1,
    "mode": "frames",
    "before_color": (0.9, 0.35, 0.3),
    "after_color": (0.3, 0.8, 0.4),
    "opacity": 0.5,
    "falloff": True,
})

# --- track targets ----------------------------------------------------------------


def parse_target(target: str) -> tuple[str, str | None, str]:
    """Split a track target into ``(object, bone or None, property)``.

    ``"ball/location.x"`` → ``("ball", None, "location.x")``;
    ``"lamp/neck/rotation"`` → ``("lamp", "neck", "rotation")``. Raises
    ``ValueError`` for a string of the wrong shape (it does not look the names
    up: see :func:`app.validation.target_problem`). Names cannot contain ``/``
    (the checker refuses them), so the split is unambiguous.
    """
    parts = target.split("/")
    if len(parts) not in (2, 3) or not all(part.strip() for part in parts):
        raise ValueError(f"must be 'OBJECT/PROPERTY' or 'OBJECT/BONE/PROPERTY' (got {target!r})")
    if len(parts) == 2:
        return parts[0], None, parts[1]
    return parts[0], parts[1], parts[2]


__all__ = [
    "FORMAT", "VERSION", "OBJECT_KINDS", "PATH_KINDS", "JOINT_TYPES",
    "OBJECT_PROPERTIES", "BONE_PROPERTIES", "TRANSFORM_PROPERTIES", "MOTION_PROPERTIES",
    "DOCUMENT_OVERLAYS", "OVERLAY_NAMES",
    "DEFAULT_FPS", "DEFAULT_FRAME_START", "DEFAULT_FRAME_END", "DEFAULT_BACKGROUND",
    "DEFAULT_CAMERA_CENTER", "DEFAULT_CAMERA_HEIGHT", "DEFAULT_COLOR", "DEFAULT_RADIUS",
    "DEFAULT_SIZE", "DEFAULT_BONE_LENGTH", "DEFAULT_TENSION", "parse_target",
    "READ_VERSIONS", "VERSION_2_PROPERTIES", "DEFAULT_ANCHOR", "DEFAULT_PHYSICS",
    "MIN_PHYSICS_STEP", "MAX_PHYSICS_STEP", "TARGET_REF_KINDS", "IK_BENDS", "DEFAULT_IK",
    "DEFAULT_SOUND_VOLUME", "ONION_MODES", "MAX_ONION_GHOSTS", "DEFAULT_ONION",
]
