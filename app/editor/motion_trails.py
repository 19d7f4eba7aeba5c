"""Editable motion trails (Maya's editable motion trail) for keyed objects in the Viewport.

For every selected object with ``location.x`` / ``location.y`` keys (and no follow-path),
the Viewport draws the trajectory of its pivot over the scene's frame range, a dot at
each frame that has a location key and, at dots where both axes are keyed with bezier
segments, the two handles as points in space (x handle value, y handle value).

Dragging a dot moves the location keys at that frame (a missing axis gets a key there);
dragging a handle moves the bezier handles of x and y together (automatic handles
become aligned, vector ones free, as in the Graph Editor). The mouse moves in world
space; the keys live in the parent's space, so the motion is mapped back through the
parent's world matrix at that frame. Each drag is one undo step; Esc or a right click
cancels it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from imgui_bundle import imgui

from app.editor import key_edit as ke
from app.editor import panel_common as pc
from app.editor.state import EditorState
from app.vocabulary import parse_target

PICK_PX = 7.0
MAX_SAMPLES = 2000  # trajectory samples per object (frames, or fewer for long shots)
DRAG_REFRESH_S = 0.1  # while another panel drags keys, trails follow this often
TRAIL = (0.55, 0.8, 1.0, 0.75)
DOT = (1.0, 1.0, 1.0, 1.0)
DOT_CURRENT = (1.0, 0.72, 0.25, 1.0)
HANDLE = (0.95, 0.55, 0.85, 1.0)
AXES = ("location.x", "location.y")


@dataclass
class Trail:
    """One object's trail: its trajectory and, per frame with a location key, the pivot
    and the handles in world space (arrays, so a 1,000-key track costs no Python loop)."""

    name: str
    tracks: dict[str, int]  # axis -> track index
    points: np.ndarray  # (n, 2) world trajectory
    frames: np.ndarray  # (m,) frames with a location key
    world: np.ndarray  # (m, 2) the pivot at those frames, world
    # side -> (m,) bool (both axes keyed there, bezier) and (m, 2) world handle points
    handles: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)


@dataclass
class TrailCache:
    key: tuple | None = None
    trails: list[Trail] = field(default_factory=list)
    computed_at: float = -1e9  # state.clock() when the trails were last computed


_cache = pc.PerEditor(TrailCache)


def location_tracks(state: EditorState, name: str) -> dict[str, int]:
    """axis -> track index of an object's location keys."""
    out = {}
    for i, track in enumerate(state.doc.tracks):
        obj, bone, prop = parse_target(track.target)
        if obj == name and bone is None and prop in AXES:
            out[prop] = i
    return out


def _parent_matrices(state: EditorState, obj, frames: np.ndarray) -> np.ndarray:
    """(n, 3, 3) world matrices of the object's parent at ``frames`` (identity: none)."""
    if obj.parent is None:
        return np.broadcast_to(np.eye(3), (len(frames), 3, 3))
    poses = state.scene.evaluate_poses(frames)
    return np.array([np.asarray(p.world[obj.parent], float) for p in poses])


def _locations(state: EditorState, tracks: dict[str, int], obj, frames) -> np.ndarray:
    """(n, 2) location in the parent's space at ``frames`` (static value where unkeyed)."""
    out = np.empty((len(frames), 2))
    for col, axis in enumerate(AXES):
        if axis in tracks:
            fc = state.fcurve(tracks[axis])
            out[:, col] = np.asarray(fc.evaluate(np.asarray(frames, float)), float)
        else:  # not keyed: its static value, the same at every frame
            out[:, col] = state.pose.values.get(f"{obj.name}/{axis}", 0.0)
    return out


def _to_world(parents: np.ndarray, local: np.ndarray) -> np.ndarray:
    """Points (n, 2) in the parents' spaces (n, 3, 3) -> world (n, 2)."""
    return np.einsum("nij,nj->ni", parents[:, :2, :2], local) + parents[:, :2, 2]


