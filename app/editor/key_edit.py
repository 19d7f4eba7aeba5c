"""Key operations shared by the Graph Editor and the Dope Sheet.

Pure Python/numpy over f-curves (``spline.fcurve.FCurve``): nothing here
knows about ImGui, and only :func:`selected_channels` looks at the editor
state. ``curves`` is always a sequence indexed by track index
(``[track_fcurve(t) for t in doc.tracks]``); keys and handles are
referenced as ``(track, key)`` and ``(track, key, "left" | "right")``.

Operations mutate the curves' ``keys`` and leave ``update()`` to the caller
(the editor's ``state.touch(tracks)``), except where noted. Because ``update()``
sorts and merges keys, key indices change; operations therefore return
:class:`KeyRefs` (the keys themselves) which are turned back into indices
with :meth:`KeyRefs.resolve` once the curves are updated.
"""

from __future__ import annotations

import copy
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

# The curve vocabulary (also read from here by the Graph Editor's menus).
from spline.vocabulary import (
    AUTO_HANDLE_TYPES,
    CYCLE_MODES,
    EASING_PARAMETERS,
    EASINGS,
    EXTRAPOLATIONS,
    HANDLE_TYPES,
    INTERPOLATIONS,
    MERGE_THRESHOLD,
    STORED_HANDLE_TYPES,
)

if TYPE_CHECKING:  # annotation only: the key operations never need the editor at run time
    from app.editor.state import EditorState

SIDES = ("left", "right")

# Keys closer than this are the same key (Blender's BEZT_BINARYSEARCH_THRESH).
SAME_FRAME = MERGE_THRESHOLD

KeyRef = tuple[int, int]
HandleRef = tuple[int, int, str]


# -- reading curves ----------------------------------------------------------------
def key_frames(fc: Any) -> np.ndarray:
    """Frames of a curve's keys, shape (n,)."""
    return np.fromiter((k.frame for k in fc.keys), dtype=float, count=len(fc.keys))


def key_values(fc: Any) -> np.ndarray:
    """Values of a curve's keys, shape (n,)."""
    return np.fromiter((k.value for k in fc.keys), dtype=float, count=len(fc.keys))


def handle_shown(fc: Any) -> np.ndarray:
    """Which handles shape the curve, shape (n, 2) bool (columns left, right).

    A right handle matters when its key's segment is bezier; a left handle
    when the previous key's segment is; the outer handles of the end keys
    matter for linear extrapolation of a bezier end key.
    """
    bez = np.fromiter(
        (k.interpolation == "bezier" for k in fc.keys), dtype=bool, count=len(fc.keys)
    )
    shown = np.zeros((len(bez), 2), dtype=bool)
    if len(bez):
        shown[:, 1] = bez
        shown[1:, 0] = bez[:-1]
        shown[0, 0] = bez[0]
    return shown


def side_index(side: str) -> int:
    return 0 if side == "left" else 1


# -- references that survive update() ------------------------------------------------
@dataclass
class KeyRefs:
    """Keys (and handles) held by identity, so selections survive sorting."""

    keys: list[tuple[int, Any]] = field(default_factory=list)
    handles: list[tuple[int, Any, str]] = field(default_factory=list)

    @classmethod
    def capture(
        cls,
        curves: Sequence[Any],
        keys: Iterable[KeyRef] = (),
        handles: Iterable[HandleRef] = (),
    ) -> KeyRefs:
        refs = cls()
        for t, k in keys:
            if _valid(curves, t, k):
                refs.keys.append((t, curves[t].keys[k]))
        for t, k, side in handles:
            if _valid(curves, t, k):
                refs.handles.append((t, curves[t].keys[k], side))
        return refs

    def resolve(self, curves: Sequence[Any]) -> tuple[set[KeyRef], set[HandleRef]]:
        """Current indices of the held keys; keys merged away are dropped."""
        index: dict[int, dict[int, int]] = {}

        def find(t: int, key: Any) -> int | None:
            if not 0 <= t < len(curves):
                return None
            table = index.get(t)
            if table is None:
                table = {id(k): i for i, k in enumerate(curves[t].keys)}
                index[t] = table
            return table.get(id(key))

        keys = set()
        for t, key in self.keys:
            i = find(t, key)
            if i is not None:
                keys.add((t, i))
        handles = set()
        for t, key, side in self.handles:
            i = find(t, key)
            if i is not None:
                handles.add((t, i, side))
        return keys, handles


