"""Secondary motion: damped springs integrated with a fixed substep (pure numpy).

Two kinds of body, both driven by the keyed (and parented, and IK) motion:

* a **point** (an object's location): the shown position is the driven one
  plus an offset ``o`` that obeys, in world units and seconds,

      o'' = −inertia·p''(t) − (strength/mass)·o − c·o' + (wind, −gravity)

  with ``p`` the driven point.  ``inertia`` 1 is a free mass on a spring (it
  lags when ``p`` accelerates and overshoots when it stops), 0 follows ``p``
  rigidly;  gravity and wind are accelerations.
* a **bone** (its rotation): a mass at the tail on a rotational spring about
  the head; the offset angle ``θ`` from the driven direction ``a`` obeys

      θ'' = −inertia·(a'' + h''·n/L) − (strength/mass)·θ − c·θ' + (wind, −gravity)·n/L

  with ``h`` the driven head, ``L`` the bone's length and ``n`` the unit normal
  of the shown direction ``a + θ`` (the torque of the head's acceleration and
  of the constant forces on the tail mass).  A child bone is driven by its
  parent's *shown* pose, so a chain whips.

Integration (Spine 4.2's physics constraint scheme): semi-implicit Euler with a
fixed step ``dt = 1/step`` seconds from ``frame_start``: the velocity takes
the acceleration, the position takes the new velocity, then the velocity is
multiplied by ``damping^(60·dt)`` (so ``c = −60·ln damping``).  The driver's
second derivative is the change of its velocity over consecutive substeps,
so the body starts at rest relative to its driver at ``frame_start``.  A frame
between two substeps takes the linear blend of their states.  Every state is
a function of the substep index alone: see :class:`Trajectory`, the cache
that makes any frame cost a look-up and any order of evaluation give the
same result.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from app.limits import MAX_PHYSICS_SUBSTEPS

#: The fields of a physics settings record, in the format's order.
SETTINGS_FIELDS = ("inertia", "strength", "damping", "mass", "gravity", "wind", "step")


@dataclass(frozen=True)
class SpringParams:
    """Per-body spring constants as arrays of N bodies (from settings records)."""

    inertia: np.ndarray
    stiffness: np.ndarray  # strength / mass, 1/s²
    damping: np.ndarray  # 0..1, per 1/60 s
    gravity: np.ndarray
    wind: np.ndarray

    @classmethod
    def from_settings(cls, settings) -> SpringParams:
        def column(name):
            return np.array([float(getattr(s, name)) for s in settings], dtype=np.float64)

        return cls(inertia=column("inertia"), stiffness=column("strength") / column("mass"),
                   damping=column("damping"), gravity=column("gravity"), wind=column("wind"))

    def decay(self, dt: float) -> np.ndarray:
        """The velocity factor of one substep, ``damping^(60·dt)``."""
        return np.power(self.damping, 60.0 * dt)


def substep_count(frame: float, frame_start: float, fps: float, rate: float) -> float:
    """How many substeps (fractional) lie between ``frame_start`` and ``frame``."""
    return (frame - frame_start) / fps * rate


# --------------------------------------------------------------------------
# points (object locations)
# --------------------------------------------------------------------------


@dataclass
class PointState:
    """The state of N point springs after some substep: offsets, velocities, driver."""

    offset: np.ndarray  # (N, 2)
    velocity: np.ndarray  # (N, 2)
    driver: np.ndarray  # (N, 2) driven point at that substep
    driver_velocity: np.ndarray  # (N, 2) over the substep that ended there

    @classmethod
    def at_rest(cls, driver: np.ndarray) -> PointState:
        driver = np.asarray(driver, dtype=np.float64)
        zeros = np.zeros_like(driver)
        return cls(zeros.copy(), zeros.copy(), driver.copy(), np.full_like(driver, np.nan))


def step_points(state: PointState, drivers: np.ndarray, params: SpringParams,
                dt: float) -> tuple[np.ndarray, PointState]:
    """Advance N point springs over the driver positions of the next substeps.

    Parameters
    ----------
    state : the state at the substep before ``drivers[0]``
    drivers : (K, N, 2) driven points at the next K substeps

    Returns
    -------
    offsets (K, N, 2) at those substeps, and the state after the last one.
    """
    drivers = np.asarray(drivers, dtype=np.float64)
    offsets = np.empty_like(drivers)
    o, v = state.offset.copy(), state.velocity.copy()
    p, vp = state.driver.copy(), state.driver_velocity.copy()
    decay = params.decay(dt)[:, None]
    inertia = params.inertia[:, None]
    stiffness = params.stiffness[:, None]
    force = np.stack([params.wind, -params.gravity], axis=1)
    for k in range(len(drivers)):
        velocity = (drivers[k] - p) / dt
        # the first substep has no earlier driver velocity: no jolt at the start
        change = np.where(np.isnan(vp), 0.0, velocity - vp)
        v += -inertia * change + dt * (force - stiffness * o)
        o += v * dt
        v *= decay
        p, vp = drivers[k], velocity
        offsets[k] = o
    return offsets, PointState(o, v, p.copy(), vp.copy())


# --------------------------------------------------------------------------
# bones (rotation about the head)
# --------------------------------------------------------------------------


@dataclass
class BoneState:
    """The state of an armature's physics bones after some substep."""

    angle: np.ndarray  # (P,) offset θ of each physics bone
    velocity: np.ndarray  # (P,)
    driven_angle: np.ndarray  # (P,) driven direction a
    driven_head: np.ndarray  # (P, 2)
    angle_rate: np.ndarray  # (P,) a' over the substep that ended here (nan: none yet)
    head_velocity: np.ndarray  # (P, 2)


