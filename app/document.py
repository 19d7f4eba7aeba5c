"""The Inbetween keyframe document: dataclasses, loading and atomic saving.

A document on disk is JSON (``"format": "inbetween"``, ``"version": 2``; the
fields are described in ``docs/format.md``). A version 1 file reads as version 2
with every newer field at its default, and is saved as version 2.
:func:`load` / :func:`loads` check it completely (:mod:`app.validation`) and
build the dataclasses below;
:func:`dumps` writes it back in a canonical form (fixed key order, every field
present, 2-space indent, short arrays on one line), so that
``dumps(loads(dumps(doc))) == dumps(doc)``. :func:`save` is atomic.

Tracks hold a :class:`spline.fcurve.FCurve`. Loading builds every one (so
that anything the engine refuses, or a handle its recalculation would push
out of range, is reported with its JSON path at once); only a :class:`Track`
made from a dict, or a :meth:`Document.copy`, builds its curve on first use.

Handles of ``vector`` / ``auto`` / ``auto_clamped`` sides are derived data:
the engine recomputes them, and files store ``null`` for them. Free and
aligned handles are held as Blender's float32 numbers; saving writes each one
as the file had it while its float32 value is unchanged, else as the shortest
text of that float32 value (see :func:`_write_handles`), so a save without an
edit changes no number.

Files are read through :func:`app.safe_io.read_regular_file` (regular files
only, never blocking on a FIFO, at most :data:`app.limits.MAX_DOCUMENT_BYTES`).
"""

from __future__ import annotations

import copy
import json
import math
import os
import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from app.atomic import atomic_write_text
from app.limits import MAX_DOCUMENT_BYTES, MAX_MAGNITUDE
from app.validation import (
    DocumentError,
    check_all,
    check_document,
    check_track,
    parse_json,
    validate_all,
)
from app.vocabulary import (
    BONE_PROPERTIES,
    DEFAULT_ANCHOR,
    DEFAULT_BACKGROUND,
    DEFAULT_BONE_LENGTH,
    DEFAULT_CAMERA_CENTER,
    DEFAULT_CAMERA_HEIGHT,
    DEFAULT_COLOR,
    DEFAULT_FPS,
    DEFAULT_FRAME_END,
    DEFAULT_FRAME_START,
    DEFAULT_IK,
    DEFAULT_ONION,
    DEFAULT_PHYSICS,
    DEFAULT_RADIUS,
    DEFAULT_SIZE,
    DEFAULT_SOUND_VOLUME,
    DEFAULT_TENSION,
    FORMAT,
    OBJECT_PROPERTIES,
    VERSION,
    parse_target,
)
from spline.vocabulary import DERIVED_HANDLE_TYPES

if TYPE_CHECKING:
    from spline.fcurve import FCurve
    from spline.path import Path2D

__all__ = [
    "BONE_PROPERTIES", "OBJECT_PROPERTIES", "FORMAT", "VERSION",
    "Bone", "Camera", "Document", "DocumentError", "FollowPath", "IKConstraint", "Marker",
    "MotionPath", "OnionSettings", "PhysicsSettings", "SceneObject", "Skin", "Sound",
    "TargetRef", "Track",
    "canonical_text", "dumps", "load", "loads", "new_document", "parse_target", "save",
    "validate_file", "validate_all",
]

Vec2 = tuple[float, float]
Color = tuple[float, float, float]


def _vec(values) -> tuple[float, ...]:
    return tuple(float(v) for v in values)


def _vecs(rows) -> list[tuple[float, ...]]:
    return [tuple(float(v) for v in row) for row in rows]


# ---------------------------------------------------------------------------
# Dataclasses
# ---------------------------------------------------------------------------


@dataclass
class Camera:
    """The world rectangle shown: ``height`` world units tall, centred on ``center``, +y up."""

    center: Vec2 = DEFAULT_CAMERA_CENTER
    height: float = DEFAULT_CAMERA_HEIGHT

    def to_dict(self) -> dict:
        return {"center": list(self.center), "height": self.height}


@dataclass
class PhysicsSettings:
    """Secondary motion (version 2): an object's location, or a bone's rotation, lags
    and overshoots the motion it is given (a spring; see ``docs/format.md``)."""

    inertia: float = DEFAULT_PHYSICS["inertia"]
    strength: float = DEFAULT_PHYSICS["strength"]
    damping: float = DEFAULT_PHYSICS["damping"]
    mass: float = DEFAULT_PHYSICS["mass"]
    gravity: float = DEFAULT_PHYSICS["gravity"]
    wind: float = DEFAULT_PHYSICS["wind"]
    step: float = DEFAULT_PHYSICS["step"]

    @classmethod
    def from_dict(cls, d: dict) -> PhysicsSettings:
        return cls(**{name: d[name] for name in DEFAULT_PHYSICS})

    def to_dict(self) -> dict:
        return {name: getattr(self, name) for name in DEFAULT_PHYSICS}


@dataclass
class TargetRef:
    """What an IK target or pole names: ``kind`` ``"object"`` (its world location) or
    ``"bone"`` (the world head of a bone of the same armature), and its ``name``."""

    kind: str
    name: str

    @classmethod
    def from_dict(cls, d: dict) -> TargetRef:
        ((kind, name),) = d.items()
        return cls(kind, name)

    def to_dict(self) -> dict:
        return {self.kind: self.name}


