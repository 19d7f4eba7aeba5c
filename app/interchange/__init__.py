"""Interchange: glTF 2.0 export and import, baked keyframe JSON (see docs/interchange.md).

Modules: :mod:`.gltf_io` (containers, accessors), :mod:`.resample` (error-bounded
key reduction), :mod:`.gltf_export` (scene → nodes and channels; the file) with
:mod:`.gltf_channels` (exact conversion), :mod:`.gltf_resample` (resampling
plans), :mod:`.gltf_tolerance` (world distance → channel tolerances),
:mod:`.gltf_angles` (quaternions, continuous angles, the auto-stretch split),
:mod:`.gltf_meshes`, :mod:`.gltf_writer` (samplers) and :mod:`.gltf_measure`
(``--verbose``); :mod:`.gltf_import`, :mod:`.baked`.
"""

from __future__ import annotations

from typing import Any

#: Default resampling tolerance, as a fraction of each channel's value range (Lottie,
#: Spine, glTF import; glTF export holds a world distance, see gltf_tolerance).
DEFAULT_TOLERANCE = 1e-4


def as_document(doc: Any):
    """A :class:`app.document.Document` from a document or its parsed JSON dict."""
    from app.document import Document

    if isinstance(doc, Document):
        return doc
    if isinstance(doc, dict):
        return Document.from_dict(doc)
    raise TypeError(f"expected a Document or a document dict, got {type(doc).__name__}")


def frame_range(doc, frames: tuple[float, float] | None) -> tuple[float, float]:
    """The frame range to export: ``frames`` if given, else the document's own."""
    if frames is None:
        return float(doc.frame_start), float(doc.frame_end)
    start, end = (float(f) for f in frames)
    if end < start:
        raise ValueError(f"frame range {start:g}-{end:g} ends before it starts")
    return start, end
