"""Draw a document at a frame into any moderngl framebuffer.

::

    renderer = Renderer(ctx, doc, base_dir=Path("shots"))
    renderer.render(12, framebuffer, (1280, 720), overlays={"paths", "ticks"})
    renderer.lines.draw([points], color=(1, 0.6, 0.1, 1), width=3)   # editor extras
    renderer.markers.draw(points, shape="diamond", size=9, selected=True)

Order of a frame: background, grid, onion skins, objects (``z`` then list order),
then overlays (paths, ticks, handles, bones). Everything is anti-aliased
analytically in its shader (outline edges of meshes, distance to lines and marker
shapes), which on a software rasterizer is several times cheaper than
multisampling; ``samples > 1`` adds multisampling of the scene on top. Colours are
blended as premultiplied alpha everywhere.

Per frame the scene evaluator computes transforms and skin matrices and the
renderer only writes uniforms: geometry, paths and ticks are uploaded once, and
into a texture target the background and grid are copied from a picture drawn
once per view. After
editing the document call :meth:`Renderer.invalidate` (geometry changed) or
:meth:`Renderer.invalidate_animation` (only tracks or paths changed).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Iterable
from pathlib import Path

import moderngl

from app.render import OVERLAY_NAMES, onion
from app.render.camera import Camera
from app.render.grid import GridPass
from app.render.lines import LineDrawer
from app.render.markers import MarkerDrawer
from app.render.overlay_layer import OverlayLayer
from app.render.overlays import CURRENT_COLOR, Overlays
from app.render.scene_layer import SceneLayer
from app.scene import SceneEvaluator
from app.vocabulary import parse_target

# How far a ghost is tinted toward its before / after colour (Document.onion).
ONION_TINT = 0.65
#: While a drag holds the spacing ticks, they are redrawn at most this often (seconds).
TICKS_HOLD_SECONDS = 0.1
#: ... and no sooner than this many times what the last redraw took.
TICKS_HOLD_COST_FACTOR = 10.0
CURRENT_DOT_SIZE = 9.0  # the ticks' current-position dot, as app/render/overlays.py draws it


class Renderer:
    """GPU drawing of one document.

    Parameters
    ----------
    ctx : moderngl.Context
    doc : app.document.Document
    base_dir : path, optional
        Folder of the document file, where textures are looked up before ``assets/``.
    samples : int
        Extra multisampling of the scene (1, the default, relies on the shaders' own
        anti-aliasing alone).
    scene : app.scene.SceneEvaluator, optional
        An evaluator of ``doc`` that its owner rebuilds after every edit (the
        editor's). Shared, it is not rebuilt a second time by
        :meth:`invalidate_animation`; by default the renderer makes its own.
    """

    def __init__(self, ctx: moderngl.Context, doc, base_dir: str | Path | None = None,
                 samples: int = 1, scene: SceneEvaluator | None = None):
        self.ctx = ctx
        self.doc = doc
        self.base_dir = Path(base_dir) if base_dir is not None else None
        self.samples = max(1, min(int(samples), ctx.max_samples))
        self._owns_scene = scene is None
        self.scene = SceneEvaluator(doc) if scene is None else scene
        self.lines = LineDrawer(ctx)
        self.markers = MarkerDrawer(ctx)
        self.camera: Camera | None = None
        self._grid: GridPass | None = None
        self._layer: SceneLayer | None = None
        self._overlays = Overlays(ctx, doc, self.scene, self.lines, self.markers)
        self._msaa: tuple[tuple[int, int], moderngl.Framebuffer] | None = None
        self._backdrop: tuple | None = None  # (size/format, view drawn, framebuffer)
        self._onion_names: set[str] | None = None
        self._onion_keys: dict | None = None  # keyframes mode: key frames -> objects
        self._textures: dict = {}  # decoded images by file, kept across invalidate()
        self._revision = getattr(doc, "revision", None)
        #: Keep the spacing ticks in a layer redrawn only when they change (the editor's
        #: viewport); off, every frame draws them (renders stay exact).
        self.cache_ticks = False
        #: While set (a drag in progress), the ticks layer is redrawn at most every
        #: TICKS_HOLD_SECONDS for the same view, not on every mouse move.
        self.hold_ticks = False
        self._ticks_layer: OverlayLayer | None = None
        self._ticks_view: tuple | None = None
        self._ticks_serial = -1
        self._ticks_drawn_at = 0.0
        self._ticks_cost = 0.0
        self._animation_serial = 0

    # -- document changes ----------------------------------------------------

    def invalidate(self) -> None:
        """The document changed (objects, geometry): rebuild everything on the next frame.

        A document with a ``revision`` attribute is watched: a new value invalidates
        automatically at the next :meth:`render`.
        """
        if self._layer is not None:
            self._layer.release()
            self._layer = None
        self.invalidate_animation()

    def invalidate_animation(self) -> None:
        """Only tracks, keys or paths changed: re-read the animation, keep the geometry."""
        if self._owns_scene:
            self.scene.rebuild()
        self._overlays.invalidate()
        self._onion_names = None
        self._onion_keys = None
        self._animation_serial += 1  # the cached overlay layer is out of date

    # -- drawing -------------------------------------------------------------

    def render(
        self,
        frame: float,
        framebuffer: moderngl.Framebuffer,
        size: tuple[int, int],
        overlays: Iterable[str] = (),
        camera: Camera | None = None,
        pose=None,
    ) -> None:
        """Draw the document at ``frame`` into ``framebuffer`` (viewport ``(0, 0, *size)``).

        The image fills the lower-left ``size`` pixels of the framebuffer (all of it for
        a framebuffer of that size, the usual case: an offscreen texture or a render).

        ``overlays`` is any of ``app.render.OVERLAY_NAMES``; ``camera``
        defaults to the document's camera at ``size``; ``pose`` is the scene at
        ``frame`` when the caller has it already (the editor's cached pose), else it
        is evaluated here.
        """
        overlays = set(overlays)
        unknown = overlays - set(OVERLAY_NAMES)
        if unknown:
            raise ValueError(f"unknown overlay(s) {', '.join(sorted(unknown))}; "
                             f"choose from {', '.join(OVERLAY_NAMES)}")
        revision = getattr(self.doc, "revision", None)
        if revision != self._revision:
            self._revision = revision
            self.invalidate()
        size = (int(size[0]), int(size[1]))
        camera = camera or Camera.from_document(self.doc, size)
        self.camera = camera
        self.lines.camera = camera
        self.markers.camera = camera
        if pose is None:
            pose = self.scene.evaluate(frame)

        target = self._scene_target(framebuffer, size)
        target.use()
        target.viewport = (0, 0, *size)
        background = tuple(float(c) for c in self.doc.background)
        if "grid" in overlays and self._backdrop_fits(target, size):
            self._draw_backdrop(target, size, camera, background)
        else:
            target.clear(*background[:3], 1.0)
            if "grid" in overlays:
                self._grid_pass().draw(camera)
        if "onion" in overlays:
            self._draw_onion(frame, camera)
        self._scene_layer().draw(pose, camera)
        if target is not framebuffer:
            self.ctx.copy_framebuffer(framebuffer, target)
        framebuffer.use()
        framebuffer.viewport = (0, 0, *size)
        if overlays - {"grid", "onion"}:
            self._draw_overlays(overlays, pose, camera, framebuffer, size)

    def _draw_overlays(self, overlays: set[str], pose, camera: Camera,
                       framebuffer: moderngl.Framebuffer, size) -> None:
        """The overlays; with :attr:`cache_ticks`, the spacing ticks (thousands of
        segments that change with edits, not with the frame) come from a layer redrawn
        only when the document or the view changes, or not at all while
        :attr:`hold_ticks`."""
        if not (self.cache_ticks and "ticks" in overlays):
            self._overlays.draw(overlays, pose, camera)
            return
        if "paths" in overlays:
            self._overlays.draw({"paths"}, pose, camera)
        if self._ticks_layer is None:
            self._ticks_layer = OverlayLayer(self.ctx)
        view = (camera.view_matrix().tobytes(), tuple(size))
        # While a drag holds the ticks they still follow it, a few times a second:
        # spacing is what the animator watches while dragging a key.
        # Each refresh waits at least ten times what the last one cost, so a scene
        # whose ticks are dear does not spend its drag redrawing them.
        now = time.perf_counter()
        wait = max(TICKS_HOLD_SECONDS, TICKS_HOLD_COST_FACTOR * self._ticks_cost)
        held = (self.hold_ticks and self._ticks_view == view
                and now - self._ticks_drawn_at < wait)
        serial = self._ticks_serial if held else self._animation_serial
        if serial != self._ticks_serial:
            self._ticks_drawn_at = now

        def draw_ticks() -> None:
            # Drawn at a pose that places nothing, so the ticks' "current position"
            # dots (which follow the frame) stay out of the layer and are drawn on it.
            started = time.perf_counter()
            self._overlays.draw({"ticks"}, dataclasses.replace(pose, world={}), camera)
            self._ticks_cost = time.perf_counter() - started

        self._ticks_layer.draw_over(framebuffer, size, (serial, view), draw_ticks)
        self._ticks_view, self._ticks_serial = view, serial
        # The charted objects are those of the last chart build (this serial's); Overlays
        # has no public accessor for them yet (requested from its owner).
        current = [pose.world[n][:2, 2] for n in self._overlays._charts if n in pose.world]
        if current:
            self.markers.draw(current, "circle", CURRENT_DOT_SIZE, CURRENT_COLOR, camera=camera)
        rest = overlays - {"paths", "ticks"}
        if rest:
            self._overlays.draw(rest, pose, camera)

    def _scene_target(self, framebuffer: moderngl.Framebuffer, size) -> moderngl.Framebuffer:
        attachments = framebuffer.color_attachments
        already = attachments and getattr(attachments[0], "samples", 0) > 1
        if self.samples <= 1 or already:
            return framebuffer
        if self._msaa is None or self._msaa[0] != size:
            if self._msaa is not None:
                self._release_msaa()
            color = self.ctx.renderbuffer(size, 4, samples=self.samples)
            self._msaa = (size, self.ctx.framebuffer(color_attachments=[color]))
        return self._msaa[1]

    @staticmethod
    def _backdrop_fits(target: moderngl.Framebuffer, size) -> bool:
        """Can the cached backdrop be copied over ``target`` (same size, one plain texture)?"""
        attachments = target.color_attachments
        return (len(attachments) == 1 and isinstance(attachments[0], moderngl.Texture)
                and attachments[0].samples == 0 and tuple(target.size) == tuple(size))

    def _draw_backdrop(self, target: moderngl.Framebuffer, size, camera: Camera,
                       background) -> None:
        """Background and grid: drawn once per view into a texture, then only copied.

        The grid is a full-screen shader pass, among the dearest things of a frame on
        a software rasterizer, yet it changes only with the view. The copy holds the
        very pixels the pass would write (same size and format, no filtering).
        """
        texture = target.color_attachments[0]
        form = (tuple(size), texture.components, texture.dtype)
        if self._backdrop is None or self._backdrop[0] != form:
            self._release_backdrop()
            color = self.ctx.texture(size, texture.components, dtype=texture.dtype)
            self._backdrop = (form, None, self.ctx.framebuffer(color_attachments=[color]))
        view = (camera.ndc_to_world().tobytes(), float(camera.pixels_per_unit),
                tuple(background[:3]))
        form, drawn_view, fbo = self._backdrop
        if drawn_view != view:
            fbo.use()
            fbo.viewport = (0, 0, *size)
            fbo.clear(*background[:3], 1.0)
            self._grid_pass().draw(camera)
            self._backdrop = (form, view, fbo)
            target.use()
        self.ctx.copy_framebuffer(target, fbo)

    def _release_backdrop(self) -> None:
        if self._backdrop is not None:
            fbo = self._backdrop[2]
            for attachment in fbo.color_attachments:
                attachment.release()
            fbo.release()
            self._backdrop = None

    def _scene_layer(self) -> SceneLayer:
        if self._layer is None:
            self._layer = SceneLayer(self.ctx, self.doc, self.base_dir, self._textures)
        return self._layer

    def _grid_pass(self) -> GridPass:
        if self._grid is None:
            self._grid = GridPass(self.ctx)
        return self._grid

    def _draw_onion(self, frame: float, camera: Camera) -> None:
        """Ghosts of the moving objects as Document.onion says (see app/render/onion.py);
        in "keyframes" mode each object's ghosts stand at its own neighbouring keys."""
        names = self._onion_objects()
        if not names:
            return
        settings = self.doc.onion
        start, end = float(self.doc.frame_start), float(self.doc.frame_end)
        if settings.mode == "keyframes":
            groups = self._onion_key_groups()
        else:
            groups = {(): names}
        # (ghost, objects) pairs, farthest first so nearer ghosts end up on top.
        drawn = [(g, only) for keys, only in groups.items()
                 for g in onion.ghosts(settings, frame, start, end, keys)]
        if not drawn:
            return
        drawn.sort(key=lambda pair: -pair[0].order)
        layer = self._scene_layer()
        poses = self.scene.evaluate_poses([g.frame for g, _ in drawn])
        for pose, (g, only) in zip(poses, drawn, strict=True):
            layer.draw(pose, camera, (*g.color, ONION_TINT), g.alpha, only=only)

    def _onion_key_groups(self) -> dict[tuple[float, ...], set[str]]:
        """The ghosted objects grouped by the frames of the keys that move them (their own,
        their parents', their armatures'): where "keyframes" mode puts their ghosts."""
        if self._onion_keys is None:
            by_name = {o.name: o for o in self.doc.objects}
            frames_of: dict[str, set[float]] = {}
            for t in self.doc.tracks:
                frames_of.setdefault(parse_target(t.target)[0], set()).update(
                    k.frame for k in t.fcurve.keys)
            groups: dict[tuple[float, ...], set[str]] = {}
            for name in self._onion_objects():
                movers, at = set(), name
                while at is not None and at not in movers and at in by_name:
                    movers.add(at)
                    obj = by_name[at]
                    if obj.skin:
                        movers.add(obj.skin.armature)
                    at = obj.parent
                keys = tuple(sorted(set().union(*(frames_of.get(m, set()) for m in movers))))
                groups.setdefault(keys, set()).add(name)
            self._onion_keys = groups
        return self._onion_keys

    def _onion_objects(self) -> set[str]:
        """Objects that move (own or parent's animation, or a posed armature's skin)."""
        if self._onion_names is None:
            targets = (parse_target(t.target) for t in self.doc.tracks)
            animated_armatures = {obj for obj, bone, _ in targets if bone is not None}
            names = set()
            for obj in self.doc.objects:
                name = obj.name
                armature = obj.skin.armature if obj.skin else None
                if self.scene.is_moving(name) or (
                    armature and (armature in animated_armatures or self.scene.is_moving(armature))
                ):
                    names.add(name)
            self._onion_names = names
        return self._onion_names

    def _release_msaa(self) -> None:
        if self._msaa is not None:
            fbo = self._msaa[1]
            for attachment in fbo.color_attachments:
                attachment.release()
            fbo.release()
            self._msaa = None

    def release(self) -> None:
        """Free every GPU resource this renderer made."""
        if self._layer is not None:
            self._layer.release()
        for texture in self._textures.values():
            texture.release()
        self._textures.clear()
        self._overlays.release()
        self.lines.release()
        self.markers.release()
        if self._grid is not None:
            self._grid.release()
        self._release_msaa()
        self._release_backdrop()
        if self._ticks_layer is not None:
            self._ticks_layer.release()
            self._ticks_layer = None