@dataclass
class IKConstraint:
    """A bone's IK constraint (version 2); the bone carrying it ends the chain.

    ``chain`` counts bones from it up through its parents; ``bend`` +1 bends the
    elbow counter-clockwise, -1 clockwise (a ``pole`` decides instead when given);
    ``stretch`` lets the chain scale along its length to reach a far target.
    """

    target: TargetRef
    chain: int = DEFAULT_IK["chain"]
    bend: int = DEFAULT_IK["bend"]
    pole: TargetRef | None = DEFAULT_IK["pole"]
    stretch: bool = DEFAULT_IK["stretch"]

    @classmethod
    def from_dict(cls, d: dict) -> IKConstraint:
        pole = d["pole"]
        return cls(target=TargetRef.from_dict(d["target"]), chain=d["chain"], bend=d["bend"],
                   pole=TargetRef.from_dict(pole) if pole is not None else None,
                   stretch=d["stretch"])

    def to_dict(self) -> dict:
        return {"target": self.target.to_dict(), "chain": self.chain, "bend": self.bend,
                "pole": self.pole.to_dict() if self.pole is not None else None,
                "stretch": self.stretch}


@dataclass
class Bone:
    """A bone of an armature; ``props`` holds the static values of its animatable properties."""

    name: str
    parent: str | None = None
    head: Vec2 = (0.0, 0.0)
    length: float = DEFAULT_BONE_LENGTH
    rest_rotation: float = 0.0
    props: dict[str, float] = field(default_factory=lambda: dict(BONE_PROPERTIES))
    ik: IKConstraint | None = None
    physics: PhysicsSettings | None = None

    @classmethod
    def from_dict(cls, d: dict) -> Bone:
        return cls(name=d["name"], parent=d["parent"], head=_vec(d["head"]),
                   length=d["length"], rest_rotation=d["rest_rotation"],
                   props={p: d[p] for p in BONE_PROPERTIES},
                   ik=IKConstraint.from_dict(d["ik"]) if d["ik"] is not None else None,
                   physics=_physics(d["physics"]))

    def to_dict(self) -> dict:
        out = {"name": self.name, "parent": self.parent, "head": list(self.head),
               "length": self.length, "rest_rotation": self.rest_rotation}
        out.update({p: self.props.get(p, default) for p, default in BONE_PROPERTIES.items()})
        out["ik"] = self.ik.to_dict() if self.ik is not None else None
        out["physics"] = self.physics.to_dict() if self.physics is not None else None
        return out


def _physics(d: dict | None) -> PhysicsSettings | None:
    return PhysicsSettings.from_dict(d) if d is not None else None


@dataclass
class Skin:
    """Binding of a mesh's vertices to up to 4 bones of ``armature`` (one row per vertex)."""

    armature: str
    joints: list[tuple[int, int, int, int]]
    weights: list[tuple[float, float, float, float]]

    @classmethod
    def from_dict(cls, d: dict) -> Skin:
        return cls(armature=d["armature"], joints=[tuple(row) for row in d["joints"]],
                   weights=_vecs(d["weights"]))

    def to_dict(self) -> dict:
        return {"armature": self.armature, "joints": [list(r) for r in self.joints],
                "weights": [list(r) for r in self.weights]}


@dataclass
class FollowPath:
    """The object rides ``path`` at arc-length fraction ``path_offset``; ``orient`` turns it."""

    path: str
    orient: bool = False

    def to_dict(self) -> dict:
        return {"path": self.path, "orient": self.orient}


