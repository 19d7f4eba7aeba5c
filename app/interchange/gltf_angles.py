"""Angles for glTF nodes: quaternions about +z and rotations read back from matrices.

glTF rotates with unit quaternions; a document turns about +z by an angle
that may wind past ±180°. Angles taken from matrices (a path rider's
orientation, an auto stretch split into two nodes) are defined only modulo a
period, so :class:`BranchReference` keeps them continuous over time however
the resampler samples them. :class:`VelocityStretch` and :class:`StretchSplit`
turn an auto-stretched object's matrix into the rotations and scales of two
TRS nodes.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from app.limits import frame_count


def quaternions(degrees: np.ndarray) -> np.ndarray:
    """Unit quaternions (x, y, z, w) of rotations about +z, (n,) degrees → (n, 4)."""
    half = np.radians(np.asarray(degrees, dtype=np.float64)) / 2
    zeros = np.zeros_like(half)
    return np.stack([zeros, zeros, np.sin(half), np.cos(half)], axis=-1)


def lerp_angle_columns(degrees: np.ndarray) -> np.ndarray:
    """(θ, sin θ/2, cos θ/2) per angle, (n,) degrees → (n, 3).

    Interpolated linearly between two keys, column 0 is what slerp plays (for
    a turn about one axis, slerp is linear in the angle, the short way while
    the keys are less than 180° apart) and columns 1–2 are the z and w of the
    normalised linear quaternion blend (nlerp) that Blender plays, so
    :func:`slerp_nlerp_error` can hold a LINEAR sampler to both at once.
    """
    half = np.radians(np.asarray(degrees, dtype=np.float64)) / 2
    return np.stack([np.asarray(degrees, dtype=np.float64), np.sin(half), np.cos(half)],
                    axis=-1)


def slerp_nlerp_error(true: np.ndarray, approx: np.ndarray) -> np.ndarray:
    """Degrees between the true angle and the worse of slerp and nlerp playback.

    ``true`` and ``approx`` are :func:`lerp_angle_columns` rows, ``approx``
    linearly interpolated between keys (m, 3) → (m,).
    """
    by_slerp = np.abs(true[:, 0] - approx[:, 0])
    shown = 2.0 * np.arctan2(approx[:, 1], approx[:, 2])  # nlerp's angle (the norm cancels)
    by_nlerp = np.abs(np.degrees(np.angle(np.exp(1j * (np.radians(true[:, 0]) - shown)))))
    return np.maximum(by_slerp, by_nlerp)


def quaternion_angle_error(true: np.ndarray, approx: np.ndarray) -> np.ndarray:
    """Angle in degrees between rotations about z, as a player shows them (normalised)."""
    a_true = np.arctan2(true[:, 2], true[:, 3])
    a_approx = np.arctan2(approx[:, 2], approx[:, 3])
    diff = np.angle(np.exp(2j * (a_true - a_approx)))  # wrap the full angle to ±π
    return np.abs(np.degrees(diff))


def inverse_2x2(m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inverses of the (n, 2, 2) matrices ``m`` and which of them exist.

    A matrix is singular here when its determinant is below 1e-12 of its
    squared size (a scale of 0, or nearly): its inverse is returned as the
    identity, and ``ok`` is False for it, so that callers decide what a
    collapsed transform means instead of failing on ``Singular matrix``.
    """
    a, b, c, d = m[:, 0, 0], m[:, 0, 1], m[:, 1, 0], m[:, 1, 1]
    det = a * d - b * c
    size2 = a * a + b * b + c * c + d * d
    ok = np.abs(det) > 1e-12 * size2
    safe = np.where(ok, det, 1.0)
    inv = np.empty_like(m)
    inv[:, 0, 0], inv[:, 0, 1] = np.where(ok, d / safe, 1.0), np.where(ok, -b / safe, 0.0)
    inv[:, 1, 0], inv[:, 1, 1] = np.where(ok, -c / safe, 0.0), np.where(ok, a / safe, 1.0)
    return inv, ok


# Samples per frame of the dense references that pick an angle's branch.
REFERENCE_SAMPLES_PER_FRAME = 16


