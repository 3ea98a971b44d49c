"""Rotor geometry, allocation matrix ``F`` and the allocation block (MODEL.md S2).

``w = F u``: the body wrench ``w = [F_b; tau_b]`` produced by the signed squared
rotor speeds ``u``. Both controllers compute a wrench and command ``u = F^-1 w``.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from ._jit import small_kernel
from ._lazy import control as ct
from .airframe import Platform
from .signals import vec

__all__ = ["rotation_x", "rotation_y", "rotation_z", "rotor_geometry", "allocation_matrix",
           "allocation_inverse", "matvec", "allocation"]


def rotation_x(a: float) -> np.ndarray:
    """Elementary rotation about x (S1)."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rotation_y(a: float) -> np.ndarray:
    """Elementary rotation about y (S1)."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rotation_z(a: float) -> np.ndarray:
    """Elementary rotation about z (S1)."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotor_geometry(platform: Platform) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rotor positions, thrust directions and spin signs (S2).

    Rotor ``i = 1..N`` sits at arm angle ``theta_i = (i-1) 2 pi / N``, has radial tilt
    ``alpha_i = (-1)^(i-1) alpha``, tangential tilt ``beta`` and spin ``k_i = (-1)^i``.

    Returns
    -------
    positions : (N, 3) ndarray, ``p_i`` in the body frame [m]
    directions : (N, 3) ndarray, unit thrust directions
        ``v_i = Rz(theta_i) Ry(beta) Rx(alpha_i) e3``
    spins : (N,) ndarray, ``k_i`` in {-1, +1}
    """
    n = int(platform.n_rotors)
    alpha = math.radians(platform.radial_tilt_deg)
    beta = math.radians(platform.tangential_tilt_deg)
    positions = np.zeros((n, 3))
    directions = np.zeros((n, 3))
    spins = np.zeros(n)
    e3 = np.array([0.0, 0.0, 1.0])
    for i in range(n):  # i is 0-based here: rotor i+1
        theta = i * 2.0 * math.pi / n
        positions[i] = platform.arm_length * np.array([math.cos(theta), math.sin(theta), 0.0])
        alpha_i = alpha if i % 2 == 0 else -alpha
        directions[i] = rotation_z(theta) @ rotation_y(beta) @ rotation_x(alpha_i) @ e3
        spins[i] = -1.0 if i % 2 == 0 else 1.0
    return positions, directions, spins


def allocation_matrix(platform: Platform, *, check_rank: bool = True) -> np.ndarray:
    """The (6, N) allocation matrix ``F`` with ``w = F u`` (S2).

    Column i: ``F[:3, i] = c_f v_i``, ``F[3:, i] = c_t k_i v_i + p_i x (c_f v_i)``.
    Computed once per platform (a batch of many lanes asks for it per lane); every call
    returns its own copy.

    Raises
    ------
    ValueError
        If ``check_rank`` and ``rank F < 6``: the platform is under-actuated and
        neither inversion law is defined.
    """
    return _allocation_matrix(platform, check_rank).copy()


@functools.lru_cache(maxsize=64)
def _allocation_matrix(platform: Platform, check_rank: bool) -> np.ndarray:
    positions, directions, spins = rotor_geometry(platform)
    cf, ct_ = platform.thrust_coefficient, platform.torque_coefficient
    F = np.zeros((6, len(spins)))
    for i in range(len(spins)):
        F[:3, i] = cf * directions[i]
        F[3:, i] = ct_ * spins[i] * directions[i] + np.cross(positions[i], cf * directions[i])
    if check_rank:
        rank = np.linalg.matrix_rank(F)
        if rank < 6:
            raise ValueError(
                f"Platform is under-actuated: rank F = {rank} < 6 for "
                f"radial_tilt_deg={platform.radial_tilt_deg!r}, "
                f"tangential_tilt_deg={platform.tangential_tilt_deg!r}, "
                f"n_rotors={platform.n_rotors!r}; both inversion laws need full rank")
    return F


def allocation_inverse(F: np.ndarray) -> np.ndarray:
    """``F^-1`` for a square full-rank ``F`` (pseudo-inverse for N > 6 rotors)."""
    if F.shape[0] == F.shape[1]:
        return np.linalg.inv(F)
    return np.linalg.pinv(F)


@small_kernel
def matvec(M, x, out):
    """``out = M x`` for a small dense matrix (no allocation)."""
    for i in range(M.shape[0]):
        s = 0.0
        for j in range(M.shape[1]):
            s += M[i, j] * x[j]
        out[i] = s


def allocation(platform: Platform, sample_time: float, *,
               name: str = "allocation") -> ct.NonlinearIOSystem:
    """Static allocation block ``u = F^-1 w`` (S2, S10 step 4).

    Inputs: ``w[0..5]`` commanded wrench [N, N m].
    Outputs: ``u[0..N-1]`` signed squared rotor speeds [(rad/s)^2].
    """
    F_inv = allocation_inverse(allocation_matrix(platform))
    n = F_inv.shape[0]

    def output(t, x, w, params):
        u = np.empty(n)
        matvec(F_inv, w, u)
        return u

    return ct.nlsys(None, output, name=name, inputs=vec("w", 6), outputs=vec("u", n),
                    dt=sample_time)