@dataclass
class SceneObject:
    """One object of the scene.

    ``props`` holds the static value of every animatable property (keys of
    :data:`OBJECT_PROPERTIES`); a track on the same target overrides it. Only
    the kind-specific fields of ``kind`` are meaningful (and saved):
    circle ``radius``; rectangle ``width``/``height``; polygon ``points``;
    mesh ``vertices``/``triangles``/``uvs``/``texture``/``skin``; armature ``bones``.
    """

    name: str
    kind: str = "empty"
    parent: str | None = None
    color: Color = DEFAULT_COLOR
    z: float = 0.0
    props: dict[str, float] = field(default_factory=lambda: dict(OBJECT_PROPERTIES))
    auto_stretch: float = 0.0
    follow_path: FollowPath | None = None
    radius: float = DEFAULT_RADIUS
    width: float = DEFAULT_SIZE
    height: float = DEFAULT_SIZE
    points: list[Vec2] = field(default_factory=list)
    vertices: list[Vec2] = field(default_factory=list)
    triangles: list[tuple[int, int, int]] = field(default_factory=list)
    uvs: list[Vec2] | None = None
    texture: str | None = None
    skin: Skin | None = None
    bones: list[Bone] = field(default_factory=list)
    #: (version 2) the pivot in the object's own coordinates; ``location`` places it.
    anchor: Vec2 = DEFAULT_ANCHOR
    physics: PhysicsSettings | None = None

    def bone(self, name: str) -> Bone:
        """The bone called ``name`` (``KeyError`` if there is none)."""
        for bone in self.bones:
            if bone.name == name:
                return bone
        raise KeyError(f"armature {self.name!r} has no bone {name!r}")

    @classmethod
    def from_dict(cls, d: dict) -> SceneObject:
        follow = d["follow_path"]
        obj = cls(name=d["name"], kind=d["kind"], parent=d["parent"], color=_vec(d["color"]),
                  z=d["z"], props={p: d[p] for p in OBJECT_PROPERTIES},
                  auto_stretch=d["auto_stretch"],
                  follow_path=FollowPath(**follow) if follow else None,
                  anchor=_vec(d["anchor"]), physics=_physics(d["physics"]))
        kind = d["kind"]
        if kind == "circle":
            obj.radius = d["radius"]
        elif kind == "rectangle":
            obj.width, obj.height = d["width"], d["height"]
        elif kind == "polygon":
            obj.points = _vecs(d["points"])
        elif kind == "mesh":
            obj.vertices = _vecs(d["vertices"])
            obj.triangles = [tuple(t) for t in d["triangles"]]
            obj.uvs = _vecs(d["uvs"]) if d["uvs"] is not None else None
            obj.texture = d["texture"]
            obj.skin = Skin.from_dict(d["skin"]) if d["skin"] else None
        elif kind == "armature":
            obj.bones = [Bone.from_dict(b) for b in d["bones"]]
        return obj

    def to_dict(self) -> dict:
        out: dict[str, Any] = {"name": self.name, "kind": self.kind, "parent": self.parent,
                               "color": list(self.color), "z": self.z,
                               "anchor": list(self.anchor)}
        out.update({p: self.props.get(p, default) for p, default in OBJECT_PROPERTIES.items()})
        out["auto_stretch"] = self.auto_stretch
        out["follow_path"] = self.follow_path.to_dict() if self.follow_path else None
        out["physics"] = self.physics.to_dict() if self.physics is not None else None
        if self.kind == "circle":
            out["radius"] = self.radius
        elif self.kind == "rectangle":
            out["width"], out["height"] = self.width, self.height
        elif self.kind == "polygon":
            out["points"] = [list(p) for p in self.points]
        elif self.kind == "mesh":
            out["vertices"] = [list(v) for v in self.vertices]
            out["triangles"] = [list(t) for t in self.triangles]
            out["uvs"] = [list(uv) for uv in self.uvs] if self.uvs is not None else None
            out["texture"] = self.texture
            out["skin"] = self.skin.to_dict() if self.skin else None
        elif self.kind == "armature":
            out["bones"] = [b.to_dict() for b in self.bones]
        return out


@dataclass
class Marker:
    """A named frame of the timeline (version 2)."""

    name: str
    frame: float

    def to_dict(self) -> dict:
        return {"name": self.name, "frame": self.frame}


@dataclass
class Sound:
    """The document's sound (version 2): ``path`` relative to the document's folder (see
    :func:`sound_file`), first sample played at frame ``offset``, ``volume`` 0..1."""

    path: str
    offset: float = DEFAULT_FRAME_START
    volume: float = DEFAULT_SOUND_VOLUME

    def to_dict(self) -> dict:
        return {"path": self.path, "offset": self.offset, "volume": self.volume}


@dataclass
class OnionSettings:
    """How onion skins are shown (version 2; see ``docs/format.md``)."""

    before: int = DEFAULT_ONION["before"]
    after: int = DEFAULT_ONION["after"]
    step: int = DEFAULT_ONION["step"]
    mode: str = DEFAULT_ONION["mode"]
    before_color: Color = DEFAULT_ONION["before_color"]
    after_color: Color = DEFAULT_ONION["after_color"]
    opacity: float = DEFAULT_ONION["opacity"]
    falloff: bool = DEFAULT_ONION["falloff"]

    @classmethod
    def from_dict(cls, d: dict) -> OnionSettings:
        values = {name: d[name] for name in DEFAULT_ONION}
        values["before_color"] = _vec(d["before_color"])
        values["after_color"] = _vec(d["after_color"])
        return cls(**values)

    def to_dict(self) -> dict:
        out = {name: getattr(self, name) for name in DEFAULT_ONION}
        out["before_color"] = list(self.before_color)
        out["after_color"] = list(self.after_color)
        return out


@dataclass
class MotionPath:
    """A named 2-D motion path in world coordinates (see ``docs/format.md``)."""

    name: str
    kind: str = "bezier"
    points: list[Vec2] = field(default_factory=list)
    tangents: list[Vec2] | None = None    # hermite only
    tension: float = DEFAULT_TENSION      # catmull_rom only
    joints: list[str] | None = None       # bezier only; None = all smooth
    closed: bool = False

    @classmethod
    def from_dict(cls, d: dict) -> MotionPath:
        return cls(name=d["name"], kind=d["kind"], points=_vecs(d["points"]),
                   tangents=_vecs(d["tangents"]) if "tangents" in d else None,
                   tension=d.get("tension", DEFAULT_TENSION),
                   joints=list(d["joints"]) if "joints" in d else None,
                   closed=d["closed"])

    def to_dict(self) -> dict:
        out: dict[str, Any] = {"name": self.name, "kind": self.kind,
                               "points": [list(p) for p in self.points]}
        if self.kind == "bezier":
            from app.validation import bezier_joint_count

            n = bezier_joint_count(len(self.points), self.closed)
            out["joints"] = list(self.joints) if self.joints is not None else ["smooth"] * n
        elif self.kind == "hermite":
            out["tangents"] = [list(t) for t in (self.tangents or [])]
        else:
            out["tension"] = self.tension
        out["closed"] = self.closed
        return out

    def to_path2d(self) -> Path2D:
        """The engine's :class:`spline.path.Path2D` for this path."""
        from spline.path import Path2D

        return Path2D.from_dict(self.to_dict())


