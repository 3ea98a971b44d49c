"""The built-in laws' disturbance estimators as linear models at hover (``registry.Estimator``).

Each law's registration (``diagrams.controllers``) names its estimator here; the frequency
analysis (``analysis.frequency``) and the studies read them from the registry, so a law
registered with an ``Estimator`` appears in them with no list edited. One axis per
channel, the nominal model at hover (``R = I``, the gyroscopic term vanishes):

``INDI``  the implicit estimate ``[m_n (acc_f + g e3) - R F_f ; J_n Omega_dot_f - tau_f]``
          of the synchronised filters (S8): the raw residual through the low-pass
          ``G_lpf = (1 - phi) z / (z - phi)``, ``phi = exp(-2 pi f_c Ts)`` (S6); it reads
          the accelerometer (force) and differentiates the filtered gyro (torque).
``NDO``   the first-order observer of the raw residual (S9), pole ``exp(-lambda Ts)``;
          the accelerometer and the differentiated raw gyro.
``MBO``   the momentum observer (``blocks.mbo``, S15): the same first-order filter from
          the momentum residual, which differences the velocity and the rate.
``ESO``   the extended-state observer per axis (``blocks.eso``, S15), triple pole at
          ``exp(-w Ts)``, from its exact step matrices ``Phi``, ``Gamma``.
``NONE``  plain NDI, which estimates nothing (``d_hat = 0``).

The wrench ``d`` applied over ``[t_k, t_k+1]`` reaches the accelerometer at ``t_k+1`` and
the momentum over the same step, so the disturbance paths of the first-order estimators
are ``z^-1 G(z) = (1 - p)/(z - p)``. python-control is imported when a model is first
built.
"""

from __future__ import annotations

import numpy as np

from indindo.blocks._lazy import control as ct
from indindo.blocks.eso import eso_bandwidths, eso_matrices
from indindo.blocks.filters import filter_pole
from indindo.blocks.ndo import observer_decay
from indindo.blocks.parameters import Settings

from .registry import Estimator

__all__ = ["ESO", "INDI", "MBO", "NDO", "NONE", "difference_tf", "eso_disturbance_ss",
           "eso_measurement_ss", "filter_poles", "first_order_tf", "observer_poles"]


# ------------------------------------------------------------------ building blocks
def first_order_tf(pole: float, sample_time: float) -> ct.TransferFunction:
    """``(1 - pole) / (1 - pole z^-1) = (1 - pole) z / (z - pole)``, unit DC gain (S6, S9)."""
    return ct.tf([1.0 - pole, 0.0], [1.0, -pole], dt=sample_time)


def delayed_first_order_tf(pole: float, sample_time: float) -> ct.TransferFunction:
    """``z^-1`` times ``first_order_tf``: ``(1 - pole) / (z - pole)``."""
    return ct.tf([1.0 - pole], [1.0, -pole], dt=sample_time)


def difference_tf(sample_time: float) -> ct.TransferFunction:
    """Backward difference ``(1 - z^-1)/Ts = (z - 1)/(Ts z)`` (S6)."""
    return ct.tf([1.0, -1.0], [sample_time, 0.0], dt=sample_time)


def filter_poles(settings: Settings) -> tuple[float, float]:
    """INDI's filter poles ``phi = exp(-2 pi f_c Ts)``, force and torque (S6)."""
    Ts, f = settings.sample_time, settings.filters
    return (filter_pole(f.translational_cutoff_hz, Ts), filter_pole(f.rotational_cutoff_hz, Ts))


def observer_poles(settings: Settings) -> tuple[float, float]:
    """The first-order observers' poles ``exp(-lambda Ts)``, force and torque (S9)."""
    decay = observer_decay(settings.observer, settings.sample_time)
    return float(decay[0]), float(decay[3])


def eso_disturbance_ss(bandwidth: float, sample_time: float) -> ct.StateSpace:
    """One ESO axis: external force (or torque) held over a step to its estimate.

    The plant moves ``y_k+1 = y_k + Ts (b_k + a_k)`` (``a = d / m_n``, or ``tau / J_n``)
    and the observer (``blocks.eso``) steps ``z_k+1 = Phi z_k + Gamma_0 b_k + Gamma_1 y_k
    + Gamma_2 y_k+1``. A constant ``y`` with ``b = 0`` is a fixed point ``z = [y, 0, 0]``
    (``Phi e1 + Gamma_1 + Gamma_2 = e1``) and ``b`` enters both alike, so in
    ``zeta = z - [y, 0, 0]`` the estimate depends on the disturbance only:
    ``zeta_k+1 = Phi zeta_k + Ts (Gamma_2 - e1) a_k``, ``d_hat_k = m_n zeta_2,k``
    (unit DC gain, one step of delay; poles: the triple ``exp(-w Ts)``).
    """
    phi, gamma = eso_matrices([bandwidth], sample_time)
    e1 = np.array([1.0, 0.0, 0.0])
    B = (sample_time * (gamma[0][:, 2] - e1)).reshape(3, 1)
    return ct.ss(phi[0], B, np.array([[0.0, 1.0, 0.0]]), [[0.0]], dt=sample_time)