@dataclass
class BranchReference:
    """A densely sampled, unwrapped angle that picks the branch (mod ``period``) of
    angles computed at any frames, so a channel's angle function is continuous
    however the resampler calls it (quaternions of θ and θ + 360° differ in sign)."""

    frames: np.ndarray
    angles: np.ndarray
    period: float

    @classmethod
    def build(cls, raw: Callable[[np.ndarray], np.ndarray], start: float, end: float,
              period: float, valid: Callable[[np.ndarray], np.ndarray] | None = None):
        # Checked before allocating (the range, not the frame either side of it).
        frame_count(start, end, 1.0 / REFERENCE_SAMPLES_PER_FRAME,
                    f"the angle reference over frames {start:g}-{end:g}")
        n = int(np.ceil((end - start + 2) * REFERENCE_SAMPLES_PER_FRAME)) + 1
        frames = np.linspace(start - 1.0, end + 1.0, n)
        angles = np.asarray(raw(frames), dtype=np.float64)
        if valid is not None:
            # Where the angle means nothing (an isotropic stretch), turn steadily from
            # the last good angle to the next, the short way: no jump for the keys to
            # ramp over (the ends hold the nearest good one).
            ok = np.asarray(valid(frames), dtype=bool)
            if ok.any():
                good = np.flatnonzero(ok)
                turned = np.unwrap(angles[good], period=period)
                return cls(frames, np.interp(np.arange(n), good, turned), period)
            # meaningless throughout (a shape scaled to nothing): any angle will do
            angles = np.zeros(n)
        return cls(frames, np.unwrap(angles, period=period), period)

    def reference(self, frames: np.ndarray) -> np.ndarray:
        return np.interp(frames, self.frames, self.angles)

    def align(self, frames: np.ndarray, raw: np.ndarray) -> np.ndarray:
        ref = self.reference(frames)
        return raw + self.period * np.round((ref - raw) / self.period)


class StretchSplit:
    """Local matrices with auto stretch (a general 2×2, shear included) as two TRS nodes.

    ``M = R(ω) · K`` (polar decomposition, det > 0) and ``K = R(γ) · diag(k_γ, k_⊥)
    · R(−γ)``; the outer node gets rotation ω + γ and scale (k_γ, k_⊥), the inner
    one rotation −γ. γ is continued through isotropic moments (Rellich's
    choice: eigenvalues keep their eigenvectors rather than their order).
    """

    def __init__(self, local: Callable[[np.ndarray], np.ndarray], start: float, end: float):
        self.local = local
        self.omega_ref = BranchReference.build(lambda f: self._parts(f)[0], start, end, 360.0)
        self.gamma_ref = BranchReference.build(lambda f: self._parts(f)[1], start, end, 90.0,
                                               valid=lambda f: self._parts(f)[4])

    def _parts(self, frames: np.ndarray):
        m = self.local(frames)[:, :2, :2]
        a, b, c, d = m[:, 0, 0], m[:, 0, 1], m[:, 1, 0], m[:, 1, 1]
        omega = np.arctan2(c - b, a + d)
        co, so = np.cos(omega), np.sin(omega)
        # K = R(−ω) · M, symmetric positive definite for det M > 0.
        p = co * a + so * c
        r = 0.5 * ((co * b + so * d) + (-so * a + co * c))
        q = -so * b + co * d
        gamma = 0.5 * np.arctan2(2 * r, p - q)
        mean, radius = 0.5 * (p + q), np.hypot(0.5 * (p - q), r)
        anisotropic = radius > 1e-9 * np.maximum(np.abs(mean), 1e-300)
        return np.degrees(omega), np.degrees(gamma), mean + radius, mean - radius, anisotropic

    def __call__(self, frames: np.ndarray):
        """(outer rotation °, outer scale (n, 3), inner rotation °, inner scale) at ``frames``."""
        omega, gamma_raw, k_big, k_small, ok = self._parts(frames)
        omega = self.omega_ref.align(frames, omega)
        ref = self.gamma_ref.reference(frames)
        # γ is defined mod 90° once the eigenvalues may swap: an odd number of
        # quarter turns from the larger eigenvector puts the smaller one along γ.
        quarter = np.round((ref - gamma_raw) / 90.0)
        gamma = np.where(ok, gamma_raw + 90.0 * quarter, ref)
        odd = (np.abs(quarter) % 2 == 1) & ok
        along = np.where(odd, k_small, k_big)
        across = np.where(odd, k_big, k_small)
        scale = np.column_stack([along, across, np.ones(len(frames))])
        return omega + gamma, scale, -gamma, np.ones((len(frames), 3))


