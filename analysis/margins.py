"""Loop margins at the plant input of every registered law, linearised at hover, and
their confirmation in simulation.

The loop state of a law (``analysis.linear``: the fast engine's central-difference
Jacobian, or ``ct.linearize`` of the python-control loop) holds the plant's wrench of the
last step ``w_held = F u_k-1`` (``blocks.plant``), which the laws read back as their
applied wrench ``w_applied``. The loop is broken at the plant input, in the six wrench
channels ``[F_x, F_y, F_z, tau_x, tau_y, tau_z]`` (force body = world at hover), at one of
two points (``BREAKS``):

* ``"effectiveness"``: the physical wrench only. The laws keep reading the wrench they
  commanded; the plant receives the loop input ``w_in``. Closed with ``w_in = K w_cmd``
  it is the plant whose true control effectiveness is ``K`` times the nominal one, the
  classic INDI robustness question, so its gain margin is the effectiveness ratio where
  the loop goes unstable. With the external-wrench input ``B_d`` (``d_ext``, the same
  body-wrench effect at hover) and the commanded wrench ``w_cmd = C_w x`` the broken
  loop is ``x+ = (A - B_d C_w) x + B_d w_in``.
* ``"actuator"``: the physical wrench and what the laws read of it (``w_held``), as a
  delay or a gain between the allocation and the rotors would act: its delay margin is
  what the command latency (``blocks.vehicle.Latency.command_samples``) is up against.
  ``B_a`` is ``B_d`` with the held external wrench's identity moved to ``w_held``.

``P(z)`` maps ``w_in`` to ``w_cmd``; the loop closes with ``w_in = w_cmd`` (positive
feedback), so the loop transfer in the usual negative-feedback sign is ``L = -P``, the
input sensitivity ``S = (I + L)^-1`` and ``T = I - S``. Per channel, the loop-at-a-time
``L_i`` has the five other channels closed. Margins come from ``ct.stability_margins`` on
the frequency response (a dense grid up to Nyquist; its polynomial method is unusable for
loops of 60-100 states with poles near ``z = 1``), the phase crossover at Nyquist itself
added (a real ``L(-1) < 0`` is where an inner loop leaves through ``z = -1``): the gain
margin (the smallest factor above 1), the lower gain margin (the largest below 1), the
phase margin, and the delay margin ``min_c PM_c / omega_c`` [s] and in samples of ``Ts``.
The disk margin at skew 0 is ``1 / max |S - 1/2|`` per channel, and for the MIMO loop
``ct.disk_margins`` when python-control has slycot, else the unstructured bound
``1 / max sigma_max(S - I/2)`` (a lower bound of the structured one, equal to it for a
diagonal loop).

Simulation (fast engine, deterministic): the delay limit is the smallest command latency
in whole samples whose loop, started at the hover equilibrium moved by a small step,
grows (``deviation_growth``); the gain limit per channel scales the physical wrench of that
channel by a factor (emulated through the external wrench, ``(K - 1) w_cmd`` each step,
the force turned to the world frame with the attitude of the step) and bisects on the
factor. The windy case holds the mean wind of a wind model with its drag: the constant
drag force and moment at hover enter as an external wrench, the drag ``-d v`` through the
case.

Noise at the rotors: the stationary covariance of the linearised loop driven by the IMU's
white noise (``predicted_rotor_noise``: the H2 gain of every noise path to the command
times the sensor variance) against the sample std of the rotor commands of a noisy run
(``simulated_rotor_noise``).

``summary`` computes every number as plain data; the section and ``data/margins.csv`` are
written by ``report.margins``, the command is ``indindo margins`` (``commands.margins``).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from indindo.blocks._lazy import control as ct
from indindo.blocks.allocation import allocation_inverse, allocation_matrix
from indindo.blocks.parameters import (DEFAULT_SETTINGS, WIND_MODELS, Case, Settings,
                                       WindModel)
from indindo.diagrams import fast, registry
from indindo.diagrams.fast import DEXT_HELD, N_PLANT, W_HELD

from .linear import D_EXT, N_EXO, fast_stepper, hover_case, hover_equilibrium, hover_settings, \
    linearize_loop

__all__ = ["BREAKS", "CHANNELS", "ENGINES", "GROWTH_SIZE", "LOWEST_FREQUENCY",
           "N_FREQUENCIES", "WINDY_MODEL", "BrokenLoop", "broken_loop", "broken_from",
           "channel_loop_response", "delay_settings", "delayed_equilibrium",
           "deviation_growth", "effectiveness_growth", "equilibrium", "first_order_margins",
           "frequency_grid", "law_margins", "loop_matrices", "mimo_margins",
           "siso_margins", "simulated_delay_limit", "simulated_gain_limit", "windy_case",
           "windy_wrench", "ACC_NOISE", "GYRO_NOISE", "predicted_rotor_noise",
           "simulated_rotor_noise", "NOISE_SENSOR", "DELAY_HORIZON_S", "GAIN_STEPS",
           "GAIN_BRACKET", "GAIN_RTOL", "NOISE_DURATION_S", "NOISE_TOL", "summary",
           "THRUST_RATIOS", "TORQUE_RATIOS", "TILT_ERRORS_DEG", "allocation_error",
           "error_radius", "allocation_error_map", "ROTOR_MODEL_RATIOS", "rotor_variants",
           "rotor_lag_map", "uniform_delay_margin"]

CHANNELS = ("F_x", "F_y", "F_z", "tau_x", "tau_y", "tau_z")
BREAKS = ("effectiveness", "actuator")
ENGINES = ("fast", "control")
N_FREQUENCIES = 4000            # points of the frequency grid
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


def _jacobian(f: Callable, x: np.ndarray, exo: np.ndarray, eps: float = 1e-7):
    """Central differences of ``f(x, exo)`` in ``x`` (n, n) and in ``exo`` (n, 15)."""
    n = x.size
    A = np.zeros((n, n))
    for i in range(n):
        h = eps * max(1.0, abs(x[i]))
        d = np.zeros(n)
        d[i] = h
        A[:, i] = (f(x + d, exo) - f(x - d, exo)) / (2 * h)
    B = np.zeros((n, N_EXO))
    for j in range(N_EXO):
        d = np.zeros(N_EXO)
        d[j] = eps
        B[:, j] = (f(x, exo + d) - f(x, exo - d)) / (2 * eps)
    return A, B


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


def siso_margins(L: np.ndarray, omega: np.ndarray, sample_time: float,
                 nyquist_value: complex | None = None) -> dict:
    """Margins of a SISO loop from its response ``L`` on ``omega`` (JSON-ready).

    ``ct.stability_margins`` on ``(|L|, arg L, omega)`` finds every crossing;
    ``nyquist_value`` (``L(-1)``), when real and negative, adds the phase crossover at
    Nyquist. Keys: ``gain_margin`` (smallest factor > 1, inf if none),
    ``lower_gain_margin`` (largest factor < 1, 0 if none), ``phase_margin_deg`` and
    ``crossover_rad_s`` (the crossover of the smallest delay margin),
    ``delay_margin_s``, ``delay_margin_samples``, ``disk_margin`` (skew 0),
    ``peak_sensitivity``, ``peak_complementary``.
    """
    L = np.asarray(L, dtype=complex)
    mag, phase = np.abs(L), np.degrees(np.unwrap(np.angle(L)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        gm, pm, _, wpc, wgc, _ = ct.stability_margins((mag, phase, omega), returnall=True)
    gms = [float(g) for g in np.atleast_1d(gm) if np.isfinite(g) and g > 0]
    if nyquist_value is not None:
        v = complex(nyquist_value)
        if abs(v.imag) <= 1e-9 * max(1.0, abs(v)) and v.real < 0:
            gms.append(1.0 / abs(v.real))
    above = [g for g in gms if g > 1.0]
    below = [g for g in gms if g < 1.0]
    delays = []
    for p, w in zip(np.atleast_1d(pm), np.atleast_1d(wgc)):
        if np.isfinite(p) and w > 0:
            p_rad = math.radians(float(p)) % (2 * math.pi)
            delays.append((p_rad / float(w), float(p), float(w)))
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
                                   _nyquist_channel(loop, i))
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


# ------------------------------------------------------------------ simulation
def delay_settings(settings: Settings, samples: int) -> Settings:
    """``settings`` with ``samples`` of command latency (the IMU latency kept)."""
    lat = replace(settings.vehicle.latency, command_samples=int(samples))
    return settings.with_vehicle(replace(settings.vehicle, latency=lat))


def delayed_equilibrium(controller: str, settings: Settings, x_eq: np.ndarray,
                        samples: int) -> np.ndarray:
    """The equilibrium ``x_eq`` of the loop without latency, with a command delay line of
    ``samples`` full of its rotor input ``F^-1 w_held`` inserted after the plant."""
    if settings.vehicle.rotor_dynamics is not None or settings.vehicle.latency.imu_samples:
        raise ValueError("settings.vehicle must have no rotor dynamics and no IMU latency "
                         "for the command-latency sweep")
    d = int(samples)
    if d == 0:
        return np.array(x_eq, dtype=float)
    u = allocation_inverse(allocation_matrix(settings.platform)) @ x_eq[W_HELD:W_HELD + 6]
    layout = fast.lane_layout(controller, delay_settings(settings, d))
    where = layout.blocks["command_delay"]
    if where.start != N_PLANT:
        raise ValueError(f"the command delay of {controller!r} must follow the plant")
    return np.concatenate([x_eq[:N_PLANT], np.tile(u, d), x_eq[N_PLANT:]])


def _growth(dev: np.ndarray) -> float:
    """Peak deviation over the last quarter over the peak over the third quarter."""
    n = dev.size
    if not np.all(np.isfinite(dev)):
        return math.inf
    late, before = dev[3 * n // 4:].max(), dev[n // 2:3 * n // 4].max()
    return float(late / before) if before > 0 else math.inf


def _deviation(states: np.ndarray, x_eq: np.ndarray) -> np.ndarray:
    body = np.r_[0:6, 15:18]
    return np.linalg.norm(states[:, body] - x_eq[body], axis=1)


def deviation_growth(controller: str, settings: Settings, case: Case, n_steps: int, *,
                     delay: int = 0, d_ext: np.ndarray | None = None,
                     size: float = GROWTH_SIZE, x_eq: np.ndarray | None = None) -> float:
    """Growth (``_growth``: > 1 grows) of a deterministic fast-engine run from the
    equilibrium moved by ``size`` in position, velocity and rate, with ``delay`` samples
    of command latency and the constant external wrench ``d_ext``."""
    hs = hover_settings(settings)
    x_eq = equilibrium(controller, hs, case, d_ext) if x_eq is None else x_eq
    ds = delay_settings(hs, delay)
    x0 = delayed_equilibrium(controller, hs, x_eq, delay)
    x0[0:6] += size
    x0[15:18] += size
    d = np.tile(np.zeros(6) if d_ext is None else np.asarray(d_ext, float), (int(n_steps), 1))
    with np.errstate(all="ignore"):
        states = fast.simulate_from(controller, ds, case, x0, d)
        return _growth(_deviation(states, x_eq))


def simulated_delay_limit(controller: str, settings: Settings, case: Case, upper: int,
                          n_steps: int, *, d_ext: np.ndarray | None = None) -> dict:
    """Smallest command latency [samples] in ``[1, upper]`` whose run grows (bisection;
    stability taken as monotone in the delay). ``limit`` None: stable up to ``upper``."""
    hs = hover_settings(settings)
    x_eq = equilibrium(controller, hs, case, d_ext)
    grows = lambda d: deviation_growth(controller, settings, case, n_steps, delay=d,  # noqa
                                       d_ext=d_ext, x_eq=x_eq) > 1.0
    lo, hi = 0, int(upper)
    if grows(0):
        return {"limit": 0, "stable_at": None, "upper": hi, "steps": int(n_steps)}
    if not grows(hi):
        return {"limit": None, "stable_at": hi, "upper": hi, "steps": int(n_steps)}
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (lo, mid) if grows(mid) else (mid, hi)
    return {"limit": hi, "stable_at": lo, "upper": int(upper), "steps": int(n_steps)}


def effectiveness_growth(controller: str, settings: Settings, case: Case, channel: int,
                         scale: float, n_steps: int, *, size: float = GROWTH_SIZE,
                         x_eq: np.ndarray | None = None) -> float:
    """Growth of a run whose plant applies ``scale`` times the commanded wrench in
    ``channel`` (the others as commanded): ``d_ext = (scale - 1) w_cmd`` each step, the
    force turned to the world frame with the step's attitude. The growth is that of the
    step-to-step change of position, velocity and rate."""
    hs = hover_settings(settings)
    f = fast_stepper(controller, hs, case)
    x = (hover_equilibrium(controller, hs, case) if x_eq is None else x_eq).copy()
    x_ref = x.copy()
    x[0:6] += size
    x[15:18] += size
    exo = np.zeros(N_EXO)
    dev = np.empty(int(n_steps))
    with np.errstate(all="ignore"):
        for k in range(int(n_steps)):
            exo[:] = 0.0
            w_cmd = f(x, exo)[W_HELD:W_HELD + 6]  # the wrench does not read d_ext_k
            extra = np.zeros(6)
            extra[channel] = (scale - 1.0) * w_cmd[channel]
            if channel < 3:
                extra[0:3] = x[6:15].reshape(3, 3) @ extra[0:3]
            exo[D_EXT] = extra
            x_next = f(x, exo)
            # the step-to-step change: the slow outer-loop transient of the start does not
            # hide a growing fast mode (an effectiveness limit is a crossing at Nyquist)
            dev[k] = np.linalg.norm(np.r_[x_next[0:6] - x[0:6], x_next[15:18] - x[15:18]])
            x = x_next
            if not np.isfinite(dev[k]) or np.linalg.norm(x[0:3] - x_ref[0:3]) > 1e3:
                return math.inf
    return _growth(dev)


def simulated_gain_limit(controller: str, settings: Settings, case: Case, channel: int,
                         lo: float, hi: float, n_steps: int, *, rtol: float = 1e-2) -> dict:
    """The effectiveness factor in ``[lo, hi]`` (``lo`` stable) where the run starts to
    grow, by bisection to ``rtol``; ``limit`` None when ``hi`` is still stable."""
    hs = hover_settings(settings)
    x_eq = hover_equilibrium(controller, hs, case)
    grows = lambda k: effectiveness_growth(controller, settings, case, channel, k,  # noqa
                                           n_steps, x_eq=x_eq) > 1.0
    if grows(lo):
        return {"limit": None, "stable_at": None, "lo": lo, "hi": hi, "error": "lo grows"}
    if not grows(hi):
        return {"limit": None, "stable_at": hi, "lo": lo, "hi": hi}
    while hi - lo > rtol * lo:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if grows(mid) else (mid, hi)
    return {"limit": hi, "stable_at": lo, "lo": lo, "hi": hi, "steps": int(n_steps)}


# ------------------------------------------------------------------ noise at the rotors
#: the exogenous inputs of the accelerometer and the gyro noise (``linear.N_EXO`` layout)
ACC_NOISE, GYRO_NOISE = slice(9, 12), slice(12, 15)


def predicted_rotor_noise(controller: str, settings: Settings, sensor) -> dict:
    """Stationary std of the rotor commands ``u = F^-1 w_cmd`` under white IMU noise.

    The closed loop at hover (fast engine's Jacobian, ``x+ = A x + B_n n``) driven by the
    accelerometer and gyro noise of ``sensor`` (variances ``var_acc``, ``var_gyro``): the
    state covariance solves ``P = A P A^T + B_n Sigma B_n^T`` and the command's is
    the held wrench's block of ``P`` (``x_k+1[w_held] = w_cmd,k``, so the noise of step k,
    which the command reads at once, is in it), turned to the rotors with ``F^-1``: the
    H2 gain of each noise path times the sensor variance. Returns
    ``{"rotor_std": [...], "wrench_std": [...]}`` per rotor and per wrench channel.
    """
    import scipy.linalg

    hs = hover_settings(settings)
    case = hover_case()
    x = hover_equilibrium(controller, hs, case)
    A, B = _jacobian(fast_stepper(controller, hs, case), x, np.zeros(N_EXO))
    Bn = np.c_[B[:, ACC_NOISE], B[:, GYRO_NOISE]]
    sigma = np.diag([sensor.var_acc] * 3 + [sensor.var_gyro] * 3)
    P = scipy.linalg.solve_discrete_lyapunov(A, Bn @ sigma @ Bn.T)
    P_w = P[W_HELD:W_HELD + 6, W_HELD:W_HELD + 6]  # the held wrench is w_cmd one step late
    F_inv = allocation_inverse(allocation_matrix(hs.platform))
    return {"rotor_std": np.sqrt(np.diag(F_inv @ P_w @ F_inv.T)).tolist(),
            "wrench_std": np.sqrt(np.diag(P_w)).tolist()}


def simulated_rotor_noise(controller: str, settings: Settings, sensor, duration_s: float, *,
                          seed: int = 0, discard_s: float = 1.0) -> dict:
    """Sample std of the rotor commands and the wrench in a fast-engine run at hover with
    the IMU noise of ``sensor`` (its biases removed: they only move the mean), after
    ``discard_s``; ``rotor_rate_rms`` is the RMS of ``(u_k - u_k-1)/Ts``."""
    hs = replace(hover_settings(settings), duration=float(duration_s))
    quiet = replace(sensor, bias_acc=0.0, bias_gyro=0.0)
    run = fast.simulate_fast(controller, Case("rotor_noise", sensor=quiet, reps=1), hs,
                             seed=seed)
    if run.status != "completed":
        return {"status": run.status}
    k0 = int(round(discard_s / hs.sample_time))
    u, w = run["u"][k0:], run["w"][k0:]
    du = np.diff(u, axis=0) / hs.sample_time
    return {"status": run.status, "rotor_std": u.std(axis=0).tolist(),
            "wrench_std": w.std(axis=0).tolist(),
            "rotor_rate_rms": np.sqrt(np.mean(du * du, axis=0)).tolist()}


# ------------------------------------------------------------------ allocation errors
THRUST_RATIOS = (0.5, 0.75, 1.0, 1.5, 2.0)     # true c_f over the laws' (map axis)
TORQUE_RATIOS = (0.5, 0.75, 1.0, 1.5, 2.0)     # true c_t over the laws' (map axis)
TILT_ERRORS_DEG = (-10.0, -5.0, 0.0, 5.0, 10.0)  # true tilt minus the laws' (both angles)


def allocation_error(platform, *, thrust_ratio: float = 1.0, torque_ratio: float = 1.0,
                     tilt_error_deg: float = 0.0) -> np.ndarray:
    """``E = F_true F^-1 - I``: the plant's wrench is ``(I + E) w_cmd`` when the true
    rotors differ from the allocation the laws invert (thrust and torque coefficients
    scaled, both tilt angles off by ``tilt_error_deg``)."""
    true = replace(platform, thrust_coefficient=platform.thrust_coefficient * thrust_ratio,
                   torque_coefficient=platform.torque_coefficient * torque_ratio,
                   radial_tilt_deg=platform.radial_tilt_deg + tilt_error_deg,
                   tangential_tilt_deg=platform.tangential_tilt_deg + tilt_error_deg)
    return allocation_matrix(true) @ allocation_inverse(allocation_matrix(platform)) - np.eye(6)


def error_radius(loop: BrokenLoop, E: np.ndarray) -> float:
    """Spectral radius of the effectiveness loop closed through the true allocation:
    ``A + B (I + E) C`` (> 1: unstable)."""
    return float(np.max(np.abs(np.linalg.eigvals(loop.A + loop.B @ (np.eye(6) + E)
                                                 @ loop.C))))


def allocation_error_map(controller: str, settings: Settings = DEFAULT_SETTINGS, *,
                         thrust_ratios: Sequence[float] = THRUST_RATIOS,
                         torque_ratios: Sequence[float] = TORQUE_RATIOS,
                         tilt_errors_deg: Sequence[float] = TILT_ERRORS_DEG,
                         loop: BrokenLoop | None = None) -> dict:
    """Linear stability of one law under allocation errors at hover: the spectral radius
    over thrust x torque coefficient ratios (``[i, j] = (torque_ratios[i],
    thrust_ratios[j])``), over tilt errors, and the uniform thrust-and-torque ratio where
    the loop first leaves the unit circle (bisection in [1, 1e4], None if stable)."""
    hs = hover_settings(settings)
    loop = loop or broken_loop(controller, hs, break_point="effectiveness")
    P = hs.platform
    grid = [[error_radius(loop, allocation_error(P, thrust_ratio=a, torque_ratio=b))
             for a in thrust_ratios] for b in torque_ratios]
    tilt = [error_radius(loop, allocation_error(P, tilt_error_deg=e)) for e in tilt_errors_deg]
    radius = lambda k: error_radius(loop, allocation_error(P, thrust_ratio=k,  # noqa: E731
                                                           torque_ratio=k))
    lo, hi = 1.0, 1e4
    limit = None
    if radius(hi) > 1.0:
        while hi / lo > 1.0 + 1e-4:
            mid = math.sqrt(lo * hi)
            lo, hi = (lo, mid) if radius(mid) > 1.0 else (mid, hi)
        limit = hi
    return {"thrust_ratios": list(map(float, thrust_ratios)),
            "torque_ratios": list(map(float, torque_ratios)),
            "coefficient_radius": grid, "tilt_errors_deg": list(map(float, tilt_errors_deg)),
            "tilt_radius": tilt, "uniform_ratio_limit": limit,
            "all_stable": bool(max(max(r) for r in grid) < 1.0 and max(tilt) < 1.0)}


# ------------------------------------------------------------------ rotor lag
#: the laws' rotor time constant over the true one (``"modelled"`` feedback, S16)
ROTOR_MODEL_RATIOS = (0.5, 1.0, 2.0)


def rotor_variants(time_constant: float,
                   ratios: Sequence[float] = ROTOR_MODEL_RATIOS) -> dict[str, object]:
    """``{name: RotorDynamics}``: the modelled feedback with the laws' time constant at
    each ratio of the true one, the commanded and the measured feedback."""
    from indindo.blocks.vehicle import RotorDynamics
    out: dict[str, object] = {f"modelled x{r:g}": RotorDynamics(time_constant, "modelled",
                                                                time_constant * r)
                              for r in ratios}
    out["commanded"] = RotorDynamics(time_constant, "commanded")
    out["measured"] = RotorDynamics(time_constant, "measured")
    return out


def rotor_lag_map(controller: str, settings: Settings = DEFAULT_SETTINGS, *,
                  time_constant: float | None = None,
                  ratios: Sequence[float] = ROTOR_MODEL_RATIOS,
                  n_frequencies: int = N_FREQUENCIES) -> dict:
    """The effectiveness loop's smallest margins over the channels for each rotor-speed
    feedback of ``rotor_variants`` (first-order rotors of ``time_constant``, default
    ``blocks.vehicle.DEFAULT_ROTOR_TIME_CONSTANT``), the plant input being the rotors'
    output. ``stable``: the closed loop's spectral radius below 1."""
    from indindo.blocks.vehicle import DEFAULT_ROTOR_TIME_CONSTANT
    tau = DEFAULT_ROTOR_TIME_CONSTANT if time_constant is None else float(time_constant)
    hs = hover_settings(settings)
    out = {"time_constant_s": tau, "ratios": list(map(float, ratios)), "variants": {}}
    for name, dyn in rotor_variants(tau, ratios).items():
        vs = hs.with_vehicle(replace(hs.vehicle, rotor_dynamics=dyn))
        m = law_margins(controller, vs, break_point="effectiveness",
                        n_frequencies=n_frequencies)
        ch = m["channels"]
        out["variants"][name] = {
            "spectral_radius": m["closed_loop_spectral_radius"],
            "stable": bool(m["closed_loop_spectral_radius"] < 1.0),
            "min_gain_margin": min(c["gain_margin"] for c in ch.values()),
            "min_phase_margin_deg": min(c["phase_margin_deg"] for c in ch.values()),
            "min_delay_margin_samples": min(c["delay_margin_samples"] for c in ch.values()),
            "min_disk_margin": min(c["disk_margin"] for c in ch.values())}
    return out


