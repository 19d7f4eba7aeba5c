"""Reading framebuffers and comparing renders with reference images.

Reference images live in ``tests/app/reference_images/NAME.png``. To regenerate
them after an intended change in the look of renders, run::

    INBETWEEN_REGEN_IMAGES=1 .venv/bin/pytest tests/app/test_renderer.py

and look at the new files before committing them. When a comparison fails the
actual image, the expected one and a magnified difference are written to
``tests/app/_failures/`` (ignored by git).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from PIL import Image

REFERENCE_DIR = Path(__file__).parent / "reference_images"
FAILURE_DIR = Path(__file__).parent / "_failures"
REGENERATE = os.environ.get("INBETWEEN_REGEN_IMAGES") == "1"

# Software rasterizers differ in the last bit of edge coverage and in MSAA sample
# positions: a channel may move by a few levels along edges, nowhere else.
LEVEL_TOLERANCE = 24
MAX_BAD_FRACTION = 0.0005
MAX_MEAN_ERROR = 0.3
DIFF_GAIN = 8


def read_rgb(framebuffer, size) -> np.ndarray:
    """(height, width, 3) uint8 image of ``framebuffer``, top row first."""
    data = framebuffer.read(viewport=(0, 0, *size), components=3, alignment=1)
    return np.frombuffer(data, np.uint8).reshape(size[1], size[0], 3)[::-1].copy()


def assert_matches_reference(image: np.ndarray, name: str) -> None:
    """Compare an (h, w, 3) uint8 image with ``reference_images/NAME.png``."""
    path = REFERENCE_DIR / f"{name}.png"
    if REGENERATE:
        REFERENCE_DIR.mkdir(parents=True, exist_ok=True)
        Image.fromarray(image).save(path, compress_level=9)
        return
    if not path.is_file():
        raise AssertionError(
            f"no reference image {path}; create it with INBETWEEN_REGEN_IMAGES=1 and review it"
        )
    expected = np.asarray(Image.open(path).convert("RGB"))
    problem = None
    if expected.shape != image.shape:
        problem = f"size {image.shape[1]}x{image.shape[0]}, expected " \
                  f"{expected.shape[1]}x{expected.shape[0]}"
    else:
        error = np.abs(image.astype(np.int16) - expected.astype(np.int16)).max(axis=2)
        bad = float((error > LEVEL_TOLERANCE).mean())
        mean = float(error.mean())
        if bad > MAX_BAD_FRACTION or mean > MAX_MEAN_ERROR:
            problem = (f"{bad:.2%} of pixels differ by more than {LEVEL_TOLERANCE} levels "
                       f"(allowed {MAX_BAD_FRACTION:.2%}), mean error {mean:.2f} "
                       f"(allowed {MAX_MEAN_ERROR})")
    if problem is None:
        return
    FAILURE_DIR.mkdir(parents=True, exist_ok=True)
    Image.fromarray(image).save(FAILURE_DIR / f"{name}_actual.png")
    Image.fromarray(expected).save(FAILURE_DIR / f"{name}_expected.png")
    if expected.shape == image.shape:
        diff = np.abs(image.astype(np.int16) - expected.astype(np.int16)) * DIFF_GAIN
        Image.fromarray(np.clip(diff, 0, 255).astype(np.uint8)).save(
            FAILURE_DIR / f"{name}_diff.png"
        )
    raise AssertionError(f"render {name!r} differs from {path.name}: {problem}; "
                         f"see {FAILURE_DIR}/{name}_*.png")
