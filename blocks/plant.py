"""The hexarotor: rigid-body dynamics with drag wind force, RK4 + SO(3) step (MODEL.md S3).

State ``x = (p, v, R, Omega)``: 18 numbers, ``R`` row-major (body to world).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ._jit import kernel, small_kernel
from ._lazy import control as ct
from .linalg3 import (PROJECTED_R, cross, gyroscopic, mat3_vec, project_to_so3, rot_t_vec,
                      rot_vec)
from .allocation import allocation_matrix, matvec
from .parameters import Case, ModelOptions, Platform
from .signals import signals, vec
from .validators import Vec3, finite, nonnegative, positive

__all__ = [
    "N_STATE", "P", "V", "R", "OMEGA", "RigidBody", "initial_state", "translational_acceleration",
    "rigid_body_derivative", "project_to_so3", "plant_step", "PLANT_STATES", "N_HELD",
    "PLANT_OUTPUTS", "plant", "plant_initial_state",
]

N_STATE = 18
P, V, R, OMEGA = slice(0, 3), slice(3, 6), slice(6, 15), slice(15, 18)
if R != PROJECTED_R:
    raise ImportError("the plant's attitude must sit where linalg3.project_to_so3 works")


@dataclass(frozen=True)
class RigidBody:
    """True physical parameters of the plant (S3)."""

    mass: float                               # m [kg]
    inertia: Vec3                             # diag(J) [kg m^2]
    drag: float = 0.0                         # d, D = d I3 [N s/m]
    center_of_pressure: Vec3 = (0.0, 0.0, 0.02)  # r_cp, body frame [m]
    gravity: float = 9.81                     # g [m/s^2]

    def __post_init__(self):
        positive("RigidBody", "mass", self.mass)
        positive("RigidBody", "inertia", self.inertia, (3,))
        nonnegative("RigidBody", "drag", self.drag)
        finite("RigidBody", "center_of_pressure", self.center_of_pressure, (3,))
        positive("RigidBody", "gravity", self.gravity)

    @classmethod
    def from_case(cls, platform: Platform, case: Case,
                  options: ModelOptions | None = None) -> "RigidBody":
        """``m = m_n (1 + dm)``, ``J = J_n (1 + dJ)``, drag of the case's wind.

        Built (and checked) once per (platform, case, options): the body is immutable.
        """
        return _rigid_body(cls, platform, case, options or ModelOptions())

    def arrays(self):
        """``(mass, J, J^-1, drag, r_cp, g)`` as the kernels take them."""
        J = np.diag(np.asarray(self.inertia, dtype=float))
        return (float(self.mass), J, np.linalg.inv(J), float(self.drag),
                np.asarray(self.center_of_pressure, dtype=float), float(self.gravity))


@functools.lru_cache(maxsize=256)
def _rigid_body(cls, platform: Platform, case: Case, options: ModelOptions) -> RigidBody:
    return cls(mass=platform.mass * (1.0 + case.mass_variation),
               inertia=tuple(j * (1.0 + case.inertia_variation) for j in platform.inertia),
               drag=case.wind.drag, center_of_pressure=options.center_of_pressure,
               gravity=platform.gravity)


def initial_state(position=(1.0, 0.2, 0.1), velocity=(0.0, 0.0, 0.0)) -> np.ndarray:
    """``x0 = (p0, v0, I, 0)``: level and at rest by default (S3); ``v0`` from the start
    options (S18)."""
    x = np.zeros(N_STATE)
    x[P] = position
    x[V] = velocity
    x[R] = np.eye(3).ravel()
    return x


# ------------------------------------------------------------------ kernels
@kernel
def translational_acceleration(x, force_b, v_wind, d_ext, mass, drag, gravity, out):
    """World-frame acceleration ``v_dot = -g e3 + (R F_b + d_F + d_ext,F) / m`` (S3).

    ``d_F = -drag (v - v_wind)``; ``d_ext`` (6,) is an optional external wrench
    [force (world) N; torque (body) N m] at the centre of mass (0 in the paper's cases).
    ``out`` : (3,) [m/s^2].
    """
    f0, f1, f2 = rot_vec(x, force_b[0], force_b[1], force_b[2], 6)  # R = x[6:15]
    out[0] = (f0 - drag * (x[3] - v_wind[0]) + d_ext[0]) / mass
    out[1] = (f1 - drag * (x[4] - v_wind[1]) + d_ext[1]) / mass
    out[2] = (f2 - drag * (x[5] - v_wind[2]) + d_ext[2]) / mass
    out[2] -= gravity


@small_kernel
def rigid_body_derivative(x, force_b, torque_b, v_wind, d_ext, mass, inertia, inertia_inv,
                          drag, r_cp, gravity, dx):
    """Newton-Euler equations of S3, ``dx = f(x, w, v_wind, d_ext)`` (all 18 numbers).

    p_dot = v;  v_dot = -g e3 + (R F_b + d_F + d_ext,F)/m;  R_dot = R hat(Omega);
    Omega_dot = J^-1 (-Omega x J Omega + tau_b + r_cp x (R^T d_F) + d_ext,tau).
    """
    for i in range(3):
        dx[i] = x[3 + i]
    translational_acceleration(x, force_b, v_wind, d_ext, mass, drag, gravity, dx[3:6])
    w0, w1, w2 = x[15], x[16], x[17]
    # row i of R hat(Omega) is (row i of R) x Omega
    for i in range(3):
        dx[6 + 3 * i], dx[7 + 3 * i], dx[8 + 3 * i] = cross(
            x[6 + 3 * i], x[7 + 3 * i], x[8 + 3 * i], w0, w1, w2)
    # drag moment: d_F expressed in body, applied at r_cp
    f0 = -drag * (x[3] - v_wind[0])
    f1 = -drag * (x[4] - v_wind[1])
    f2 = -drag * (x[5] - v_wind[2])
    b0, b1, b2 = rot_t_vec(x, f0, f1, f2, 6)  # R = x[6:15]
    c0, c1, c2 = cross(r_cp[0], r_cp[1], r_cp[2], b0, b1, b2)
    # gyroscopic moment and the total torque
    g0, g1, g2 = gyroscopic(inertia, w0, w1, w2)
    t0 = -g0 + torque_b[0] + c0 + d_ext[3]
    t1 = -g1 + torque_b[1] + c1 + d_ext[4]
    t2 = -g2 + torque_b[2] + c2 + d_ext[5]
    dx[15], dx[16], dx[17] = mat3_vec(inertia_inv, t0, t1, t2)


@kernel
def plant_step(x, wrench, v_wind, d_ext, mass, inertia, inertia_inv, drag, r_cp, gravity, dt,
               work, x_next):
    """One classical RK4 step of length ``dt`` with wrench, wind and d_ext held (S3).

    Parameters
    ----------
    x : (18,) state at t_k.   wrench : (6,) applied body wrench [N, N m].
    v_wind : (3,) wind velocity [m/s].   d_ext : (6,) external wrench (see
    ``translational_acceleration``).   work : (5, 18) scratch.   x_next : (18,) result.
    """
    force_b = wrench[0:3]
    torque_b = wrench[3:6]
    k1, k2, k3, k4, xt = work[0], work[1], work[2], work[3], work[4]
    rigid_body_derivative(x, force_b, torque_b, v_wind, d_ext, mass, inertia, inertia_inv, drag,
                          r_cp, gravity, k1)
    for i in range(N_STATE):
        xt[i] = x[i] + 0.5 * dt * k1[i]
    rigid_body_derivative(xt, force_b, torque_b, v_wind, d_ext, mass, inertia, inertia_inv, drag,
                          r_cp, gravity, k2)
    for i in range(N_STATE):
        xt[i] = x[i] + 0.5 * dt * k2[i]
    rigid_body_derivative(xt, force_b, torque_b, v_wind, d_ext, mass, inertia, inertia_inv, drag,
                          r_cp, gravity, k3)
    for i in range(N_STATE):
        xt[i] = x[i] + dt * k3[i]
    rigid_body_derivative(xt, force_b, torque_b, v_wind, d_ext, mass, inertia, inertia_inv, drag,
                          r_cp, gravity, k4)
    for i in range(N_STATE):
        x_next[i] = x[i] + (dt / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    project_to_so3(x_next)


# ------------------------------------------------------------------ the block
PLANT_STATES = signals(("p", 3), ("v", 3), ("R", 9), ("Omega", 3),
                       ("w_held", 6), ("v_wind_held", 3), ("d_ext_held", 6))
N_HELD = 15  # w_held, v_wind_held, d_ext_held
PLANT_OUTPUTS = signals(("p", 3), ("v", 3), ("R", 9), ("Omega", 3),
                        ("acc", 3), ("w_applied", 6))


def plant(platform: Platform, body: RigidBody, sample_time: float, *,
          effectiveness: np.ndarray | None = None,
          name: str = "plant") -> ct.NonlinearIOSystem:
    """The vehicle as a discrete-time python-control system (S3, S10 step 5).

    Inputs
        ``u[0..N-1]`` rotor inputs (signed squared speeds), ``v_wind[0..2]`` [m/s],
        ``d_ext[0..5]`` external wrench [force (world) N; torque (body) N m].
    States
        ``p, v, R (row-major), Omega`` (18), plus ``w_held`` (6), ``v_wind_held`` (3) and
        ``d_ext_held`` (6): the wrench ``F u_{k-1}``, the wind and the external wrench
        held over the last step.
    Outputs
        ``p, v, R, Omega`` of the state; ``acc`` the true world-frame acceleration
        ``v_dot(x_k, w_{k-1}, v_wind,k-1)`` (what an ideal accelerometer reads, S5);
        ``w_applied`` the wrench ``F u_{k-1}`` acting over the last step.

    ``effectiveness`` : the plant's true (6, N) control effectiveness, in place of ``F``
    (``VehicleOptions.plant_effectiveness``, S16.11); None: ``F``.
    """
    F = allocation_matrix(platform) if effectiveness is None else np.array(effectiveness,
                                                                          dtype=float)
    n_u = F.shape[1]
    mass, J, J_inv, drag, r_cp, g = body.arrays()

    def update(t, xs, inp, params):
        u, v_wind, d_ext = inp[:n_u], inp[n_u:n_u + 3], inp[n_u + 3:n_u + 9]
        out = np.empty(N_STATE + N_HELD)
        wrench = out[N_STATE:N_STATE + 6]
        matvec(F, u, wrench)
        plant_step(xs[:N_STATE], wrench, v_wind, d_ext, mass, J, J_inv, drag, r_cp, g,
                   sample_time, np.empty((5, N_STATE)), out[:N_STATE])
        out[N_STATE + 6:N_STATE + 9] = v_wind
        out[N_STATE + 9:] = d_ext
        return out

    def output(t, xs, inp, params):
        y = np.empty(N_STATE + 9)
        y[:N_STATE] = xs[:N_STATE]
        held = xs[N_STATE:]
        translational_acceleration(xs, held[0:3], held[6:9], held[9:15], mass, drag, g,
                                   y[N_STATE:N_STATE + 3])
        y[N_STATE + 3:] = held[0:6]
        return y

    return ct.nlsys(update, output, name=name, dt=sample_time,
                    inputs=vec("u", n_u) + vec("v_wind", 3) + vec("d_ext", 6),
                    states=PLANT_STATES, outputs=PLANT_OUTPUTS)


def plant_initial_state(x0: np.ndarray, hover_wrench: np.ndarray, v_wind_0: np.ndarray,
                        d_ext_0: np.ndarray | None = None) -> np.ndarray:
    """Initial block state: ``x0``, ``w_-1 = w_hover``, ``v_wind,-1 = v_wind,0`` (S10)."""
    d0 = np.zeros(6) if d_ext_0 is None else np.asarray(d_ext_0, dtype=float)
    return np.concatenate([x0, hover_wrench, v_wind_0, d0])