class Track:
    """An animation track: ``target`` (``"OBJECT/PROPERTY"`` or ``"OBJECT/BONE/PROPERTY"``)
    and its f-curve.

    ``fcurve`` is a :class:`spline.fcurve.FCurve`. :func:`load` builds it at
    once; a track made from a checked dict (:meth:`from_dict`,
    :meth:`Document.copy`) builds it on first access. Edits go through it
    (mutate ``fcurve.keys`` then call ``fcurve.update()``).
    """

    __slots__ = ("_target", "_fcurve", "_data", "_read")

    #: Counts target changes of every track, so that :meth:`Document.track_for`'s
    #: index notices a rename (the editor assigns ``track.target`` directly).
    renames = 0

    def __init__(self, target: str, fcurve: FCurve | None = None, *, data: dict | None = None):
        if fcurve is None and data is None:
            raise TypeError("Track needs an fcurve or a checked track dict")
        self._target = target
        self._fcurve = fcurve
        self._data = data
        # The free / aligned handles as the file wrote them, by the key that read
        # them (see _build): what to_dict writes back while the engine's float32
        # copy still says the same.
        self._read: dict[int, tuple[Any, list | None, list | None]] = {}

    @property
    def target(self) -> str:
        return self._target

    @target.setter
    def target(self, value: str) -> None:
        if value != self._target:
            Track.renames += 1
        self._target = value

    @classmethod
    def from_dict(cls, d: dict) -> Track:
        """Build from a track dict (checked here unless it came out of the document checker)."""
        checked = check_track(d)
        return cls(checked["target"], data=checked)

    @property
    def fcurve(self) -> FCurve:
        if self._fcurve is None:
            # Rounding drift is settled as on loading; a handle really out of
            # range (only made by a program, never loaded) is refused on saving.
            self._build("track")
        return self._fcurve

    @fcurve.setter
    def fcurve(self, value: FCurve) -> None:
        # (the handles read stay paired with their keys: a new curve made of the
        # same Key objects still writes them as they were read)
        self._fcurve = value
        self._data = None

    def _build(self, where: str) -> tuple[str, str] | None:
        """Build the f-curve from the checked dict, which it replaces; returns what
        :func:`_settle_stored_handles` reports (``ValueError`` for an engine refusal).

        The engine keeps handles as Blender's float32 numbers (1.1333 becomes
        1.1332999467849731); the handles the file gave are remembered, by key, so
        that saving writes them as the user wrote them.
        """
        data = self._data
        curve, read = _curve_from_checked(data, where)
        self._fcurve, self._data = curve, None  # the FCurve is now the one source of truth
        self._read = read
        return _settle_stored_handles(data["keys"], curve.keys)

    @property
    def key_count(self) -> int:
        return len(self._fcurve.keys) if self._fcurve is not None else len(self._data["keys"])

    def to_dict(self) -> dict:
        """The track JSON dict (plain values; :func:`dumps` checks and canonicalises it).

        Derived handles (``vector`` / ``auto`` / ``auto_clamped`` sides) are left
        out: the file stores ``null`` for them, so what the engine computed for
        them (however far out extreme keys put it) is never written or re-checked.
        """
        if self._fcurve is not None:
            d = _plain(self._fcurve.to_dict())
            _write_handles(self._fcurve.keys, d["keys"], self._read)
        else:
            d = copy.deepcopy(self._data)
        d["target"] = self.target
        return d

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Track):
            return NotImplemented
        return check_track(self.to_dict()) == check_track(other.to_dict())

    __hash__ = None  # mutable

    def __repr__(self) -> str:
        return f"Track({self.target!r}, {self.key_count} keys)"


class _TrackList(list):
    """``Document.tracks``: a plain list that counts its own changes.

    The editor edits ``doc.tracks`` in place (append, ``del``, assignment), so
    :meth:`Document.track_for` keeps its target index valid by comparing this
    count (and :attr:`Track.renames`) with the ones it was built at: O(1) per
    look-up instead of a scan of every track.
    """

    changes = 0

    def _changed(self) -> None:
        self.changes += 1


def _counting(name: str):
    method = getattr(list, name)

    def counted(self, *args, **kwargs):
        self._changed()
        return method(self, *args, **kwargs)

    counted.__name__ = name
    counted.__doc__ = method.__doc__
    return counted


for _name in ("append", "extend", "insert", "pop", "remove", "clear", "sort", "reverse",
              "__setitem__", "__delitem__", "__iadd__", "__imul__"):
    setattr(_TrackList, _name, _counting(_name))
del _name


