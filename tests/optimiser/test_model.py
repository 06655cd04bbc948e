"""The discretised model against closed forms: free fall, hover, constant torque, and simulate() against
iterating A_d, B_d, c_d; the Trajectory's between-stage evaluation against the same discretisation."""

from __future__ import annotations

import numpy as np
import pytest

from wyfiwyg_cli.optimiser import model
from wyfiwyg_cli.optimiser.trajectory import Trajectory
from wyfiwyg_cli.shotfile.vehicle import G

MASS, INERTIA = 1.5, 0.03


def _iterate(x0, u, dt, mass=MASS, inertia=INERTIA):
    a, b, c = model.discretise(dt, mass, inertia)
    xs = [np.asarray(x0, float)]
    for ui in u:
        xs.append(a @ xs[-1] + b @ ui + c)
    return np.array(xs)


def _x0(r=(1.0, -2.0, 30.0), v=(3.0, -1.0, 4.0), psi=0.3, omega=0.2, psi_g=0.1, phi_g=-0.4):
    x = np.zeros(model.NX)
    x[model.R] = r
    x[model.PSI] = psi
    x[model.V] = v
    x[model.OMEGA] = omega
    x[model.PSI_G] = psi_g
    x[model.PHI_G] = phi_g
    return x


@pytest.mark.parametrize("dt", [0.02, 0.05, 0.137])
def test_free_fall_matches_closed_form(dt):
    n = 40
    x0 = _x0()
    xs = _iterate(x0, np.zeros((n, model.NU)), dt)
    t = np.arange(n + 1) * dt
    g = np.array([0.0, 0.0, -G])
    expected_r = x0[model.R] + np.outer(t, x0[model.V]) + 0.5 * np.outer(t**2, g)
    expected_v = x0[model.V] + np.outer(t, g)
    assert np.allclose(xs[:, model.R], expected_r, rtol=0, atol=1e-9)
    assert np.allclose(xs[:, model.V], expected_v, rtol=0, atol=1e-9)
    # no input: yaw turns at its initial rate, the gimbal stays put
    assert np.allclose(xs[:, model.PSI], x0[model.PSI] + x0[model.OMEGA] * t, atol=1e-12)
    assert np.allclose(xs[:, model.PSI_G], x0[model.PSI_G])
    assert np.allclose(xs[:, model.PHI_G], x0[model.PHI_G])
    # and the vectorised simulation agrees
    sim = model.simulate(x0, np.zeros((n, model.NU)), dt, MASS, INERTIA)
    assert np.allclose(sim[:, model.R], expected_r, rtol=0, atol=1e-9)


def test_hover_holds_position():
    n = 200
    u = np.zeros((n, model.NU))
    u[:, 2] = MASS * G
    x0 = _x0(v=(0, 0, 0), omega=0.0)
    for xs in (_iterate(x0, u, 0.05), model.simulate(x0, u, 0.05, MASS, INERTIA)):
        assert np.allclose(xs[:, model.R], x0[model.R], rtol=0, atol=1e-9)
        assert np.allclose(xs[:, model.V], 0.0, atol=1e-10)
        assert np.allclose(xs[:, model.PSI], x0[model.PSI])


def test_constant_inputs_integrate_exactly():
    """A constant force and torque: r = r0 + v0 t + (F/m + g) t^2 / 2, psi = psi0 + w0 t + M/I t^2 / 2,
    gimbal angles linear in their rates."""
    n, dt = 25, 0.08
    f = np.array([1.2, -0.7, MASS * G + 2.0])
    u = np.tile(np.concatenate([f, [0.05, 0.3, -0.2]]), (n, 1))
    x0 = _x0()
    xs = _iterate(x0, u, dt)
    t = np.arange(n + 1) * dt
    acc = f / MASS + np.array([0, 0, -G])
    expected = x0[model.R] + np.outer(t, x0[model.V]) + 0.5 * np.outer(t**2, acc)
    assert np.allclose(xs[:, model.R], expected, atol=1e-9)
    assert np.allclose(xs[:, model.PSI], x0[model.PSI] + x0[model.OMEGA] * t + 0.5 * 0.05 / INERTIA * t**2,
                       atol=1e-9)
    assert np.allclose(xs[:, model.PSI_G], x0[model.PSI_G] + 0.3 * t, atol=1e-12)
    assert np.allclose(xs[:, model.PHI_G], x0[model.PHI_G] - 0.2 * t, atol=1e-12)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_simulate_equals_iterating_the_discrete_model(seed):
    rng = np.random.default_rng(seed)
    n, dt, mass, inertia = 300, float(rng.uniform(0.01, 0.2)), float(rng.uniform(0.3, 5)), 0.05
    u = rng.normal(size=(n, model.NU)) * [3, 3, 5, 0.1, 0.5, 0.5]
    u[:, 2] += mass * G
    x0 = rng.normal(size=model.NX)
    sim = model.simulate(x0, u, dt, mass, inertia)
    ref = _iterate(x0, u, dt, mass, inertia)
    assert sim.shape == (n + 1, model.NX)
    assert np.allclose(sim, ref, rtol=1e-10, atol=1e-8)


