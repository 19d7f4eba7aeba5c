"""The document camera: one mapping between world and pixels for renders and the editor.

The camera shows a world rectangle of height ``height`` centred on ``center``; its
width is ``height * aspect`` with ``aspect = width_px / height_px``. World +y is up.
Pixel coordinates have their origin at the top-left corner of the framebuffer, +y
down (image rows, mouse positions); pixel ``(i, j)`` covers ``[i, i+1) x [j, j+1)``
so its centre is ``(i + 0.5, j + 0.5)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from app.document import Document



@dataclass(frozen=True)
class Camera:
    """World ↔ pixel mapping for a framebuffer of ``size = (width_px, height_px)``."""

    center: tuple[float, float]
    height: float
    size: tuple[int, int]

    @classmethod
    def from_document(cls, doc: Document, size: tuple[int, int]) -> Camera:
        """The document's camera (``camera.center``, ``camera.height``) at ``size``."""
        center, height = doc.camera.center, float(doc.camera.height)
        return cls((float(center[0]), float(center[1])), height, (int(size[0]), int(size[1])))

    @property
    def aspect(self) -> float:
        return self.size[0] / self.size[1]

    @property
    def width(self) -> float:
        """Visible world width."""
        return self.height * self.aspect

    @property
    def pixels_per_unit(self) -> float:
        return self.size[1] / self.height

    def world_to_pixel(self, points) -> np.ndarray:
        """World points ``(..., 2)`` → pixel coordinates ``(..., 2)`` (top-left origin)."""
        p = np.asarray(points, dtype=np.float64)
        k = self.pixels_per_unit
        x = (p[..., 0] - self.center[0]) * k + 0.5 * self.size[0]
        y = 0.5 * self.size[1] - (p[..., 1] - self.center[1]) * k
        return np.stack([x, y], axis=-1)

    def pixel_to_world(self, pixels) -> np.ndarray:
        """Pixel coordinates ``(..., 2)`` → world points ``(..., 2)``."""
        q = np.asarray(pixels, dtype=np.float64)
        k = self.pixels_per_unit
        x = (q[..., 0] - 0.5 * self.size[0]) / k + self.center[0]
        y = (0.5 * self.size[1] - q[..., 1]) / k + self.center[1]
        return np.stack([x, y], axis=-1)

    def view_matrix(self) -> np.ndarray:
        """3×3 matrix mapping world points to normalized device coordinates."""
        sx = 2.0 / self.width
        sy = 2.0 / self.height
        return np.array(
            [[sx, 0.0, -sx * self.center[0]], [0.0, sy, -sy * self.center[1]], [0.0, 0.0, 1.0]]
        )

    def pixel_matrix(self) -> np.ndarray:
        """3×3 matrix mapping pixel coordinates (top-left origin) to device coordinates."""
        w, h = self.size
        return np.array([[2.0 / w, 0.0, -1.0], [0.0, -2.0 / h, 1.0], [0.0, 0.0, 1.0]])

    def ndc_to_world(self) -> np.ndarray:
        """Inverse of :meth:`view_matrix`."""
        return np.linalg.inv(self.view_matrix())


def mat3_bytes(matrix: np.ndarray) -> bytes:
    """A row-major 3×3 numpy matrix as the column-major float32 bytes a GLSL ``mat3`` wants."""
    return np.ascontiguousarray(np.asarray(matrix, dtype=np.float32).T).tobytes()