def _valid(curves: Sequence[Any], t: int, k: int) -> bool:
    return 0 <= t < len(curves) and 0 <= k < len(curves[t].keys)


def tracks_of(keys: Iterable[KeyRef] = (), handles: Iterable[HandleRef] = ()) -> set[int]:
    return {r[0] for r in keys} | {r[0] for r in handles}


# -- selection -------------------------------------------------------------------------
def keys_in_box(fc: Any, f0: float, f1: float, v0: float, v1: float) -> np.ndarray:
    """Indices of keys inside the data box (bounds in any order), shape (m,)."""
    fa, fb = sorted((f0, f1))
    va, vb = sorted((v0, v1))
    fr, vals = key_frames(fc), key_values(fc)
    inside = (fr >= fa) & (fr <= fb) & (vals >= va) & (vals <= vb)
    return np.flatnonzero(inside)


def handles_in_box(
    fc: Any, f0: float, f1: float, v0: float, v1: float, only_shown: bool = True
) -> list[tuple[int, str]]:
    """(key index, side) of handles inside the data box."""
    if not fc.keys:
        return []
    fa, fb = sorted((f0, f1))
    va, vb = sorted((v0, v1))
    h = np.asarray(fc.handles(), dtype=float)  # (n, 2, 2)
    inside = (h[..., 0] >= fa) & (h[..., 0] <= fb) & (h[..., 1] >= va) & (h[..., 1] <= vb)
    if only_shown:
        inside &= handle_shown(fc)
    ks, ss = np.nonzero(inside)
    return [(int(k), SIDES[s]) for k, s in zip(ks, ss, strict=True)]


def toggle(selected: set, items: Iterable) -> set:
    """Shift-click semantics: all already selected → deselect them, else add them."""
    items = set(items)
    if items and items <= selected:
        return selected - items
    return selected | items


# -- snapping --------------------------------------------------------------------------
def snap_frames(frames: np.ndarray, targets: np.ndarray | None = None, reach: float = 0.0):
    """Whole frames, or the frame of a nearby target key within ``reach`` frames.

    ``targets`` are the frames of the keys that are *not* being moved: a
    dragged key never snaps to itself or to its fellow dragged keys.
    """
    frames = np.asarray(frames, dtype=float)
    out = np.round(frames)
    if targets is None or reach <= 0 or len(targets) == 0:
        return out
    targets = np.sort(np.asarray(targets, dtype=float))
    i = np.clip(np.searchsorted(targets, frames), 1, len(targets)) if len(targets) > 1 else None
    if i is None:
        nearest = np.full_like(frames, targets[0])
    else:
        lo, hi = targets[i - 1], targets[np.minimum(i, len(targets) - 1)]
        nearest = np.where(np.abs(frames - lo) <= np.abs(frames - hi), lo, hi)
    dist = np.abs(frames - nearest)
    use = (dist <= reach) & (dist < np.abs(frames - out))
    return np.where(use, nearest, out)


# -- moving keys and handles -----------------------------------------------------------
def _pos(h: Any) -> tuple[float, float] | None:
    return None if h is None else (float(h[0]), float(h[1]))


@dataclass
class _MovedKey:
    key: Any
    frame: float
    value: float
    left: tuple[float, float] | None
    right: tuple[float, float] | None