@dataclass
class Document:
    """A whole Inbetween document (see ``docs/format.md``)."""

    fps: float = DEFAULT_FPS
    frame_start: float = DEFAULT_FRAME_START
    frame_end: float = DEFAULT_FRAME_END
    background: Color = DEFAULT_BACKGROUND
    camera: Camera = field(default_factory=Camera)
    objects: list[SceneObject] = field(default_factory=list)
    paths: list[MotionPath] = field(default_factory=list)
    tracks: list[Track] = field(default_factory=list)
    markers: list[Marker] = field(default_factory=list)
    sound: Sound | None = None
    onion: OnionSettings = field(default_factory=OnionSettings)

    # -- look-ups -------------------------------------------------------------

    def object(self, name: str) -> SceneObject:
        """The object called ``name`` (``KeyError`` if there is none)."""
        for obj in self.objects:
            if obj.name == name:
                return obj
        raise KeyError(f"no object {name!r}")

    def path(self, name: str) -> MotionPath:
        """The motion path called ``name`` (``KeyError`` if there is none)."""
        for path in self.paths:
            if path.name == name:
                return path
        raise KeyError(f"no path {name!r}")

    def __setattr__(self, name: str, value: Any) -> None:
        # Whatever list is assigned, the document keeps a counting copy of it (see
        # _TrackList): edit ``doc.tracks`` afterwards, not the list that was given.
        if name == "tracks" and type(value) is not _TrackList:
            value = _TrackList(value)
        object.__setattr__(self, name, value)

    def track_for(self, target: str) -> Track | None:
        """The track animating ``target``, or None (the first one, should there be two)."""
        tracks = self.tracks
        index = self.__dict__.get("_track_index")
        if index is None or index[0] is not tracks or index[1] != (tracks.changes,
                                                                    Track.renames):
            by_target: dict[str, Track] = {}
            for track in tracks:
                by_target.setdefault(track.target, track)
            index = (tracks, (tracks.changes, Track.renames), by_target)
            object.__setattr__(self, "_track_index", index)
        return index[2].get(target)

    def animatable_targets(self) -> list[str]:
        """Every valid track target, objects in list order, bones after their armature's own."""
        targets = []
        for obj in self.objects:
            targets.extend(f"{obj.name}/{p}" for p in OBJECT_PROPERTIES)
            if obj.kind == "armature":
                for bone in obj.bones:
                    targets.extend(f"{obj.name}/{bone.name}/{p}" for p in BONE_PROPERTIES)
        return targets

    def static_value(self, target: str) -> float:
        """The value of ``target`` where no track animates it (``KeyError`` if invalid)."""
        obj_name, bone_name, prop = parse_target(target)
        obj = self.object(obj_name)
        props = obj.bone(bone_name).props if bone_name is not None else obj.props
        if prop not in props:
            raise KeyError(f"{target!r} is not an animatable property")
        return props[prop]

    def draw_order(self) -> list[SceneObject]:
        """Objects back to front: by ``z``, ties in list order."""
        return sorted(self.objects, key=lambda obj: obj.z)  # sorted() is stable

    # -- conversion ----------------------------------------------------------

    @classmethod
    def from_dict(cls, data: Any, source: str = "<document>") -> Document:
        """Check ``data`` (parsed JSON) and build a document; raises :class:`DocumentError`.

        The tracks' f-curves are built here too, so that anything the engine
        refuses is reported now, with its JSON path, rather than at first use.
        """
        doc = cls._from_checked(check_document(data, source))
        for error in _engine_problems(doc, source):
            raise error
        return doc

    @classmethod
    def _from_checked(cls, d: dict) -> Document:
        return cls(
            fps=d["fps"], frame_start=d["frame_start"], frame_end=d["frame_end"],
            background=_vec(d["background"]),
            camera=Camera(center=_vec(d["camera"]["center"]), height=d["camera"]["height"]),
            objects=[SceneObject.from_dict(o) for o in d["objects"]],
            paths=[MotionPath.from_dict(p) for p in d["paths"]],
            tracks=[Track(t["target"], data=t) for t in d["tracks"]],
            markers=[Marker(m["name"], m["frame"]) for m in d["markers"]],
            sound=Sound(**d["sound"]) if d["sound"] is not None else None,
            onion=OnionSettings.from_dict(d["onion"]),
        )

    def to_dict(self) -> dict:
        """The document as plain JSON values (not re-checked; :func:`dumps` checks)."""
        return {
            "format": FORMAT, "version": VERSION,
            "fps": self.fps, "frame_start": self.frame_start, "frame_end": self.frame_end,
            "background": list(self.background), "camera": self.camera.to_dict(),
            "objects": [o.to_dict() for o in self.objects],
            "paths": [p.to_dict() for p in self.paths],
            "tracks": [t.to_dict() for t in self.tracks],
            "markers": [m.to_dict() for m in self.markers],
            "sound": self.sound.to_dict() if self.sound is not None else None,
            "onion": self.onion.to_dict(),
        }

    def copy(self) -> Document:
        """An independent deep copy (through the canonical dict)."""
        return Document._from_checked(check_document(_plain(self.to_dict())))


# ---------------------------------------------------------------------------
# Reading and writing
# ---------------------------------------------------------------------------


def loads(text: str | bytes, source: str = "<string>") -> Document:
    """Parse and check a document from JSON text; raises :class:`DocumentError`."""
    if isinstance(text, bytes):
        text = _decode(text, source)
    return Document.from_dict(parse_json(text, source), source)


def load(path: str | os.PathLike) -> Document:
    """Read and check the document file at ``path``; raises :class:`DocumentError`.

    Messages name the file by the path as given (``ball.json: fps: must be > 0``).
    """
    source = os.fspath(path)
    return loads(_read(source), source)