def eso_measurement_ss(bandwidth: float, sample_time: float) -> ct.StateSpace:
    """One ESO axis: its measurement ``y_k`` (velocity or rate) to ``z_2,k`` (b = 0).

    State ``[z_k-1, y_k-1]``: ``z_k = Phi z_k-1 + Gamma_1 y_k-1 + Gamma_2 y_k``.
    """
    phi, gamma = eso_matrices([bandwidth], sample_time)
    g1, g2 = gamma[0][:, 1], gamma[0][:, 2]
    A = np.zeros((4, 4))
    A[:3, :3], A[:3, 3] = phi[0], g1
    B = np.r_[g2, 1.0].reshape(4, 1)
    C = np.r_[phi[0][1], g1[1]].reshape(1, 4)
    return ct.ss(A, B, C, [[g2[1]]], dt=sample_time)


def _inertia(settings: Settings) -> list[float]:
    return [float(j) for j in settings.platform.inertia]


# ------------------------------------------------------------------ INDI's implicit estimate (S8)
def indi_disturbance(settings: Settings) -> dict:
    """``z^-1 G_lpf`` per channel."""
    return {ch: delayed_first_order_tf(p, settings.sample_time)
            for ch, p in zip(("force", "torque"), filter_poles(settings))}


def indi_noise(settings: Settings) -> dict:
    """Accelerometer noise to the force estimate ``m_n G_lpf``; gyro noise to the torque
    estimate: filtered, then differentiated ``J_i D G_lpf``."""
    Ts = settings.sample_time
    g_force, g_torque = (first_order_tf(p, Ts) for p in filter_poles(settings))
    D = difference_tf(Ts)
    J = _inertia(settings)
    return {"force": [float(settings.platform.mass) * g_force] * 3,
            "torque": [J[i] * (D * g_torque) for i in range(3)]}


# ------------------------------------------------------------------ the first-order NDO (S9)
def ndo_disturbance(settings: Settings) -> dict:
    """``z^-1 G_obs`` per channel."""
    return {ch: delayed_first_order_tf(p, settings.sample_time)
            for ch, p in zip(("force", "torque"), observer_poles(settings))}


def ndo_noise(settings: Settings) -> dict:
    """``m_n G_obs`` from the accelerometer; the raw gyro differentiated, then observed,
    ``G_obs J_i D``."""
    Ts = settings.sample_time
    g_force, g_torque = (first_order_tf(p, Ts) for p in observer_poles(settings))
    D = difference_tf(Ts)
    J = _inertia(settings)
    return {"force": [float(settings.platform.mass) * g_force] * 3,
            "torque": [(g_torque * D) * J[i] for i in range(3)]}


# ------------------------------------------------------------------ the momentum observer (S15)
def mbo_noise(settings: Settings) -> dict:
    """The momentum residual differences the velocity and the rate: ``m_n D G_obs``,
    ``J_i D G_obs`` (the gyroscopic term, quadratic in the rate, is left out)."""
    Ts = settings.sample_time
    g_force, g_torque = (first_order_tf(p, Ts) for p in observer_poles(settings))
    D = difference_tf(Ts)
    J = _inertia(settings)
    return {"force": [float(settings.platform.mass) * (D * g_force)] * 3,
            "torque": [J[i] * (D * g_torque) for i in range(3)]}


# ---------------------------------------------------------- the extended-state observer (S15)
def eso_disturbance(settings: Settings) -> dict:
    """``eso_disturbance_ss`` at the force and the torque bandwidth."""
    w = eso_bandwidths(settings.observer)
    Ts = settings.sample_time
    return {"force": eso_disturbance_ss(float(w[0]), Ts),
            "torque": eso_disturbance_ss(float(w[3]), Ts)}


def eso_noise(settings: Settings) -> dict:
    """``m_n`` and ``J_i`` times ``eso_measurement_ss`` (velocity and rate)."""
    w = eso_bandwidths(settings.observer)
    Ts = settings.sample_time
    eso_f, eso_t = eso_measurement_ss(float(w[0]), Ts), eso_measurement_ss(float(w[3]), Ts)
    J = _inertia(settings)
    return {"force": [float(settings.platform.mass) * eso_f] * 3,
            "torque": [J[i] * eso_t for i in range(3)]}


INDI = Estimator("indi", "INDI implicit (LPF)", ("accelerometer", "gyro"),
                 indi_disturbance, indi_noise)
NDO = Estimator("ndo", "NDO (first order)", ("accelerometer", "gyro"),
                ndo_disturbance, ndo_noise)
MBO = Estimator("mbo", "MBO (first order, momentum)", ("velocity", "rate"),
                ndo_disturbance, mbo_noise)
ESO = Estimator("eso", "ESO (triple pole)", ("velocity", "rate"), eso_disturbance, eso_noise)
NONE = Estimator("none", "none (d_hat = 0)")
