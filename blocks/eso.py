"""Linear extended-state observer per axis for the NDI law.

Each of the six axes is a chain ``x1' = b + x2``, ``x2' = x3``, ``x3' = 0`` (a disturbance
with a constant rate), measured through ``y = x1``:

- translational axis ``i`` (world frame): ``x1 = v_i``, known input
  ``b_i = (R F_b / m_n - g e3)_i``, disturbance in acceleration units, ``d_hat_F = m_n z2``;
- rotational axis ``i`` (body frame): ``x1 = Omega_i``, known input
  ``b_i = (J_n^-1 (tau_b - Omega x J_n Omega))_i``, ``d_hat_tau = J_n z2`` (body torque).

The observer ``z' = (A - L C) z + B b + L y`` with ``L = [3 w, 3 w^2, w^3]`` has the
characteristic polynomial ``(s + w)^3``: a triple pole at the bandwidth ``w`` (by default
the NDO's ``lambda``: 30 rad/s on the force axes, 60 rad/s on the torque axes). A step
disturbance ``d`` is estimated as ``z2 = d (1 - e^(-w t) (1 + w t - w^2 t^2))``, and a ramp
``d = s t`` with zero steady-state error (the first-order NDO lags by ``s / lambda``).

Discretisation, exact per axis over ``[t_k-1, t_k]`` for ``b`` held at ``b_k-1`` (ZOH) and
``y`` linear from ``y_k-1`` to ``y_k`` (first-order hold)::

    z_k = Phi z_k-1 + Gamma[:, 0] b_k-1 + Gamma[:, 1] y_k-1 + Gamma[:, 2] y_k

with ``Phi = expm((A - L C) Ts)`` and ``Gamma`` from the exponential of the observer
augmented with ``b``, ``y`` and ``y'`` (``eso_matrices``). ``y`` is the velocity (world) and
the rate as the outer loop reads them; ``b_k-1`` uses the wrench ``w_applied,k = [F_b;
tau_b]_k-1`` applied over the step, with the trapezoid ``(R_k-1 + R_k) F_b / 2`` for the
rotating thrust and ``(G(Omega_k-1) + G(Omega_k)) / 2`` for the gyroscopic term
``G = Omega x J_n Omega`` (trapezoids, as in the momentum observer). Under a
disturbance and a known input constant over the step the velocity is linear in time, so
both holds are exact and ``z_k`` is the continuous observer sampled at ``t_k``. Holding
``y_k`` instead (ZOH) would advance the measurement by half a sample on average: an
``s Ts / 2`` lead on a ramp ``d = s t`` and an error up to ``Ts/2 max|dz2/dt|`` on a step.

State (33): ``z`` per axis (6 x [z1, z2, z3]), ``y_prev`` (6) and ``R_prev`` (9). Initial
state: ``z1 = y_prev = `` the first sample of ``v`` and ``Omega`` as read, ``z2 = z3 = 0``,
``R_prev = R_0``.
"""

from __future__ import annotations

import numpy as np

from ._jit import kernel
from ._lazy import control as ct
from .linalg3 import gyroscopic, inline, mat3_vec, rot_vec
from .parameters import ObserverGains, Platform
from .signals import signals, vec
from .validators import positive_argument, signal_name

__all__ = ["N_AXES", "N_STATE", "eso_bandwidths", "eso_matrices", "eso_known_input", "eso_step",
           "eso_initial_state", "extended_state_observer"]

N_AXES = 6
N_STATE = 3 * N_AXES + N_AXES + 9  # z per axis, y_prev, R_prev


def eso_bandwidths(gains: ObserverGains) -> np.ndarray:
    """Observer bandwidth ``w`` per axis (6,): the force bandwidth thrice, the torque one thrice."""
    return np.array([gains.force_bandwidth] * 3 + [gains.torque_bandwidth] * 3, dtype=float)