class BoneChains:
    """The physics bones of one armature and how their shown poses compose.

    Parameters
    ----------
    parents : parent index of each bone (parents first), -1 for roots
    physics : index into ``settings`` for each physics bone, None otherwise
    settings : the physics settings records of the physics bones
    lengths : rest length of each bone
    """

    def __init__(self, parents, physics, settings, lengths):
        self.parents = list(parents)
        self.slot = list(physics)
        self.params = SpringParams.from_settings(settings)
        self.lengths = [float(v) for v in lengths]
        # bones whose shown pose differs from the driven one: physics bones
        # and everything below them
        self.affected = []
        moved = [False] * len(self.parents)
        depth = [0] * len(self.parents)
        for j, p in enumerate(self.parents):
            moved[j] = self.slot[j] is not None or (p >= 0 and moved[p])
            depth[j] = depth[p] + 1 if p >= 0 else 0
            if moved[j]:
                self.affected.append(j)
        # the affected bones by depth level: (bones, which are physics bones, their slots)
        self._levels = []
        for d in sorted({depth[j] for j in self.affected}):
            level = np.array([j for j in self.affected if depth[j] == d], dtype=np.intp)
            own = np.array([self.slot[j] is not None for j in level])
            slots = np.array([self.slot[j] for j in level if self.slot[j] is not None],
                             dtype=np.intp)
            self._levels.append((level, own, slots))
        # the same for :meth:`shown`, in positions of ``self._order`` (the affected bones
        # level after level, so that a level is a slice): per level (start, stop, parent
        # positions, has, mine), with the common cases marked (has None: every bone's parent
        # is affected, False: none is; mine True: every bone is a physics bone, None: none
        # is) so that a frame pays for no masks it does not need
        self._order = np.concatenate([level for level, _, _ in self._levels]) \
            if self._levels else np.zeros(0, dtype=np.intp)
        where = {int(j): i for i, j in enumerate(self._order)}
        physics_positions, self._shown_levels = [], []
        start = 0
        for level, own, _slots in self._levels:
            stop = start + len(level)
            up = np.array([where.get(self.parents[j], -1) for j in level], dtype=np.intp)
            has = up >= 0
            physics_positions += [start + i for i in np.flatnonzero(own)]
            self._shown_levels.append((
                start, stop, np.maximum(up, 0),
                None if has.all() else (False if not has.any() else has),
                True if own.all() else (None if not own.any() else own)))
            start = stop
        self._physics_positions = np.array(physics_positions, dtype=np.intp)
        self._physics_slots = np.array([self.slot[j] for j in
                                        self._order[self._physics_positions]], dtype=np.intp)
        self.parents = np.asarray(self.parents, dtype=np.intp)
        self.lengths_array = np.asarray(self.lengths, dtype=np.float64)

    def rest_state(self, worlds: np.ndarray) -> BoneState:
        """At rest with the driven pose ``worlds`` (n_bones, 3, 3) at ``frame_start``."""
        n = len(self.params.inertia)
        angle, head = np.zeros(n), np.zeros((n, 2))
        for j, slot in enumerate(self.slot):
            if slot is not None:
                angle[slot] = math.atan2(worlds[j, 1, 0], worlds[j, 0, 0])
                head[slot] = worlds[j, :2, 2]
        nan = np.full(n, np.nan)
        return BoneState(np.zeros(n), np.zeros(n), angle, head, nan, np.full((n, 2), np.nan))

    def shown(self, worlds: np.ndarray, angles: np.ndarray, mixes: np.ndarray) -> np.ndarray:
        """The shown world matrices of every bone over F frames.

        ``worlds``: (n_bones, F, 3, 3) driven world matrices; ``angles``: (F, P) offsets;
        ``mixes``: (n_bones, F) physics_mix of each bone.  Each physics bone turns by its
        mixed offset about its (shown) head, carrying everything below it.  Computed a
        depth level of the hierarchy at a time: each bone's rigid correction
        ``p ↦ R(Θ)·p + t`` is its parent's, then its own turn about its shown head.
        """
        out = worlds.copy()
        frames = worlds.shape[1]
        order = self._order
        n = len(order)
        theta = np.empty((n, frames))
        tx = np.empty((n, frames))
        ty = np.empty((n, frames))
        # the driven heads and the mixed turns of every physics bone, gathered once
        bones = order[self._physics_positions]
        heads = np.zeros((n, frames, 2))
        heads[self._physics_positions] = worlds[bones, :, :2, 2]
        turns = np.zeros((n, frames))
        turns[self._physics_positions] = angles[:, self._physics_slots].T * mixes[bones]
        head_x, head_y = heads[..., 0], heads[..., 1]
        for start, stop, parents, has, mine in self._shown_levels:
            if has is None and mine is True:
                # the common level: every bone a physics bone under an affected parent;
                # the same arithmetic as below, written straight into its rows
                t0, x0, y0 = theta[parents], tx[parents], ty[parents]
                c, s = np.cos(t0), np.sin(t0)
                hx, hy = head_x[start:stop], head_y[start:stop]
                hx = c * hx - s * hy + x0
                hy = s * head_x[start:stop] + c * hy + y0
                turn = turns[start:stop]
                tc, ts = np.cos(turn), np.sin(turn)
                rx, ry = x0 - hx, y0 - hy
                np.add(t0, turn, theta[start:stop])
                np.add(tc * rx - ts * ry, hx, tx[start:stop])
                np.add(ts * rx + tc * ry, hy, ty[start:stop])
                continue
            # the parent's correction (none above a root); masks only where a level mixes
            if has is None:
                th, x, y = theta[parents], tx[parents], ty[parents]
            elif has is False:
                th, x, y = (np.zeros((stop - start, frames)) for _ in range(3))
            else:
                th, x, y = (np.where(has[:, None], v[parents], 0.0) for v in (theta, tx, ty))
            if mine is not None:
                # each physics bone turns by its offset about its shown head
                own = slice(None) if mine is True else mine
                t0, x0, y0 = th[own], x[own], y[own]
                c, s = np.cos(t0), np.sin(t0)
                head = heads[start:stop][own]
                hx = c * head[..., 0] - s * head[..., 1] + x0
                hy = s * head[..., 0] + c * head[..., 1] + y0
                turn = turns[start:stop][own]
                tc, ts = np.cos(turn), np.sin(turn)
                rx, ry = x0 - hx, y0 - hy
                t1, x1, y1 = t0 + turn, tc * rx - ts * ry + hx, ts * rx + tc * ry + hy
                if mine is True:
                    th, x, y = t1, x1, y1
                else:
                    th[own], x[own], y[own] = t1, x1, y1
            theta[start:stop], tx[start:stop], ty[start:stop] = th, x, y
        # R(Θ)·W + t for every affected bone at once (the correction is a rotation and a
        # translation), written out
        w = worlds[order]
        c, s = np.cos(theta)[..., None], np.sin(theta)[..., None]
        shown = np.empty_like(w)
        shown[..., 0, :] = c * w[..., 0, :] - s * w[..., 1, :]
        shown[..., 1, :] = s * w[..., 0, :] + c * w[..., 1, :]
        shown[..., 2, :] = w[..., 2, :]
        shown[..., 0, 2] += tx * w[..., 2, 2]
        shown[..., 1, 2] += ty * w[..., 2, 2]
        out[order] = shown
        return out

    def step(self, state: BoneState, worlds: np.ndarray, mixes: np.ndarray,
             dt: float) -> tuple[np.ndarray, BoneState]:
        """Advance over K substeps of driven world matrices ``worlds`` (K, n_bones, 3, 3).

        ``mixes``: (K, n_bones).  Returns the offsets (K, P) and the new state.
        """
        k_count = len(worlds)
        out = np.empty((k_count, len(self.params.inertia)))
        theta = state.angle.copy()
        omega = state.velocity.copy()
        a_prev, h_prev = state.driven_angle.copy(), state.driven_head.copy()
        rate_prev, hv_prev = state.angle_rate.copy(), state.head_velocity.copy()
        decay = self.params.decay(dt)
        prm = self.params
        n = len(self.parents)
        # A level of the hierarchy depends only on the levels above it at the same
        # substep, so each level is integrated over all K substeps before the next:
        # what its driver does (heads, directions, their changes) is array work over
        # K, and only the integrator's update runs substep by substep.
        rigid = np.zeros((3, n, k_count))  # Θ, tx, ty of each bone's correction
        for level, own, slots in self._levels:
            parents = np.maximum(self.parents[level], 0)
            has = (self.parents[level] >= 0)[:, None]
            th, x, y = (np.where(has, rigid[c][parents], 0.0) for c in range(3))
            if own.any():
                j = level[own]
                w = worlds[:, j]  # (K, P_level, 3, 3)
                c, si = np.cos(th[own]).T, np.sin(th[own]).T  # (K, P_level)
                hx = c * w[..., 0, 2] - si * w[..., 1, 2] + x[own].T
                hy = si * w[..., 0, 2] + c * w[..., 1, 2] + y[own].T
                a = np.arctan2(w[..., 1, 0], w[..., 0, 0]) + th[own].T
                length = self.lengths_array[j] * np.hypot(w[..., 0, 0], w[..., 1, 0])
                safe = np.where(length > 0, length, 1.0)
                # the turn over each substep, wrapped (the direction may cross ±π); the
                # directions themselves only enter through sin and cos.  Everything here
                # is elementwise in k, so the result does not depend on how the substeps
                # were split into calls (the cache's order independence is exact).
                turn = np.mod(np.diff(np.vstack([a_prev[slots][None], a]), axis=0) + np.pi,
                              2.0 * np.pi) - np.pi
                rate = turn / dt
                hvx = np.diff(np.vstack([h_prev[slots, 0][None], hx]), axis=0) / dt
                hvy = np.diff(np.vstack([h_prev[slots, 1][None], hy]), axis=0) / dt
                # changes of the driver's velocities; none before the first substep
                # (the body starts moving with its driver)
                d_rate = np.nan_to_num(np.diff(np.vstack([rate_prev[slots][None], rate]),
                                               axis=0), nan=0.0)
                dvx = np.nan_to_num(np.diff(np.vstack([hv_prev[slots, 0][None], hvx]),
                                            axis=0), nan=0.0)
                dvy = np.nan_to_num(np.diff(np.vstack([hv_prev[slots, 1][None], hvy]),
                                            axis=0), nan=0.0)
                inertia, stiffness = prm.inertia[slots], prm.stiffness[slots]
                wind, gravity, factor = prm.wind[slots], prm.gravity[slots], decay[slots]
                t_level, w_level = theta[slots], omega[slots]
                history = np.empty_like(a)
                for k in range(k_count):
                    shown = a[k] + t_level
                    nx, ny = -np.sin(shown), np.cos(shown)
                    kick = -inertia * (d_rate[k] + (dvx[k] * nx + dvy[k] * ny) / safe[k])
                    accel = -stiffness * t_level + (wind * nx - gravity * ny) / safe[k]
                    w_level = (w_level + kick + dt * accel)
                    t_level = t_level + w_level * dt
                    w_level = w_level * factor
                    history[k] = t_level
                theta[slots], omega[slots] = t_level, w_level
                a_prev[slots], rate_prev[slots] = a[-1], rate[-1]
                h_prev[slots, 0], h_prev[slots, 1] = hx[-1], hy[-1]
                hv_prev[slots, 0], hv_prev[slots, 1] = hvx[-1], hvy[-1]
                out[:, slots] = history
                # then each bone turns by its (mixed) offset about its shown head
                turn_by = (history * mixes[:, j]).T  # (P_level, K)
                tc, ts = np.cos(turn_by), np.sin(turn_by)
                rx, ry = x[own] - hx.T, y[own] - hy.T
                th[own] = th[own] + turn_by
                x[own] = tc * rx - ts * ry + hx.T
                y[own] = ts * rx + tc * ry + hy.T
            rigid[0][level], rigid[1][level], rigid[2][level] = th, x, y
        return out, BoneState(theta, omega, a_prev, h_prev, rate_prev, hv_prev)


