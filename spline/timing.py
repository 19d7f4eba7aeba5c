"""CSS timing functions: ``cubic-bezier()`` solved as browsers do, ``steps()``, keywords.

``cubic-bezier(x1, y1, x2, y2)`` is the Bézier curve from (0, 0) through the
control points (x1, y1), (x2, y2) to (1, 1); the output for a progress x is
y(t) where x(t) = x. The solver follows WebKit's ``UnitBezier``: polynomial
coefficients evaluated by Horner, Newton's method from a guess read off a
small sample table, bisection where Newton stalls, ε = 1e-7 on x. A few
safeguarded Newton steps then take t to full double precision: WebKit's ε is
absolute on x, and where x'(t) is small it would become a visible error on y
(this keeps agreement with the algebraic solver of the ``bezier-easing``
package near 1e-12).

Every timing function is a vectorised callable: ``f(progress)`` takes any
array and returns an array of the same shape (a float for a scalar).
"""

from __future__ import annotations

import math
import re

import numpy as np

__all__ = [
    "TimingFunctionError",
    "TimingFunction",
    "CubicBezier",
    "Steps",
    "cubic_bezier",
    "steps",
    "KEYWORDS",
    "keyword",
    "parse_timing_function",
]


class TimingFunctionError(ValueError):
    """A timing function given with invalid parameters or unparseable text."""


def _result(x: np.ndarray, out: np.ndarray) -> np.ndarray | float:
    """Arrays come back as arrays; a scalar input gives a plain float."""
    return float(out) if np.ndim(x) == 0 else out


class TimingFunction:
    """Base class: a vectorised map progress → output (0 ↦ 0 and 1 ↦ 1 for CSS functions)."""

    def __call__(self, progress):  # pragma: no cover - interface
        raise NotImplementedError

    def to_css(self) -> str:  # pragma: no cover - interface
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.to_css()}>"


# ---------------------------------------------------------------------------
# cubic-bezier()
# ---------------------------------------------------------------------------

# Sample-table size for Newton's first guess (Chromium's gfx::CubicBezier uses 11).
_SPLINE_SAMPLES = 11
# WebKit's UnitBezier gives up on Newton when |x'(t)| is below this.
_MIN_SLOPE = 1e-6
_NEWTON_ITERATIONS = 4
# Bisection halves an interval of width ≤ 1; 60 halvings reach double resolution.
_BISECTION_ITERATIONS = 60
# Newton converges in a handful of steps; the cap leaves room for bisection steps
# (60 halvings reach double resolution) where the slope vanishes at the root.
_REFINE_ITERATIONS = 64


def _format_number(v: float) -> str:
    return f"{v:.10g}"