@dataclass
class _TrackDrag:
    fc: Any
    original: list  # the key list as it was when the drag began
    moved: list[_MovedKey] = field(default_factory=list)
    ripple: list[_MovedKey] = field(default_factory=list)
    anchor: _MovedKey | None = None  # the last moved key: ripple keys follow it
    handles: list[_HandleStart] = field(default_factory=list)


@dataclass
class _HandleStart:
    """A key whose handles are dragged: what to restore and where the drag began."""

    key: Any
    sides: set[str]  # the handles being moved
    types: tuple[str, str]
    select_left: bool
    stored: tuple[Any, Any]  # handle_left/right as they were stored
    start: tuple[tuple[float, float], tuple[float, float]]  # after type conversion


class KeyDrag:
    """Moves keys and handles by an offset from where the drag began.

    Every :meth:`apply` starts again from the original positions (no drift,
    and keys merged by ``update()`` when passing over another key come back
    when the drag moves on). Dragging a handle alone converts its type as
    Blender does: auto/auto-clamped → aligned (both sides when both are
    automatic), vector → free.

    Parameters
    ----------
    curves : sequence of FCurve, indexed by track.
    keys, handles : the selection to move.
    ripple : also shift every later key of the same tracks by the frame
        offset of that track's last moved key.
    snap_targets : frames keys may snap to; default, every key of the
        involved tracks that is not moved.
    """

    def __init__(
        self,
        curves: Sequence[Any],
        keys: Iterable[KeyRef] = (),
        handles: Iterable[HandleRef] = (),
        ripple: bool = False,
        snap_targets: np.ndarray | None = None,
    ) -> None:
        self.curves = curves
        self.tracks: dict[int, _TrackDrag] = {}
        keys = {r for r in keys if _valid(curves, *r)}
        handles = {r for r in handles if _valid(curves, r[0], r[1]) and (r[0], r[1]) not in keys}
        self.refs = KeyRefs.capture(curves, sorted(keys), sorted(handles))
        by_track: dict[int, list[int]] = {}
        for t, k in keys:
            by_track.setdefault(t, []).append(k)
        for t, ks in by_track.items():
            td = self._track(t)
            for k in sorted(ks, key=lambda i: (curves[t].keys[i].frame, i)):
                td.moved.append(self._snapshot(curves[t].keys[k]))
            td.anchor = td.moved[-1]
            if ripple:
                last = td.anchor.frame
                moved_ids = {id(m.key) for m in td.moved}
                td.ripple = [
                    self._snapshot(key)
                    for key in td.original
                    if id(key) not in moved_ids and key.frame > last
                ]
        by_key: dict[tuple[int, int], set[str]] = {}
        for t, k, side in handles:
            by_key.setdefault((t, k), set()).add(side)
        computed: dict[int, np.ndarray] = {}
        for (t, k), sides in sorted(by_key.items()):
            if t not in computed:  # one recalculated set per track, not per handle
                computed[t] = np.asarray(curves[t].handles(), dtype=float)
            self._prepare_handles(self._track(t), k, sides, computed[t][k])
        self.snap_targets = (
            snap_targets if snap_targets is not None else self._default_targets()
        )
        self.last_offset = (0.0, 0.0)

    def _track(self, t: int) -> _TrackDrag:
        td = self.tracks.get(t)
        if td is None:
            fc = self.curves[t]
            td = self.tracks[t] = _TrackDrag(fc, list(fc.keys))
        return td

    @staticmethod
    def _snapshot(key: Any) -> _MovedKey:
        return _MovedKey(
            key, float(key.frame), float(key.value), _pos(key.handle_left), _pos(key.handle_right)
        )

    def _prepare_handles(
        self, td: _TrackDrag, k: int, sides: set[str], computed: np.ndarray
    ) -> None:
        """Fill in automatic handle positions and convert types; ``computed`` (2, 2)."""
        key = td.fc.keys[k]
        types = (key.handle_left_type, key.handle_right_type)
        select_left = bool(key.select_left_handle)
        stored = (_pos(key.handle_left), _pos(key.handle_right))
        # Automatic handles have no stored position: take the recalculated one.
        key.handle_left = (float(computed[0, 0]), float(computed[0, 1]))
        key.handle_right = (float(computed[1, 0]), float(computed[1, 1]))
        both_auto = (key.handle_left_type in AUTO_HANDLE_TYPES
                     and key.handle_right_type in AUTO_HANDLE_TYPES)
        for side in SIDES:
            attr = f"handle_{side}_type"
            kind = getattr(key, attr)
            if kind in AUTO_HANDLE_TYPES and (both_auto or side in sides):
                setattr(key, attr, "aligned")
            elif kind == "vector" and side in sides:
                setattr(key, attr, "free")
        # Blender's tie-break for aligned + aligned: the handle being moved wins.
        key.select_left_handle = "left" in sides and "right" not in sides
        td.handles.append(
            _HandleStart(
                key, set(sides), types, select_left, stored, (key.handle_left, key.handle_right)
            )
        )

    def _default_targets(self) -> np.ndarray:
        moved = set()
        for td in self.tracks.values():
            moved.update(id(m.key) for m in td.moved)
            moved.update(id(m.key) for m in td.ripple)
        frames = [k.frame for td in self.tracks.values() for k in td.original if id(k) not in moved]
        return np.asarray(frames, dtype=float)

    def apply(
        self,
        dframe: float,
        dvalue: float = 0.0,
        snap: bool = True,
        snap_reach: float = 0.0,
        value_scale: dict[int, float] | None = None,
    ) -> set[int]:
        """Place everything at original + offset; returns the tracks changed.

        ``value_scale`` converts a display-value offset into each track's
        own units (the normalized view). The caller runs ``update()`` (or
        ``state.touch``) on the returned tracks.
        """
        self.last_offset = (dframe, dvalue)
        for t, td in self.tracks.items():
            dv = dvalue / (value_scale.get(t, 1.0) if value_scale else 1.0)
            td.fc.keys[:] = td.original
            if td.moved:
                raw = np.array([m.frame for m in td.moved]) + dframe
                new = snap_frames(raw, self.snap_targets, snap_reach) if snap else raw
                for m, f in zip(td.moved, new.tolist(), strict=True):
                    _place(m, f - m.frame, dv)
                shift = float(new[-1]) - td.anchor.frame
                for m in td.ripple:
                    _place(m, shift, 0.0)
            for h in td.handles:
                # The side not dragged starts from its first position too, so an
                # aligned partner is re-rotated from there each time.
                for i, side in enumerate(SIDES):
                    hx, hy = h.start[i]
                    if side in h.sides:
                        hx, hy = hx + dframe, hy + dv
                    setattr(h.key, f"handle_{side}", (hx, hy))
        return set(self.tracks)

    def cancel(self) -> set[int]:
        """Put everything back as it was (types included); returns the tracks."""
        for td in self.tracks.values():
            td.fc.keys[:] = td.original
            for m in (*td.moved, *td.ripple):
                _place(m, 0.0, 0.0)
            for h in td.handles:
                h.key.handle_left_type, h.key.handle_right_type = h.types
                h.key.select_left_handle = h.select_left
                h.key.handle_left, h.key.handle_right = h.stored
        return set(self.tracks)

    def selection(self) -> tuple[set[KeyRef], set[HandleRef]]:
        """Indices of the dragged keys and handles after the last update."""
        return self.refs.resolve(self.curves)


