"""The springs against independent references: the closed-form damped oscillator for one
mass, scipy's solve_ivp on a driven 3-link chain, and the cache's order independence."""

import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from app.rig.physics import BoneChains, PointState, SpringParams, Trajectory, step_points
from app.scene import trs_matrices


def _settings(**fields):
    base = dict(inertia=1.0, strength=100.0, damping=0.85, mass=1.0, gravity=0.0, wind=0.0,
                step=1000.0)
    base.update(fields)
    return SimpleNamespace(**base)


def _damped(t, x0, omega0, c, v0=0.0):
    """Closed form of x'' = -omega0² x - c x', x(0) = x0, x'(0) = v0 (under-damped)."""
    zeta_w = c / 2
    wd = math.sqrt(omega0 ** 2 - zeta_w ** 2)
    return np.exp(-zeta_w * t) * (x0 * np.cos(wd * t) + (v0 + zeta_w * x0) / wd * np.sin(wd * t))


def test_point_spring_settles_under_gravity_like_the_closed_form_oscillator():
    """Constant driver, gravity on: o(t) = -g/ω0² (1 - damped cosine), x equals the steady
    value minus the closed form started at the steady value.  Semi-implicit Euler is first
    order: at 1000 substeps a second the error is under 1% of the droop and halves with dt."""
    s = _settings(strength=80.0, mass=2.0, damping=0.9, gravity=9.8)
    params = SpringParams.from_settings([s])
    omega0 = math.sqrt(s.strength / s.mass)
    c = -60.0 * math.log(s.damping)
    droop = -s.gravity / omega0 ** 2
    errors = []
    for rate in (1000.0, 2000.0):
        dt = 1.0 / rate
        n = int(2.0 * rate)
        drivers = np.zeros((n, 1, 2))
        offsets, _ = step_points(PointState.at_rest(np.zeros((1, 2))), drivers, params, dt)
        t = dt * np.arange(1, n + 1)
        expected = droop - _damped(t, droop, omega0, c)
        np.testing.assert_allclose(offsets[:, 0, 0], 0.0, atol=1e-15)
        errors.append(np.abs(offsets[:, 0, 1] - expected).max())
    assert errors[0] < 0.01 * abs(droop)
    assert errors[1] < 0.6 * errors[0]  # first-order convergence toward the closed form


def test_point_spring_lags_a_jump_like_the_closed_form():
    """Driver jumps by J once: with inertia 1 the mass stays behind (offset -J) and springs back.
    The damper joins the mass to the driver, so the jump also gives it a velocity c·J."""
    s = _settings(strength=150.0, damping=0.8)
    params = SpringParams.from_settings([s])
    rate, jump = 1000.0, 0.7
    dt = 1.0 / rate
    n = 1500
    drivers = np.zeros((n, 1, 2))
    drivers[10:, 0, 0] = jump
    offsets, _ = step_points(PointState.at_rest(np.zeros((1, 2))), drivers, params, dt)
    t = dt * np.arange(n - 10)
    c = -60 * math.log(s.damping)
    expected = _damped(t, -jump, math.sqrt(s.strength), c, v0=c * jump)
    assert np.abs(offsets[10:, 0, 0] - expected).max() < 0.01 * jump


def _chain_worlds(times, lengths, rests, amplitude, omega):
    """Driven world matrices of a 3-bone chain hanging from a head that swings sideways and
    turns: root head h(t) = (A sin Ωt, 0), root angle -90° + 20° sin(1.3 Ωt)."""
    worlds = np.zeros((len(times), 3, 3, 3))
    hx = amplitude * np.sin(omega * times)
    root_angle = -90.0 + 20.0 * np.sin(1.3 * omega * times)
    m = trs_matrices(hx, 0.0 * hx, root_angle, 1.0, 1.0)
    for j in range(3):
        if j > 0:
            m = m @ trs_matrices(lengths[j - 1], 0.0, rests[j], 1.0, 1.0)
        worlds[:, j] = m
    return worlds


def _reference_chain(lengths, rests, amplitude, omega, s, t_end):
    k = s.strength / s.mass
    c = -60 * math.log(s.damping)
    g = np.array([s.wind, -s.gravity])

    def rhs(t, y):
        theta, w = y[:3], y[3:]
        # driver of the root: head and direction with two derivatives
        h = np.array([amplitude * math.sin(omega * t), 0.0])
        dh = np.array([amplitude * omega * math.cos(omega * t), 0.0])
        ddh = np.array([-amplitude * omega ** 2 * math.sin(omega * t), 0.0])
        w2 = 1.3 * omega
        a = math.radians(-90 + 20 * math.sin(w2 * t))
        da = math.radians(20 * w2 * math.cos(w2 * t))
        dda = math.radians(-20 * w2 ** 2 * math.sin(w2 * t))
        acc = np.zeros(3)
        phi = dphi = ddphi = 0.0  # the parent's shown direction, once there is a parent
        for j in range(3):
            if j > 0:
                a, da, dda = phi + math.radians(rests[j]), dphi, ddphi
            phi = a + theta[j]
            u = np.array([math.cos(phi), math.sin(phi)])
            n = np.array([-math.sin(phi), math.cos(phi)])
            L = lengths[j]
            acc[j] = (-s.inertia * (dda + ddh @ n / L) - k * theta[j] - c * w[j]
                      + g @ n / L)
            dphi, ddphi = da + w[j], dda + acc[j]
            # the tail drives the next bone's head
            h, dh, ddh = (h + L * u, dh + L * dphi * n,
                          ddh + L * (ddphi * n - dphi ** 2 * u))
        return np.concatenate([w, acc])

    return solve_ivp(rhs, (0, t_end), np.zeros(6), rtol=1e-10, atol=1e-12, dense_output=True)


