"""What the renderer keeps between frames: spacing charts per object, the backdrop, packing.

Every cache is checked against the uncached result: pixels of a freshly built
renderer (or of the uncached drawing path), compared exactly.
"""

import numpy as np
import pytest

from app.document import Document
from app.gl.context import make_current
from app.render import Camera, Renderer
from app.render.gpu import RESTART_INDEX
from app.render.lines import pack_polylines

OVERLAYS = ("grid", "paths", "ticks", "handles", "bones")
SIZE = (240, 136)


@pytest.fixture(autouse=True)
def _gl_current(gl_ctx):
    make_current(gl_ctx)


def _doc() -> Document:
    """Two independently moving objects, and a child carried round by a turning parent
    (the parent turns in place: it has no spacing of its own, the child has)."""
    def keys(*pairs):
        return [{"frame": f, "value": v} for f, v in pairs]

    return Document.from_dict({
        "format": "inbetween", "version": 1, "frame_start": 1, "frame_end": 12,
        "background": [0.05, 0.05, 0.08], "camera": {"center": [0, 0], "height": 10},
        "objects": [
            {"name": "a", "kind": "circle", "radius": 0.4},
            {"name": "b", "kind": "rectangle", "width": 0.6, "height": 0.6},
            {"name": "pivot", "kind": "empty"},
            {"name": "moon", "kind": "circle", "radius": 0.3, "parent": "pivot",
             "location.x": 2.0},
        ],
        "tracks": [
            {"target": "a/location.x", "keys": keys((1, -4.0), (12, 4.0))},
            {"target": "b/location.y", "keys": keys((1, -3.0), (6, 3.0), (12, -3.0))},
            {"target": "pivot/rotation", "keys": keys((1, 0.0), (12, 180.0))},
        ],
    })


def _texture_target(ctx, size=SIZE):
    texture = ctx.texture(size, 4)
    return ctx.framebuffer(color_attachments=[texture])


def _pixels(framebuffer) -> np.ndarray:
    return np.frombuffer(framebuffer.read(components=4), np.uint8).copy()


def _fresh_pixels(ctx, doc, frame, overlays=OVERLAYS, camera=None) -> np.ndarray:
    target = _texture_target(ctx)
    renderer = Renderer(ctx, doc)
    try:
        renderer.render(frame, target, SIZE, overlays, camera=camera)
        return _pixels(target)
    finally:
        renderer.release()
        target.color_attachments[0].release()
        target.release()


def _edit_key(doc, target, index, value):
    track = doc.track_for(target)
    track.fcurve.keys[index].value = value
    track.fcurve.update()


def _builds(renderer) -> dict[str, int]:
    return {name: chart.builds for name, chart in renderer._overlays._charts.items()}


def test_editing_one_track_rebuilds_only_the_charts_it_moves(gl_ctx):
    doc = _doc()
    target = _texture_target(gl_ctx)
    renderer = Renderer(gl_ctx, doc)
    renderer.render(4, target, SIZE, OVERLAYS)
    assert set(_builds(renderer)) == {"a", "b", "moon"}
    before = _builds(renderer)

    _edit_key(doc, "a/location.x", 1, 1.5)
    renderer.invalidate_animation()
    renderer.render(4, target, SIZE, OVERLAYS)
    after = _builds(renderer)
    assert after["a"] == before["a"] + 1
    assert after["b"] == before["b"] and after["moon"] == before["moon"]
    assert np.array_equal(_pixels(target), _fresh_pixels(gl_ctx, doc, 4))

    # The moon has no track of its own: turning its parent moves it, so it is rebuilt.
    _edit_key(doc, "pivot/rotation", 1, 90.0)
    renderer.invalidate_animation()
    renderer.render(7, target, SIZE, OVERLAYS)
    latest = _builds(renderer)
    assert latest["moon"] == after["moon"] + 1
    assert latest["a"] == after["a"] and latest["b"] == after["b"]
    assert np.array_equal(_pixels(target), _fresh_pixels(gl_ctx, doc, 7))
    renderer.release()