def validate_file(path: str | os.PathLike) -> list[DocumentError]:
    """Every problem of the document file at ``path`` (empty when it loads)."""
    source = os.fspath(path)
    try:
        data = parse_json(_decode(_read(source), source), source)
    except DocumentError as err:
        return [err]
    checked, errors = check_all(data, source)
    if errors:
        return errors
    return list(_engine_problems(Document._from_checked(checked), source))


def _engine_problems(doc: Document, source: str):
    """DocumentErrors for what the engine refuses or computes out of range (normally none).

    The checker in :mod:`app.validation` mirrors the engine's rules; this is
    the safety net that keeps a disagreement from surfacing as a traceback,
    and the one place that sees the handles the recalculation produces: a
    free or aligned handle is saved as the engine leaves it, so it must stay
    within the range the checker will demand of it when the file is saved
    and read again.
    """
    for i, track in enumerate(doc.tracks):
        if track._fcurve is not None:
            continue
        try:
            problem = track._build(f"tracks[{i}]")
        except ValueError as err:
            path, _, reason = str(err).partition(": ")
            yield DocumentError(source, path, reason)
            continue
        except ArithmeticError as err:  # an engine bug on extreme keys: still one line
            yield DocumentError(source, f"tracks[{i}].keys",
                                f"the engine cannot compute this curve ({err!r})")
            continue
        if problem:
            yield DocumentError(source, f"tracks[{i}].{problem[0]}", problem[1])
    for i, motion_path in enumerate(doc.paths):
        try:
            motion_path.to_path2d()
        except ValueError as err:  # PathError, or a refusal of the numpy underneath
            field_name, _, reason = str(err).partition(": ")
            yield DocumentError(source, f"paths[{i}].{field_name}", reason)
        except ArithmeticError as err:
            yield DocumentError(source, f"paths[{i}]",
                                f"the engine cannot compute this path ({err!r})")


def _curve_from_checked(data: dict, where: str) -> tuple[FCurve, dict]:
    """The updated f-curve of a track dict the checker returned, and the stored
    handles it read: ``{id(key): (key, handle_left, handle_right)}`` for each key
    with one (the checked lists; None for a derived side).

    As ``FCurve.from_dict(data)``, without checking every key field again
    (the checker did, and a long track has a million keys).
    """
    from spline.fcurve import FCurve, Key

    keys = []
    read = {}
    for k in data["keys"]:
        key = Key(k["frame"], k["value"], interpolation=k["interpolation"], easing=k["easing"],
                  handle_left_type=k["handle_left_type"],
                  handle_right_type=k["handle_right_type"], handle_left=k["handle_left"],
                  handle_right=k["handle_right"], back=k["back"], amplitude=k["amplitude"],
                  period=k["period"], key_type=k["type"])
        left, right = key.handle_left, key.handle_right
        if left is not None:
            key.handle_left = tuple(left)
        if right is not None:
            key.handle_right = tuple(right)
        if left is not None or right is not None:  # (the checker nulls derived sides)
            read[id(key)] = (key, left, right)
        keys.append(key)
    cycles = data["cycles"]
    curve = FCurve(keys, extrapolation=data["extrapolation"],
                   cycles=dict(cycles) if cycles is not None else None,
                   auto_smoothing=data["auto_smoothing"])
    try:
        curve.update()
    except ValueError as err:
        raise ValueError(f"{where}.{err}") from None
    return curve, read


def _write_handles(keys: list, written: list[dict], read: dict) -> None:
    """Set the handles of the key dicts ``written`` (from ``keys``, one each) as saved.

    Derived sides are left out: the file stores ``null`` for them, so what the
    engine computed for them (however far out extreme keys put it) is never
    written or re-checked. A free or aligned coordinate whose float32 value is
    still the one read is written as the file had it; any other (edited,
    re-aligned, made by a program) as the shortest text of the engine's float32
    number (:func:`_shortest_float32`), never as that number's 17-digit double.
    """
    import numpy as np

    derived = DERIVED_HANDLE_TYPES
    sides = []  # (key dict, field, stored [x, y], given [x, y] or None)
    for key, out in zip(keys, written, strict=True):
        entry = read.get(id(key))
        given = entry[1:] if entry is not None and entry[0] is key else (None, None)
        for side, was in zip(("handle_left", "handle_right"), given, strict=True):
            if out[side + "_type"] in derived:
                out.pop(side, None)
            elif out.get(side) is not None:
                sides.append((out, side, out[side], was))
    if not sides:
        return
    # One numpy pass decides which coordinates are as read (a long track has a
    # million); only the others cost a shortest-text search each.
    nan = (math.nan, math.nan)
    stored = np.array([row[2] for row in sides], dtype=np.float64).astype(np.float32)
    given = np.array([row[3] or nan for row in sides], dtype=np.float64).astype(np.float32)
    same = stored == given  # (NaN, for no handle read, equals nothing)
    for (out, side, _, was), kept in zip(sides, same.all(axis=1).tolist(), strict=True):
        if kept:
            out[side] = list(was)
    for row in np.flatnonzero(~same.all(axis=1)).tolist():
        out, side, xy, was = sides[row]
        out[side] = [was[i] if same[row, i] else _shortest_float32(xy[i]) for i in (0, 1)]


_FLOAT32 = struct.Struct("f")


def _float32(x: float) -> float:
    """``x`` rounded to float32 (as the engine stores handles), as a Python float."""
    try:
        return _FLOAT32.unpack(_FLOAT32.pack(x))[0]
    except OverflowError:  # beyond float32's range (not a document's number): itself
        return x