def _place(m: _MovedKey, df: float, dv: float) -> None:
    key = m.key
    key.frame = m.frame + df
    key.value = m.value + dv
    key.handle_left = None if m.left is None else (m.left[0] + df, m.left[1] + dv)
    key.handle_right = None if m.right is None else (m.right[0] + df, m.right[1] + dv)


def move_keys(
    curves: Sequence[Any],
    keys: Iterable[KeyRef],
    dframe: float,
    dvalue: float = 0.0,
    ripple: bool = False,
) -> KeyRefs:
    """Move keys by an exact offset in one go (no snapping); returns their refs."""
    drag = KeyDrag(curves, keys, ripple=ripple)
    drag.apply(dframe, dvalue, snap=False)
    return drag.refs


# -- creating and deleting -------------------------------------------------------------
def new_key(frame: float, value: float) -> Any:
    """A key as the UI makes it: bezier, auto-clamped (Blender's defaults)."""
    from spline.fcurve import Key

    return Key(frame=float(frame), value=float(value))


def find_key(fc: Any, frame: float) -> int | None:
    """Index of the key within :data:`SAME_FRAME` of ``frame``, if any."""
    if not fc.keys:
        return None
    d = np.abs(key_frames(fc) - float(frame))
    i = int(np.argmin(d))
    return i if d[i] < SAME_FRAME else None


