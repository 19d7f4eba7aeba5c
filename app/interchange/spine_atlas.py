"""The texture atlas of a Spine export: the document's images packed on one page.

Spine runtimes read images only through an atlas: a text file (libGDX format,
Spine 4 spelling) naming the page image and, per region, its rectangle on the
page. Each texture file the document uses becomes one region, whole and
unrotated, so a mesh attachment's uvs (0..1 over its region, v down) are the
document's uvs with v flipped; the runtime maps them onto the page itself
(``MeshAttachment.updateRegion``).

Packing is shelf packing (images sorted by height, placed left to right in
rows no wider than :data:`PAGE_WIDTH` or the widest image), with
:data:`PADDING` transparent pixels around every image so that linear
filtering at a region's edge never reads its neighbour.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import PurePosixPath

import numpy as np

PAGE_WIDTH = 2048
PADDING = 2


@dataclass(frozen=True)
class Region:
    name: str
    x: int
    y: int  # from the page's top row (libGDX pages are y-down)
    width: int
    height: int


def region_name(texture: str, taken: set[str]) -> str:
    """A region name for a texture file: its stem with only safe characters, unique."""
    stem = re.sub(r"[^A-Za-z0-9_.-]+", "_", PurePosixPath(texture.replace("\\", "/")).stem)
    name, n = stem or "texture", 2
    while name in taken:
        name, n = f"{stem}_{n}", n + 1
    return name


def pack(images: list[tuple[str, np.ndarray]]) -> tuple[np.ndarray, list[Region]]:
    """One RGBA page (h, w, 4) holding every image (name, (h, w, 4) uint8), and the regions."""
    widest = max(img.shape[1] for _, img in images)
    limit = max(PAGE_WIDTH, widest + 2 * PADDING)
    order = sorted(range(len(images)), key=lambda i: (-images[i][1].shape[0], i))
    placed: dict[int, tuple[int, int]] = {}
    x = y = row = 0
    for i in order:
        h, w = images[i][1].shape[:2]
        if x > 0 and x + w + 2 * PADDING > limit:
            x, y, row = 0, y + row, 0
        placed[i] = (x + PADDING, y + PADDING)
        x += w + 2 * PADDING
        row = max(row, h + 2 * PADDING)
    width = max(px + images[i][1].shape[1] + PADDING for i, (px, _) in placed.items())
    height = y + row
    page = np.zeros((height, width, 4), dtype=np.uint8)
    regions = []
    for i, (name, img) in enumerate(images):
        px, py = placed[i]
        h, w = img.shape[:2]
        page[py:py + h, px:px + w] = img
        regions.append(Region(name, px, py, w, h))
    return page, regions


def atlas_text(page_file: str, page: np.ndarray, regions: list[Region]) -> str:
    """The ``.atlas`` file: the page (its PNG's file name, size) and every region."""
    h, w = page.shape[:2]
    lines = [page_file, f"size: {w}, {h}", "filter: Linear, Linear", "pma: false"]
    for r in regions:
        lines += [r.name, f"bounds: {r.x}, {r.y}, {r.width}, {r.height}"]
    return "\n".join(lines) + "\n"
