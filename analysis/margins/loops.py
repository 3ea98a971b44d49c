"""The hover loop of a law broken at the plant input, and its margins (see the package's
docstring)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from indindo.blocks._lazy import control as ct
from indindo.blocks.parameters import (DEFAULT_SETTINGS, WIND_MODELS, Case, Settings,
                                       WindModel)
from indindo.diagrams import fast, registry
from indindo.diagrams.fast import DEXT_HELD, W_HELD

from ..linear import (D_EXT, N_EXO, fast_stepper, hover_case, hover_equilibrium,
                      hover_settings, linearize_loop, step_jacobian)

__all__ = ["BREAKS", "BrokenLoop", "CHANNELS", "ENGINES", "GROWTH_SIZE", "LOWEST_FREQUENCY",
           "N_FREQUENCIES", "WINDY_MODEL", "broken_from", "broken_loop", "channel_loop_response",
           "equilibrium", "first_order_margins", "frequency_grid", "law_margins", "loop_matrices",
           "mimo_margins", "siso_margins", "uniform_delay_margin", "windy_case", "windy_wrench"]

CHANNELS = ("F_x", "F_y", "F_z", "tau_x", "tau_y", "tau_z")
BREAKS = ("effectiveness", "actuator")
ENGINES = ("fast", "control")
N_FREQUENCIES = 400             # points of the frequency grid (crossings placed exactly)
LOWEST_FREQUENCY = 1e-2         # [rad/s] its lowest point
GROWTH_SIZE = 1e-4              # the step off the equilibrium of a growth run
WINDY_MODEL = "strong_gusty"    # the wind model whose mean and drag make the windy case


# ------------------------------------------------------------------ operating points
def windy_case(model: str = WINDY_MODEL) -> Case:
    """A deterministic case with the drag of ``WIND_MODELS[model]`` (no gusts)."""
    if model not in WIND_MODELS:
        raise ValueError(f"wind model must be one of {tuple(WIND_MODELS)}, got {model!r}")
    w = WIND_MODELS[model]
    return Case(f"mean_{model}", wind=WindModel(name=f"mean_{model}", drag=w.drag))


def windy_wrench(settings: Settings, model: str = WINDY_MODEL) -> np.ndarray:
    """The mean wind's drag wrench at hover (R = I, v = 0) [N, N m]: ``d v_wind`` at the
    centre of mass and its moment ``r_cp x d v_wind`` (S3)."""
    w = WIND_MODELS[model]
    force = float(w.drag) * np.asarray(w.mean, dtype=float)
    r_cp = np.asarray(settings.options.center_of_pressure, dtype=float)
    return np.r_[force, np.cross(r_cp, force)]


def _exo(d_ext: np.ndarray | None) -> np.ndarray:
    exo = np.zeros(N_EXO)
    if d_ext is not None:
        exo[D_EXT] = d_ext
    return exo


_jacobian = step_jacobian  # central differences of the step in x and in exo


def equilibrium(controller: str, settings: Settings, case: Case,
                d_ext: np.ndarray | None = None, *, tol: float = 1e-12,
                max_iter: int = 8) -> np.ndarray:
    """The fixed point of the fast engine's step under a constant external wrench.

    Newton steps from the hover equilibrium (``linear.hover_equilibrium``; without
    ``d_ext`` that equilibrium itself), or, under vehicle options, from the loop's
    initial state at rest (``fast.initial_loop_state``: every block, the rotors' and the
    rotor model's included, at its first-sample rule).
    """
    if settings.vehicle.is_paper_model:
        x = hover_equilibrium(controller, settings, case)
        if d_ext is None or not np.any(d_ext):
            return x
    else:  # the vehicle blocks start from the first samples too (rotors at hover speed)
        x = fast.initial_loop_state(controller, settings, case, np.zeros(N_EXO))
    f, exo = fast_stepper(controller, settings, case), _exo(d_ext)
    for _ in range(max_iter):
        step = f(x, exo) - x
        if np.max(np.abs(step)) <= tol:
            return x
        A, _ = _jacobian(f, x, exo)
        x = x + np.linalg.solve(np.eye(x.size) - A, step)
    raise ValueError(f"no equilibrium of {controller!r} under d_ext = "
                     f"{np.round(d_ext, 6).tolist()}: residual {np.max(np.abs(step)):.3g}")


# ------------------------------------------------------------------ broken loops
@dataclass(frozen=True)
class BrokenLoop:
    """``x+ = A x + B w_in``, ``w_cmd = C x``: the loop broken at the plant input.

    Closing ``w_in = w_cmd`` gives the loop back; ``L = -P`` with ``P = C (zI - A)^-1 B``.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    sample_time: float

    def plant_response(self, omega: np.ndarray) -> np.ndarray:
        """``P(e^{j omega Ts})``, (n_omega, 6, 6), by batched linear solves."""
        z = np.exp(1j * np.asarray(omega, dtype=float) * self.sample_time)
        n = self.A.shape[0]
        M = z[:, None, None] * np.eye(n)[None] - self.A[None]
        X = np.linalg.solve(M, np.broadcast_to(self.B, (z.size,) + self.B.shape))
        return self.C[None] @ X

    def loop_response(self, omega: np.ndarray) -> np.ndarray:
        """``L = -P`` on the grid, (n_omega, 6, 6)."""
        return -self.plant_response(omega)

    def state_space(self) -> ct.StateSpace:
        """``L = -P`` as a python-control system (dt = Ts)."""
        return ct.ss(self.A, self.B, -self.C, np.zeros((self.C.shape[0], self.B.shape[1])),
                     self.sample_time)

    def closed_with_delay(self, samples: int) -> np.ndarray:
        """The closed loop's step matrix with ``samples`` steps of delay in every channel."""
        d = int(samples)
        n, m = self.A.shape[0], self.B.shape[1]
        if d == 0:
            return self.A + self.B @ self.C
        N = n + d * m
        M = np.zeros((N, N))
        M[:n, :n] = self.A
        M[:n, n:n + m] = self.B           # the oldest command enters the plant
        for k in range(d - 1):            # the register shifts by one
            M[n + k * m:n + (k + 1) * m, n + (k + 1) * m:n + (k + 2) * m] = np.eye(m)
        M[n + (d - 1) * m:, :n] = self.C  # the newest command
        return M


def loop_matrices(controller: str, settings: Settings, case: Case, *, engine: str = "fast",
                  d_ext: np.ndarray | None = None):
    """``(A, B_d, C_w)`` of the closed loop at its equilibrium.

    ``engine="fast"``: the fast engine's Jacobian (``C_w`` the rows of ``w_held``, what
    the step writes as the next held wrench); ``"control"``: ``ct.linearize`` of the
    python-control loop (``C_w`` its output ``w``, the commanded wrench; no ``d_ext``).
    """
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {ENGINES}, got {engine!r}")
    if engine == "control":
        if d_ext is not None and np.any(d_ext):
            raise ValueError("d_ext must be None with engine 'control' (it linearises at "
                             "rest)")
        lin = linearize_loop(controller, settings, case)
        ins, outs = list(lin.input_labels), list(lin.output_labels)
        B = lin.B[:, [ins.index(f"d_ext[{i}]") for i in range(6)]]
        rows = [outs.index(f"w[{i}]") for i in range(6)]
        if np.any(lin.D[rows][:, [ins.index(f"d_ext[{i}]") for i in range(6)]]):
            raise ValueError(f"loop of {controller!r}: the wrench reads d_ext directly")
        return np.asarray(lin.A), np.asarray(B), np.asarray(lin.C[rows])
    x = equilibrium(controller, settings, case, d_ext)
    A, B = _jacobian(fast_stepper(controller, settings, case), x, _exo(d_ext))
    return A, B[:, D_EXT], A[W_HELD:W_HELD + 6].copy()


def broken_from(A: np.ndarray, B_d: np.ndarray, C_w: np.ndarray, sample_time: float,
                break_point: str = "effectiveness") -> BrokenLoop:
    """The loop broken at ``break_point`` (``BREAKS``) from the closed loop's matrices."""
    if break_point not in BREAKS:
        raise ValueError(f"break_point must be one of {BREAKS}, got {break_point!r}")
    B = np.array(B_d, dtype=float)
    if break_point == "actuator":
        B[DEXT_HELD:DEXT_HELD + 6] = 0.0
        B[W_HELD:W_HELD + 6] = np.eye(6)
    return BrokenLoop(np.asarray(A) - B @ C_w, B, np.asarray(C_w, dtype=float),
                      float(sample_time))


def broken_loop(controller: str, settings: Settings = DEFAULT_SETTINGS,
                case: Case | None = None, *, engine: str = "fast",
                break_point: str = "effectiveness",
                d_ext: np.ndarray | None = None) -> BrokenLoop:
    """The hover loop of a registered law broken at the plant input."""
    registry.get(controller)
    hs = hover_settings(settings)
    A, B, C = loop_matrices(controller, hs, case or hover_case(), engine=engine, d_ext=d_ext)
    return broken_from(A, B, C, hs.sample_time, break_point)


# ------------------------------------------------------------------ margins
def frequency_grid(sample_time: float, n: int = N_FREQUENCIES) -> np.ndarray:
    """``n`` log-spaced frequencies from ``LOWEST_FREQUENCY`` to just below Nyquist."""
    return np.logspace(math.log10(LOWEST_FREQUENCY), math.log10(0.9999 * math.pi / sample_time),
                       int(n))


def channel_loop_response(L: np.ndarray, channel: int) -> np.ndarray:
    """Loop-at-a-time ``L_i`` of channel ``i`` from the MIMO ``L`` (n_omega, m, m): the
    other channels closed, ``L_i = L_ii - L_iJ (I + L_JJ)^-1 L_Ji``."""
    m = L.shape[1]
    J = [j for j in range(m) if j != channel]
    if not J:
        return L[:, channel, channel]
    inner = np.linalg.solve(np.eye(len(J))[None] + L[:, J][:, :, J], L[:, J][:, :, [channel]])
    return L[:, channel, channel] - (L[:, [channel]][:, :, J] @ inner)[:, 0, 0]


def _crossings(g: np.ndarray) -> np.ndarray:
    """Indices ``i`` where ``g > 0`` differs between ``g[i]`` and ``g[i + 1]``."""
    pos = np.asarray(g) > 0
    return np.flatnonzero(pos[:-1] != pos[1:])


def _crossing(fun: Callable[[float], float], omega: np.ndarray, values: np.ndarray, i: int,
              exact: bool) -> float:
    """The frequency in ``[omega[i], omega[i + 1]]`` where ``fun`` changes sign: Brent's
    method on the exact response when ``exact``, else interpolated on the grid (log omega)."""
    a, b = float(omega[i]), float(omega[i + 1])
    if exact:
        from scipy.optimize import brentq
        return float(brentq(fun, a, b, xtol=1e-13 * b, rtol=4 * np.finfo(float).eps))
    t = values[i] / (values[i] - values[i + 1])
    return float(a * (b / a) ** t)


def siso_margins(L: np.ndarray, omega: np.ndarray, sample_time: float,
                 nyquist_value: complex | None = None,
                 response: Callable[[np.ndarray], np.ndarray] | None = None) -> dict:
    """Margins of a SISO loop from its response ``L`` on ``omega`` (JSON-ready).

    The grid brackets every crossing: gain crossovers (``|L| = 1``) and phase crossovers
    (``Im L = 0`` with ``Re L < 0``, where the phase is -180 deg); each is placed by Brent's
    method on ``response`` (``response(omega) -> L``, exact to rounding), or, without it,
    by interpolation on the grid. ``nyquist_value`` (``L(-1)``), when real and negative,
    adds the phase crossover at Nyquist. Keys: ``gain_margin`` (smallest factor > 1, inf
    if none), ``lower_gain_margin`` (largest factor < 1, 0 if none), ``phase_margin_deg``
    (``180 + arg L`` in (-180, 180]) and ``crossover_rad_s`` (the crossover of the smallest
    delay margin), ``delay_margin_s`` (``((pi + arg L) mod 2 pi) / omega_c``),
    ``delay_margin_samples``, ``disk_margin`` (skew 0), ``peak_sensitivity``,
    ``peak_complementary`` (on the grid).
    """
    L = np.asarray(L, dtype=complex)
    omega = np.asarray(omega, dtype=float)
    exact = response is not None
    at = (lambda w: complex(np.asarray(response(np.array([w]))).reshape(-1)[0])) if exact \
        else None
    mag = np.abs(L) - 1.0
    gms = []
    for i in _crossings(L.imag):
        w = _crossing(lambda x: at(x).imag, omega, L.imag, i, exact)
        v = at(w) if exact else L[i] + (L[i + 1] - L[i]) * (w - omega[i]) / (omega[i + 1]
                                                                            - omega[i])
        if v.real < 0 and abs(v.real) > 0:
            gms.append(1.0 / abs(v.real))
    if nyquist_value is not None:
        v = complex(nyquist_value)
        if abs(v.imag) <= 1e-9 * max(1.0, abs(v)) and v.real < 0:
            gms.append(1.0 / abs(v.real))
    above = [g for g in gms if g > 1.0]
    below = [g for g in gms if g < 1.0]
    delays = []
    for i in _crossings(mag):
        w = _crossing(lambda x: abs(at(x)) - 1.0, omega, mag, i, exact)
        v = at(w) if exact else L[i] + (L[i + 1] - L[i]) * (w - omega[i]) / (omega[i + 1]
                                                                            - omega[i])
        lag = (math.pi + math.atan2(v.imag, v.real)) % (2 * math.pi)  # phase to reach -180
        pm = math.degrees(lag if lag <= math.pi else lag - 2 * math.pi)
        delays.append((lag / w, pm, w))
    S = 1.0 / (1.0 + L)
    if delays:
        dm, pm_c, w_c = min(delays)
    else:
        dm, pm_c, w_c = math.inf, math.inf, math.nan
    return {"gain_margin": min(above) if above else math.inf,
            "lower_gain_margin": max(below) if below else 0.0,
            "phase_margin_deg": pm_c, "crossover_rad_s": w_c,
            "delay_margin_s": dm, "delay_margin_samples": dm / sample_time,
            "disk_margin": float(1.0 / np.max(np.abs(S - 0.5))),
            "peak_sensitivity": float(np.max(np.abs(S))),
            "peak_complementary": float(np.max(np.abs(1.0 - S)))}


def mimo_margins(loop: BrokenLoop, omega: np.ndarray, L: np.ndarray | None = None) -> dict:
    """Peaks of ``sigma_max(S)``, ``sigma_max(T)`` and the MIMO disk margin (skew 0).

    ``disk_margin_method``: ``"ct.disk_margins"`` (structured, slycot present) or
    ``"unstructured bound"`` (``1 / max sigma_max(S - I/2)``).
    """
    L = loop.loop_response(omega) if L is None else L
    m = L.shape[1]
    S = np.linalg.inv(np.eye(m)[None] + L)
    sv = lambda M: np.linalg.svd(M, compute_uv=False)[:, 0]  # noqa: E731
    out = {"peak_sensitivity": float(sv(S).max()),
           "peak_complementary": float(sv(np.eye(m)[None] - S).max())}
    try:
        dm, _, _ = ct.disk_margins(loop.state_space(), omega, skew=0.0)
        out.update(disk_margin=float(dm), disk_margin_method="ct.disk_margins")
    except ct.ControlMIMONotImplemented:
        out.update(disk_margin=float(1.0 / sv(S - 0.5 * np.eye(m)[None]).max()),
                   disk_margin_method="unstructured bound")
    return out


def _nyquist_channel(loop: BrokenLoop, channel: int) -> complex:
    return complex(channel_loop_response(loop.loop_response(np.array([math.pi
                                                                     / loop.sample_time])),
                                         channel)[0])


def _channel_response(loop: BrokenLoop, channel: int) -> Callable[[np.ndarray], np.ndarray]:
    return lambda w: channel_loop_response(loop.loop_response(np.atleast_1d(w)), channel)


def law_margins(controller: str, settings: Settings = DEFAULT_SETTINGS, *,
                engine: str = "fast", break_point: str = "effectiveness",
                case: Case | None = None, d_ext: np.ndarray | None = None,
                n_frequencies: int = N_FREQUENCIES, loop: BrokenLoop | None = None) -> dict:
    """Every margin of one law's loop broken at ``break_point``: ``{"channels": {name:
    siso_margins}, "mimo": mimo_margins, ...}``."""
    loop = loop or broken_loop(controller, settings, case, engine=engine,
                               break_point=break_point, d_ext=d_ext)
    omega = frequency_grid(loop.sample_time, n_frequencies)
    L = loop.loop_response(omega)
    channels = {name: siso_margins(channel_loop_response(L, i), omega, loop.sample_time,
                                   _nyquist_channel(loop, i), _channel_response(loop, i))
                for i, name in enumerate(CHANNELS)}
    return {"controller": controller, "break_point": break_point, "engine": engine,
            "sample_time_s": loop.sample_time, "channels": channels,
            "uniform_delay_margin_samples": uniform_delay_margin(loop, omega),
            "mimo": mimo_margins(loop, omega, L),
            "closed_loop_spectral_radius": float(np.max(np.abs(np.linalg.eigvals(
                loop.A + loop.B @ loop.C))))}


def uniform_delay_margin(loop: BrokenLoop, omega: np.ndarray) -> float:
    """Smallest delay [samples], the same in every channel, that makes the loop unstable.

    Generalised Nyquist: the closed loop with the delay ``tau`` is ``I + L e^{-j omega
    tau}``; an eigenvalue ``lambda_k(omega)`` of ``L`` (a characteristic locus, tracked
    across the grid by matching the nearest eigenvalues) that crosses ``|lambda| = 1`` at
    ``omega_c`` reaches -1 first at ``tau = ((pi + arg lambda_k) mod 2 pi) / omega_c``.
    Equal to the smallest loop-at-a-time delay margin when the channels are decoupled,
    below it when they are coupled. inf when no locus crosses 1.
    """
    from scipy.optimize import linear_sum_assignment

    lam = np.linalg.eigvals(loop.loop_response(omega))
    for i in range(1, lam.shape[0]):
        a, b = lam[i - 1], lam[i]
        cost = np.abs(a[:, None] - b[None, :]) / (np.abs(a[:, None]) + np.abs(b[None, :])
                                                  + 1e-300)
        _, cols = linear_sum_assignment(cost)
        lam[i] = b[cols]
    best = math.inf
    g = np.abs(lam) - 1.0
    for k in range(lam.shape[1]):
        for i in np.flatnonzero(np.sign(g[:-1, k]) != np.sign(g[1:, k])):
            t = g[i, k] / (g[i, k] - g[i + 1, k])
            w = omega[i] * (omega[i + 1] / omega[i]) ** t
            z = lam[i, k] + t * (lam[i + 1, k] - lam[i, k])
            tau = ((math.pi + math.atan2(z.imag, z.real)) % (2 * math.pi)) / w
            best = min(best, tau / loop.sample_time)
    return best


def first_order_margins(gain: float, sample_time: float) -> dict:
    """Closed forms of the discrete integrator loop ``L = k / (z - 1)``, ``0 < k < 2``.

    Closed loop pole ``1 - k``: gain margin ``2 / k``. ``|L| = 1`` at
    ``theta = 2 asin(k/2)`` (``omega_c = theta / Ts``), where ``arg L = -(pi + theta)/2``:
    phase margin ``(pi - theta) / 2``, delay margin ``PM / omega_c``.
    """
    k = float(gain)
    if not 0 < k < 2:
        raise ValueError(f"gain must be in (0, 2), got {gain!r}")
    theta = 2 * math.asin(k / 2)
    pm = (math.pi - theta) / 2
    return {"gain_margin": 2 / k, "phase_margin_deg": math.degrees(pm),
            "crossover_rad_s": theta / sample_time,
            "delay_margin_s": pm * sample_time / theta, "delay_margin_samples": pm / theta}