def test_discretise_structure():
    a, b, c = model.discretise(0.1, 2.0, 0.5)
    assert a.shape == (model.NX, model.NX) and b.shape == (model.NX, model.NU) and c.shape == (model.NX,)
    # gravity only enters the vertical position and velocity
    assert np.flatnonzero(c).tolist() == [2, 6]
    assert c[2] == pytest.approx(-G * 0.1**2 / 2) and c[6] == pytest.approx(-G * 0.1)
    assert b[0, 0] == pytest.approx(0.1**2 / 4) and b[4, 0] == pytest.approx(0.05)
    assert b[model.PSI, model.M] == pytest.approx(0.01) and b[model.OMEGA, model.M] == pytest.approx(0.2)


def _trajectory_from(x, u, dt):
    return Trajectory(
        t=np.arange(len(x)) * dt, position=x[:, model.R], velocity=x[:, model.V],
        body_heading_rad=x[:, model.PSI],
        body_yaw_rate=x[:, model.OMEGA], gimbal_yaw_rad=x[:, model.PSI_G], gimbal_pitch_rad=x[:, model.PHI_G],
        force=u[:, model.F], yaw_torque=u[:, model.M], gimbal_rates=u[:, [model.UG_PSI, model.UG_PHI]],
        mass=MASS, yaw_inertia=INERTIA)


def test_at_time_is_the_zero_order_hold_solution_between_stages():
    rng = np.random.default_rng(7)
    n, dt = 50, 0.1
    u = rng.normal(size=(n, model.NU))
    u[:, 2] += MASS * G
    x0 = rng.normal(size=model.NX)
    x = model.simulate(x0, u, dt, MASS, INERTIA)
    traj = _trajectory_from(x, u, dt)
    # at the stage boundaries: the states themselves
    pose = traj.at_time(traj.t)
    assert np.allclose(pose.position, x[:, model.R])
    assert np.allclose(pose.heading_rad, x[:, model.PSI] + x[:, model.PSI_G])
    # inside a stage: one step of the discrete model with the partial step length
    i = np.arange(n)
    tau = rng.uniform(0, dt, size=n)
    pose = traj.at_time(i * dt + tau)
    for k in (0, 17, 49):
        a, b, c = model.discretise(tau[k], MASS, INERTIA)
        xk = a @ x[k] + b @ u[k] + c
        assert np.allclose(pose.position[k], xk[model.R], atol=1e-10)
        assert np.allclose(pose.velocity[k], xk[model.V], atol=1e-10)
        assert pose.body_heading_rad[k] == pytest.approx(xk[model.PSI], abs=1e-10)
        assert pose.gimbal_pitch_rad[k] == pytest.approx(xk[model.PHI_G], abs=1e-10)
    # beyond the ends: clamped
    assert np.allclose(traj.at_time(-1.0).position, x[0, model.R])
    assert np.allclose(traj.at_time(99.0).position, x[-1, model.R])


def test_samples_round_trip():
    rng = np.random.default_rng(3)
    n, dt = 20, 0.05
    u = rng.normal(size=(n, model.NU))
    x = model.simulate(rng.normal(size=model.NX), u, dt, MASS, INERTIA)
    traj = _trajectory_from(x, u, dt)
    back = Trajectory.from_samples(traj.to_samples(), MASS, INERTIA)
    for name in ("t", "position", "velocity", "body_heading_rad", "gimbal_yaw_rad", "gimbal_pitch_rad", "force",
                 "yaw_torque", "gimbal_rates"):
        assert np.allclose(getattr(back, name), getattr(traj, name), atol=1e-8), name