def insert_key(fc: Any, frame: float, value: float | None = None) -> Any:
    """Key the curve at ``frame`` (its current value unless given); returns the key.

    A key already there keeps its settings and gets the new value, as
    Blender's Insert Keyframe does.
    """
    if value is None:
        value = float(np.asarray(fc.evaluate(np.array([float(frame)])))[0])
    i = find_key(fc, frame)
    if i is not None:
        key = fc.keys[i]
        dv = float(value) - key.value
        key.value = float(value)
        _shift_handles(key, 0.0, dv)
        return key
    key = new_key(frame, value)
    if fc.keys:
        # Keep the neighbour's interpolation so a linear or stepped curve stays so.
        frames = key_frames(fc)
        j = int(np.searchsorted(frames, frame))
        neighbour = fc.keys[max(j - 1, 0)]
        key.interpolation = neighbour.interpolation
        key.easing = neighbour.easing
    fc.keys.append(key)
    return key


def _shift_handles(key: Any, df: float, dv: float) -> None:
    if key.handle_left is not None:
        key.handle_left = (key.handle_left[0] + df, key.handle_left[1] + dv)
    if key.handle_right is not None:
        key.handle_right = (key.handle_right[0] + df, key.handle_right[1] + dv)


def delete_keys(curves: Sequence[Any], keys: Iterable[KeyRef]) -> tuple[set[int], list[int]]:
    """Remove keys; returns (tracks changed, tracks left without keys).

    A track needs at least one key: the caller removes the emptied tracks
    (Blender deletes an F-curve whose last key is deleted).
    """
    by_track: dict[int, set[int]] = {}
    for t, k in keys:
        if _valid(curves, t, k):
            by_track.setdefault(t, set()).add(k)
    emptied = []
    for t, ks in by_track.items():
        fc = curves[t]
        fc.keys[:] = [key for i, key in enumerate(fc.keys) if i not in ks]
        if not fc.keys:
            emptied.append(t)
    return set(by_track), sorted(emptied)


def duplicate_keys(curves: Sequence[Any], keys: Iterable[KeyRef], dframe: float = 0.0) -> KeyRefs:
    """Copies of keys, placed ``dframe`` later, inserted right after their originals.

    No ``update()`` is run: with ``dframe == 0`` the copies sit on their
    originals and a drag that starts now (Shift+D) can still move them away
    before ``update()`` merges coincident keys. The returned refs are the
    copies; with ``KeyRefs.resolve`` before any update they give the indices
    in the unsorted list.
    """
    refs = KeyRefs()
    by_track: dict[int, set[int]] = {}
    for t, k in keys:
        if _valid(curves, t, k):
            by_track.setdefault(t, set()).add(k)
    for t, ks in sorted(by_track.items()):
        fc = curves[t]
        out = []
        for i, key in enumerate(fc.keys):
            out.append(key)
            if i in ks:
                dup = copy.deepcopy(key)
                dup.frame = key.frame + dframe
                _shift_handles(dup, dframe, 0.0)
                out.append(dup)
                refs.keys.append((t, dup))
        fc.keys[:] = out
    return refs


