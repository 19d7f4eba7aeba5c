"""`Path2D`: piecewise cubic 2-D curves (motion paths).

A path is built from the document's PATH dict (``kind`` bezier | hermite |
catmull_rom) and is held internally as Bézier segments, shape (n_seg, 4, 2).
The global parameter ``u`` runs over [0, n_seg]: segment ``i`` covers
[i, i + 1] with local parameter t = u − i.

Joints (bezier paths only) say how neighbouring segments meet at an anchor:

* ``corner``: the two handles are independent (C0);
* ``aligned``: the handles are collinear and opposite, lengths free (G1);
* ``smooth``: the handles mirror each other, equal lengths (C1).

Joint types are enforced when the path is built (a handle pair that breaks
its joint's rule is made to obey it, symmetrically) and kept by `move_point`,
so a path is always as continuous as its joints say.

Arc length uses Gauss–Legendre quadrature on intervals refined adaptively
until halving an interval no longer changes its length; the cumulative table
is rebuilt only when the path changes. Distance → parameter inverts it with
safeguarded Newton steps.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from . import bases
from .vocabulary import JOINT_TYPES, PATH_KINDS

__all__ = ["PATH_KINDS", "JOINT_TYPES", "MAX_COORDINATE", "PathError", "Path2D"]

#: Largest magnitude of a point or tangent coordinate: lengths, distances and
#: picking square coordinate differences, which stay finite below 1e154 (the
#: Bézier control points may reach 4× this: a hermite knot plus a third of
#: its tangent, a catmull_rom knot plus its tension's share).
MAX_COORDINATE = 1e150


class PathError(ValueError):
    """Invalid path data; the message starts with the offending field."""


# Gauss–Legendre rule on [0, 1]: 8 nodes integrate polynomials of degree 15 exactly.
_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(8)
_GL_NODES = 0.5 * (_GL_NODES + 1.0)
_GL_WEIGHTS = 0.5 * _GL_WEIGHTS
# Arc-length refinement: start with this many intervals per segment, halve an
# interval while its length and the sum of its halves differ by more than
# _LENGTH_RTOL of the whole path, at most _LENGTH_MAX_DEPTH times.
_LENGTH_START_INTERVALS = 4
_LENGTH_RTOL = 1e-14
_LENGTH_MAX_DEPTH = 12
# Closest point: pieces per segment to start the branch and bound with, and how
# many times surviving pieces are refined and halved.
_PICK_SAMPLES = 24
_PICK_LEVELS = 6
# Flattening stops halving a piece after this many levels (at most 65536 pieces per
# segment, about 1e-9 of its size: far below what drawing needs).
_FLATTEN_MAX_DEPTH = 16


# ---------------------------------------------------------------------------
# Validation of the document's PATH dict
# ---------------------------------------------------------------------------


def _point_array(value, field: str) -> np.ndarray:
    if isinstance(value, np.ndarray):
        if value.ndim != 2 or value.shape[1] != 2 or not np.issubdtype(value.dtype, np.number):
            raise PathError(f"{field}: must be an (n, 2) array of numbers, got shape {value.shape}")
        value = value.astype(float).tolist()
    if not isinstance(value, Sequence) or isinstance(value, str):
        raise PathError(f"{field}: must be a list of [x, y] points")
    rows = []
    for i, p in enumerate(value):
        ok = (isinstance(p, Sequence) and not isinstance(p, str) and len(p) == 2
              and not isinstance(p[0], bool) and not isinstance(p[1], bool))
        if ok:
            try:
                rows.append((float(p[0]), float(p[1])))
            except (TypeError, ValueError):
                ok = False
        if not ok:
            raise PathError(f"{field}[{i}]: must be [x, y] with two numbers, got {p!r}")
    out = np.array(rows, dtype=float).reshape(-1, 2)
    not_finite = np.flatnonzero(~np.isfinite(out).all(axis=1))
    if len(not_finite):
        i = int(not_finite[0])
        raise PathError(f"{field}[{i}]: must be finite numbers, got {value[i]!r}")
    too_far = np.flatnonzero(np.abs(out).max(axis=1, initial=0.0) > MAX_COORDINATE)
    if len(too_far):
        i = int(too_far[0])
        raise PathError(f"{field}[{i}]: must be within ±{MAX_COORDINATE:g} (squared distances "
                        f"would overflow), got {value[i]!r}")
    return out


def _segment_count(kind: str, n_points: int, closed: bool) -> int:
    if kind == "bezier":
        if closed:
            if n_points < 3 or n_points % 3 != 0:
                raise PathError(
                    "points: a closed bezier path needs 3n control points (anchor, handle, "
                    f"handle per segment), got {n_points}"
                )
            return n_points // 3
        if n_points < 4 or (n_points - 1) % 3 != 0:
            raise PathError(
                f"points: an open bezier path needs 3n+1 control points, got {n_points}"
            )
        return (n_points - 1) // 3
    if n_points < 2:
        raise PathError(f"points: a {kind} path needs at least 2 knots, got {n_points}")
    return n_points if closed else n_points - 1


def _unit(v: np.ndarray) -> tuple[np.ndarray, float]:
    n = float(np.hypot(v[0], v[1]))
    return (v / n if n > 0 else v), n


def _units(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_unit` of every row of ``v`` (k, 2): unit rows (zero rows kept) and lengths."""
    n = np.hypot(v[:, 0], v[:, 1])
    return np.divide(v, n[:, None], out=v.copy(), where=n[:, None] > 0), n


# ---------------------------------------------------------------------------
# Path2D
# ---------------------------------------------------------------------------