def eso_matrices(bandwidths, sample_time: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact step matrices ``Phi`` (n, 3, 3) and ``Gamma`` (n, 3, 3) of the per-axis observer.

    ``z_k = Phi z_k-1 + Gamma[:, 0] b + Gamma[:, 1] y_k-1 + Gamma[:, 2] y_k`` for ``b`` held
    over the step and ``y`` linear in time from ``y_k-1`` to ``y_k``: the exponential of the
    observer augmented with ``b' = 0``, ``q' = y'``, ``y'' = 0`` (``q(t_k-1) = y_k-1``).
    """
    import scipy.linalg  # set-up only: the fast engine's import does not load it

    w = np.asarray(bandwidths, dtype=float).reshape(-1)
    positive_argument("sample_time", sample_time)
    if not np.all(np.isfinite(w) & (w > 0)):
        raise ValueError(f"bandwidths must be positive and finite, got {w.tolist()!r}")
    phi, gamma = np.empty((w.size, 3, 3)), np.empty((w.size, 3, 3))
    for i, wi in enumerate(w):
        # augmented state [z (3), b, q = y(t), y'] with q' = y'
        m = np.zeros((6, 6))
        m[:3, :3] = [[-3 * wi, 1.0, 0.0], [-3 * wi**2, 0.0, 1.0], [-wi**3, 0.0, 0.0]]
        m[:3, 3:5] = [[1.0, 3 * wi], [0.0, 3 * wi**2], [0.0, wi**3]]
        m[4, 5] = 1.0
        ed = scipy.linalg.expm(m * sample_time)
        # y' = (y_k - y_k-1) / Ts
        ramp = ed[:3, 5] / sample_time
        phi[i] = ed[:3, :3]
        gamma[i] = np.column_stack([ed[:3, 3], ed[:3, 4] - ramp, ramp])
    return phi, gamma


@inline
def eso_known_input(omega, R, w_applied, state, mass_n, inertia_n, inertia_n_inv, gravity, b):
    """Known input ``b`` (6,) of the six axes over the last step.

    b_F   = (R_k-1 + R_k) F_b,k-1 / (2 m_n) - g e3                              (world)
    b_tau = J_n^-1 (tau_b,k-1 - (G(Omega_k-1) + G(Omega_k)) / 2),  G = Omega x J_n Omega  (body)

    ``Omega_k-1`` and ``R_k-1`` are read from the observer state (33,) at ``state[21:24]``
    and ``state[24:33]``.
    """
    f0, f1, f2 = w_applied[0], w_applied[1], w_applied[2]
    a0, a1, a2 = rot_vec(state, f0, f1, f2, 24)
    c0, c1, c2 = rot_vec(R, f0, f1, f2)
    b[0] = 0.5 * (a0 + c0) / mass_n
    b[1] = 0.5 * (a1 + c1) / mass_n
    b[2] = 0.5 * (a2 + c2) / mass_n - gravity
    p0, p1, p2 = gyroscopic(inertia_n, state[21], state[22], state[23])
    q0, q1, q2 = gyroscopic(inertia_n, omega[0], omega[1], omega[2])
    b[3], b[4], b[5] = mat3_vec(inertia_n_inv, w_applied[3] - 0.5 * (p0 + q0),
                                w_applied[4] - 0.5 * (p1 + q1), w_applied[5] - 0.5 * (p2 + q2))


@inline
def _axis_step(phi, gamma, state, b, y, i, state_next):
    """Axis i: ``z_k = Phi z_k-1 + Gamma [b; y_k-1; y_k]`` and ``y_prev <- y_k``."""
    z0, z1, z2, y_prev = state[3 * i], state[3 * i + 1], state[3 * i + 2], state[18 + i]
    for j in range(3):
        state_next[3 * i + j] = (phi[i, j, 0] * z0 + phi[i, j, 1] * z1 + phi[i, j, 2] * z2
                                 + gamma[i, j, 0] * b + gamma[i, j, 1] * y_prev
                                 + gamma[i, j, 2] * y)
    state_next[18 + i] = y


@kernel
def eso_step(v, omega, R, w_applied, state, mass_n, inertia_n, inertia_n_inv, gravity, phi,
             gamma, d_hat, state_next):
    """One step of the six-axis ESO: ``d_hat_k`` (6,) and the next state (33,).

    Parameters
    ----------
    v : (3,) velocity (world) [m/s].   omega : (3,) body rate [rad/s].
    R : (9,) row-major attitude.   w_applied : (6,) wrench applied over the last step.
    state : (33,) ``[z_0 (3), ..., z_5 (3), y_prev (6), R_prev (9)]``, ``z_i = [z1, z2, z3]``
        of axis i, ``y_prev = [v_k-1, Omega_k-1]``.
    mass_n, inertia_n (3, 3), inertia_n_inv (3, 3), gravity : nominal model.
    phi : (6, 3, 3), gamma : (6, 3, 3) from ``eso_matrices``.
    d_hat : (6,) result [force (world) N; torque (body) N m].
    state_next : (33,) ``[z_k, v_k, Omega_k, R_k]``.
    """
    # d_hat holds the known input b until the estimate replaces it
    b = d_hat
    eso_known_input(omega, R, w_applied, state, mass_n, inertia_n, inertia_n_inv, gravity, b)
    for i in range(3):
        _axis_step(phi, gamma, state, b[i], v[i], i, state_next)
        _axis_step(phi, gamma, state, b[3 + i], omega[i], 3 + i, state_next)
    for i in range(9):
        state_next[24 + i] = R[i]
    for i in range(3):
        d_hat[i] = mass_n * state_next[3 * i + 1]
    d_hat[3], d_hat[4], d_hat[5] = mat3_vec(inertia_n, state_next[10], state_next[13],
                                            state_next[16])


def eso_initial_state(v0, omega0, R0) -> np.ndarray:
    """Initial state (33,): ``z1 = y_prev = [v_0, Omega_0]``, ``z2 = z3 = 0``, ``R_prev = R_0``."""
    x1 = np.concatenate([np.asarray(v0, dtype=float).reshape(3),
                         np.asarray(omega0, dtype=float).reshape(3)])
    z = np.zeros((N_AXES, 3))
    z[:, 0] = x1
    return np.concatenate([z.ravel(), x1, np.asarray(R0, dtype=float).reshape(9)])


def extended_state_observer(platform: Platform, gains: ObserverGains, sample_time: float, *,
                            name: str = "eso", omega: str = "Omega",
                            bandwidths=None) -> ct.NonlinearIOSystem:
    """Six-axis linear ESO block (module docstring).

    Parameters
    ----------
    platform : nominal model ``m_n``, ``J_n``, ``g``.
    gains : bandwidths ``w`` = ``force_bandwidth`` (axes 0-2), ``torque_bandwidth`` (3-5).
    sample_time : Ts [s].   name : block name.
    omega : base name of the rate input (``"Omega"`` true, ``"Omega_meas"`` gyro).
    bandwidths : optional (6,) per-axis ``w`` [rad/s] replacing those of ``gains``.

    Inputs: ``v`` (3), ``<omega>`` (3), ``R`` (9), ``w_applied`` (6) = ``F u_k-1``.
    States: ``z`` (18: ``z[3 i + j]`` = ``z_(j+1)`` of axis i), ``y_prev`` (6: ``v``,
    ``Omega`` of the last step), ``R_prev`` (9); initial value
    ``eso_initial_state(v_0, Omega_0, R_0)``.
    Outputs: ``d_hat`` (6) = [m_n z2 (world) N; J_n z2 (body) N m].
    """
    signal_name("omega", omega)
    w = eso_bandwidths(gains) if bandwidths is None else np.asarray(bandwidths, dtype=float)
    if w.shape != (N_AXES,):
        raise ValueError(f"bandwidths must have 6 entries, got {np.shape(bandwidths)!r}")
    phi, gamma = eso_matrices(w, sample_time)
    m_n, J_n, g = float(platform.mass), platform.inertia_matrix, float(platform.gravity)
    J_inv = np.linalg.inv(J_n)

    def step(x, u):
        d_hat, x_next = np.empty(6), np.empty(N_STATE)
        eso_step(u[0:3], u[3:6], u[6:15], u[15:21], x, m_n, J_n, J_inv, g, phi, gamma, d_hat,
                 x_next)
        return d_hat, x_next

    return ct.nlsys(lambda t, x, u, params: step(x, u)[1],
                    lambda t, x, u, params: step(x, u)[0], name=name, dt=sample_time,
                    inputs=signals(("v", 3), (omega, 3), ("R", 9), ("w_applied", 6)),
                    outputs=vec("d_hat", 6),
                    states=signals(("z", 3 * N_AXES), ("y_prev", N_AXES), ("R_prev", 9)))