# -- key settings -------------------------------------------------------------------------
def _keys(curves: Sequence[Any], keys: Iterable[KeyRef]):
    for t, k in sorted(set(keys)):
        if _valid(curves, t, k):
            yield t, curves[t].keys[k]


def set_interpolation(curves: Sequence[Any], keys: Iterable[KeyRef], mode: str) -> set[int]:
    """Interpolation of the segments starting at the keys; returns the tracks changed."""
    _check(mode, INTERPOLATIONS, "interpolation")
    changed = set()
    for t, key in _keys(curves, keys):
        key.interpolation = mode
        changed.add(t)
    return changed


def set_easing(
    curves: Sequence[Any],
    keys: Iterable[KeyRef],
    easing: str | None = None,
    **params: float,
) -> set[int]:
    """Easing direction and/or parameters (``back``, ``amplitude``, ``period``)."""
    if easing is not None:
        _check(easing, EASINGS, "easing")
    for name in params:
        _check(name, EASING_PARAMETERS, "easing parameter")
    changed = set()
    for t, key in _keys(curves, keys):
        if easing is not None:
            key.easing = easing
        for name, value in params.items():
            setattr(key, name, float(value))
        changed.add(t)
    return changed


def set_handle_type(
    curves: Sequence[Any],
    keys: Iterable[KeyRef],
    handles: Iterable[HandleRef],
    kind: str,
) -> set[int]:
    """Handle type of both sides of the keys and of the single handles given.

    Free and aligned handles keep where they are drawn now (their stored
    position is filled in from the recalculated handles).
    """
    _check(kind, HANDLE_TYPES, "handle type")
    sides: dict[tuple[int, int], set[str]] = {}
    for t, k in keys:
        sides.setdefault((t, k), set()).update(SIDES)
    for t, k, side in handles:
        sides.setdefault((t, k), set()).add(side)
    changed = set()
    computed: dict[int, np.ndarray] = {}
    for (t, k), which in sorted(sides.items()):
        if not _valid(curves, t, k):
            continue
        fc = curves[t]
        if t not in computed:
            computed[t] = np.asarray(fc.handles(), dtype=float)
        key = fc.keys[k]
        for side in which:
            setattr(key, f"handle_{side}_type", kind)
            if kind in STORED_HANDLE_TYPES:
                h = computed[t][k, side_index(side)]
                setattr(key, f"handle_{side}", (float(h[0]), float(h[1])))
        changed.add(t)
    return changed


def set_extrapolation(curves: Sequence[Any], tracks: Iterable[int], mode: str) -> set[int]:
    _check(mode, EXTRAPOLATIONS, "extrapolation")
    changed = set()
    for t in tracks:
        if 0 <= t < len(curves):
            curves[t].extrapolation = mode
            changed.add(t)
    return changed


def set_cycles(
    curves: Sequence[Any], tracks: Iterable[int], before: str, after: str
) -> set[int]:
    """Cycle modes before/after the keys; ``none`` on both sides removes cycling."""
    _check(before, CYCLE_MODES, "cycle mode")
    _check(after, CYCLE_MODES, "cycle mode")
    value = None if before == after == "none" else {"before": before, "after": after}
    changed = set()
    for t in tracks:
        if 0 <= t < len(curves):
            curves[t].cycles = None if value is None else dict(value)
            changed.add(t)
    return changed


def _check(value: str, allowed: Sequence[str], what: str) -> None:
    if value not in allowed:
        raise ValueError(f"unknown {what} {value!r}; expected one of {', '.join(allowed)}")