class Path2D:
    """Piecewise cubic 2-D curve made of Bézier segments.

    Parameters
    ----------
    kind : {"bezier", "hermite", "catmull_rom"}
    points : array_like, shape (n_points, 2)
        bezier: control points, 3n+1 open (anchor, handle, handle, anchor, ...)
        or 3n closed (the last two are the handles of the segment back to
        point 0); hermite and catmull_rom: the knots.
    tangents : array_like, shape (n_points, 2), hermite only
        Derivative with respect to the segment parameter at each knot.
    tension : float, catmull_rom only
        Knot tangent = tension · (next − previous); 0.5 is Catmull-Rom. Open
        ends use a knot mirrored through the end point.
    joints : sequence of str, bezier only
        ``joints[j]`` joins segment j to segment j + 1 (n − 1 entries open, n
        closed, the last one at point 0); default all ``smooth``.
    closed : bool
    name : str, optional
        Kept for `to_dict`.
    """

    def __init__(
        self,
        kind: str,
        points,
        *,
        tangents=None,
        tension: float = 0.5,
        joints: Sequence[str] | None = None,
        closed: bool = False,
        name: str | None = None,
    ) -> None:
        if kind not in PATH_KINDS:
            raise PathError(f"kind: must be one of {', '.join(PATH_KINDS)}, got {kind!r}")
        if not isinstance(closed, bool):
            raise PathError(f"closed: must be true or false, got {closed!r}")
        self.kind = kind
        self.closed = closed
        self.name = name
        self._points = _point_array(points, "points")
        self._n_seg = _segment_count(kind, len(self._points), closed)
        self._tangents: np.ndarray | None = None
        self._tension = 0.5
        if kind == "hermite":
            if tangents is None:
                raise PathError("tangents: a hermite path needs one tangent per knot")
            self._tangents = _point_array(tangents, "tangents")
            if len(self._tangents) != len(self._points):
                raise PathError(
                    f"tangents: need one per knot ({len(self._points)}), got {len(self._tangents)}"
                )
        elif tangents is not None:
            raise PathError(f"tangents: only hermite paths have tangents, this one is {kind}")
        if kind == "catmull_rom":
            try:
                self._tension = float(tension)
            except (TypeError, ValueError):
                raise PathError(f"tension: must be a number, got {tension!r}") from None
            if isinstance(tension, bool) or not math.isfinite(self._tension):
                raise PathError(f"tension: must be a finite number, got {tension!r}")
        n_joints = self._n_seg if closed else self._n_seg - 1
        if joints is None:
            self._joints = ["smooth"] * (n_joints if kind == "bezier" else 0)
        else:
            if isinstance(joints, str) or not isinstance(joints, Sequence):
                raise PathError("joints: must be a list of corner | aligned | smooth")
            for i, j in enumerate(joints):
                if j not in JOINT_TYPES:
                    raise PathError(
                        f"joints[{i}]: must be one of {', '.join(JOINT_TYPES)}, got {j!r}"
                    )
            if kind != "bezier":
                if any(j != "smooth" for j in joints):
                    raise PathError(
                        f"joints: a {kind} path is smooth at every knot; only bezier paths "
                        "take corner or aligned joints"
                    )
                self._joints = []
            elif len(joints) != n_joints:
                raise PathError(
                    f"joints: this path has {n_joints} joint(s) between segments, "
                    f"got {len(joints)} entries"
                )
            else:
                self._joints = list(joints)
        if kind == "bezier" and self._joints:
            self._enforce_joints(range(len(self._joints)),
                                 max(1.0, float(np.abs(self._points).max())))
        self._rebuild()

    # -- document form --------------------------------------------------

    @classmethod
    def from_dict(cls, d: Mapping) -> Path2D:
        """Build from the document's PATH dict (fields as in docs/architecture.md).

        Raises
        ------
        PathError
            Message ``"FIELD: reason"`` for anything invalid.
        """
        if not isinstance(d, Mapping):
            raise PathError(f"path: must be an object, got {type(d).__name__}")
        if "kind" not in d:
            raise PathError("kind: missing (bezier | hermite | catmull_rom)")
        if "points" not in d:
            raise PathError("points: missing")
        return cls(
            d["kind"],
            d["points"],
            tangents=d.get("tangents"),
            tension=d.get("tension", 0.5),
            joints=d.get("joints"),
            closed=d.get("closed", False),
            name=d.get("name"),
        )

    def to_dict(self) -> dict:
        """The document's PATH dict; ``from_dict(p.to_dict())`` rebuilds the same path."""
        d: dict = {}
        if self.name is not None:
            d["name"] = self.name
        d["kind"] = self.kind
        d["points"] = self._points.tolist()
        if self.kind == "hermite":
            d["tangents"] = self._tangents.tolist()
        if self.kind == "catmull_rom":
            d["tension"] = self._tension
        if self.kind == "bezier":
            d["joints"] = list(self._joints)
        d["closed"] = self.closed
        return d

    @classmethod
    def from_segments(cls, segments, joints=None, closed: bool = False) -> Path2D:
        """A bezier path from chained segments, shape (n_seg, 4, 2).

        Segment i must end where segment i + 1 starts (and the last where the
        first starts, if closed); ``joints`` default to ``corner``, so the
        segments are kept exactly.
        """
        seg = np.asarray(segments, dtype=float)
        if seg.ndim != 3 or seg.shape[1:] != (4, 2) or seg.shape[0] < 1:
            raise PathError(f"segments: need shape (n_seg, 4, 2), got {seg.shape}")
        ends = seg[:-1, 3] if not closed else seg[:, 3]
        starts = seg[1:, 0] if not closed else np.roll(seg[:, 0], -1, axis=0)
        if not np.allclose(ends, starts, rtol=0.0, atol=1e-12 * max(1.0, np.abs(seg).max())):
            raise PathError("segments: each segment must start where the previous one ends")
        pts = [seg[0, 0]]
        for s in seg:
            pts.extend([s[1], s[2], s[3]])
        if closed:
            pts = pts[:-1]
        n_joints = len(seg) if closed else len(seg) - 1
        return cls(
            "bezier",
            np.array(pts).tolist(),
            joints=list(joints) if joints is not None else ["corner"] * n_joints,
            closed=closed,
        )

    def copy(self) -> Path2D:
        """An independent path with the same data (for undo snapshots)."""
        return Path2D.from_dict(self.to_dict())

    # -- read-only views ------------------------------------------------

    @property
    def points(self) -> np.ndarray:
        """Control points / knots as given, shape (n_points, 2) (a copy)."""
        return self._points.copy()

    @property
    def tangents(self) -> np.ndarray | None:
        """Hermite knot tangents, shape (n_points, 2), or None."""
        return None if self._tangents is None else self._tangents.copy()

    @property
    def tension(self) -> float:
        return self._tension

    @property
    def joints(self) -> list[str]:
        return list(self._joints)

    @property
    def n_segments(self) -> int:
        return self._n_seg

    @property
    def segments(self) -> np.ndarray:
        """Bézier control points of every segment, shape (n_seg, 4, 2) (a copy)."""
        return self._bez.copy()

    @property
    def coefficients(self) -> np.ndarray:
        """Power-basis coefficients per segment, rows for t³, t², t, 1; shape (n_seg, 4, 2)."""
        return self._coef.copy()

    @property
    def length(self) -> float:
        """Total arc length."""
        return float(self._cum[-1])

    # -- building -------------------------------------------------------

    def _rebuild(self) -> None:
        """Derived data (segments, coefficients, arc-length table, pick samples)."""
        p = self._points
        n = self._n_seg
        if self.kind == "bezier":
            idx = (3 * np.arange(n)[:, None] + np.arange(4)[None, :]) % len(p)
            self._bez = p[idx]
        elif self.kind == "hermite":
            k = np.arange(n)
            k1 = (k + 1) % len(p)
            g = np.stack([p[k], p[k1], self._tangents[k], self._tangents[k1]], axis=1)
            self._bez = bases.hermite_to_bezier(g)
        else:
            windows = bases.segment_windows(p, closed=self.closed)
            self._bez = bases.cardinal_to_bezier(windows, self._tension)
        self._scale = max(1.0, float(np.abs(self._bez).max()))
        if not self._scale <= 4.0 * MAX_COORDINATE:  # NaN fails too
            # points are checked on the way in, so tangents or tension did it
            cause = {"bezier": "points", "hermite": "tangents", "catmull_rom": "tension"}
            raise PathError(f"{cause[self.kind]}: too large: the curve's control points "
                            f"would reach {self._scale:g}")
        self._coef = bases.power_coefficients(bases.BEZIER, self._bez)
        self._build_length_table()
        t = np.linspace(0.0, 1.0, _PICK_SAMPLES + 1)
        self._pick_xy = self._eval(np.arange(n)[:, None], np.broadcast_to(t, (n, len(t))))

    def _joint_anchor(self, j: int) -> tuple[int, int, int]:
        """Indices (incoming handle, anchor, outgoing handle) of joint j (bezier)."""
        n_pts = len(self._points)
        a = (3 * (j + 1)) % n_pts
        return (a - 1) % n_pts, a, (a + 1) % n_pts

    def _enforce_joint(self, j: int) -> None:
        """Make the handle pair at joint j obey its type, treating both sides alike."""
        self._enforce_joints([j], max(1.0, float(np.abs(self._points).max())))

    def _enforce_joints(self, joints, scale: float) -> None:
        """:meth:`_enforce_joint` for several joints at once (vectorized).

        Every handle belongs to one joint, so the joints do not interact.
        ``scale`` (the largest coordinate, or 1) sets the tolerance under which
        a smooth pair counts as mirrored already.
        """
        p = self._points
        js = np.asarray(joints, dtype=np.intp)
        kinds = np.array([self._joints[j] for j in js.tolist()], dtype=object)
        a = (3 * (js + 1)) % len(p)
        i_in, i_out = (a - 1) % len(p), (a + 1) % len(p)

        smooth = kinds == "smooth"
        if smooth.any():
            s_in, s_a, s_out = i_in[smooth], a[smooth], i_out[smooth]
            anchor = p[s_a]
            off = np.abs(p[s_in] + p[s_out] - 2.0 * anchor).max(axis=1) > 1e-12 * scale
            s_in, s_out, anchor = s_in[off], s_out[off], anchor[off]
            half = 0.5 * (p[s_out] - p[s_in])
            p[s_in] = anchor - half
            p[s_out] = anchor + half

        aligned = kinds == "aligned"
        if aligned.any():
            al_in, al_a, al_out = i_in[aligned], a[aligned], i_out[aligned]
            anchor = p[al_a]
            u_in, l_in = _units(anchor - p[al_in])
            u_out, l_out = _units(p[al_out] - anchor)
            cross = u_in[:, 0] * u_out[:, 1] - u_in[:, 1] * u_out[:, 0]
            dot = u_in[:, 0] * u_out[:, 0] + u_in[:, 1] * u_out[:, 1]
            # a zero-length handle has no direction to align; a straight pair is done
            turn = (l_in != 0.0) & (l_out != 0.0) & ~((np.abs(cross) <= 1e-12) & (dot > 0.0))
            direction, norm = _units(u_in + u_out)
            # handles folded onto each other: keep the outgoing direction
            direction = np.where((norm <= 1e-12)[:, None], u_out, direction)
            p[al_in[turn]] = (anchor - l_in[:, None] * direction)[turn]
            p[al_out[turn]] = (anchor + l_out[:, None] * direction)[turn]

    def set_joint(self, j: int, kind: str) -> None:
        """Change the type of joint j (bezier) and make its handles obey it."""
        if self.kind != "bezier":
            raise PathError(f"joints: only bezier paths have joint types, this one is {self.kind}")
        if kind not in JOINT_TYPES:
            raise PathError(f"joints[{j}]: must be one of {', '.join(JOINT_TYPES)}, got {kind!r}")
        if not 0 <= j < len(self._joints):
            raise PathError(f"joints[{j}]: this path has {len(self._joints)} joint(s)")
        self._joints[j] = kind
        self._enforce_joint(j)
        self._rebuild()

    # -- evaluation -----------------------------------------------------

    def _locate(self, u) -> tuple[np.ndarray, np.ndarray]:
        """Global parameter → (segment index, local t); wraps if closed, clamps if open."""
        u = np.asarray(u, dtype=float)
        n = self._n_seg
        if self.closed:
            u = np.mod(u, n)
        else:
            u = np.clip(u, 0.0, n)
        seg = np.clip(np.floor(u).astype(np.intp), 0, n - 1)
        return seg, u - seg

    def _eval(self, seg: np.ndarray, t: np.ndarray, order: int = 0) -> np.ndarray:
        """Horner on the coefficients of segment ``seg`` at local ``t``; shape t.shape + (2,)."""
        c = self._coef[seg]  # (..., 4, 2)
        a, b, cc, d = c[..., 0, :], c[..., 1, :], c[..., 2, :], c[..., 3, :]
        s = t[..., None]
        if order == 0:
            return ((a * s + b) * s + cc) * s + d
        if order == 1:
            return (3.0 * a * s + 2.0 * b) * s + cc
        if order == 2:
            return 6.0 * a * s + 2.0 * b
        raise ValueError(f"derivative order must be 0, 1 or 2, got {order}")

    def point(self, u) -> np.ndarray:
        """Points at global parameters.

        Parameters
        ----------
        u : float or array, shape (...)
            In [0, n_seg]; wrapped for closed paths, clamped for open ones.

        Returns
        -------
        ndarray, shape (..., 2)
        """
        seg, t = self._locate(u)
        return self._eval(seg, t)

    def derivative(self, u, order: int = 1) -> np.ndarray:
        """dᵏp/duᵏ (order 1 or 2) at global parameters; shape (..., 2).

        At a joint (integer u) the segment starting there is used.
        """
        seg, t = self._locate(u)
        return self._eval(seg, t, order)

    # -- arc length -----------------------------------------------------

    def _speed(self, seg: np.ndarray, t: np.ndarray) -> np.ndarray:
        d = self._eval(seg, t, 1)
        return np.hypot(d[..., 0], d[..., 1])

    def _gl(self, seg: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Gauss–Legendre length of segment ``seg`` between local parameters a and b."""
        h = (b - a)[..., None]
        t = a[..., None] + h * _GL_NODES
        return (self._speed(seg[..., None], t) @ _GL_WEIGHTS) * h[..., 0]

    def _build_length_table(self) -> None:
        seg, a, b = self._initial_intervals()
        estimate = self._gl(seg, a, b)
        tol = _LENGTH_RTOL * max(float(estimate.sum()), np.finfo(float).tiny)
        kept_seg, kept_a, kept_b, kept_len = [], [], [], []
        whole = estimate
        for depth in range(_LENGTH_MAX_DEPTH + 1):
            mid = 0.5 * (a + b)
            left, right = self._gl(seg, a, mid), self._gl(seg, mid, b)
            halves = left + right
            done = np.abs(halves - whole) <= tol
            if depth == _LENGTH_MAX_DEPTH:
                done[:] = True
            kept_seg.append(seg[done])
            kept_a.append(a[done])
            kept_b.append(b[done])
            kept_len.append(halves[done])
            todo = ~done
            if not todo.any():
                break
            seg = np.concatenate([seg[todo], seg[todo]])
            a, b = np.concatenate([a[todo], mid[todo]]), np.concatenate([mid[todo], b[todo]])
            whole = np.concatenate([left[todo], right[todo]])
        seg = np.concatenate(kept_seg)
        a = np.concatenate(kept_a)
        order = np.lexsort((a, seg))
        self._iv_seg = seg[order]
        self._iv_a = a[order]
        self._iv_b = np.concatenate(kept_b)[order]
        self._iv_start = self._iv_seg + self._iv_a  # global u where each interval starts
        self._cum = np.concatenate([[0.0], np.cumsum(np.concatenate(kept_len)[order])])

    def _initial_intervals(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Uniform intervals per segment, also cut where the speed has an extremum.

        |p'(t)| has a kink where p'(t) = 0 (a cusp, or a line that turns back),
        which quadrature converges on only slowly; such points are minima of
        the speed, i.e. roots of p'·p'' (a cubic), so cutting there leaves every
        kink at an interval end. Vectorized over segments.
        """
        n = self._n_seg
        uniform = np.arange(1, _LENGTH_START_INTERVALS) / _LENGTH_START_INTERVALS
        roots = _speed_extrema(self._coef)  # (n, 3), NaN where there is none
        cuts = np.concatenate(
            [np.zeros((n, 1)), np.broadcast_to(uniform, (n, len(uniform))), roots,
             np.ones((n, 1))], axis=1)
        cuts.sort(axis=1)  # NaN sorts last
        # keep each distinct cut once (as np.unique would), in order
        keep = ~np.isnan(cuts)
        keep[:, 1:] &= cuts[:, 1:] != cuts[:, :-1]
        seg = np.repeat(np.arange(n), keep.sum(axis=1))
        edges = cuts[keep]
        inner = np.flatnonzero(seg[1:] == seg[:-1])  # consecutive edges of one segment
        return seg[inner], edges[inner], edges[inner + 1]

    def arc_length(self, u) -> np.ndarray:
        """Arc length from u = 0 to u (clamped to [0, n_seg]).

        Parameters
        ----------
        u : float or array, shape (...)

        Returns
        -------
        ndarray, shape (...)
        """
        u = np.clip(np.asarray(u, dtype=float), 0.0, self._n_seg)
        k = np.clip(np.searchsorted(self._iv_start, u, side="right") - 1, 0, len(self._iv_a) - 1)
        seg = self._iv_seg[k]
        t = np.clip(u - seg, 0.0, 1.0)
        return self._cum[k] + self._gl(seg, self._iv_a[k], np.maximum(t, self._iv_a[k]))

    def param_at_distance(self, s) -> np.ndarray:
        """Global parameter u whose arc length from the start is s (clamped to [0, length]).

        Safeguarded Newton in the table interval that brackets s; converges to
        about 1e-13 of the path length.

        Parameters
        ----------
        s : float or array, shape (...)

        Returns
        -------
        u : ndarray, shape (...)
        """
        s_arr = np.asarray(s, dtype=float)
        shape = s_arr.shape
        total = self.length
        s_flat = np.clip(s_arr.ravel(), 0.0, total)
        m = len(self._iv_a)
        k = np.clip(np.searchsorted(self._cum, s_flat, side="right") - 1, 0, m - 1)
        seg = self._iv_seg[k]
        lo, hi = self._iv_a[k].copy(), self._iv_b[k].copy()
        base = self._cum[k]
        width = self._cum[k + 1] - base
        frac = np.divide(s_flat - base, width, out=np.zeros_like(s_flat), where=width > 0)
        t = lo + frac * (hi - lo)
        a0 = self._iv_a[k]
        tol = 1e-13 * max(total, np.finfo(float).tiny)
        idx = np.flatnonzero(width > 0)
        for _ in range(60):
            if idx.size == 0:
                break
            ti, segi = t[idx], seg[idx]
            f = base[idx] + self._gl(segi, a0[idx], ti) - s_flat[idx]
            converged = np.abs(f) <= tol
            lo_i = np.where(f < 0.0, ti, lo[idx])
            hi_i = np.where(f > 0.0, ti, hi[idx])
            d = self._speed(segi, ti)
            newton = ti - np.divide(f, d, out=np.zeros_like(f), where=d > 0)
            ok = (d > 0) & (newton >= lo_i) & (newton <= hi_i)
            t_next = np.where(converged, ti, np.where(ok, newton, 0.5 * (lo_i + hi_i)))
            t[idx], lo[idx], hi[idx] = t_next, lo_i, hi_i
            moving = ~converged & (np.abs(t_next - ti) > 4.0 * np.finfo(float).eps)
            idx = idx[moving]
        return (seg + t).reshape(shape)

    def param_at_fraction(self, f) -> np.ndarray:
        """Global parameter at arc-length fraction f (wrapped to [0, 1) if closed, else clamped)."""
        f = np.asarray(f, dtype=float)
        f = np.mod(f, 1.0) if self.closed else np.clip(f, 0.0, 1.0)
        return self.param_at_distance(f * self.length)

    def point_at_fraction(self, f) -> np.ndarray:
        """Point at arc-length fraction f, for constant-speed travel; shape f.shape + (2,)."""
        return self.point(self.param_at_fraction(f))

    def tangent(self, u) -> np.ndarray:
        """Unit tangent at global parameters u; shape (..., 2).

        Where the derivative vanishes (a zero-length handle), the direction of
        a short chord around u inside the same segment is used; a path of
        zero length gets (1, 0).
        """
        seg, t = self._locate(u)
        d = self._eval(seg, t, 1)
        norm = np.hypot(d[..., 0], d[..., 1])
        flat = norm <= 1e-12 * self._scale
        if np.any(flat):
            h = 1e-6
            chord = self._eval(seg, np.minimum(t + h, 1.0)) - self._eval(
                seg, np.maximum(t - h, 0.0)
            )
            d = np.where(flat[..., None], chord, d)
            norm = np.hypot(d[..., 0], d[..., 1])
        out = np.divide(d, norm[..., None], out=np.zeros_like(d), where=norm[..., None] > 0)
        out[..., 0] = np.where(norm > 0, out[..., 0], 1.0)
        return out

    def normal(self, u) -> np.ndarray:
        """Unit left normal (tangent turned +90°, counter-clockwise); shape (..., 2)."""
        tan = self.tangent(u)
        return np.stack([-tan[..., 1], tan[..., 0]], axis=-1)

    def tangent_at_fraction(self, f) -> np.ndarray:
        """Unit tangent at arc-length fraction f; shape f.shape + (2,)."""
        return self.tangent(self.param_at_fraction(f))

    def normal_at_fraction(self, f) -> np.ndarray:
        """Unit left normal at arc-length fraction f; shape f.shape + (2,)."""
        return self.normal(self.param_at_fraction(f))

    # -- drawing and picking ---------------------------------------------

    def flatten(self, tolerance: float) -> np.ndarray:
        """Polyline within ``tolerance`` of the curve (adaptive subdivision).

        A piece is accepted once both inner control points lie within the
        tolerance of its chord: the piece then lies in their convex hull, so
        every curve point is within the tolerance of the chord. All vertices
        are on the curve. Closed paths end with the first point repeated.

        Parameters
        ----------
        tolerance : float, > 0 (world units)

        Returns
        -------
        ndarray, shape (m, 2)
        """
        tolerance = float(tolerance)
        if not tolerance > 0.0 or not math.isfinite(tolerance):
            raise ValueError(f"flatten: tolerance must be a positive number, got {tolerance!r}")
        ctrl = self._bez
        seg = np.arange(self._n_seg)
        t0 = np.zeros(self._n_seg)
        width = 1.0
        out_seg, out_t, out_pt = [], [], []
        for depth in range(_FLATTEN_MAX_DEPTH + 1):
            q0, q3 = ctrl[:, 0], ctrl[:, 3]
            dist = np.maximum(
                _distance_to_chord(ctrl[:, 1], q0, q3), _distance_to_chord(ctrl[:, 2], q0, q3)
            )
            flat = dist <= tolerance
            if depth == _FLATTEN_MAX_DEPTH:
                flat[:] = True
            out_seg.append(seg[flat])
            out_t.append(t0[flat])
            out_pt.append(q0[flat])
            rest = ~flat
            if not rest.any():
                break
            left, right = bases.split_bezier(ctrl[rest], 0.5)
            width *= 0.5
            ctrl = np.concatenate([left, right])
            seg = np.concatenate([seg[rest], seg[rest]])
            t0 = np.concatenate([t0[rest], t0[rest] + width])
        seg = np.concatenate(out_seg)
        t0 = np.concatenate(out_t)
        pts = np.concatenate(out_pt)
        order = np.lexsort((t0, seg))
        return np.concatenate([pts[order], self._bez[-1:, 3]])

    def closest_point(self, p) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The point of the path nearest to p.

        Branch and bound: the path is cut into 24 pieces per segment; a piece
        whose control-point box is farther than the best distance found so far
        cannot hold the answer and is dropped, the others are refined by
        safeguarded Newton on (B(t) − p)·B'(t) = 0 inside the piece and then
        halved, a few times over. The piece holding the true nearest point is
        never dropped, so a small loop between samples is not missed.

        Parameters
        ----------
        p : array, shape (2,) or (m, 2)

        Returns
        -------
        u : float or ndarray, shape (m,)
            Global parameter (in [0, n_seg), closed; [0, n_seg], open).
        point : ndarray, shape (2,) or (m, 2)
        distance : float or ndarray, shape (m,)
        """
        q = np.asarray(p, dtype=float)
        single = q.ndim == 1
        q = np.atleast_2d(q)
        if q.ndim != 2 or q.shape[-1] != 2:
            raise ValueError(f"closest_point: points must have shape (2,) or (m, 2), got {q.shape}")
        m = len(q)
        n = self._n_seg
        # upper bound: the nearest sample (piece end points)
        d_samples = np.hypot(*(q[:, None, None, :] - self._pick_xy[None]).transpose(3, 0, 1, 2))
        flat = d_samples.reshape(m, -1)
        k_best = np.argmin(flat, axis=1)
        best = flat[np.arange(m), k_best]
        best_seg = k_best // (_PICK_SAMPLES + 1)
        best_t = (k_best % (_PICK_SAMPLES + 1)) / _PICK_SAMPLES
        # every (query, piece) pair to start with
        width = 1.0 / _PICK_SAMPLES
        slack = 1e-12 * max(1.0, float(np.abs(self._pick_xy).max()), float(np.abs(q).max()))
        rows = np.repeat(np.arange(m), n * _PICK_SAMPLES)
        seg = np.tile(np.repeat(np.arange(n), _PICK_SAMPLES), m)
        t0 = np.tile(np.tile(np.arange(_PICK_SAMPLES) * width, n), m)
        for level in range(_PICK_LEVELS):
            ctrl = self._piece_control_points(seg, t0, width)
            lo_box, hi_box = ctrl.min(axis=1), ctrl.max(axis=1)
            gap = np.maximum(np.maximum(lo_box - q[rows], q[rows] - hi_box), 0.0)
            # The slack is absolute too: for a point on the curve ``best`` is ~0 and
            # the rounding of a piece's box (~1e-16 of the coordinates) would drop
            # the very piece that holds it.
            keep = np.hypot(gap[:, 0], gap[:, 1]) <= best[rows] * (1 + 1e-12) + slack
            rows, seg, t0 = rows[keep], seg[keep], t0[keep]
            if rows.size == 0:
                break
            t = self._refine_closest(seg, t0 + 0.5 * width, t0.copy(), t0 + width, q[rows])
            dist = np.hypot(*(self._eval(seg, t) - q[rows]).T)
            order = np.lexsort((dist, rows))
            first = order[np.flatnonzero(np.r_[True, np.diff(rows[order]) != 0])]
            r = rows[first]
            better = dist[first] < best[r]
            r = r[better]
            best[r], best_seg[r], best_t[r] = (
                dist[first][better],
                seg[first][better],
                t[first][better],
            )
            if level + 1 < _PICK_LEVELS:  # halve the surviving pieces
                width *= 0.5
                rows = np.concatenate([rows, rows])
                seg = np.concatenate([seg, seg])
                t0 = np.concatenate([t0, t0 + width])
        u_best = best_seg + best_t
        if self.closed:
            u_best = np.mod(u_best, n)
        pt = self._eval(best_seg, best_t)
        if single:
            return float(u_best[0]), pt[0], float(best[0])
        return u_best, pt, best

    def _piece_control_points(self, seg: np.ndarray, a: np.ndarray, w: float) -> np.ndarray:
        """Bézier control points of segment ``seg`` restricted to [a, a + w]; shape (k, 4, 2)."""
        c = self._coef[seg]
        s = a[:, None]
        # Taylor coefficients of p(a + w·s) in s, then power → Bézier
        d0 = ((c[:, 0] * s + c[:, 1]) * s + c[:, 2]) * s + c[:, 3]
        d1 = ((3 * c[:, 0] * s + 2 * c[:, 1]) * s + c[:, 2]) * w
        d2 = (3 * c[:, 0] * s + c[:, 1]) * w * w
        d3 = c[:, 0] * w**3
        return np.stack([d0, d0 + d1 / 3, d0 + (2 * d1 + d2) / 3, d0 + d1 + d2 + d3], axis=1)

    def _refine_closest(self, seg, t, lo, hi, target) -> np.ndarray:
        """Safeguarded Newton on g(t) = (B(t) − target)·B'(t) within [lo, hi] of segment seg."""
        for _ in range(40):
            diff = self._eval(seg, t) - target
            d1 = self._eval(seg, t, 1)
            d2 = self._eval(seg, t, 2)
            g = (diff * d1).sum(-1)
            gp = (d1 * d1).sum(-1) + (diff * d2).sum(-1)
            # g < 0: the distance still shrinks ahead of t, the minimum lies above
            lo = np.where(g < 0.0, t, lo)
            hi = np.where(g > 0.0, t, hi)
            newton = t - np.divide(g, gp, out=np.zeros_like(g), where=gp > 0)
            ok = (gp > 0) & (newton >= lo) & (newton <= hi)
            t_next = np.where(g == 0.0, t, np.where(ok, newton, 0.5 * (lo + hi)))
            if np.all(np.abs(t_next - t) <= 4.0 * np.finfo(float).eps):
                return t_next
            t = t_next
        return t

    def control_polygon(self) -> np.ndarray:
        """Polyline through every segment's Bézier control points, shape (3·n_seg + 1, 2).

        Closed paths end with their first point repeated.
        """
        return np.concatenate([self._bez[:, :3].reshape(-1, 2), self._bez[-1:, 3]])

    # -- editing ----------------------------------------------------------

    def editable_points(self) -> np.ndarray:
        """Points the editor can drag, shape (m, 2); indices are those of `move_point`.

        bezier: the control points. hermite: the knots, then one tangent
        handle per knot drawn at knot + tangent/3 (where the Bézier handle
        lies). catmull_rom: the knots.
        """
        if self.kind == "hermite":
            return np.concatenate([self._points, self._points + self._tangents / 3.0])
        return self._points.copy()

    def editable_roles(self) -> list[str]:
        """``"anchor"`` or ``"handle"`` for each of `editable_points`."""
        if self.kind == "bezier":
            return ["anchor" if i % 3 == 0 else "handle" for i in range(len(self._points))]
        if self.kind == "hermite":
            return ["anchor"] * len(self._points) + ["handle"] * len(self._points)
        return ["anchor"] * len(self._points)

    def handle_lines(self) -> np.ndarray:
        """Line segments anchor → handle for drawing, shape (k, 2, 2)."""
        roles = self.editable_roles()
        pts = self.editable_points()
        lines = []
        n = len(self._points)
        for i, role in enumerate(roles):
            if role != "handle":
                continue
            if self.kind == "hermite":
                anchor = i - n
            else:
                anchor = (i - 1) if i % 3 == 1 else (i + 1) % n
            lines.append([pts[anchor], pts[i]])
        return np.array(lines, dtype=float).reshape(-1, 2, 2)

    def move_point(self, index: int, xy) -> None:
        """Drag editable point ``index`` to ``xy``, keeping the joint rules.

        bezier: moving an anchor carries its two handles along; moving a
        handle at a ``smooth`` joint mirrors the opposite handle (same
        length), at an ``aligned`` joint turns it to stay opposite (its
        length kept), at a ``corner`` leaves it. hermite: knots move with
        their tangents; a tangent handle sets tangent = 3·(xy − knot).
        catmull_rom: knots.
        """
        n_editable = len(self.editable_points())
        if isinstance(index, bool) or not isinstance(index, (int, np.integer)):
            raise PathError(f"move_point: index must be an integer, got {index!r}")
        if not 0 <= index < n_editable:
            raise PathError(f"move_point: index {index} out of range 0..{n_editable - 1}")
        xy = np.asarray(xy, dtype=float)
        if xy.shape != (2,) or not np.all(np.isfinite(xy)):
            raise PathError(f"move_point: position must be two finite numbers, got {xy!r}")
        if np.abs(xy).max() > MAX_COORDINATE:
            raise PathError(f"move_point: position must be within ±{MAX_COORDINATE:g}, got {xy!r}")
        p = self._points
        n = len(p)
        if self.kind == "hermite":
            if index < n:
                p[index] = xy
            else:
                self._tangents[index - n] = 3.0 * (xy - p[index - n])
        elif self.kind == "catmull_rom":
            p[index] = xy
        elif index % 3 == 0:
            delta = xy - p[index]
            for i in (index - 1, index, index + 1):
                if self.closed or 0 <= i < n:
                    p[i % n] += delta
        else:
            self._move_handle(index, xy)
        self._rebuild()

    def split_segment(self, u: float) -> int:
        """Insert an anchor at global parameter u without changing the shape (bezier).

        The segment is split by de Casteljau; the new joint is ``aligned``
        (the two new handles are collinear, their lengths in the ratio
        t : 1 − t). The shape is kept exactly unless a neighbouring joint is
        ``smooth``: its handles are mirrored again, since the halves' speeds
        no longer match it. Returns the index of the new anchor in `points`.
        """
        if self.kind != "bezier":
            raise PathError(
                f"split_segment: only bezier paths can be split, this one is {self.kind}"
            )
        seg, t = self._locate(np.asarray(u, dtype=float))
        seg, t = int(seg), float(t)
        if t <= 1e-9 or t >= 1.0 - 1e-9:
            raise PathError(f"split_segment: u = {u} is at an anchor already")
        left, right = bases.split_bezier(self._bez[seg : seg + 1], t)
        start = 3 * seg
        new = np.concatenate([left[0, 1:3], left[0, 3:4], right[0, 1:3]])  # h, h, anchor, h, h
        pts = self._points
        # for the closing segment of a closed path the tail is empty (it ends at point 0)
        self._points = np.concatenate([pts[: start + 1], new, pts[start + 3 :]])
        self._joints.insert(seg, "aligned")
        self._n_seg += 1
        # The halves run at t and 1 − t of the old speed, so a smooth joint next to
        # them loses its equal handle lengths: mirror it again (a small local change).
        for j in (seg - 1, seg + 1):
            if self.closed:
                j %= len(self._joints)
            if 0 <= j < len(self._joints) and j != seg:
                self._enforce_joint(j)
        self._rebuild()
        return start + 3

    def _move_handle(self, index: int, xy: np.ndarray) -> None:
        p = self._points
        n = len(p)
        if index % 3 == 1:
            anchor, opposite = index - 1, index - 2
        else:
            anchor, opposite = (index + 1) % n, (index + 2) % n
        p[index] = xy
        is_joint = self.closed or 0 < anchor < n - 1
        if not is_joint:
            return
        j = (anchor // 3 - 1) % len(self._joints)
        kind = self._joints[j]
        opposite %= n
        if kind == "smooth":
            p[opposite] = 2.0 * p[anchor] - xy
        elif kind == "aligned":
            direction, norm = _unit(xy - p[anchor])
            if norm > 0.0:
                length = float(np.hypot(*(p[opposite] - p[anchor])))
                p[opposite] = p[anchor] - length * direction

    def __repr__(self) -> str:
        closed = ", closed" if self.closed else ""
        return f"<Path2D {self.kind}, {self._n_seg} segment(s){closed}, length {self.length:.6g}>"


def _speed_extrema(coef: np.ndarray) -> np.ndarray:
    """Roots in (0, 1) of p'·p'' for each segment, shape (n_seg, 3), NaN-padded.

    p'·p'' = 18|a|² t³ + 18 a·b t² + (4|b|² + 6 a·c) t + 2 b·c for the power
    coefficients a, b, c (rows t³, t², t). Each segment is first scaled by a
    power of two (exact), so that the products cannot overflow for large
    coordinates; the roots are the eigenvalues of the same companion matrices
    ``np.roots`` would build, batched by degree.
    """
    n = len(coef)
    out = np.full((n, 3), np.nan)
    size = np.abs(coef[:, :3]).max(axis=(1, 2))
    exponent = np.frexp(np.where(size > 0, size, 1.0))[1]
    c = np.ldexp(coef[:, :3], -exponent[:, None, None])
    a, b, cc = c[:, 0], c[:, 1], c[:, 2]

    def dot(u, v):
        return u[:, 0] * v[:, 0] + u[:, 1] * v[:, 1]

    poly = np.stack([18 * dot(a, a), 18 * dot(a, b), 4 * dot(b, b) + 6 * dot(a, cc),
                     2 * dot(b, cc)], axis=1)
    big = np.abs(poly) > 1e-14 * np.abs(poly).max(axis=1, keepdims=True)
    nonzero = poly != 0.0
    lead = np.argmax(big, axis=1)  # first coefficient that counts
    last = 3 - np.argmax(nonzero[:, ::-1], axis=1)  # trailing zeros give roots at 0
    for first in range(3):
        for final in range(first + 1, 4):
            rows = np.flatnonzero(big.any(axis=1) & (lead == first) & (last == final))
            if not len(rows):
                continue
            p = poly[rows, first:final + 1]
            degree = final - first
            companion = np.zeros((len(rows), degree, degree))
            companion[:, 0, :] = -p[:, 1:] / p[:, :1]
            if degree > 1:
                companion[:, np.arange(1, degree), np.arange(degree - 1)] = 1.0
            roots = np.linalg.eigvals(companion)
            real = roots.real
            ok = (np.abs(roots.imag) <= 1e-12) & (real > 1e-9) & (real < 1 - 1e-9)
            out[rows[:, None], np.arange(degree)] = np.where(ok, real, np.nan)
    return out


def _distance_to_chord(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from points p to the line segments a–b; all (k, 2) → (k,)."""
    ab = b - a
    denom = (ab * ab).sum(-1)
    s = np.divide(((p - a) * ab).sum(-1), denom, out=np.zeros(len(p)), where=denom > 0)
    s = np.clip(s, 0.0, 1.0)
    d = p - (a + s[:, None] * ab)
    return np.hypot(d[:, 0], d[:, 1])