def _shortest_float32(x: float) -> float:
    """The double with the fewest significant digits that rounds to float32 ``x``.

    ``x`` = 1.1332999467849731 (float32 1.1333) gives 1.1333, which ``repr``
    prints as such and which reads back (JSON double, then the engine's float32)
    to the same float32. ``x`` that is not a float32 value is returned as it is:
    nothing is rounded that the engine did not round. Trying 6 to 9 significant
    digits ("%g" drops trailing zeros, so 5.4 comes out of 6) finds the shortest;
    9 always suffice for float32, and the check covers the double rounding of
    the read path.
    """
    if _float32(x) != x:
        return x
    for digits in (6, 7, 8, 9):
        number = float(f"{x:.{digits}g}")
        if _float32(number) == x:
            return number
    return x  # pragma: no cover - 9 digits always name a float32


#: How far (relative) the float32 recalculation may carry a stored handle past
#: ±MAX_MAGNITUDE and still be brought back to it: an aligned handle is
#: re-rounded on every load, a few float32 ulps (6e-8 each) at a time.
_HANDLE_DRIFT = 1e-6


def _settle_stored_handles(given: list[dict], keys: list) -> tuple[str, str] | None:
    """Keep every free / aligned handle of ``keys`` (after ``update()``) within
    ±MAX_MAGNITUDE, as the file that saves them must be; returns (JSON path under
    the track, reason) for the first one the recalculation sends out of range,
    else None.

    An aligned handle is turned to oppose its neighbour, keeping its length, so
    keys near the range's edge can push it out: that is refused. Rounding
    drift past the edge is clamped back instead, so that a document that
    loads always saves, and what it saves always loads again. Derived handles
    are not saved and need neither.
    """
    derived = DERIVED_HANDLE_TYPES
    limit = MAX_MAGNITUDE
    with_stored = [key for key in keys  # most keys have none: one cheap pass
                   if key.handle_left_type not in derived or key.handle_right_type not in derived]
    for key in with_stored:
        for side in ("left", "right"):
            handle = getattr(key, f"handle_{side}")
            if getattr(key, f"handle_{side}_type") in derived or handle is None:
                continue
            x, y = handle
            if abs(x) <= limit and abs(y) <= limit:
                continue
            if abs(x) <= limit * (1 + _HANDLE_DRIFT) and abs(y) <= limit * (1 + _HANDLE_DRIFT):
                setattr(key, f"handle_{side}", (max(-limit, min(limit, x)),
                                                max(-limit, min(limit, y))))
                continue
            # (NaN ends here too) update() sorts the keys: name the key by its place in the file
            index = next((n for n, k in enumerate(given) if k["frame"] == key.frame), None)
            where = "keys" if index is None else f"keys[{index}]"
            return (f"{where}.handle_{side}",
                    f"must be a finite number within ±{limit:g} once the handles "
                    f"are recalculated (they would put it at [{x:g}, {y:g}])")
    return None


def dumps(doc: Document) -> str:
    """The canonical JSON text of ``doc`` (checked first: an invalid document is refused)."""
    return canonical_text(_plain(doc.to_dict()), "<document being saved>")


def canonical_text(data: Any, source: str = "<document>") -> str:
    """The canonical JSON text of parsed document JSON ``data``, as the checker reads it.

    Opening a document and saving it without an edit gives this text: every
    number as the file wrote it (in its shortest form: ``1.10`` is ``1.1``),
    defaults filled in, derived handles ``null``. Raises :class:`DocumentError`.
    """
    return _format(check_document(data, source), 0) + "\n"


def save(doc: Document, path: str | os.PathLike) -> None:
    """Write ``doc`` to ``path`` atomically (the old file stays intact on any failure)."""
    atomic_write_text(path, dumps(doc))


def texture_candidates(name: str, base_dir: Path | None) -> list[Path]:
    """Where a document's texture file is looked for: beside the document, then the
    bundled assets. A name that would lead outside either folder (an absolute path,
    ``..``, a symlink pointing out) is not looked for there."""
    import importlib.resources

    from app.safe_io import UnsafePathError, resolve_inside

    folders = [] if base_dir is None else [Path(base_dir)]
    folders.append(Path(str(importlib.resources.files("assets"))))
    candidates = []
    for folder in folders:
        try:
            candidates.append(resolve_inside(folder, name))
        except UnsafePathError:
            continue
    return candidates


def texture_refusal(name: str, base_dir: Path | None) -> str | None:
    """Why the texture name ``name`` is refused outright (absolute, ``..`` escape), or None."""
    from app.safe_io import UnsafePathError, resolve_inside

    try:
        resolve_inside(base_dir if base_dir is not None else ".", name)
    except UnsafePathError as err:
        return str(err)
    return None


def sound_file(name: str, base_dir: str | os.PathLike | None) -> Path:
    """Where the document's sound ``name`` is: inside ``base_dir`` (the document's
    folder; None: the current one), symlinks followed. Raises
    :class:`app.safe_io.UnsafePathError` for a name that leads outside it (the
    loader already refused absolute and ``..`` names; a symlink can still point
    out). The file need not exist."""
    from app.safe_io import resolve_inside

    return resolve_inside(base_dir if base_dir is not None else ".", name)


