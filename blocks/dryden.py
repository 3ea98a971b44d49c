"""Dryden turbulence as a wind process (MIL-F-8785C / MIL-HDBK-1797 low altitude, MODEL.md S16).

Parameters are SI; the low-altitude formulas take the altitude ``h`` in feet (1 ft =
0.3048 m) and give the scale lengths in feet, converted back to metres::

    L_u = L_v = h / (0.177 + 0.000823 h)^1.2,     L_w = h                       [ft]
    sigma_w = 0.1 W20,     sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4

``W20`` is the mean wind speed at 20 ft: 15, 30, 45 kt for the light, moderate and
severe levels (1 kt = 1852/3600 m/s), or given directly. The form is stated for
10 ft <= h <= 1000 ft; below 10 ft the 10 ft values are used (the vehicle hovers lower).

Shaping filters, ``T = L / V``, driven by white noise of unit one-sided PSD per rad/s::

    H_u(s) = sigma_u sqrt(2 L_u / (pi V)) / (1 + T_u s)
    H_v(s) = sigma_v sqrt(L_v / (pi V)) (1 + sqrt(3) T_v s) / (1 + T_v s)^2      (same for w)

with the one-sided PSDs ``Phi(omega) = |H(j omega)|^2`` whose integral over ``omega >= 0``
is ``sigma^2``. ``V`` is the speed at which the frozen turbulence field is carried past
the vehicle; a hovering vehicle has no airspeed of its own, so ``V`` is the mean wind
speed at ``h`` (log profile below), floored at ``airspeed_floor``, unless set.

Mean wind (MIL-F-8785C log profile, ``z0 = 0.15 ft``): ``W(h) = W20 ln(h/z0) / ln(20/z0)``,
blowing horizontally towards ``direction_deg`` (from world x towards y). The turbulence
axes are u along the mean wind, v horizontal to its left, w vertical (world z, up).

Exact discretisation. Each filter is a state-space model ``x' = A x + B eta`` (unit
intensity), ``y = C x``; ``Phi = exp(A Ts)`` and the driving-noise covariance
``Q_d = int_0^Ts exp(A s) B B^T exp(A^T s) ds`` come from Van Loan's block exponential,
so the sampled state has exactly the covariance of the continuous one at every lag. The
wind stream gives one standard normal per component and step, fewer than the states, so
the sampled output is generated in its innovations form (steady-state Kalman predictor of
``y`` from its past, ``R = 0``)::

    y_k = C xh_k + e_k,     xh_k+1 = Phi xh_k + K e_k,     e_k = sqrt(Omega) xi_k

which has the same Gaussian law as ``y_k = C x(t_k)``: its autocovariance equals
``C exp(A k Ts) P C^T`` at every lag ``k`` (``P`` the stationary covariance). Started with
``xh_0 ~ N(0, P - Sigma)`` (``Sigma`` the prediction-error covariance) the sequence is
stationary from its first sample; ``initial_state`` makes that start from 6 standard
normals of a separate stream.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._jit import kernel
from .validators import finite, flag, one_of, positive, positive_argument, show

__all__ = ["FOOT", "KNOT", "INTENSITY_W20_KT", "MIN_ALTITUDE_FT", "MAX_ALTITUDE_FT",
           "ROUGHNESS_FT", "DrydenTurbulence", "shaping_filters", "DrydenProcess",
           "dryden_wind"]

FOOT = 0.3048                 # [m]
KNOT = 1852.0 / 3600.0        # [m/s]
#: W20 of the intensity levels [kt] (MIL-F-8785C low altitude)
INTENSITY_W20_KT = {"light": 15.0, "moderate": 30.0, "severe": 45.0}
#: Validity of the low-altitude form [ft]
MIN_ALTITUDE_FT, MAX_ALTITUDE_FT = 10.0, 1000.0
#: Surface roughness length of the mean-wind log profile [ft]
ROUGHNESS_FT = 0.15


@dataclass(frozen=True)
class DrydenTurbulence:
    """Low-altitude Dryden turbulence and mean wind (S16), SI units.

    Bounds: ``altitude`` positive and at most 1000 ft (304.8 m); ``intensity`` one of
    ``INTENSITY_W20_KT``; ``wind_speed_20ft`` None or non-negative (it overrides the
    level); ``airspeed`` None or positive; ``airspeed_floor`` positive; ``direction_deg``
    finite.
    """

    altitude: float = MIN_ALTITUDE_FT * FOOT   # h [m]
    intensity: str = "light"                   # W20 = 15 | 30 | 45 kt
    wind_speed_20ft: float | None = None       # W20 [m/s]
    airspeed: float | None = None              # V [m/s]; None: max(W(h), airspeed_floor)
    airspeed_floor: float = 1.0                # [m/s]
    direction_deg: float = 0.0                 # mean wind heading, from world x towards y
    add_mean_wind: bool = True                 # add W(h) to the turbulence

    def __post_init__(self):
        w = "DrydenTurbulence"
        h = float(positive(w, "altitude", self.altitude))
        if h > MAX_ALTITUDE_FT * FOOT:
            raise ValueError(f"{w}.altitude must be at most {MAX_ALTITUDE_FT * FOOT!r} m "
                             f"(1000 ft, the low-altitude form), got {show(self.altitude)}")
        one_of(w, "intensity", self.intensity, tuple(INTENSITY_W20_KT))
        if self.wind_speed_20ft is not None:
            if float(finite(w, "wind_speed_20ft", self.wind_speed_20ft)) < 0:
                raise ValueError(f"{w}.wind_speed_20ft must be >= 0, "
                                 f"got {show(self.wind_speed_20ft)}")
        if self.airspeed is not None:
            positive(w, "airspeed", self.airspeed)
        positive(w, "airspeed_floor", self.airspeed_floor)
        finite(w, "direction_deg", self.direction_deg)
        flag(w, "add_mean_wind", self.add_mean_wind)

    @property
    def w20(self) -> float:
        """W20, the mean wind speed at 20 ft [m/s]."""
        if self.wind_speed_20ft is not None:
            return float(self.wind_speed_20ft)
        return INTENSITY_W20_KT[self.intensity] * KNOT

    @property
    def altitude_ft(self) -> float:
        """h [ft] as the formulas use it: clamped up to 10 ft."""
        return max(self.altitude / FOOT, MIN_ALTITUDE_FT)

    @property
    def mean_wind_speed(self) -> float:
        """``W(h) = W20 ln(h/z0) / ln(20/z0)`` [m/s]."""
        return self.w20 * math.log(self.altitude_ft / ROUGHNESS_FT) / math.log(
            20.0 / ROUGHNESS_FT)

    @property
    def mean_wind(self) -> np.ndarray:
        """The mean wind velocity, world frame [m/s] (zero when ``add_mean_wind`` is off)."""
        if not self.add_mean_wind:
            return np.zeros(3)
        psi = math.radians(self.direction_deg)
        return self.mean_wind_speed * np.array([math.cos(psi), math.sin(psi), 0.0])

    @property
    def axes(self) -> np.ndarray:
        """(3, 3) world components of the turbulence axes u, v, w (as columns)."""
        psi = math.radians(self.direction_deg)
        c, s = math.cos(psi), math.sin(psi)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    @property
    def speed(self) -> float:
        """V [m/s]: ``airspeed``, else ``max(W(h), airspeed_floor)``."""
        if self.airspeed is not None:
            return float(self.airspeed)
        return max(self.mean_wind_speed, float(self.airspeed_floor))

    @property
    def scale_lengths(self) -> np.ndarray:
        """``(L_u, L_v, L_w)`` [m]."""
        h = self.altitude_ft
        l_uv = h / (0.177 + 0.000823 * h) ** 1.2
        return np.array([l_uv, l_uv, h]) * FOOT

    @property
    def intensities(self) -> np.ndarray:
        """``(sigma_u, sigma_v, sigma_w)`` [m/s]."""
        h = self.altitude_ft
        sigma_w = 0.1 * self.w20
        sigma_uv = sigma_w / (0.177 + 0.000823 * h) ** 0.4
        return np.array([sigma_uv, sigma_uv, sigma_w])

    def psd(self, omega: np.ndarray) -> np.ndarray:
        """One-sided PSDs ``Phi_u, Phi_v, Phi_w`` at ``omega`` [rad/s], (3, n) [(m/s)^2 s/rad].

        Their integrals over ``omega >= 0`` are the variances ``sigma^2``.
        """
        omega = np.asarray(omega, dtype=float)
        V = self.speed
        (lu, lv, lw), (su, sv, sw) = self.scale_lengths, self.intensities
        out = np.empty((3, omega.size))
        out[0] = su ** 2 * 2.0 * lu / (math.pi * V) / (1.0 + (lu * omega / V) ** 2)
        for i, (L, s) in ((1, (lv, sv)), (2, (lw, sw))):
            x2 = (L * omega / V) ** 2
            out[i] = s ** 2 * L / (math.pi * V) * (1.0 + 3.0 * x2) / (1.0 + x2) ** 2
        return out


def shaping_filters(turbulence: DrydenTurbulence) -> list[tuple[np.ndarray, np.ndarray,
                                                               np.ndarray]]:
    """``(A, B, C)`` of the three shaping filters, driven by unit-intensity white noise.

    ``C (sI - A)^-1 B = sqrt(pi) H(s)`` (unit intensity = one-sided PSD pi per rad/s).
    u: ``A = -1/T``, ``B = sigma sqrt(2/T)``, ``C = 1``. v, w: a unit-variance first-order
    state ``x1`` and a second pole ``x2' = (x1 - x2)/T``, ``y = c1 x1 + c2 x2`` with
    ``c1 = sqrt(3) sigma / sqrt(2)``, ``c2 = (1 - sqrt(3)) sigma / sqrt(2)``.
    """
    V = turbulence.speed
    filters = []
    for i, (L, s) in enumerate(zip(turbulence.scale_lengths, turbulence.intensities)):
        a = V / L
        if i == 0:
            filters.append((np.array([[-a]]), np.array([[s * math.sqrt(2.0 * a)]]),
                            np.array([[1.0]])))
            continue
        g = math.sqrt(2.0 * a)
        k = s * math.sqrt(1.0 / a)        # sigma sqrt(T)
        c1 = k * math.sqrt(3.0) * a / g
        c2 = k * a * (1.0 - math.sqrt(3.0)) / g
        filters.append((np.array([[-a, 0.0], [a, -a]]), np.array([[g], [0.0]]),
                        np.array([[c1, c2]])))
    return filters


def _discrete(A, B, ts):
    """``(Phi, Q_d)`` by Van Loan: ``expm([[-A, B B^T], [0, A^T]] Ts)``."""
    import scipy.linalg as sl  # set-up only: a run without Dryden wind never loads it

    n = A.shape[0]
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n], M[:n, n:], M[n:, n:] = -A, B @ B.T, A.T
    E = sl.expm(M * ts)
    phi = E[n:, n:].T
    q = phi @ E[:n, n:]
    return phi, 0.5 * (q + q.T)


def _sqrt_psd(M):
    """A square root ``S S^T = M`` of a symmetric positive semi-definite matrix."""
    vals, vecs = np.linalg.eigh(0.5 * (M + M.T))
    return vecs * np.sqrt(np.clip(vals, 0.0, None))


@dataclass
class DrydenProcess:
    """The discretised Dryden wind of one sample time: constants of ``dryden_wind`` (S16).

    Attributes (components u, v, w padded to two states each; u's second state stays 0):
    ``phi`` (3, 2, 2), ``gain`` (3, 2) = K, ``out`` (3, 2) = C, ``sd`` (3,) = sqrt(Omega),
    ``axes`` (3, 3), ``mean`` (3,), ``init_sqrt`` (3, 2, 2) with
    ``init_sqrt init_sqrt^T = P - Sigma``; ``P`` (3, 2, 2) the stationary covariances.
    """

    turbulence: DrydenTurbulence
    sample_time: float

    def __post_init__(self):
        import scipy.linalg as sl  # set-up only: a run without Dryden wind never loads it

        ts = positive_argument("sample_time", self.sample_time)
        self.phi = np.zeros((3, 2, 2))
        self.gain = np.zeros((3, 2))
        self.out = np.zeros((3, 2))
        self.sd = np.zeros(3)
        self.init_sqrt = np.zeros((3, 2, 2))
        self.P = np.zeros((3, 2, 2))
        self.axes = self.turbulence.axes
        self.mean = self.turbulence.mean_wind
        for i, (A, B, C) in enumerate(shaping_filters(self.turbulence)):
            n = A.shape[0]
            phi, q = _discrete(A, B, ts)
            P = sl.solve_continuous_lyapunov(A, -B @ B.T)
            if not np.any(q):  # zero intensity: no turbulence on this axis
                self.phi[i, :n, :n] = phi
                self.out[i, :n] = C[0]
                continue
            sigma = sl.solve_discrete_are(phi.T, C.T, q, np.zeros((1, 1)))
            omega = float((C @ sigma @ C.T)[0, 0])
            self.phi[i, :n, :n] = phi
            self.gain[i, :n] = (phi @ sigma @ C.T)[:, 0] / omega
            self.out[i, :n] = C[0]
            self.sd[i] = math.sqrt(omega)
            self.P[i, :n, :n] = P
            self.init_sqrt[i, :n, :n] = _sqrt_psd(P - sigma)

    def initial_state(self, zeta: np.ndarray | None = None) -> np.ndarray:
        """``xh_0`` (3, 2): ``init_sqrt zeta`` for 6 standard normals ``zeta`` (stationary
        start), or 0 (start from rest, the output variance then rises to sigma^2)."""
        if zeta is None:
            return np.zeros((3, 2))
        zeta = np.asarray(zeta, dtype=float).reshape(3, 2)
        return np.einsum("ijk,ik->ij", self.init_sqrt, zeta)

    def take(self, xi: np.ndarray, state: np.ndarray) -> np.ndarray:
        """Wind velocities (n, 3) [m/s, world] from the draws ``xi`` (n, 3); ``state``
        (3, 2) is advanced in place (carry it from chunk to chunk)."""
        xi = np.asarray(xi, dtype=float)
        v = np.empty((xi.shape[0], 3))
        dryden_wind(xi, self.phi, self.gain, self.out, self.sd, self.axes, self.mean, state, v)
        return v


@kernel
def dryden_wind(xi, phi, gain, out_map, sd, axes, mean, state, out):
    """Dryden wind velocity samples from standard normals (S16).

    For each step k and turbulence axis i (u, v, w), with ``e = sd_i xi_k,i``::

        y_i = C_i xh_i + e,        xh_i <- Phi_i xh_i + K_i e

    and ``out_k = mean + axes y``. ``xi`` : (n, 3); ``phi`` (3, 2, 2), ``gain`` (3, 2),
    ``out_map`` (3, 2) = C, ``sd`` (3,), ``axes`` (3, 3), ``mean`` (3,); ``state`` (3, 2)
    the predictor states, updated in place; ``out`` : (n, 3) [m/s].
    """
    for k in range(xi.shape[0]):
        y0 = 0.0
        y1 = 0.0
        y2 = 0.0
        for i in range(3):
            e = sd[i] * xi[k, i]
            s0 = state[i, 0]
            s1 = state[i, 1]
            y = out_map[i, 0] * s0 + out_map[i, 1] * s1 + e
            state[i, 0] = phi[i, 0, 0] * s0 + phi[i, 0, 1] * s1 + gain[i, 0] * e
            state[i, 1] = phi[i, 1, 0] * s0 + phi[i, 1, 1] * s1 + gain[i, 1] * e
            if i == 0:
                y0 = y
            elif i == 1:
                y1 = y
            else:
                y2 = y
        for j in range(3):
            out[k, j] = mean[j] + axes[j, 0] * y0 + axes[j, 1] * y1 + axes[j, 2] * y2