# --------------------------------------------------------------------------
# the cache
# --------------------------------------------------------------------------


class Trajectory:
    """States at substeps 0, 1, 2 ... computed once, in order, then looked up.

    ``advance(k0, k1)`` is called with the substeps still missing; it must
    return their values (k1 − k0, ...) computed from the stored integrator
    state.  Substep 0 is ``frame_start`` (the rest state).  Whatever order the
    frames are asked in, every value is the same function of its substep
    index, so scrubbing backwards, random access and a render that starts
    in the middle all give the sequential result.
    """

    def __init__(self, first: np.ndarray, advance):
        self._chunks = [np.asarray(first, dtype=np.float64)[None]]
        self._values = self._chunks[0]
        self._advance = advance

    def __len__(self) -> int:
        return len(self._values)

    def _extend(self, last: int) -> None:
        have = len(self._values)
        if last < have:
            return
        if last > MAX_PHYSICS_SUBSTEPS:
            from app.limits import LimitError

            raise LimitError(f"physics: a frame more than {MAX_PHYSICS_SUBSTEPS:,} substeps "
                             "after frame_start exceeds the limit of the simulation")
        # grow geometrically so that playback costs amortised O(1) per frame
        want = min(max(last + 1, have + max(16, have // 4)), MAX_PHYSICS_SUBSTEPS + 1)
        self._values = np.concatenate([self._values, self._advance(have, want)])

    def sample(self, counts: np.ndarray) -> np.ndarray:
        """Values at fractional substep counts (linear between substeps; before 0: rest)."""
        counts = np.asarray(counts, dtype=np.float64)
        if counts.shape == (1,):
            return self._sample_one(float(counts[0]))
        counts = np.maximum(counts, 0.0)
        # beyond the limit (or not finite): refused by _extend, before any allocation
        counts = np.where(np.isfinite(counts), counts, MAX_PHYSICS_SUBSTEPS + 1.0)
        counts = np.minimum(counts, MAX_PHYSICS_SUBSTEPS + 1.0)
        if counts.size == 0:
            return np.empty((0,) + self._values.shape[1:])
        # a count that is an integer up to rounding noise is that substep
        counts = np.where(np.abs(counts - np.round(counts)) < 1e-9, np.round(counts), counts)
        low = np.floor(counts).astype(np.int64)
        self._extend(int(low.max()) + 1)
        frac = (counts - low).reshape((-1,) + (1,) * (self._values.ndim - 1))
        return self._values[low] * (1.0 - frac) + self._values[low + 1] * frac

    def _sample_one(self, count: float) -> np.ndarray:
        """:meth:`sample` of one count (a scrubbed frame) in Python floats: the same
        arithmetic, step for step, without a dozen array calls on one element."""
        count = max(count, 0.0)
        count = min(count, MAX_PHYSICS_SUBSTEPS + 1.0) if math.isfinite(count) else (
            MAX_PHYSICS_SUBSTEPS + 1.0)
        nearest = float(round(count))  # half to even, as np.round
        if abs(count - nearest) < 1e-9:
            count = nearest
        low = math.floor(count)
        self._extend(low + 1)
        frac = count - low
        return (self._values[low:low + 1] * (1.0 - frac)
                + self._values[low + 1:low + 2] * frac)