def _key_indices(frames_of_keys: np.ndarray, at: np.ndarray) -> np.ndarray:
    """For each frame of ``at``, the index of the key there (within SAME_FRAME), else -1."""
    if not len(frames_of_keys):
        return np.full(len(at), -1)
    i = np.clip(np.searchsorted(frames_of_keys, at), 0, len(frames_of_keys) - 1)
    lo = np.clip(i - 1, 0, len(frames_of_keys) - 1)
    nearest = np.where(np.abs(frames_of_keys[lo] - at) < np.abs(frames_of_keys[i] - at), lo, i)
    return np.where(np.abs(frames_of_keys[nearest] - at) < ke.SAME_FRAME, nearest, -1)


def trails(state: EditorState) -> list[Trail]:
    """The trails of the selected keyed objects (cached per document revision)."""
    cache = _cache(state)
    key = (id(state.doc), state.revision, tuple(sorted(state.selection.objects)))
    if cache.key == key:
        return cache.trails
    now = state.clock()
    if (cache.key is not None and cache.key[0] == key[0] and cache.key[2] == key[2]
            and state.dragging and not isinstance(state.tool, TrailDrag)
            and now - cache.computed_at < DRAG_REFRESH_S):
        # Another panel drags keys (a new revision every frame): follow it ten times a
        # second, not every frame (a long track's trail costs a few milliseconds).
        return cache.trails
    cache.key, cache.trails, cache.computed_at = key, [], now
    doc = state.doc
    for name in sorted(state.selection.objects):
        try:
            obj = doc.object(name)
        except KeyError:
            continue
        tracks = location_tracks(state, name)
        if tracks and obj.follow_path is None:
            cache.trails.append(_trail(state, obj, tracks))
    return cache.trails


def _trail(state: EditorState, obj, tracks: dict[str, int]) -> Trail:
    doc = state.doc
    start, end = float(doc.frame_start), float(doc.frame_end)
    n = int(min(max(end - start, 1.0) + 1, MAX_SAMPLES))
    frames = np.linspace(start, end, n)
    per_axis = {a: pc.key_arrays(state, t)[0] for a, t in tracks.items()}
    key_frames = np.unique(np.concatenate(list(per_axis.values())))
    everywhere = np.concatenate([frames, key_frames])
    parents = _parent_matrices(state, obj, everywhere)
    world = _to_world(parents, _locations(state, tracks, obj, everywhere))
    index = {a: _key_indices(f, key_frames) for a, f in per_axis.items()}
    handles = _handle_points(state, tracks, index, parents[n:]) if len(index) == 2 else {}
    return Trail(obj.name, tracks, world[:n], key_frames, world[n:], handles)


def _handle_points(state: EditorState, tracks, index, parents: np.ndarray) -> dict:
    """side -> (shown per key frame, world points (m, 2)): the handles of key frames where
    both axes have a key, as points in space (x handle value, y handle value)."""
    ix, iy = index["location.x"], index["location.y"]
    fx, fy = (state.fcurve(tracks[a]) for a in AXES)
    hx, hy = np.asarray(fx.handles(), float), np.asarray(fy.handles(), float)
    shown_x, shown_y = ke.handle_shown(fx), ke.handle_shown(fy)
    both = (ix >= 0) & (iy >= 0)
    jx, jy = np.where(both, ix, 0), np.where(both, iy, 0)
    out = {}
    for s, side in enumerate(ke.SIDES):
        ok = both & shown_x[jx, s] & shown_y[jy, s] if len(hx) and len(hy) else both
        local = np.stack([hx[jx, s, 1], hy[jy, s, 1]], axis=1) if len(hx) and len(hy) \
            else np.zeros((len(ix), 2))
        out[side] = (ok, _to_world(parents, local))
    return out


# -- drawing ------------------------------------------------------------------------
def shown(state: EditorState) -> bool:
    """Trails show with the Viewport's Paths overlay."""
    return bool(state.overlays.get("paths", True))