def test_an_object_that_stops_moving_loses_its_chart(gl_ctx):
    doc = _doc()
    target = _texture_target(gl_ctx)
    renderer = Renderer(gl_ctx, doc)
    renderer.render(3, target, SIZE, OVERLAYS)
    _edit_key(doc, "b/location.y", 1, -3.0)   # all three keys at -3: b stands still
    _edit_key(doc, "b/location.y", 2, -3.0)
    renderer.invalidate_animation()
    renderer.render(3, target, SIZE, OVERLAYS)
    assert set(_builds(renderer)) == {"a", "moon"}
    assert np.array_equal(_pixels(target), _fresh_pixels(gl_ctx, doc, 3))
    renderer.release()


def test_rebuilt_overlays_write_into_their_buffers(gl_ctx, monkeypatch):
    doc = _doc()
    target = _texture_target(gl_ctx)
    renderer = Renderer(gl_ctx, doc)
    renderer.render(2, target, SIZE, OVERLAYS)
    created = []
    original = gl_ctx.buffer
    monkeypatch.setattr(gl_ctx, "buffer", lambda *a, **k: created.append(a) or original(*a, **k))
    for value in (2.0, -1.0, 3.5):   # same key count: every chart fits its buffers
        _edit_key(doc, "a/location.x", 1, value)
        _edit_key(doc, "pivot/rotation", 1, value * 40)
        renderer.invalidate_animation()
        renderer.render(5, target, SIZE, OVERLAYS)
    monkeypatch.undo()
    assert created == []
    assert np.array_equal(_pixels(target), _fresh_pixels(gl_ctx, doc, 5))
    renderer.release()


def test_unchanged_paths_keep_their_batches_and_edited_ones_show(gl_ctx):
    doc = Document.from_dict({
        "format": "inbetween", "version": 1, "frame_start": 1, "frame_end": 10,
        "camera": {"center": [0, 0], "height": 10},
        "objects": [{"name": "dot", "kind": "circle", "radius": 0.3,
                     "follow_path": {"path": "arc"}}],
        "paths": [{"name": "arc", "kind": "catmull_rom",
                   "points": [[-4, -2], [0, 3], [4, -2]]}],
        "tracks": [{"target": "dot/path_offset",
                    "keys": [{"frame": 1, "value": 0.0}, {"frame": 10, "value": 1.0}]}],
    })
    target = _texture_target(gl_ctx)
    renderer = Renderer(gl_ctx, doc)
    renderer.render(3, target, SIZE, OVERLAYS)
    overlays = renderer._overlays
    sources = dict(overlays._sources)
    renderer.invalidate_animation()
    renderer.render(3, target, SIZE, OVERLAYS)
    assert overlays._sources == sources          # nothing to rebuild: same paths
    doc.paths[0].points[1] = [0.5, 4.0]
    renderer.invalidate_animation()
    renderer.render(3, target, SIZE, OVERLAYS)
    assert overlays._sources["paths"] != sources["paths"]
    assert np.array_equal(_pixels(target), _fresh_pixels(gl_ctx, doc, 3))
    renderer.release()


@pytest.mark.parametrize("camera", [None, Camera((1.5, -0.5), 4.0, SIZE)])
def test_backdrop_copy_gives_the_pixels_of_the_grid_pass(gl_ctx, camera):
    """A texture target gets the cached backdrop; a renderbuffer target the direct pass."""
    doc = _doc()
    renderer = Renderer(gl_ctx, doc)
    direct = gl_ctx.simple_framebuffer(SIZE)      # a renderbuffer: drawn directly
    cached = _texture_target(gl_ctx)
    for frame in (1, 6):
        renderer.render(frame, direct, SIZE, OVERLAYS, camera=camera)
        renderer.render(frame, cached, SIZE, OVERLAYS, camera=camera)
        assert renderer._backdrop is not None
        assert np.array_equal(_pixels(direct), _pixels(cached))
    # A new view redraws the backdrop.
    moved = Camera((-2.0, 1.0), 7.0, SIZE)
    renderer.render(6, direct, SIZE, OVERLAYS, camera=moved)
    renderer.render(6, cached, SIZE, OVERLAYS, camera=moved)
    assert np.array_equal(_pixels(direct), _pixels(cached))
    renderer.release()


