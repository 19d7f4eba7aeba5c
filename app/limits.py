"""Documented limits: what one file or one command may cost.

Every file Inbetween reads may come from a stranger. These bounds keep a small
hostile file (or a careless argument) from costing gigabytes or minutes; each
one is listed with its reason in ``docs/limits.md``. Exceeding one is a
:class:`LimitError`, reported as one line naming the file, the JSON path (or the
argument) and the limit.
"""

from __future__ import annotations

import math

__all__ = [
    "LimitError",
    "MAX_BONES",
    "MAX_DOCUMENT_BYTES",
    "MAX_FRAMES_PER_COMMAND",
    "MAX_GLTF_BYTES",
    "MAX_GLTF_ELEMENTS",
    "MAX_GLTF_ELEMENTS_PER_BYTE",
    "MAX_IMPORTED_ITEMS",
    "MAX_FRAME_FILE_BYTES",
    "MAX_POLYGON_POINTS",
    "MAX_IMAGE_SIDE",
    "MAX_INT_DIGITS",
    "MAX_JSON_DEPTH",
    "MAX_MAGNITUDE",
    "MAX_TEXTURE_BYTES",
    "MAX_PHYSICS_SUBSTEPS",
    "MAX_SOUND_BYTES",
    "MAX_SOUND_SECONDS",
    "MAX_TEXTURE_PIXELS",
    "frame_count",
]

#: Largest document file read (bytes). A 1M-key track is about 60 MB.
MAX_DOCUMENT_BYTES = 256 * 1024 * 1024

#: Deepest nesting of JSON arrays / objects in any file we parse. Documents
#: need 6 levels, glTF about 8; Python's parser would hit its recursion limit
#: near 1,000 and every recursive pass after it costs stack.
MAX_JSON_DEPTH = 64

#: Longest integer literal in a JSON file (digits). Python refuses more than
#: 4,300 when converting; any real frame, index or count has fewer than 20.
MAX_INT_DIGITS = 64

#: Largest magnitude of any number in a document (frames, values, handles,
#: coordinates, sizes) and of frame numbers on the command line. The engine
#: computes in float32 like Blender (largest value 3.4e38); keeping inputs at
#: or below 1e9 keeps cubic products far from overflow.
MAX_MAGNITUDE = 1e9

#: Most frames (or sample times) one command evaluates, renders or writes.
MAX_FRAMES_PER_COMMAND = 1_000_000

#: Largest texture accepted, in pixels (width × height) and per side. Pillow
#: decodes lazily, so the size is checked from the header before decoding:
#: a 10 KB PNG can otherwise claim 4 GB of pixels.
MAX_TEXTURE_PIXELS = 8192 * 8192
MAX_IMAGE_SIDE = 16384

#: Largest texture file read (bytes).
MAX_TEXTURE_BYTES = 256 * 1024 * 1024

#: Largest sound file the editor reads (bytes): about 6 minutes of 16-bit stereo WAV at
#: 48 kHz; a compressed file of this size can hold hours, hence the duration limit too.
MAX_SOUND_BYTES = 64 * 1024 * 1024
#: Longest sound decoded (seconds): decoded to mono float32 it costs 4 bytes a sample, so
#: 20 minutes at 48 kHz is about 230 MB at most.
MAX_SOUND_SECONDS = 20 * 60

#: The most substeps a physics simulation runs from ``frame_start`` (about 55 minutes
#: of animation at 60 substeps a second): a frame further away is refused rather than
#: simulated for hours.
MAX_PHYSICS_SUBSTEPS = 200_000

#: Most points in one polygon: the renderer's ear clipping is quadratic (a
#: 4,096-point comb already takes seconds) and so is the worst case of the
#: self-crossing check.
MAX_POLYGON_POINTS = 4096

#: Most keys, objects and mesh vertices one glTF import may write: beyond this
#: the document would exceed MAX_DOCUMENT_BYTES and could not be opened again.
MAX_IMPORTED_ITEMS = 250_000

#: Largest ``sample --at-file`` list (bytes): a million frames is about 10 MB.
MAX_FRAME_FILE_BYTES = 64 * 1024 * 1024

#: Most bones in one armature: the skinning shader holds the bone matrices in
#: one uniform block, and OpenGL guarantees only 16 KiB for it (32 bytes a bone).
MAX_BONES = 512

#: Largest glTF / GLB file or external buffer read (bytes).
MAX_GLTF_BYTES = 512 * 1024 * 1024

#: An accessor without a buffer view is all zeros of any declared count, so its
#: count is bounded by the size of the file that declares it (elements per
#: byte of JSON + buffers), and every accessor by an absolute ceiling.
MAX_GLTF_ELEMENTS_PER_BYTE = 16
MAX_GLTF_ELEMENTS = 16_000_000


class LimitError(ValueError):
    """A documented limit was exceeded; ``str()`` is the one-line message."""


def frame_count(first: float, last: float, step: float, what: str = "frames") -> int:
    """The number of samples ``first, first + step, …, ≤ last``, checked against
    :data:`MAX_FRAMES_PER_COMMAND` *before* anything is allocated.

    Raises :class:`LimitError` for non-finite or out-of-range ends, a step that is
    not a positive finite number, or more than the limit.
    """
    for name, value in (("first frame", first), ("last frame", last)):
        if not math.isfinite(value) or abs(value) > MAX_MAGNITUDE:
            raise LimitError(f"{what}: {name} {value!r} is outside ±{MAX_MAGNITUDE:g}")
    if not (math.isfinite(step) and step > 0):
        raise LimitError(f"{what}: step must be a finite number > 0, got {step!r}")
    if last < first:
        raise LimitError(f"{what}: range ends before it starts ({first:g} > {last:g})")
    span = (last - first) / step  # may be inf for a tiny step: that is over the limit too
    if not span < MAX_FRAMES_PER_COMMAND:
        raise LimitError(f"{what}: {first:g} to {last:g} by {step:g} would exceed the limit "
                         f"of {MAX_FRAMES_PER_COMMAND:,} frames per command")
    # Rounding as np.arange would, without asking it to allocate first.
    count = math.floor(span + 1e-9) + 1
    if count > MAX_FRAMES_PER_COMMAND:
        raise LimitError(
            f"{what}: {count:,} frames exceed the limit of {MAX_FRAMES_PER_COMMAND:,} per command"
        )
    return count
