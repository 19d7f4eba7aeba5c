"""Overlays drawn over the scene: motion paths, handles, spacing ticks, bones, and the
editor's selection highlight.

Paths, handles and spacing ticks depend only on the document, so they are built
once into GPU batches (:class:`~app.render.lines.LineBatch`,
:class:`~app.render.markers.MarkerBatch`) and only redrawn per frame. Bones and
the current-position dots follow the pose: a handful of points per frame, drawn
through the shared immediate drawers.

Ticks are an animator's spacing chart: one short mark across each animated
object's trajectory per frame (longer and warmer on the frames where that object
has keys), so closely packed ticks read as slow and wide gaps as fast.

The selection highlight (:func:`draw_selection`) is Blender's: a thick line along
the outline of each selected shape (:func:`app.render.geometry.outline_loops` for meshes) in the
selection colour, the active one lighter, over a dark halo that keeps it readable
on a shape of about the same colour.
"""

from __future__ import annotations

import math

import numpy as np

from app.render.camera import Camera
from app.render.lines import LineBatch, LineDrawer
from app.render.markers import SELECTED_COLOR, MarkerBatch, MarkerDrawer
from app.vocabulary import MOTION_PROPERTIES, parse_target

PATH_COLOR = (0.45, 0.72, 1.0, 0.9)
PATH_WIDTH = 2.0
POLYGON_COLOR = (0.7, 0.75, 0.85, 0.35)
HANDLE_LINE_COLOR = (0.85, 0.88, 0.95, 0.8)
KNOT_COLOR = (0.96, 0.96, 0.98, 1.0)
HANDLE_COLOR = (0.45, 0.72, 1.0, 1.0)
TRAIL_COLOR = (1.0, 0.8, 0.4, 0.3)
TICK_COLOR = (1.0, 0.84, 0.5, 0.9)
KEY_TICK_COLOR = (1.0, 0.5, 0.28, 1.0)
CURRENT_COLOR = (1.0, 0.62, 0.15, 1.0)
BONE_COLOR = (0.86, 0.89, 0.97, 0.95)
BONE_HALO_COLOR = (0.05, 0.05, 0.08, 0.55)
JOINT_COLOR = (0.86, 0.89, 0.97, 1.0)
# The theme's selection colour (selected keys and points use it too); the active
# object is lighter, as in Blender.
SELECTION_COLOR = SELECTED_COLOR
ACTIVE_SELECTION_COLOR = (1.0, 0.8, 0.38, 1.0)
SELECTION_HALO_COLOR = (0.03, 0.03, 0.05, 0.75)
SELECTION_WIDTH = 3.0      # pixels
SELECTION_HALO_WIDTH = 7.0

FLATTEN_PIXELS = 0.2       # flattening tolerance, in pixels of the document camera at 720 p
TICK_HALF = 0.011          # tick half-length, in document-camera heights
KEY_TICK_HALF = 0.02
TRAIL_SAMPLES_PER_FRAME = 4


def path2d(path):
    """The engine's ``Path2D`` of a document path (dataclass or dict)."""
    if hasattr(path, "to_path2d"):
        return path.to_path2d()
    from spline.path import Path2D

    return Path2D.from_dict(path)