def test_shared_scene_is_not_rebuilt_by_the_renderer(gl_ctx):
    from app.scene import SceneEvaluator

    doc = _doc()
    scene = SceneEvaluator(doc)
    rebuilt = []
    original = scene.rebuild
    scene.rebuild = lambda: rebuilt.append(1) or original()
    renderer = Renderer(gl_ctx, doc, scene=scene)
    target = _texture_target(gl_ctx)
    renderer.render(2, target, SIZE, OVERLAYS)
    _edit_key(doc, "a/location.x", 1, 0.5)
    scene.rebuild()                      # the owner rebuilds once...
    renderer.invalidate_animation()      # ...and the renderer does not again
    assert rebuilt == [1]
    renderer.render(2, target, SIZE, OVERLAYS)
    assert np.array_equal(_pixels(target), _fresh_pixels(gl_ctx, doc, 2))
    renderer.release()


def _reference_pack(polylines, colors):
    """Strip by strip, straight from the documented layout."""
    colors = np.broadcast_to(np.asarray(colors, np.float32), (len(polylines), 4))
    vertices, indices, offset = [], [], 0
    for line, color in zip(polylines, colors, strict=True):
        pts = [tuple(p) for p in np.asarray(line, np.float32).reshape(-1, 2)]
        if not pts:
            continue
        if len(pts) == 1:
            pts = pts * 2
        n = len(pts)
        closed = n > 3 and pts[0] == pts[-1]
        own = list(range(offset, offset + n))
        if indices:
            indices.append(RESTART_INDEX)
        indices += [own[-2] if closed else own[0], *own, own[1] if closed else own[-1]]
        vertices += [(*p, *color) for p in pts]
        offset += n
    return np.array(vertices, np.float32).reshape(-1, 6), np.array(indices, np.uint32)


def test_packing_matches_the_strip_by_strip_layout():
    rng = np.random.default_rng(7)
    for _ in range(60):
        lines = []
        for _ in range(rng.integers(0, 6)):
            pts = rng.normal(size=(rng.integers(0, 7), 2)).round(1)
            if len(pts) > 3 and rng.random() < 0.5:
                pts[-1] = pts[0]
            lines.append(pts)
        colors = rng.random((len(lines), 4)) if rng.random() < 0.5 else rng.random(4)
        got = pack_polylines(lines, colors)
        want = _reference_pack(lines, colors)
        assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])
    ticks = rng.normal(size=(9, 2, 2))
    as_array = pack_polylines(ticks, (1, 0.5, 0, 1))
    as_list = _reference_pack(list(ticks), (1, 0.5, 0, 1))
    assert np.array_equal(as_array[0], as_list[0]) and np.array_equal(as_array[1], as_list[1])


def test_msaa_target_still_draws_the_grid(gl_ctx):
    """Multisampled scenes cannot take a single-sample copy: the pass is drawn there."""
    doc = _doc()
    renderer = Renderer(gl_ctx, doc, samples=4)
    target = _texture_target(gl_ctx)
    renderer.render(1, target, SIZE, ("grid",))
    plain = Renderer(gl_ctx, doc, samples=4)
    color = gl_ctx.renderbuffer(SIZE, 4)
    other = gl_ctx.framebuffer(color_attachments=[color])
    plain.render(1, other, SIZE, ("grid",))
    assert renderer._backdrop is None
    assert np.array_equal(_pixels(target), _pixels(other))
    renderer.release()
    plain.release()
