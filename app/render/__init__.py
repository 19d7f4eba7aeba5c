"""GPU rendering of documents: ``Renderer(ctx, doc).render(frame, framebuffer, size, overlays)``.

See :mod:`app.render.renderer` for the frame order and :mod:`app.render.lines` /
:mod:`app.render.markers` for the drawers the editor reuses. Importing this
package is light (names only); ``Renderer``, ``Camera`` and ``RenderError`` load
moderngl on first use.
"""

# Overlays a render can ask for: the vocabulary's (defined there once, with the
# editor's toggles); importing it keeps this package light (standard library only).
from app.vocabulary import OVERLAY_NAMES

_LAZY = {
    "Camera": "app.render.camera",
    "Renderer": "app.render.renderer",
    "RenderError": "app.render.scene_layer",
}

__all__ = ["OVERLAY_NAMES", *_LAZY]


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'app.render' has no attribute {name!r}")