class VelocityStretch:
    """Auto stretch under a parent that only rotates and scales uniformly (or none).

    The world stretch ``S = R(ψ) · diag(a, 1/a) · R(−ψ)`` (a along the velocity)
    then reads in the parent's frame as the same stretch turned by the parent's
    angle ρ, so the chain is: outer node rotation ψ − ρ and scale (a, 1/a), inner
    node rotation θ − (ψ − ρ) and the object's own scale. Every channel stays as
    smooth as the motion (unlike a polar decomposition, which kinks where the
    combined matrix is nearly isotropic). ψ is taken from the matrices, not
    recomputed from velocities, so it is whatever the scene applied.
    """

    def __init__(self, world, own, start: float, end: float):
        # frames → (W, P): the object's world matrix as if its own scale were 1 (the
        # stretch depends only on how its anchor moves and on its squash, and so stays
        # measurable when the object is scaled to 0), and its parent's; frames → (θ °,
        # scale (n, 3), squash q (n,)): W = stretch · P · R(θ) · diag(1/q, q).
        self.world, self.own = world, own
        self.ref = BranchReference.build(lambda f: self._parts(f)[0], start, end, 180.0,
                                         valid=lambda f: self._parts(f)[3])

    @staticmethod
    def applies(parent_world: np.ndarray) -> bool:
        """True when the parent's linear parts (n, 3, 3) are all similarities."""
        a = parent_world[:, :2, :2]
        gram = np.einsum("nki,nkj->nij", a, a)
        scale2 = 0.5 * (gram[:, 0, 0] + gram[:, 1, 1])
        off = np.abs(gram[:, 0, 1]) + np.abs(gram[:, 0, 0] - gram[:, 1, 1])
        return bool(np.all(off <= 1e-9 * np.maximum(scale2, 1e-300)))

    def _parts(self, frames: np.ndarray):
        world, parent = self.world(frames)
        theta, scale, squash = self.own(frames)
        r = np.radians(theta)
        turn = np.zeros((len(frames), 2, 2))  # R(θ) · diag(1/q, q)
        turn[:, 0, 0], turn[:, 0, 1] = np.cos(r) / squash, -np.sin(r) * squash
        turn[:, 1, 0], turn[:, 1, 1] = np.sin(r) / squash, np.cos(r) * squash
        inverse, regular = inverse_2x2(parent[:, :2, :2] @ turn)
        # Under a parent scaled to nothing the object is a point: no stretch shows.
        stretch = np.where(regular[:, None, None], world[:, :2, :2] @ inverse, np.eye(2))
        p, q = stretch[:, 0, 0], stretch[:, 1, 1]
        sym = 0.5 * (stretch[:, 0, 1] + stretch[:, 1, 0])
        mean, radius = 0.5 * (p + q), np.hypot(0.5 * (p - q), sym)
        psi = np.degrees(0.5 * np.arctan2(2 * sym, p - q))
        rho = np.degrees(np.arctan2(parent[:, 1, 0], parent[:, 0, 0]))
        valid = regular & (radius > 1e-9 * np.maximum(np.abs(mean), 1e-300))
        return psi - rho, mean + radius, mean - radius, valid, theta, scale

    def __call__(self, frames: np.ndarray):
        """(outer rotation °, outer scale (n, 3), inner rotation °, inner scale (n, 3))."""
        phi_raw, along, across, valid, theta, scale = self._parts(frames)
        ref = self.ref.reference(frames)
        phi = np.where(valid, self.ref.align(frames, phi_raw), ref)
        outer_scale = np.column_stack([along, across, np.ones(len(frames))])
        return phi, outer_scale, theta - phi, scale