def test_bone_chain_matches_solve_ivp_on_a_driven_three_link_chain():
    """Stated tolerance: at 1000 substeps a second the angles stay within 0.01 rad (the
    swing is ~0.5 rad), and halving the substep halves the error (first order)."""
    s = _settings(strength=60.0, damping=0.95, gravity=9.8, wind=1.5, inertia=1.0)
    lengths, rests = [1.0, 0.8, 0.6], [0.0, 15.0, -10.0]
    amplitude, omega, t_end = 0.6, 4.0, 2.0
    ref = _reference_chain(lengths, rests, amplitude, omega, s, t_end)
    errors = []
    for rate in (1000.0, 2000.0):
        dt = 1.0 / rate
        times = dt * np.arange(int(t_end * rate) + 1)
        worlds = _chain_worlds(times, lengths, rests, amplitude, omega)
        chains = BoneChains([-1, 0, 1], [0, 1, 2], [s, s, s], lengths)
        mixes = np.ones((len(times) - 1, 3))
        theta, _ = chains.step(chains.rest_state(worlds[0]), worlds[1:], mixes, dt)
        expected = ref.sol(times[1:])[:3].T
        errors.append(np.abs(theta - expected).max())
        swing = np.abs(expected).max()
    assert swing > 0.3
    assert errors[0] < 0.01, errors
    assert errors[1] < 0.6 * errors[0], errors


def test_trajectory_is_the_same_in_any_order():
    calls = []

    def advance(k0, k1):
        calls.append((k0, k1))
        k = np.arange(k0, k1, dtype=np.float64)
        return np.sin(0.1 * k) ** 2  # any function of the index, computed in order

    counts = np.random.default_rng(0).uniform(0, 300, 50)
    sequential = Trajectory(0.0, advance).sample(np.sort(counts))
    shuffled = Trajectory(0.0, advance)
    order = np.argsort(-counts)  # backwards
    backwards = np.array([shuffled.sample([c])[0] for c in counts[order]])
    np.testing.assert_array_equal(backwards[np.argsort(order)][np.argsort(counts)], sequential)
    k = 12.25
    assert float(Trajectory(0.0, advance).sample([k])[0]) == pytest.approx(
        0.75 * math.sin(1.2) ** 2 + 0.25 * math.sin(1.3) ** 2)


def test_one_count_alone_samples_as_it_does_in_a_batch():
    # a scrubbed frame takes a one-count path; it must give the batch's value bit for bit,
    # also before the start (rest), on rounding noise around a substep and on halves
    def advance(k0, k1):
        k = np.arange(k0, k1, dtype=np.float64)
        return np.stack([np.sin(0.37 * k), np.cos(0.11 * k) / 3.0], axis=1)

    counts = np.concatenate([np.random.default_rng(1).uniform(-3, 400, 200),
                             [-1.0, 0.0, 5 - 1e-10, 7 + 5e-10, 7 + 5e-9, 2.5, 3.5, 1e-300]])
    batch = Trajectory(np.zeros(2), advance).sample(counts)
    alone = Trajectory(np.zeros(2), advance)
    for c, expected in zip(counts, batch, strict=True):
        got = alone.sample([c])
        assert got.shape == (1, 2)
        np.testing.assert_array_equal(got[0], expected)
    assert alone.sample([-1.0])[0].tolist() == [0.0, 0.0]  # before the start: rest


def test_a_frame_too_far_from_the_start_is_refused_before_simulating():
    from app.limits import LimitError
    from app.rig.physics import MAX_PHYSICS_SUBSTEPS

    calls = []

    def advance(k0, k1):
        calls.append((k0, k1))
        return np.zeros(k1 - k0)

    trajectory = Trajectory(0.0, advance)
    for count in (MAX_PHYSICS_SUBSTEPS + 5.0, float("inf"), 1e300):
        with pytest.raises(LimitError, match="exceeds the limit"):
            trajectory.sample([count])
    assert calls == []
    assert trajectory.sample([10.0])[0] == 0.0  # nearer frames still work
