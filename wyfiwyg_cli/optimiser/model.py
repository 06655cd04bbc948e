"""The paper's linear quadrotor + gimbal model (Appendix A and Method), discretised with zero-order hold.

State x (10): position r (3, ENU m), body heading psi_q (rad, clockwise from north), velocity (3),
body yaw rate, gimbal yaw psi_g (relative to the body), gimbal pitch phi_g.
Input u (6): force F (3, N, gravity not included), yaw torque M (N m), gimbal rates (yaw, pitch; rad/s).

    m r'' = F + m g,    I psi_q'' = M,    psi_g' = u_g,psi,    phi_g' = u_g,phi

Every block is a chain of integrators, so the ZOH discretisation is exact in closed form.
"""

from __future__ import annotations

import numpy as np

from wyfiwyg_cli.shotfile.vehicle import G

NX = 10
NU = 6
# State indices
R = slice(0, 3)
PSI = 3
V = slice(4, 7)
OMEGA = 7
PSI_G = 8
PHI_G = 9
# Input indices
F = slice(0, 3)
M = 3
UG_PSI = 4
UG_PHI = 5

GRAVITY = np.array([0.0, 0.0, -G])


def discretise(dt: float, mass: float, yaw_inertia: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A_d, B_d, c_d of x[i+1] = A_d x[i] + B_d u[i] + c_d (exact for piecewise-constant inputs)."""
    a = np.eye(NX)
    b = np.zeros((NX, NU))
    c = np.zeros(NX)
    for k in range(3):
        a[k, 4 + k] = dt
        b[k, k] = dt**2 / (2 * mass)
        b[4 + k, k] = dt / mass
    c[R] = GRAVITY * dt**2 / 2
    c[V] = GRAVITY * dt
    a[PSI, OMEGA] = dt
    b[PSI, M] = dt**2 / (2 * yaw_inertia)
    b[OMEGA, M] = dt / yaw_inertia
    b[PSI_G, UG_PSI] = dt
    b[PHI_G, UG_PHI] = dt
    return a, b, c


def simulate(x0: np.ndarray, u: np.ndarray, dt: float, mass: float, yaw_inertia: float) -> np.ndarray:
    """Forward simulation of inputs u (N, 6) from x0: states (N+1, 10), vectorised (cumulative sums)."""
    n = len(u)
    x = np.empty((n + 1, NX))
    acc = u[:, F] / mass + GRAVITY
    vel = x0[V] + np.vstack([np.zeros(3), np.cumsum(acc * dt, axis=0)])
    pos_step = vel[:-1] * dt + acc * dt**2 / 2
    x[:, R] = x0[R] + np.vstack([np.zeros(3), np.cumsum(pos_step, axis=0)])
    x[:, V] = vel
    yaw_acc = u[:, M] / yaw_inertia
    omega = x0[OMEGA] + np.concatenate([[0.0], np.cumsum(yaw_acc * dt)])
    x[:, OMEGA] = omega
    x[:, PSI] = x0[PSI] + np.concatenate([[0.0], np.cumsum(omega[:-1] * dt + yaw_acc * dt**2 / 2)])
    x[:, PSI_G] = x0[PSI_G] + np.concatenate([[0.0], np.cumsum(u[:, UG_PSI] * dt)])
    x[:, PHI_G] = x0[PHI_G] + np.concatenate([[0.0], np.cumsum(u[:, UG_PHI] * dt)])
    return x