def find_texture(name: str, base_dir: Path | None) -> Path | None:
    """The first of :func:`texture_candidates` that is a regular file, or None."""
    return next((c for c in texture_candidates(name, base_dir) if c.is_file()), None)


def _read(source: str) -> bytes:
    from app.safe_io import UnsafePathError, read_regular_file

    try:
        return read_regular_file(source, MAX_DOCUMENT_BYTES, "file")
    except UnsafePathError as err:  # a FIFO, a device, a folder, or too large
        raise DocumentError(source, "", str(err)) from None
    except OSError as err:
        raise DocumentError(source, "", f"cannot read: {err.strerror or err}") from None


def _decode(data: bytes, source: str) -> str:
    try:
        return data.decode("utf-8-sig")  # tolerate a BOM from Windows editors
    except UnicodeDecodeError as err:
        raise DocumentError(source, "", f"not UTF-8 text (byte {err.start})") from None


def _plain(value: Any) -> Any:
    """Numpy scalars/arrays and tuples → plain JSON values (as the checker expects)."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):
        return _plain(value.tolist())
    return value


# ---------------------------------------------------------------------------
# Canonical JSON formatting
# ---------------------------------------------------------------------------

_WIDTH = 100  # a container goes on one line when it fits in this many columns


def _float(value: float) -> str:
    # repr is the shortest text that reads back to the same double; integral
    # values drop the ".0" ("24", not "24.0"), except -0.0 which would lose its sign.
    text = repr(value)
    return text[:-2] if text.endswith(".0") and text != "-0.0" else text


def _scalar(value: Any) -> str:
    if value is None:
        return "null"
    if value is True:
        return "true"
    if value is False:
        return "false"
    if isinstance(value, float):
        return _float(value)
    if isinstance(value, int):
        return str(value)
    return json.dumps(value, ensure_ascii=False)


def _inline(value: Any) -> str:
    kind = type(value)  # exact type checks: this runs once per number of a big mesh
    if kind is float:
        return _float(value)
    if kind is list:
        return "[" + ", ".join(map(_inline, value)) + "]"
    if kind is dict:
        return "{" + ", ".join(f"{_scalar(k)}: {_inline(v)}" for k, v in value.items()) + "}"
    return _scalar(value)


def _inline_within(value: Any, budget: int) -> str | None:
    """``_inline(value)`` if it is at most ``budget`` characters long, else None.

    Gives up as soon as the budget is spent, so that asking whether a whole
    mesh fits on one line costs a line's worth of work, not the mesh's.
    """
    kind = type(value)
    if kind is not list and kind is not dict:
        text = _scalar(value)
        return text if len(text) <= budget else None
    used = 2  # the brackets
    parts = []
    for item in (value if kind is list else value.items()):
        if kind is dict:
            key = _scalar(item[0]) + ": "
            text = _inline_within(item[1], budget - used - len(key))
            text = None if text is None else key + text
        else:
            text = _inline_within(item, budget - used)
        if text is None:
            return None
        used += len(text) + (2 if parts else 0)
        if used > budget:
            return None
        parts.append(text)
    body = ", ".join(parts)
    return f"[{body}]" if kind is list else f"{{{body}}}"


def _format(value: Any, indent: int, key: str | None = None) -> str:
    if not isinstance(value, (dict, list)) or not value:
        return _inline(value)
    pad = " " * (indent + 2)
    if key == "keys" and isinstance(value, list):
        # One keyframe per line, however long: keys are what diffs are about.
        return "[\n" + ",\n".join(pad + _inline(k) for k in value) + "\n" + " " * indent + "]"
    one_line = _inline_within(value, _WIDTH - indent)
    if one_line is not None:
        return one_line
    if isinstance(value, dict):
        body = ",\n".join(f"{pad}{_scalar(k)}: {_format(v, indent + 2, k)}"
                          for k, v in value.items())
        return "{\n" + body + "\n" + " " * indent + "}"
    body = ",\n".join(pad + _format(v, indent + 2) for v in value)
    return "[\n" + body + "\n" + " " * indent + "]"


# ---------------------------------------------------------------------------
# The starter document
# ---------------------------------------------------------------------------


def new_document() -> Document:
    """A small starter scene: an orange ball that rolls across and hops once."""
    # cont_accel is what Blender gives curves made in its UI (see the f-curve reference).
    track_x = {
        "target": "ball/location.x", "extrapolation": "constant", "cycles": None,
        "auto_smoothing": "cont_accel",
        "keys": [_key(1, -3.0), _key(48, 3.0)],
    }
    track_y = {
        "target": "ball/location.y", "extrapolation": "constant", "cycles": None,
        "auto_smoothing": "cont_accel",
        "keys": [_key(1, 0.0), _key(24, 2.0), _key(48, 0.0)],
    }
    data = {
        "format": FORMAT, "version": VERSION,
        "fps": 24, "frame_start": 1, "frame_end": 48,
        "background": list(DEFAULT_BACKGROUND),
        "camera": {"center": [0, 1], "height": 6},
        "objects": [{"name": "ball", "kind": "circle", "color": [0.95, 0.55, 0.2],
                     "radius": 0.5}],
        "paths": [],
        "tracks": [track_x, track_y],
    }
    return Document.from_dict(data, "<starter document>")


def _key(frame: float, value: float) -> dict:
    return {"frame": frame, "value": value}