def path_handles(segments: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Knots, handle points and handle lines of a piecewise cubic Bézier.

    Parameters
    ----------
    segments : (n, 4, 2) array of Bézier control points

    Returns
    -------
    knots : (n + 1, 2) on-curve points
    handles : (2n, 2) off-curve points
    handle_lines : (2n, 2, 2) knot → handle segments
    """
    seg = np.asarray(segments, dtype=np.float64).reshape(-1, 4, 2)
    knots = np.vstack([seg[:, 0], seg[-1:, 3]])
    handles = seg[:, 1:3].reshape(-1, 2)
    lines = np.concatenate([seg[:, [0, 1]], seg[:, [3, 2]]], axis=0)
    return knots, handles, lines


def control_polygon(curve, segments: np.ndarray) -> np.ndarray:
    """The polygon an animator edits: Bézier control points, or the knots of the other kinds.

    Returns
    -------
    (m, 2) polyline (closed paths repeat their first point).
    """
    if getattr(curve, "kind", "bezier") == "bezier":
        return np.vstack([segments[:, :3].reshape(-1, 2), segments[-1:, 3]])
    return np.vstack([segments[:, 0], segments[-1:, 3]])


def tick_marks(positions: np.ndarray, half_length: float) -> np.ndarray:
    """Short marks across a trajectory, one per sample.

    Parameters
    ----------
    positions : (F, 2) positions at consecutive frames
    half_length : float, world units

    Returns
    -------
    (F, 2, 2) segments centred on each position, perpendicular to the motion (a
    stationary sample borrows the direction of its nearest moving neighbour).
    """
    p = np.asarray(positions, dtype=np.float64)
    if len(p) < 2:
        return np.zeros((0, 2, 2))
    velocity = np.gradient(p, axis=0)
    speed = np.hypot(velocity[:, 0], velocity[:, 1])
    moving = speed > 1e-9
    if not moving.any():
        return np.zeros((0, 2, 2))
    nearest = _nearest_true(moving)
    direction = velocity[nearest] / speed[nearest][:, None]
    normal = np.stack([-direction[:, 1], direction[:, 0]], axis=1) * half_length
    return np.stack([p - normal, p + normal], axis=1)


def _nearest_true(flags: np.ndarray) -> np.ndarray:
    """For every index, the nearest index where ``flags`` is True (ties: the earlier one)."""
    idx = np.arange(len(flags))
    last = np.maximum.accumulate(np.where(flags, idx, -1))  # nearest True at or before
    following = np.where(flags, idx, len(flags))
    next_ = np.minimum.accumulate(following[::-1])[::-1]  # nearest True at or after
    before_ok = last >= 0
    after_ok = next_ < len(flags)
    use_after = after_ok & (~before_ok | (next_ - idx < idx - last))
    return np.where(use_after, next_, last)


def draw_selection(lines: LineDrawer, selected, active=(), camera: Camera | None = None,
                   scale: float = 1.0) -> None:
    """The selection highlight: ``selected`` and ``active`` polylines (world space) drawn
    thick in the selection colour, the active ones lighter, over one dark halo.

    ``scale`` is framebuffer pixels per UI pixel (the widths follow the UI).
    """
    selected, active = list(selected), list(active)
    if not selected and not active:
        return
    # One halo under everything: where two highlighted shapes cross, both stay whole.
    lines.draw(selected + active, SELECTION_HALO_COLOR, SELECTION_HALO_WIDTH * scale,
               camera=camera)
    if selected:
        lines.draw(selected, SELECTION_COLOR, SELECTION_WIDTH * scale, camera=camera)
    if active:
        lines.draw(active, ACTIVE_SELECTION_COLOR, SELECTION_WIDTH * scale, camera=camera)


def _stack(arrays: list) -> np.ndarray:
    return np.vstack(arrays) if arrays else np.zeros((0, 2))


def _key_frames(doc, name: str) -> set[float]:
    frames: set[float] = set()
    for track in doc.tracks:
        obj_name, bone_name, prop = parse_target(track.target)
        if obj_name != name or bone_name is not None or prop not in MOTION_PROPERTIES:
            continue
        frames.update(float(k.frame) for k in track.fcurve.keys)
    return frames


class _Chart:
    """The spacing chart of one object: its trail, ticks and key ticks on the GPU.

    ``inputs`` are the arrays the geometry was made from; a rebuild whose inputs
    are equal keeps the batches untouched (no tick math, no upload).
    """

    def __init__(self, ctx) -> None:
        self.inputs: tuple | None = None
        self.positions = np.zeros((0, 2))
        self.batches = (LineBatch(ctx), LineBatch(ctx), LineBatch(ctx))
        self.builds = 0

    def same_inputs(self, inputs: tuple) -> bool:
        return self.inputs is not None and len(inputs) == len(self.inputs) and all(
            np.array_equal(a, b) for a, b in zip(inputs, self.inputs, strict=True))

    def build(self, inputs: tuple) -> None:
        positions, samples, keyed, height = inputs
        trail, ticks, key_ticks = self.batches
        trail.update([samples], TRAIL_COLOR)
        ticks.update(tick_marks(positions, TICK_HALF * height)[~keyed], TICK_COLOR)
        key_ticks.update(tick_marks(positions, KEY_TICK_HALF * height)[keyed], KEY_TICK_COLOR)
        self.inputs = inputs
        self.positions = positions
        self.builds += 1

    def release(self) -> None:
        for batch in self.batches:
            batch.release()


class Overlays:
    """Builds the static overlay batches on demand; draws any subset of overlays.

    After :meth:`invalidate` every overlay is re-derived from the document when
    next drawn, but only what actually changed is rebuilt and uploaded: paths and
    handles compare the document's paths with those they were built from, and the
    spacing chart of each object compares its trajectory and keyed frames (so an
    edit of one track rebuilds only the charts of the objects it moves). Rebuilt
    batches write into their existing GPU buffers whenever the data fits.
    """

    def __init__(self, ctx, doc, scene, lines: LineDrawer, markers: MarkerDrawer):
        self.ctx = ctx
        self.doc = doc
        self.scene = scene
        self.lines = lines
        self.markers = markers
        self._batches: dict[str, list] = {}
        self._sources: dict[str, object] = {}
        self._stale: set[str] = set()
        self._charts: dict[str, _Chart] = {}
        self._charts_stale = True
        self._doc_camera = Camera.from_document(doc, (1280, 720))

    def invalidate(self) -> None:
        """The document changed: re-derive each overlay when next drawn, reusing its buffers."""
        self._stale = set(self._batches)
        self._charts_stale = True
        self._doc_camera = Camera.from_document(self.doc, (1280, 720))

    # -- static batches ------------------------------------------------------

    def _batch(self, name: str, build, source=None) -> list:
        """The GPU batches of overlay ``name``; ``build()`` gives one spec per batch:
        ``("lines", polylines, colors)`` or ``("markers", positions, style_dict)``.

        ``source`` is what the overlay is made from: when it equals the source of
        the batches already built, they are kept as they are.
        """
        if name in self._batches and name not in self._stale:
            return self._batches[name]
        if name in self._batches and source is not None and self._sources.get(name) == source:
            self._stale.discard(name)
            return self._batches[name]
        specs = build()
        batches = self._batches.get(name)
        if batches is None:
            batches = [LineBatch(self.ctx) if kind == "lines" else MarkerBatch(self.ctx)
                       for kind, *_ in specs]
            self._batches[name] = batches
        for batch, (kind, data, style) in zip(batches, specs, strict=True):
            if kind == "lines":
                batch.update(data, style)
            else:
                batch.update(data, **style)
        self._sources[name] = source
        self._stale.discard(name)
        return batches

    def _paths_source(self) -> tuple:
        """What paths and handles are made from: each path's definition, the flattening."""
        return (FLATTEN_PIXELS / self._doc_camera.pixels_per_unit,
                tuple(repr(p.to_dict() if hasattr(p, "to_dict") else p)
                      for p in self._doc_paths()))

    def _paths(self):
        def build():
            tolerance = FLATTEN_PIXELS / self._doc_camera.pixels_per_unit
            curves = [np.asarray(path2d(p).flatten(tolerance)) for p in self._doc_paths()]
            return [("lines", curves, PATH_COLOR)]

        return self._batch("paths", build, self._paths_source())

    def _handles(self):
        def build():
            polygons, handle_lines, knots, handles = [], [], [], []
            for p in self._doc_paths():
                curve = path2d(p)
                seg = np.asarray(curve.segments, dtype=np.float64)
                if len(seg) == 0:
                    continue
                polygons.append(control_polygon(curve, seg))
                k, h, lines = path_handles(seg)
                knots.append(k)
                handles.append(h)
                handle_lines.extend(lines)
            return [
                ("lines", polygons, POLYGON_COLOR),
                ("lines", handle_lines, HANDLE_LINE_COLOR),
                ("markers", _stack(handles), {"shape": "circle", "size": 7.0,
                                              "color": HANDLE_COLOR}),
                ("markers", _stack(knots), {"shape": "square", "size": 9.0,
                                            "color": KNOT_COLOR}),
            ]

        return self._batch("handles", build, self._paths_source())

    def _ticks(self) -> list[_Chart]:
        """The spacing chart of every charted object, in scene order (rebuilt as needed)."""
        if not self._charts_stale:
            return list(self._charts.values())
        self._charts_stale = False
        start = math.ceil(float(self.doc.frame_start))
        end = math.floor(float(self.doc.frame_end))
        moving = [n for n in self.scene.object_order if self.scene.is_moving(n)]
        charts: dict[str, _Chart] = {}
        if moving and end > start:
            frames = np.arange(start, end + 1, dtype=np.float64)
            fine = np.linspace(start, end, (end - start) * TRAIL_SAMPLES_PER_FRAME + 1)
            # One evaluation for both sample sets: per frame (ticks) and finer (trail).
            both = self.scene.evaluate_many(np.concatenate([frames, fine]))
            per_frame = {n: p[:len(frames)] for n, p in both.items()}
            height = self._doc_camera.height
            for name in self._charted(moving, per_frame):
                keyed = np.isin(frames, sorted(_key_frames(self.doc, name)))
                inputs = (per_frame[name], both[name][len(frames):], keyed, height)
                chart = self._charts.pop(name, None) or _Chart(self.ctx)
                if not chart.same_inputs(inputs):
                    chart.build(inputs)
                charts[name] = chart
        for chart in self._charts.values():  # objects no longer charted
            chart.release()
        self._charts = charts
        return list(charts.values())

    def _charted(self, moving: list[str], per_frame: dict[str, np.ndarray]) -> list[str]:
        """Objects whose spacing is charted: they travel, and no ancestor of theirs does.

        An object turning or squashing in place has no spacing; a child riding a
        travelling parent (a ball on its rig, a highlight on the ball) would only
        repeat the parent's chart.
        """
        parents = {o.name: o.parent for o in self.doc.objects}
        travels = {n for n in moving if np.ptp(per_frame[n], axis=0).max() > 1e-9}
        charted = []
        for name in moving:
            if name not in travels:
                continue
            parent = parents.get(name)
            while parent and parent not in travels:
                parent = parents.get(parent)
            if not parent:
                charted.append(name)
        return charted

    def _doc_paths(self):
        return list(self.doc.paths)

    # -- drawing -------------------------------------------------------------

    def draw(self, names, pose, camera: Camera) -> None:
        """Draw the overlays in ``names`` (any of ``app.render.OVERLAY_NAMES``) at ``pose``."""
        view, size = camera.view_matrix(), camera.size
        if "paths" in names:
            self._paths()[0].draw(view, size, PATH_WIDTH)
        if "ticks" in names:
            charts = self._ticks()
            # Kind by kind over all objects: the stacking of one batch per kind.
            for kind, width in enumerate((1.5, 1.5, 2.5)):
                for chart in charts:
                    chart.batches[kind].draw(view, size, width)
            current = [pose.world[n][:2, 2] for n in self._charts if n in pose.world]
            if current:
                self.markers.draw(current, "circle", 9.0, CURRENT_COLOR, camera=camera)
        if "handles" in names:
            polygon, handle_lines, handles, knots = self._handles()
            polygon.draw(view, size, 1.0)
            handle_lines.draw(view, size, 1.25)
            handles.draw(view, size)
            knots.draw(view, size)
        if "bones" in names and pose.bones:
            self._draw_bones(pose, camera)

    def _draw_bones(self, pose, camera: Camera) -> None:
        heads = np.array([b.head for b in pose.bones.values()], dtype=np.float64)
        tails = np.array([b.tail for b in pose.bones.values()], dtype=np.float64)
        axis = tails - heads
        across = np.stack([-axis[:, 1], axis[:, 0]], axis=1)
        # Blender-style octahedral outline: widest a fifth of the way along.
        side_a = heads + 0.2 * axis + 0.1 * across
        side_b = heads + 0.2 * axis - 0.1 * across
        outlines = np.stack([heads, side_a, tails, side_b, heads], axis=1)
        # A dark halo under the light outline keeps bones readable over light shapes.
        self.lines.draw(list(outlines), BONE_HALO_COLOR, 4.5, camera=camera)
        self.lines.draw(list(outlines), BONE_COLOR, 2.0, camera=camera)
        self.markers.draw(heads, "circle", 8.0, JOINT_COLOR, camera=camera)
        self.markers.draw(tails, "circle", 5.0, JOINT_COLOR, camera=camera)

    def release(self) -> None:
        for batches in self._batches.values():
            for batch in batches:
                batch.release()
        self._batches.clear()
        for chart in self._charts.values():
            chart.release()
        self._charts.clear()