# ------------------------------------------------------------------ summary
NOISE_SENSOR = "high_quality"    # the sensor quality of the rotor-noise runs
DELAY_HORIZON_S = 10.0           # [s] of each delay run
GAIN_STEPS = 2000                # steps of each effectiveness run
GAIN_BRACKET = (0.9, 1.1)        # the simulated gain limit is searched in this x linear GM
GAIN_RTOL = 2e-3                 # relative bisection tolerance of the gain limit
NOISE_DURATION_S = 5.0           # [s] of each rotor-noise run
NOISE_TOL = 0.1                  # simulated and predicted rotor noise agree within 10 %


def _min_delay(channels: dict) -> tuple[str, float]:
    name = min(channels, key=lambda c: channels[c]["delay_margin_samples"])
    return name, float(channels[name]["delay_margin_samples"])


def summary(settings: Settings = DEFAULT_SETTINGS, *, controllers: Sequence[str] | None = None,
            simulate: bool = True, n_frequencies: int = N_FREQUENCIES,
            delay_horizon_s: float = DELAY_HORIZON_S, gain_steps: int = GAIN_STEPS,
            noise_duration_s: float = NOISE_DURATION_S,
            progress: Callable[[int, int], None] | None = None) -> dict:
    """Every number of the margins section (JSON-ready).

    Per law of ``controllers`` (default: every registered law): the margins of both break
    points at hover (fast engine) and of the actuator break in the windy case; with
    ``simulate``, the simulated command-latency limit (nominal and windy), the simulated
    effectiveness limit per channel and the rotor noise, beside the linear predictions.
    """
    laws = list(registry.keys() if controllers is None else controllers)
    for c in laws:
        registry.get(c)
    for name, v in (("n_frequencies", n_frequencies), ("gain_steps", gain_steps)):
        if int(v) != v or v < 100:
            raise ValueError(f"{name} must be an integer >= 100, got {v!r}")
    for name, v in (("delay_horizon_s", delay_horizon_s), ("noise_duration_s",
                                                           noise_duration_s)):
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be positive and finite, got {v!r}")
    from indindo.blocks.parameters import SENSOR_QUALITIES

    hs = hover_settings(settings)
    Ts = hs.sample_time
    wind_case, wind_wrench = windy_case(), windy_wrench(hs)
    total = len(laws) * (3 + (2 + len(CHANNELS) + 1 if simulate else 0))
    done = [0]

    def tick():
        done[0] += 1
        if progress is not None:
            progress(done[0], total)

    out: dict = {"sample_time_s": Ts, "controllers": laws,
                 "labels": {c: registry.get(c).label for c in laws},
                 "channels": list(CHANNELS), "break_points": list(BREAKS),
                 "windy": {"model": WINDY_MODEL, "drag": float(wind_case.wind.drag),
                           "mean_wind_m_s": list(WIND_MODELS[WINDY_MODEL].mean),
                           "wrench": wind_wrench.tolist()},
                 "noise_sensor": NOISE_SENSOR, "simulated": bool(simulate),
                 "settings": {"delay_horizon_s": float(delay_horizon_s),
                              "gain_steps": int(gain_steps), "gain_bracket": list(GAIN_BRACKET),
                              "gain_rtol": GAIN_RTOL, "noise_duration_s": float(noise_duration_s),
                              "noise_tol": NOISE_TOL, "n_frequencies": int(n_frequencies)},
                 "margins": {}, "windy_margins": {}, "delay": {}, "gain": {}, "noise": {},
                 "allocation_errors": {}, "rotor_lag": {}}
    for c in laws:
        out["margins"][c] = {}
        for b in BREAKS:
            out["margins"][c][b] = law_margins(c, hs, break_point=b,
                                               n_frequencies=n_frequencies)
            tick()
        out["allocation_errors"][c] = allocation_error_map(c, hs)
        out["rotor_lag"][c] = rotor_lag_map(c, hs, n_frequencies=n_frequencies)
        try:
            out["windy_margins"][c] = law_margins(c, hs, break_point="actuator",
                                                  case=wind_case, d_ext=wind_wrench,
                                                  n_frequencies=n_frequencies)
        except ValueError as exc:  # no hover under the wind (a law without an estimator)
            out["windy_margins"][c] = {"error": str(exc)}
        tick()
        delay = {}
        for label, m, case, d_ext in (
                ("nominal", out["margins"][c]["actuator"], hover_case(), None),
                ("windy", out["windy_margins"][c], wind_case, wind_wrench)):
            if "error" in m:
                delay[label] = {"error": m["error"]}
                if simulate:
                    tick()
                continue
            ch, dm_channel = _min_delay(m["channels"])
            dm = float(m["uniform_delay_margin_samples"])
            entry = {"linear_channel": ch, "channel_samples": dm_channel,
                     "linear_samples": dm, "linear_ms": 1e3 * dm * Ts}
            if simulate and math.isfinite(dm):
                sim = simulated_delay_limit(c, hs, case, int(math.ceil(2 * dm)) + 1,
                                            int(round(delay_horizon_s / Ts)), d_ext=d_ext)
                entry["simulated"] = sim
                if sim["limit"] is not None:
                    entry["simulated_ms"] = 1e3 * sim["limit"] * Ts
                    entry["difference_samples"] = float(sim["limit"] - dm)
                tick()
            delay[label] = entry
        out["delay"][c] = delay
        gains = {}
        for i, ch in enumerate(CHANNELS):
            gm = out["margins"][c]["effectiveness"]["channels"][ch]["gain_margin"]
            entry = {"linear": gm}
            if simulate and math.isfinite(gm):
                sim = simulated_gain_limit(c, hs, hover_case(), i, GAIN_BRACKET[0] * gm,
                                           GAIN_BRACKET[1] * gm, int(gain_steps),
                                           rtol=GAIN_RTOL)
                entry["simulated"] = sim
                if sim["limit"] is not None:
                    entry["ratio"] = sim["limit"] / gm
            if simulate:
                tick()
            gains[ch] = entry
        out["gain"][c] = gains
        if simulate:
            sensor = SENSOR_QUALITIES[NOISE_SENSOR]
            pred = predicted_rotor_noise(c, hs, sensor)
            sim = simulated_rotor_noise(c, hs, sensor, noise_duration_s)
            ratio = [a / b if b > 0 else None for a, b in
                     zip(sim.get("rotor_std", []), pred["rotor_std"])]
            out["noise"][c] = {"predicted": pred, "simulated": sim, "ratio": ratio}
            tick()
    return out
