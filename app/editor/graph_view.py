"""The Graph Editor's view transform: (frame, value) ↔ screen pixels.

A :class:`GraphView` is a rectangle of the screen (the canvas) showing the
data rectangle ``[frame_min, frame_max] × [value_min, value_max]``, values
growing upwards. Everything is vectorized so whole curves and key batches are
mapped in one call. The normalized view (each curve scaled into -1..1) is a
per-curve affine map in value, :class:`ValueMapping`, applied before the view.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# Steps of a readable grid: 1, 2, 5 times a power of ten.
_NICE = (1.0, 2.0, 5.0)


@dataclass
class ValueMapping:
    """Display value = (value - offset) * scale (identity unless normalized)."""

    offset: float = 0.0
    scale: float = 1.0

    def to_display(self, values):
        return (np.asarray(values, dtype=float) - self.offset) * self.scale

    def from_display(self, display):
        return np.asarray(display, dtype=float) / self.scale + self.offset

    @classmethod
    def normalizing(cls, lo: float, hi: float) -> ValueMapping:
        """The mapping that sends [lo, hi] onto [-1, 1] (a flat curve onto 0)."""
        half = 0.5 * (hi - lo)
        mid = 0.5 * (hi + lo)
        if not math.isfinite(half) or half <= 1e-12:
            return cls(offset=mid if math.isfinite(mid) else 0.0, scale=1.0)
        return cls(offset=mid, scale=1.0 / half)


@dataclass
class GraphView:
    """Canvas rectangle in pixels and the data rectangle it shows."""

    x0: float = 0.0
    y0: float = 0.0
    width: float = 800.0
    height: float = 400.0
    frame_min: float = 0.0
    frame_max: float = 100.0
    value_min: float = -1.0
    value_max: float = 1.0

    # -- geometry -------------------------------------------------------------
    def set_rect(self, x0: float, y0: float, width: float, height: float) -> None:
        """Move/resize the canvas; the data shown keeps its pixel scale at the left/top."""
        self.x0, self.y0 = float(x0), float(y0)
        self.width, self.height = max(float(width), 1.0), max(float(height), 1.0)

    @property
    def px_per_frame(self) -> float:
        return self.width / (self.frame_max - self.frame_min)

    @property
    def px_per_value(self) -> float:
        return self.height / (self.value_max - self.value_min)

    def contains(self, x: float, y: float) -> bool:
        return self.x0 <= x < self.x0 + self.width and self.y0 <= y < self.y0 + self.height

    # -- mapping (arrays or scalars) ----------------------------------------------
    def frame_to_x(self, frames):
        return self.x0 + (np.asarray(frames, dtype=float) - self.frame_min) * self.px_per_frame

    def value_to_y(self, values):
        return self.y0 + (self.value_max - np.asarray(values, dtype=float)) * self.px_per_value

    def x_to_frame(self, xs):
        return self.frame_min + (np.asarray(xs, dtype=float) - self.x0) / self.px_per_frame

    def y_to_value(self, ys):
        return self.value_max - (np.asarray(ys, dtype=float) - self.y0) / self.px_per_value

    def to_screen(self, frames, values) -> tuple[np.ndarray, np.ndarray]:
        """Pixels of data points; same shapes as the inputs."""
        return self.frame_to_x(frames), self.value_to_y(values)

    def to_data(self, xs, ys) -> tuple[np.ndarray, np.ndarray]:
        """Data (frame, value) under pixels; same shapes as the inputs."""
        return self.x_to_frame(xs), self.y_to_value(ys)

    def point(self, frame: float, value: float) -> tuple[float, float]:
        """One data point as a pixel tuple (for tests and widgets)."""
        return float(self.frame_to_x(frame)), float(self.value_to_y(value))

    # -- navigation -----------------------------------------------------------------
    def pan_pixels(self, dx: float, dy: float) -> None:
        """Move the content by (dx, dy) pixels (a middle-mouse drag)."""
        df = dx / self.px_per_frame
        dv = dy / self.px_per_value
        self.frame_min -= df
        self.frame_max -= df
        self.value_min += dv
        self.value_max += dv

    def zoom(self, factor_x: float, factor_y: float, about_x: float, about_y: float) -> None:
        """Scale the shown ranges by 1/factor about a pixel (factor > 1 zooms in)."""
        f = float(self.x_to_frame(about_x))
        v = float(self.y_to_value(about_y))
        span_f = (self.frame_max - self.frame_min) / factor_x
        span_v = (self.value_max - self.value_min) / factor_y
        # Limits keep the mapping invertible and the grid labels finite.
        span_f = min(max(span_f, 0.05), 1e6)
        span_v = min(max(span_v, 1e-6), 1e9)
        tx = (about_x - self.x0) / self.width
        ty = (about_y - self.y0) / self.height
        self.frame_min = f - tx * span_f
        self.frame_max = self.frame_min + span_f
        self.value_max = v + ty * span_v
        self.value_min = self.value_max - span_v

    def fit(
        self,
        frame_lo: float,
        frame_hi: float,
        value_lo: float,
        value_hi: float,
        margin_px: float = 40.0,
    ) -> None:
        """Show a data rectangle with a margin in pixels on every side.

        Degenerate extents (one key, a flat curve) get a sensible span so the
        content is still centred and readable.
        """
        if frame_hi - frame_lo < 1e-6:
            frame_lo, frame_hi = frame_lo - 10.0, frame_hi + 10.0
        if value_hi - value_lo < 1e-9:
            pad = max(abs(value_lo) * 0.25, 1.0)
            value_lo, value_hi = value_lo - pad, value_hi + pad
        mx = min(margin_px, self.width * 0.25)
        my = min(margin_px, self.height * 0.25)
        sx = (frame_hi - frame_lo) / max(self.width - 2 * mx, 1.0)
        sy = (value_hi - value_lo) / max(self.height - 2 * my, 1.0)
        self.frame_min = frame_lo - mx * sx
        self.frame_max = frame_hi + mx * sx
        self.value_min = value_lo - my * sy
        self.value_max = value_hi + my * sy

    # -- grid -------------------------------------------------------------------------
    def frame_grid(self, min_px: float = 60.0) -> tuple[float, np.ndarray]:
        """Step and frames of the vertical grid lines (whole frames only)."""
        step = nice_step(min_px / self.px_per_frame, minimum=1.0)
        return step, _ticks(self.frame_min, self.frame_max, step)

    def value_grid(self, min_px: float = 40.0) -> tuple[float, np.ndarray]:
        """Step and values of the horizontal grid lines."""
        step = nice_step(min_px / self.px_per_value)
        return step, _ticks(self.value_min, self.value_max, step)


def nice_step(raw: float, minimum: float = 0.0) -> float:
    """The smallest 1/2/5·10^k step that is at least ``raw`` (and ``minimum``)."""
    raw = max(raw, minimum, 1e-12)
    exp = math.floor(math.log10(raw))
    for base in (*_NICE, 10.0):
        step = base * 10.0**exp
        if step >= raw * (1 - 1e-9):
            return step
    return 10.0 ** (exp + 1)


def _ticks(lo: float, hi: float, step: float) -> np.ndarray:
    first = math.ceil(lo / step)
    last = math.floor(hi / step)
    if last - first > 2000:  # never more lines than pixels
        last = first + 2000
    return np.arange(first, last + 1, dtype=float) * step


def format_tick(value: float, step: float) -> str:
    """A grid label with just the decimals the step needs."""
    if step >= 1.0:
        return f"{value:.0f}"
    decimals = min(max(0, -math.floor(math.log10(step) + 1e-9)), 6)
    text = f"{value:.{decimals}f}"
    return "0" if text.strip("-0.") == "" else text
