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

from collections.abc import Iterable
from pathlib import Path

import moderngl

from app.render import OVERLAY_NAMES
from app.render.camera import Camera
from app.render.grid import GridPass
from app.render.lines import LineDrawer
from app.render.markers import MarkerDrawer
from app.render.model import field
from app.render.overlays import Overlays
from app.render.scene_layer import SceneLayer
from app.scene import SceneEvaluator
from app.validation import DEFAULT_BACKGROUND

ONION_BEFORE = (0.95, 0.35, 0.35)   # past frames lean red, future frames green
ONION_AFTER = (0.35, 0.85, 0.45)
ONION_TINT = 0.65
ONION_ALPHA = 0.4


class Renderer:
    """GPU drawing of one document.

    Parameters
    ----------
    ctx : moderngl.Context
    doc : app.document.Document (or a document dict)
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
        self.onion_frames = 3
        self.onion_step = 2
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
        self._textures: dict = {}  # decoded images by file, kept across invalidate()
        self._revision = getattr(doc, "revision", None)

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
        background = tuple(float(c) for c in field(self.doc, "background", DEFAULT_BACKGROUND))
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
            self._overlays.draw(overlays, pose, camera)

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
        names = self._onion_objects()
        if not names:
            return
        start = float(field(self.doc, "frame_start", frame))
        end = float(field(self.doc, "frame_end", frame))
        layer = self._scene_layer()
        # Farthest first, so nearer ghosts sit on top.
        ghosts = []
        for k in range(self.onion_frames, 0, -1):
            alpha = ONION_ALPHA * (1.0 - (k - 1) / self.onion_frames)
            for sign, tint in ((-1, ONION_BEFORE), (1, ONION_AFTER)):
                ghost = frame + sign * k * self.onion_step
                if start <= ghost <= end:
                    ghosts.append((ghost, tint, alpha))
        poses = self.scene.evaluate_poses([g[0] for g in ghosts]) if ghosts else []
        for pose, (_, tint, alpha) in zip(poses, ghosts, strict=True):
            layer.draw(pose, camera, (*tint, ONION_TINT), alpha, only=names)

    def _onion_objects(self) -> set[str]:
        """Objects that move (own or parent's animation, or a posed armature's skin)."""
        if self._onion_names is None:
            animated_armatures = {
                str(field(t, "target")).split("/")[0]
                for t in field(self.doc, "tracks", []) or []
                if str(field(t, "target")).count("/") == 2
            }
            names = set()
            for obj in field(self.doc, "objects", []) or []:
                name = str(field(obj, "name"))
                skin = field(obj, "skin", None)
                armature = str(field(skin, "armature")) if skin else None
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