def draw(state: EditorState, lines, markers, camera, scale: float = 1.0) -> None:
    """The trails into the scene image, under the selection outline (GL): trajectory,
    handle lines, then the handles and key dots (the current frame's in orange)."""
    if not shown(state):
        return
    polylines, handle_lines, handles, dots, current = [], [], [], [], []
    for trail in trails(state):
        if len(trail.points) > 1:
            polylines.append(trail.points)
        for ok, pts in trail.handles.values():
            handle_lines.extend(np.stack([trail.world[ok], pts[ok]], axis=1))
            handles.append(pts[ok])
        now = np.abs(trail.frames - state.frame) < ke.SAME_FRAME
        dots.append(trail.world[~now])
        current.append(trail.world[now])
    if polylines:
        lines.draw(polylines, TRAIL, 1.5 * scale, camera=camera)
    if handle_lines:
        lines.draw(handle_lines, HANDLE, 1.0 * scale, camera=camera)
    for parts, color, size in ((handles, HANDLE, 6.0), (dots, DOT, 8.0),
                               (current, DOT_CURRENT, 8.0)):
        points = np.concatenate(parts) if parts else np.zeros((0, 2))
        if len(points):
            markers.draw(points, "circle", size * scale, color, camera=camera)


def pick(state: EditorState, viewport, mouse: tuple[float, float]):
    """(object, frame, handle side or None) of the dot or handle nearest the mouse (screen)
    within PICK_PX, handles first when they coincide; None if none."""
    if not shown(state):
        return None
    best, best_d = None, PICK_PX
    m = np.asarray(mouse, float)
    for trail in trails(state):
        candidates = [(side, ok, pts) for side, (ok, pts) in trail.handles.items()]
        candidates.append((None, np.ones(len(trail.frames), bool), trail.world))
        for side, ok, pts in candidates:
            if not ok.any():
                continue
            screen = np.asarray(viewport.world_to_screen(pts[ok]), float).reshape(-1, 2)
            d = np.hypot(*(screen - m).T)
            j = int(np.argmin(d))
            if d[j] < best_d:
                best, best_d = (trail.name, float(trail.frames[ok][j]), side), float(d[j])
    return best


# -- dragging -----------------------------------------------------------------------
class TrailDrag:
    """A Viewport tool: drag a trail's dot (location keys) or handle (x and y handles)."""

    name = "Motion trail"

    def __init__(self, state: EditorState, name: str, frame: float, side: str | None,
                 world: np.ndarray) -> None:
        self.start = np.asarray(world, float)
        obj = state.doc.object(name)
        tracks = location_tracks(state, name)
        pose = state.scene.evaluate_poses([frame])[0]
        parent = np.eye(3) if obj.parent is None else np.asarray(pose.world[obj.parent], float)
        self.inverse = np.linalg.inv(parent[:2, :2])  # world offset -> parent-space offset
        state.begin_drag("Move trail handle" if side else "Move trail key")
        curves = pc.curves_of(state)
        self.drags: dict[int, ke.KeyDrag] = {}
        for axis in AXES:
            t = tracks.get(axis)
            if t is None:
                continue
            fc = curves[t]
            k = ke.find_key(fc, frame)
            if k is None:
                if side is not None:
                    continue
                # The other axis is keyed here: key this one too, at its current value.
                ke.insert_key(fc, frame)
                fc.update()
                k = ke.find_key(fc, frame)
            refs = {"keys": {(t, k)}} if side is None else {"handles": {(t, k, side)}}
            self.drags[AXES.index(axis)] = ke.KeyDrag(curves, **refs)
        state.touch([tracks[a] for a in AXES if a in tracks])

    def hint(self, state: EditorState) -> str:
        return "Drag: move the keys (handles) of this frame; Esc: cancel"

    def update(self, f) -> bool:
        state = f.state
        if not state.dragging:  # undone (Ctrl+Z) or another document: nothing to move
            return True
        if f.key(imgui.Key.escape) or imgui.is_mouse_clicked(imgui.MouseButton_.right):
            state.cancel_drag()
            return True
        delta = self.inverse @ (np.asarray(f.world, float) - self.start)
        changed = set()
        for axis, drag in self.drags.items():
            changed |= drag.apply(0.0, float(delta[axis]), snap=False)
        state.touch(sorted(changed))
        if not imgui.is_mouse_down(imgui.MouseButton_.left):
            state.end_drag()
            return True
        return False

    def draw(self, f, dl) -> None:
        pass


def press(state: EditorState, viewport, frame) -> bool:
    """A left press in the Viewport: on a trail's dot or handle, start dragging it (True)."""
    mouse = imgui.get_mouse_pos()
    hit = pick(state, viewport, (mouse.x, mouse.y))
    if hit is None:
        return False
    name, key_frame, side = hit
    state.tool = TrailDrag(state, name, key_frame, side, frame.world)
    return True