class CubicBezier(TimingFunction):
    """CSS ``cubic-bezier(x1, y1, x2, y2)``.

    Parameters
    ----------
    x1, y1, x2, y2 : float
        Inner control points; x1 and x2 must lie in [0, 1], y may overshoot.
    epsilon : float
        Accepted error on x(t) = progress before the final Newton polish.
    name : str, optional
        CSS keyword this curve stands for (used by `to_css`).
    """

    def __init__(
        self,
        x1: float,
        y1: float,
        x2: float,
        y2: float,
        *,
        epsilon: float = 1e-7,
        name: str | None = None,
    ) -> None:
        values = {"x1": x1, "y1": y1, "x2": x2, "y2": y2}
        for label, v in values.items():
            try:
                ok = math.isfinite(float(v))
            except (TypeError, ValueError):
                ok = False
            if not ok:
                raise TimingFunctionError(
                    f"cubic-bezier: {label} must be a finite number, got {v!r}"
                )
        for label in ("x1", "x2"):
            if not 0.0 <= float(values[label]) <= 1.0:
                raise TimingFunctionError(
                    f"cubic-bezier: {label} must lie in [0, 1] so that time never runs "
                    f"backwards, got {values[label]!r}"
                )
        self.x1, self.y1, self.x2, self.y2 = (float(x1), float(y1), float(x2), float(y2))
        self.epsilon = float(epsilon)
        self.name = name
        # Polynomial coefficients of x(t) = ((ax·t + bx)·t + cx)·t, WebKit's UnitBezier.
        self._cx = 3.0 * self.x1
        self._bx = 3.0 * (self.x2 - self.x1) - self._cx
        self._ax = 1.0 - self._cx - self._bx
        self._cy = 3.0 * self.y1
        self._by = 3.0 * (self.y2 - self.y1) - self._cy
        self._ay = 1.0 - self._cy - self._by
        self._t_table = np.linspace(0.0, 1.0, _SPLINE_SAMPLES)
        self._x_table = self._sample_x(self._t_table)
        self.is_identity = self.x1 == self.y1 and self.x2 == self.y2

    # -- polynomial pieces (Horner) --
    def _sample_x(self, t):
        return ((self._ax * t + self._bx) * t + self._cx) * t

    def _sample_y(self, t):
        return ((self._ay * t + self._by) * t + self._cy) * t

    def _sample_dx(self, t):
        return (3.0 * self._ax * t + 2.0 * self._bx) * t + self._cx

    def _sample_dy(self, t):
        return (3.0 * self._ay * t + 2.0 * self._by) * t + self._cy

    @property
    def control_points(self) -> tuple[float, float, float, float]:
        """(x1, y1, x2, y2)."""
        return (self.x1, self.y1, self.x2, self.y2)

    def solve_t(self, x: np.ndarray) -> np.ndarray:
        """Curve parameter t in [0, 1] with x(t) = x, for x in [0, 1].

        Parameters
        ----------
        x : array, shape (...)

        Returns
        -------
        t : ndarray, shape (...)
        """
        x = np.clip(np.asarray(x, dtype=float), 0.0, 1.0)
        shape = x.shape
        x = x.ravel()
        # Guess: linear interpolation in the sample table (x(t) is monotonic on [0, 1]).
        j = np.clip(np.searchsorted(self._x_table, x, side="right") - 1, 0, _SPLINE_SAMPLES - 2)
        x_lo, x_hi = self._x_table[j], self._x_table[j + 1]
        t_lo, t_hi = self._t_table[j], self._t_table[j + 1]
        width = x_hi - x_lo
        frac = np.divide(x - x_lo, width, out=np.zeros_like(x), where=width > 0)
        t = t_lo + frac * (t_hi - t_lo)

        # Newton from the guess, as long as the slope is usable.
        done = np.zeros(x.shape, dtype=bool)
        active = np.ones(x.shape, dtype=bool)
        for _ in range(_NEWTON_ITERATIONS):
            err = self._sample_x(t) - x
            done |= active & (np.abs(err) < self.epsilon)
            active &= ~done
            d = self._sample_dx(t)
            active &= np.abs(d) >= _MIN_SLOPE
            if not active.any():
                break
            step = np.divide(err, d, out=np.zeros_like(err), where=active)
            t = np.where(active, t - step, t)
        err = self._sample_x(t) - x
        done |= active & (np.abs(err) < self.epsilon)
        # Newton can leave [0, 1], where x(t) is no longer monotonic: let bisection decide.
        done &= (t >= 0.0) & (t <= 1.0)

        if not done.all():
            todo = ~done
            t[todo] = self._bisect(x[todo], t_lo[todo], t_hi[todo])

        t = self._refine(x, t, t_lo, t_hi)
        return t.reshape(shape)

    def _refine(self, x: np.ndarray, t: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Safeguarded Newton in the bracketing table interval, to full precision.

        WebKit's ε is an absolute error on x; where x'(t) is small (x1 = 0 near
        progress 0, x2 = 1 near 1) that ε becomes a much larger error on y.
        Newton steps that would leave the bracket are replaced by bisection.
        """
        t, lo, hi = t.copy(), lo.copy(), hi.copy()
        idx = np.arange(t.shape[0])  # elements still moving
        for _ in range(_REFINE_ITERATIONS):
            if idx.size == 0:
                break
            ti, xi = t[idx], x[idx]
            err = self._sample_x(ti) - xi
            lo_i = np.where(err < 0.0, ti, lo[idx])
            hi_i = np.where(err > 0.0, ti, hi[idx])
            d = self._sample_dx(ti)
            # Any non-zero slope will do here: a wild step is caught by the bracket.
            usable = d != 0.0
            newton = ti - np.divide(err, d, out=np.zeros_like(err), where=usable)
            inside = usable & (newton >= lo_i) & (newton <= hi_i)
            t_next = np.where(err == 0.0, ti, np.where(inside, newton, 0.5 * (lo_i + hi_i)))
            t[idx], lo[idx], hi[idx] = t_next, lo_i, hi_i
            # Stop once a step moves t by no more than a few units in the last place
            # (Newton then just dithers between neighbouring doubles).
            moving = np.abs(t_next - ti) > 4.0 * np.spacing(np.maximum(np.abs(ti), 1e-300))
            idx = idx[moving]
        return t

    def _bisect(self, x: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Bisection in the sample-table interval that brackets x (WebKit's fallback)."""
        # Run to full resolution rather than stopping at ε: bisection is only reached
        # where x'(t) ≈ 0, and there an ε on x becomes a far larger error on y.
        lo, hi = lo.copy(), hi.copy()
        t = 0.5 * (lo + hi)
        for _ in range(_BISECTION_ITERATIONS):
            below = self._sample_x(t) < x
            lo = np.where(below, t, lo)
            hi = np.where(below, hi, t)
            t = 0.5 * (lo + hi)
        return t

    def __call__(self, progress):
        """Output y for progress x; x ≤ 0 gives 0 and x ≥ 1 gives 1 (NaN stays NaN).

        Parameters
        ----------
        progress : float or array, shape (...)

        Returns
        -------
        float or ndarray, shape (...)
        """
        x = np.asarray(progress, dtype=float)
        clipped = np.clip(x, 0.0, 1.0)  # NaN passes through np.clip
        if self.is_identity:
            return _result(x, clipped.copy() if clipped.ndim else clipped)
        inside = (x > 0.0) & (x < 1.0)
        out = clipped.copy() if clipped.ndim else np.array(clipped)
        if np.any(inside):
            t = self.solve_t(x[inside])
            out[inside] = self._sample_y(t)
        return _result(x, out)

    def slope(self, progress):
        """dy/dx at progress x (clamped to [0, 1]); inf where x'(t) = 0 and y'(t) ≠ 0.

        Parameters
        ----------
        progress : float or array, shape (...)

        Returns
        -------
        float or ndarray, shape (...)
        """
        x = np.asarray(progress, dtype=float)
        if self.is_identity:
            return _result(x, np.ones_like(x, dtype=float))
        t = self.solve_t(x)
        dx, dy = self._sample_dx(t), self._sample_dy(t)
        with np.errstate(divide="ignore", invalid="ignore"):
            out = np.where(dx != 0.0, dy / np.where(dx != 0.0, dx, 1.0), np.copysign(np.inf, dy))
        return _result(x, out)

    def to_css(self) -> str:
        if self.name:
            return self.name
        return "cubic-bezier({})".format(", ".join(_format_number(v) for v in self.control_points))

    def __eq__(self, other) -> bool:
        return isinstance(other, CubicBezier) and self.control_points == other.control_points

    def __hash__(self) -> int:
        return hash(("cubic-bezier",) + self.control_points)


def cubic_bezier(x1: float, y1: float, x2: float, y2: float) -> CubicBezier:
    """CSS ``cubic-bezier(x1, y1, x2, y2)`` as a vectorised callable progress → output.

    Raises
    ------
    TimingFunctionError
        If a value is not finite or x1, x2 lie outside [0, 1].
    """
    return CubicBezier(x1, y1, x2, y2)


# ---------------------------------------------------------------------------
# steps()
# ---------------------------------------------------------------------------

_STEP_POSITIONS = ("jump-start", "jump-end", "jump-none", "jump-both", "start", "end")


class Steps(TimingFunction):
    """CSS ``steps(n, position)`` (CSS Easing Functions Level 1, §3.2).

    Progress is clamped to [0, 1] first (there is no "before flag" here:
    inputs outside the animation are not step functions of anything).

    Parameters
    ----------
    n : int
        Number of steps, ≥ 1 (≥ 2 for ``jump-none``).
    position : str
        ``jump-start``, ``jump-end`` (default), ``jump-none``, ``jump-both``;
        ``start`` and ``end`` are the CSS aliases of jump-start and jump-end.
    """

    def __init__(self, n: int, position: str = "jump-end") -> None:
        if position not in _STEP_POSITIONS:
            raise TimingFunctionError(
                f"steps: position must be one of {', '.join(_STEP_POSITIONS)}, got {position!r}"
            )
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise TimingFunctionError(
                f"steps: the step count must be a positive integer, got {n!r}"
            )
        if position == "jump-none" and n < 2:
            raise TimingFunctionError(f"steps: jump-none needs at least 2 steps, got {n}")
        self.n = int(n)
        self.position = {"start": "jump-start", "end": "jump-end"}.get(position, position)

    def __call__(self, progress):
        x = np.clip(np.asarray(progress, dtype=float), 0.0, 1.0)
        step = np.floor(x * self.n)
        if self.position in ("jump-start", "jump-both"):
            step = step + 1.0
        jumps = {"jump-both": self.n + 1, "jump-none": self.n - 1}.get(self.position, self.n)
        step = np.minimum(step, jumps)
        return _result(progress, step / jumps)

    def to_css(self) -> str:
        return f"steps({self.n}, {self.position})"

    def __eq__(self, other) -> bool:
        return isinstance(other, Steps) and (self.n, self.position) == (other.n, other.position)

    def __hash__(self) -> int:
        return hash(("steps", self.n, self.position))


def steps(n: int, position: str = "jump-end") -> Steps:
    """CSS ``steps(n, position)`` as a vectorised callable; see `Steps`."""
    return Steps(n, position)


# ---------------------------------------------------------------------------
# Keywords and parsing
# ---------------------------------------------------------------------------

#: CSS keyword → control points (CSS Easing Functions Level 1, §2.2 and §3.1).
KEYWORDS: dict[str, tuple[float, float, float, float]] = {
    "linear": (0.0, 0.0, 1.0, 1.0),
    "ease": (0.25, 0.1, 0.25, 1.0),
    "ease-in": (0.42, 0.0, 1.0, 1.0),
    "ease-out": (0.0, 0.0, 0.58, 1.0),
    "ease-in-out": (0.42, 0.0, 0.58, 1.0),
}

_STEP_KEYWORDS = {"step-start": (1, "jump-start"), "step-end": (1, "jump-end")}


def keyword(name: str) -> TimingFunction:
    """The timing function of a CSS keyword (``ease``, ``step-start``...)."""
    key = name.strip().lower()
    if key in KEYWORDS:
        return CubicBezier(*KEYWORDS[key], name=key)
    if key in _STEP_KEYWORDS:
        return Steps(*_STEP_KEYWORDS[key])
    known = ", ".join(list(KEYWORDS) + list(_STEP_KEYWORDS))
    raise TimingFunctionError(f"unknown timing keyword {name!r} (known: {known})")


_FUNCTION_RE = re.compile(r"^\s*([a-z-]+)\s*\((.*)\)\s*$", re.IGNORECASE | re.DOTALL)


def _parse_number(text: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise TimingFunctionError(f"{what}: {text.strip()!r} is not a number") from None
    if not math.isfinite(value):
        raise TimingFunctionError(f"{what}: {text.strip()!r} is not a finite number")
    return value


def parse_timing_function(text: str) -> TimingFunction:
    """Parse CSS timing-function text.

    Accepts the keywords (``linear``, ``ease``, ``ease-in``, ``ease-out``,
    ``ease-in-out``, ``step-start``, ``step-end``), ``cubic-bezier(x1, y1, x2, y2)``
    and ``steps(n[, position])``. Case and white space are free.

    Raises
    ------
    TimingFunctionError
        With the reason, for anything else.
    """
    if not isinstance(text, str):
        raise TimingFunctionError(f"a timing function must be text, got {type(text).__name__}")
    match = _FUNCTION_RE.match(text)
    if match is None:
        return keyword(text)
    func = match.group(1).lower()
    args = [a.strip() for a in match.group(2).split(",")]
    if func == "cubic-bezier":
        if len(args) != 4:
            raise TimingFunctionError(
                f"cubic-bezier() takes 4 numbers, got {len(args)} in {text.strip()!r}"
            )
        return CubicBezier(*(_parse_number(a, "cubic-bezier()") for a in args))
    if func == "steps":
        if not 1 <= len(args) <= 2:
            raise TimingFunctionError(f"steps() takes 1 or 2 arguments, got {len(args)}")
        if not re.fullmatch(r"[+]?\d+", args[0]):
            raise TimingFunctionError(f"steps(): {args[0]!r} is not a positive integer")
        position = args[1].lower() if len(args) == 2 else "jump-end"
        return Steps(int(args[0]), position)
    raise TimingFunctionError(f"unknown timing function {func}() (known: cubic-bezier(), steps())")