# -- clipboard -----------------------------------------------------------------------------
def paste_keys(
    curves: Sequence[Any],
    targets: Sequence[str],
    clipboard: Sequence[Any],
    frame: float,
    destinations: Sequence[int] = (),
) -> KeyRefs:
    """Paste copied keys so the earliest lands on ``frame``; returns the new keys.

    ``clipboard`` items have ``.track``, ``.target`` and ``.key`` (a detached
    key). Where the keys go, as in Blender's Paste:

    * no ``destinations``: back into the channels they came from (by target);
    * one source channel: into every destination channel;
    * as many sources as destinations: pairwise, in track order;
    * otherwise: by target name among the destinations, else their own channel.

    A pasted key replaces a key already at its frame (Blender's "Mix").
    """
    if not clipboard:
        return KeyRefs()
    sources = list(dict.fromkeys(item.target for item in clipboard))
    dest = sorted(t for t in dict.fromkeys(destinations) if 0 <= t < len(curves))
    by_target = {name: i for i, name in enumerate(targets)}
    route: dict[str, list[int]] = {}
    if not dest:
        route = {s: [by_target[s]] for s in sources if s in by_target}
    elif len(sources) == 1:
        route = {sources[0]: dest}
    elif len(sources) == len(dest):
        route = {s: [d] for s, d in zip(sources, dest, strict=True)}
    else:
        dest_names = {targets[d]: d for d in dest}
        for s in sources:
            if s in dest_names:
                route[s] = [dest_names[s]]
            elif s in by_target:
                route[s] = [by_target[s]]
    offset = float(frame) - min(float(item.key.frame) for item in clipboard)
    refs = KeyRefs()
    for item in clipboard:
        for t in route.get(item.target, []):
            fc = curves[t]
            key = copy.deepcopy(item.key)
            key.frame = float(item.key.frame) + offset
            _shift_handles(key, offset, 0.0)
            existing = find_key(fc, key.frame)
            if existing is not None:
                fc.keys[existing] = key
            else:
                fc.keys.append(key)
            refs.keys.append((t, key))
    return refs


# -- bounds (frame all / frame selected) -------------------------------------------------
def bounds(
    curves: Sequence[Any],
    tracks: Iterable[int],
    keys: Iterable[KeyRef] | None = None,
    with_handles: bool = True,
) -> tuple[float, float, float, float] | None:
    """(frame_lo, frame_hi, value_lo, value_hi) of the keys (default: all of them)."""
    fr: list[np.ndarray] = []
    vals: list[np.ndarray] = []
    wanted: dict[int, list[int]] | None = None
    if keys is not None:
        wanted = {}
        for t, k in keys:
            wanted.setdefault(t, []).append(k)
    for t in tracks:
        if not 0 <= t < len(curves) or not curves[t].keys:
            continue
        fc = curves[t]
        if wanted is not None:
            idx = [k for k in wanted.get(t, []) if 0 <= k < len(fc.keys)]
            if not idx:
                continue
        else:
            idx = slice(None)
        fr.append(key_frames(fc)[idx])
        vals.append(key_values(fc)[idx])
        if with_handles:
            h = np.asarray(fc.handles(), dtype=float)[idx]
            shown = handle_shown(fc)[idx]
            fr.append(h[..., 0][shown])
            vals.append(h[..., 1][shown])
    if not fr:
        return None
    f = np.concatenate(fr)
    v = np.concatenate(vals)
    f, v = f[np.isfinite(f)], v[np.isfinite(v)]
    if not len(f) or not len(v):
        return None
    return float(f.min()), float(f.max()), float(v.min()), float(v.max())


# -- channel selection (shared by the channel lists of both panels) -----------------------
def selected_channels(state: EditorState) -> set[str]:
    """Targets of the channels picked in a channel list (Shift+click adds).

    Kept on the selection object so the Graph Editor and the Dope Sheet agree
    on where pasted and inserted keys go.
    """
    return state.selection.channels
