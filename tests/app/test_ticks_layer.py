"""The editor's cached spacing-ticks layer (Renderer.cache_ticks): the picture equals the
uncached one at every frame (to the rounding of one 8-bit layer), it is redrawn only when
the document or the view changes; hold_ticks spaces those redraws out during a drag."""

import numpy as np
import pytest
from test_render_caching import OVERLAYS, SIZE, _doc, _edit_key, _pixels, _texture_target

from app.gl.context import make_current
from app.render import Camera, Renderer

# One 8-bit layer laid over the frame rounds each channel once more than drawing the
# ticks straight onto it: a level or two, never more.
ROUNDING = 2


@pytest.fixture(autouse=True)
def _gl_current(gl_ctx):
    make_current(gl_ctx)


def _render(renderer, target, frame, camera=None) -> np.ndarray:
    renderer.render(frame, target, SIZE, OVERLAYS, camera=camera)
    return _pixels(target).astype(int)


def test_cached_ticks_look_like_drawn_ticks_at_every_frame(gl_ctx):
    doc = _doc()
    plain, cached = Renderer(gl_ctx, doc), Renderer(gl_ctx, doc)
    cached.cache_ticks = True
    a, b = _texture_target(gl_ctx), _texture_target(gl_ctx)
    for frame in (1, 4, 7.5, 12):
        want, got = _render(plain, a, frame), _render(cached, b, frame)
        assert np.abs(want - got).max() <= ROUNDING
        assert (want != _render(plain, a, 1)).any() or frame == 1  # the frames differ
    assert cached._ticks_layer.redraws == 1  # drawn once for the four frames
    # a new view redraws it
    camera = Camera(center=(1.0, 0.5), height=8.0, size=SIZE)
    assert np.abs(_render(plain, a, 4, camera) - _render(cached, b, 4, camera)).max() \
        <= ROUNDING
    assert cached._ticks_layer.redraws == 2
    plain.release()
    cached.release()


def test_an_edit_redraws_the_layer_unless_held(gl_ctx, monkeypatch):
    import app.render.renderer as renderer_module

    monkeypatch.setattr(renderer_module, "TICKS_HOLD_SECONDS", 1e9)  # no refresh in the test
    doc = _doc()
    renderer = Renderer(gl_ctx, doc)
    renderer.cache_ticks = True
    target = _texture_target(gl_ctx)
    _render(renderer, target, 4)
    _edit_key(doc, "a/location.x", 1, 1.5)
    renderer.invalidate_animation()
    renderer.hold_ticks = True  # a drag in progress: the old ticks stay
    held = _render(renderer, target, 4)
    assert renderer._ticks_layer.redraws == 1
    renderer.hold_ticks = False  # the drag ended: they catch up
    after = _render(renderer, target, 4)
    assert renderer._ticks_layer.redraws == 2
    fresh = Renderer(gl_ctx, doc)
    exact = _render(fresh, _texture_target(gl_ctx), 4)
    assert np.abs(after - exact).max() <= ROUNDING
    assert (np.abs(after - held) > ROUNDING).any()  # the held picture was the old one
    renderer.release()
    fresh.release()


def test_a_held_layer_still_follows_the_drag_a_few_times_a_second(gl_ctx, monkeypatch):
    import app.render.renderer as renderer_module

    monkeypatch.setattr(renderer_module, "TICKS_HOLD_SECONDS", 0.0)  # every frame is "late"
    monkeypatch.setattr(renderer_module, "TICKS_HOLD_COST_FACTOR", 0.0)
    doc = _doc()
    renderer = Renderer(gl_ctx, doc)
    renderer.cache_ticks = True
    target = _texture_target(gl_ctx)
    _render(renderer, target, 4)
    renderer.hold_ticks = True
    _edit_key(doc, "a/location.x", 1, 1.5)
    renderer.invalidate_animation()
    during = _render(renderer, target, 4)
    assert renderer._ticks_layer.redraws == 2
    fresh = Renderer(gl_ctx, doc)
    assert np.abs(during - _render(fresh, _texture_target(gl_ctx), 4)).max() <= ROUNDING
    renderer.release()
    fresh.release()
