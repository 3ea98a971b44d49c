"""Closed-loop linearisation about hover, mismatch stability map, disturbance responses.

Both python-control loops of ``diagrams.loops`` are linearised with ``ct.linearize``
about hover with the reference held at a point (Lissajous amplitudes 0). The
equilibrium is built block by block (``hover_equilibrium``): the true hover wrench
``m g e3`` held by the plant and the force filter, filters at rest, the NDO estimate at
its fixed point ``(m_n - m) g e3``; one update step leaves it unchanged to rounding.

Discrete eigenvalues ``z`` map to continuous equivalents ``s = ln(z)/Ts``. Modes with
``|z| ~ 0`` have no such equivalent and are counted apart: the six directions off SO(3)
that the projection of S3 removes in one step, the held wind and external wrench, and
states that copy another one step late (the INDI differentiator's memory of the filtered
gyro, the held wrench).

The stability map (spectral radius of the linearised step over mass and inertia
variation) uses the Jacobian of the fast engine's step (``diagrams.fast.loop_step``,
central differences), which agrees with ``ct.linearize`` of the python-control loop;
boundaries found on the map are checked by time simulation on either side.

CLI: ``indindo linear [--json FILE] [--out DIR]``.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, replace
from pathlib import Path

import control as ct
import numpy as np
from matplotlib.figure import Figure
from numba import njit

from indindo.analysis.frequency import estimator_poles
from indindo.analysis.sections import add_output_options, write_json, write_markdown
from indindo.blocks.parameters import DEFAULT_SETTINGS, Case, Settings
from indindo.blocks.tracking import attitude_error
from indindo.diagrams import fast
from indindo.diagrams.loops import CONTROLLERS, make_loop

N_EXO = 15
D_EXT = slice(3, 9)             # d_ext in the exogenous vector [v_wind, d_ext, n_acc, n_gyro]
ZERO_TOL = 1e-6                 # |z| below this: a one-step (deadbeat) mode
MISMATCH_RANGE = (-0.6, 1.5)    # dm, dJ range of the stability map
FREQUENCIES = (1.0, 2.0)        # trajectory frequencies a_x, a_y [rad/s]
MISMATCHES = (-0.2, 0.0, 0.2)   # dm = dJ of the disturbance responses
NAMES = {"indi": "INDI", "ndi_ndo": "NDI+NDO"}
CHECK_STEPS = 100               # steps of the time-simulation check of a boundary


# ------------------------------------------------------------------ operating point
def hover_settings(settings: Settings = DEFAULT_SETTINGS) -> Settings:
    """The settings with the reference held at ``[0, 0, z0]`` and the vehicle starting there."""
    ref = replace(settings.reference, amplitude_x=0.0, amplitude_y=0.0)
    return replace(settings, reference=ref,
                   initial_position=(0.0, 0.0, float(settings.reference.altitude)))


def hover_case(mass_variation: float = 0.0, inertia_variation: float = 0.0) -> Case:
    """A deterministic case (no wind, ideal sensors) with the given mismatch."""
    return Case(f"hover_dm{mass_variation:+.3f}_dJ{inertia_variation:+.3f}",
                mass_variation=float(mass_variation), inertia_variation=float(inertia_variation))


def hover_equilibrium(controller: str, settings: Settings, case: Case) -> np.ndarray:
    """The hover equilibrium state of ``make_loop(controller, settings, case)``.

    ``p = [0, 0, z0]``, ``v = 0``, ``R = I``, ``Omega = 0``; the plant holds the true hover
    wrench ``[0, 0, m g, 0, 0, 0]`` (``m = m_n (1 + dm)``), no wind or external wrench;
    INDI's filters see zero acceleration and rate and the force filter ``m g e3``; the NDO
    sits at its fixed point ``d_hat = r = (m_n - m) g e3``.
    """
    if controller not in CONTROLLERS:
        raise ValueError(f"controller must be one of {CONTROLLERS}, got {controller!r}")
    loop = make_loop(controller, settings, case)
    m_n, g = float(settings.platform.mass), float(settings.platform.gravity)
    m = m_n * (1.0 + case.mass_variation)
    body = np.zeros(18)
    body[2] = settings.reference.altitude
    body[6:15] = np.eye(3).ravel()
    hover = np.array([0.0, 0.0, m * g, 0.0, 0.0, 0.0])
    by_block = {
        "plant": np.concatenate([body, hover, np.zeros(9)]),
        "acc_filter": np.zeros(3), "gyro_filter": np.zeros(3), "gyro_diff": np.zeros(3),
        "force_filter": hover[:3], "torque_filter": hover[3:],
        "ndo": np.array([0.0, 0.0, (m_n - m) * g, 0.0, 0.0, 0.0]),
    }
    return np.concatenate([by_block[b.name] for b in loop.syslist if b.nstates])


def equilibrium_residual(controller: str, settings: Settings, case: Case,
                         x: np.ndarray) -> float:
    """``max |x_next - x|`` after one update of the python-control loop (no inputs)."""
    loop = make_loop(controller, settings, case)
    return float(np.max(np.abs(loop.dynamics(0.0, x, np.zeros(N_EXO)) - x)))


# ------------------------------------------------------------------ linear models
def linearize_loop(controller: str, settings: Settings, case: Case, *,
                   eps: float = 1e-7) -> ct.StateSpace:
    """``ct.linearize`` of the python-control loop at its hover equilibrium (dt = Ts).

    Signal names are kept, so ``lin[["e_p[0]"], ["d_ext[0]"]]``-style indexing by
    ``lin.output_labels`` / ``lin.input_labels`` works.
    """
    loop = make_loop(controller, settings, case)
    x = hover_equilibrium(controller, settings, case)
    return ct.linearize(loop, x, np.zeros(N_EXO), eps=eps, copy_names=True)


def fast_jacobian(controller: str, settings: Settings, case: Case,
                  x: np.ndarray | None = None, *, eps: float = 1e-7,
                  inputs: bool = False):
    """Central-difference Jacobian of the fast engine's step ``fast_step`` at ``x``.

    Returns ``A`` (n, n), or ``(A, B)`` with ``B`` (n, 15) w.r.t. the exogenous inputs when
    ``inputs``. Steps are ``eps * max(1, |x_i|)``.
    """
    x = hover_equilibrium(controller, settings, case) if x is None else np.asarray(x, float)
    n = x.size
    exo0 = np.zeros(N_EXO)

    def f(xx, ee):
        return fast.fast_step(controller, settings, case, xx, ee)

    A = np.zeros((n, n))
    for i in range(n):
        h = eps * max(1.0, abs(x[i]))
        d = np.zeros(n)
        d[i] = h
        A[:, i] = (f(x + d, exo0) - f(x - d, exo0)) / (2 * h)
    if not inputs:
        return A
    B = np.zeros((n, N_EXO))
    for j in range(N_EXO):
        d = np.zeros(N_EXO)
        d[j] = eps
        B[:, j] = (f(x, exo0 + d) - f(x, exo0 - d)) / (2 * eps)
    return A, B


@dataclass
class Modes:
    """Eigen-structure of a linearised discrete loop.

    ``z``: all discrete eigenvalues; ``s``: continuous equivalents ``ln(z)/Ts`` of the
    modes with ``|z| > zero_tol`` (sorted slowest first, i.e. by decreasing real part);
    ``n_zero``: modes with ``|z| <= zero_tol`` (one-step modes, reported apart).
    """

    z: np.ndarray
    s: np.ndarray
    n_zero: int
    sample_time: float

    @property
    def spectral_radius(self) -> float:
        return float(np.max(np.abs(self.z)))

    @property
    def stable(self) -> bool:
        return self.spectral_radius < 1.0

    def damping(self) -> np.ndarray:
        """Damping ratio ``-Re(s)/|s|`` of each mode in ``s``."""
        return -self.s.real / np.abs(self.s)

    def natural_frequency(self) -> np.ndarray:
        """``|s|`` [rad/s]."""
        return np.abs(self.s)

    def slowest(self, n: int = 6) -> list[dict]:
        """The ``n`` slowest modes (conjugate pairs once): s, frequency, damping."""
        out, seen = [], []
        for s in self.s:
            if any(abs(s.conjugate() - t) < 1e-9 * max(1, abs(s)) for t in seen):
                continue
            seen.append(s)
            out.append({"real_rad_s": float(s.real), "imag_rad_s": float(abs(s.imag)),
                        "natural_frequency_rad_s": float(abs(s)),
                        "damping": float(-s.real / abs(s))})
            if len(out) == n:
                break
        return out


def modes(A: np.ndarray, sample_time: float, *, zero_tol: float = ZERO_TOL) -> Modes:
    """Eigenvalues of a discrete ``A`` and their continuous equivalents ``s = ln(z)/Ts``."""
    z = np.linalg.eigvals(np.asarray(A, dtype=float))
    keep = np.abs(z) > zero_tol
    s = np.log(z[keep].astype(complex)) / sample_time
    s = s[np.argsort(-s.real, kind="stable")]
    return Modes(z=z, s=s, n_zero=int(np.sum(~keep)), sample_time=sample_time)


# ------------------------------------------------------------------ stability map
def spectral_radius(controller: str, settings: Settings, mass_variation: float,
                    inertia_variation: float) -> float:
    """Spectral radius of the linearised hover step (fast-engine Jacobian)."""
    case = hover_case(mass_variation, inertia_variation)
    return float(np.max(np.abs(np.linalg.eigvals(fast_jacobian(controller, settings, case)))))


def stability_map(controller: str, settings: Settings, dms: np.ndarray,
                  dJs: np.ndarray) -> np.ndarray:
    """Spectral radius on the grid ``[i, j] = (dJs[i], dms[j])``; > 1 is unstable."""
    return np.array([[spectral_radius(controller, settings, dm, dJ) for dm in dms]
                     for dJ in dJs])


def stability_boundary(controller: str, settings: Settings, direction: str, *,
                       lo: float = -0.9999, hi: float = MISMATCH_RANGE[0],
                       tol: float = 1e-6) -> float | None:
    """Variation where the spectral radius crosses 1 between ``lo`` (unstable side) and ``hi``.

    ``direction``: ``"mass"`` (dJ = 0), ``"inertia"`` (dm = 0) or ``"both"`` (dm = dJ).
    Bisection; None when both ends are on the same side.
    """
    def point(v):
        dm, dJ = {"mass": (v, 0.0), "inertia": (0.0, v), "both": (v, v)}[direction]
        return spectral_radius(controller, settings, dm, dJ) - 1.0

    f_lo, f_hi = point(lo), point(hi)
    if (f_lo > 0) == (f_hi > 0):
        return None
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if (point(mid) > 0) == (f_lo > 0):
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def discrete_boundary_closed_form(pole: float) -> float:
    """Mass (or inertia) variation where the inner loop's pole reaches ``z = -1``.

    With the nominal model, the acceleration feedback through a first-order estimator of
    pole ``p`` closes the inner loop at ``z = 1 - (1 - p) m_n / m``; it leaves the unit
    circle when ``m / m_n < (1 - p) / 2``, i.e. ``dm < (1 - p)/2 - 1``. The outer loop
    barely moves this (its gains are slow next to ``1/Ts``).
    """
    return (1.0 - pole) / 2.0 - 1.0


# ------------------------------------------------------------------ time simulation
@njit(cache=True)
def _run_from(controller, x0, d_ext, mass, inertia, inertia_inv, drag, c, record_every,
              states):
    """Step the compiled loop (``fast.loop_step``) from ``x0`` with ``d_ext[k]`` (n, 6)."""
    x = x0.copy()
    xn = np.zeros_like(x)
    y = np.zeros(fast.N_Y)
    work = np.zeros((5, 18))
    exo = np.zeros(15)
    for k in range(d_ext.shape[0]):
        for i in range(6):
            exo[3 + i] = d_ext[k, i]
        if k % record_every == 0:
            states[k // record_every, :] = x[:]
        fast.loop_step(controller, k * c.sample_time, x, exo, mass, inertia, inertia_inv,
                       drag, 0.0, 0.0, c, work, xn, y)
        for i in range(x.shape[0]):
            x[i] = xn[i]


def simulate_from(controller: str, settings: Settings, case: Case, x0: np.ndarray,
                  d_ext: np.ndarray, *, record_every: int = 1) -> np.ndarray:
    """Deterministic run of the fast engine from a loop state (no wind, no noise).

    Returns the loop states ``x_k`` (k = 0, record_every, ...) as (n_rec, n).
    """
    d_ext = np.ascontiguousarray(d_ext, dtype=float)
    n = d_ext.shape[0]
    c = fast.shared_parameters(settings)
    p = fast.lane_parameters([controller], [case], settings)
    xs = np.zeros(fast.N_LOOP_STATE)
    xs[:x0.size] = x0
    states = np.zeros(((n + record_every - 1) // record_every, fast.N_LOOP_STATE))
    _run_from(p.controller[0], xs, d_ext, p.mass[0], p.inertia[0], p.inertia_inv[0],
              p.drag[0], c, int(record_every), states)
    return states[:, :x0.size]


def attitude_error_from_states(states: np.ndarray) -> np.ndarray:
    """``e_R = 0.5 vee(R - R^T)`` (R_r = I, S7) from loop states (n, >= 15): (n, 3)."""
    R_r = np.eye(3).ravel()
    e_R = np.empty((states.shape[0], 3))
    for k in range(states.shape[0]):
        attitude_error(np.ascontiguousarray(states[k, 6:15]), R_r, e_R[k])
    return e_R


def perturbation_growth(controller: str, settings: Settings, case: Case, n_steps: int, *,
                        size: float = 1e-4) -> float:
    """Ratio of the deviation from hover after ``n_steps`` to the initial one.

    The start is the equilibrium moved by ``size`` in position, velocity and body rate on
    every axis (no rotation: R stays on SO(3)). > 1 grows (unstable), < 1 decays.
    """
    x_eq = hover_equilibrium(controller, settings, case)
    x0 = x_eq.copy()
    x0[0:6] += size
    x0[15:18] += size
    with np.errstate(all="ignore"):
        states = simulate_from(controller, settings, case, x0, np.zeros((n_steps + 1, 6)),
                               record_every=n_steps)
    dev = lambda x: np.linalg.norm(np.r_[x[0:6] - x_eq[0:6], x[15:18]])  # noqa: E731
    last = states[-1]
    if not np.all(np.isfinite(last)):
        return math.inf
    return float(dev(last) / dev(x0))


# ------------------------------------------------------------------ disturbance responses
def disturbance_channel(lin: ct.StateSpace, kind: str, axis: int) -> ct.StateSpace:
    """SISO channel of a named linearised loop: force -> e_p or torque -> e_R on ``axis``."""
    inp = f"d_ext[{axis if kind == 'force' else 3 + axis}]"
    out = f"e_p[{axis}]" if kind == "force" else f"e_R[{axis}]"
    i = list(lin.input_labels).index(inp)
    o = list(lin.output_labels).index(out)
    return ct.ss(lin.A, lin.B[:, [i]], lin.C[[o], :], lin.D[[o]][:, [i]], lin.dt)


def gain_at(sys: ct.LTI, omega: float) -> float:
    """``|G(e^{j omega Ts})|``."""
    return float(abs(complex(np.squeeze(sys(np.exp(1j * omega * sys.dt))))))


def simulated_amplitude(controller: str, settings: Settings, case: Case, kind: str, axis: int,
                        omega: float, amplitude: float, *, settle_s: float,
                        periods: int = 2) -> float:
    """Error amplitude per unit disturbance from a sinusoidal ``d_ext`` (fast engine).

    Starts at the hover equilibrium, applies ``amplitude sin(omega t)`` on the force
    (world) or torque (body) axis, waits ``settle_s`` for the transient, then projects
    the error onto sin/cos over ``periods`` whole periods.
    """
    Ts = settings.sample_time
    period_steps = int(round(2 * math.pi / omega / Ts))
    k0 = int(round(settle_s / Ts))
    n = k0 + periods * period_steps
    t = np.arange(n) * Ts
    d = np.zeros((n, 6))
    d[:, axis if kind == "force" else 3 + axis] = amplitude * np.sin(omega * t)
    x_eq = hover_equilibrium(controller, settings, case)
    states = simulate_from(controller, settings, case, x_eq, d)
    if kind == "force":
        e = states[:, axis] - x_eq[axis]
    else:
        e = attitude_error_from_states(states)[:, axis]
    tt, ee = t[k0:], e[k0:]
    a = 2 * np.mean(ee * np.sin(omega * tt))
    b = 2 * np.mean(ee * np.cos(omega * tt))
    return float(math.hypot(a, b) / amplitude)


# ------------------------------------------------------------------ summary
def _modes_entry(m: Modes, n_slow: int = 6) -> dict:
    return {"spectral_radius": m.spectral_radius,
            "one_minus_spectral_radius": 1.0 - m.spectral_radius, "n_modes": int(m.z.size),
            "n_zero_modes": m.n_zero, "slowest": m.slowest(n_slow),
            "fastest_rad_s": float(m.s.real.min())}


def summary(settings: Settings = DEFAULT_SETTINGS, *, grid: int = 22,
            simulate: bool = True, boundary_tol: float = 1e-6) -> dict:
    """Every number of the linear section, computed (JSON-ready)."""
    hs = hover_settings(settings)
    Ts = hs.sample_time
    out: dict = {"sample_time_s": Ts, "mismatch_range": list(MISMATCH_RANGE),
                 "mismatches": list(MISMATCHES), "frequencies_rad_s": list(FREQUENCIES)}
    # modes and equilibrium residuals, nominal and +-20 %
    lin_models: dict = {}
    out["modes"] = {}
    for ctrl in CONTROLLERS:
        for dv in MISMATCHES:
            case = hover_case(dv, dv)
            x = hover_equilibrium(ctrl, hs, case)
            lin = linearize_loop(ctrl, hs, case)
            lin_models[(ctrl, dv)] = lin
            m = modes(lin.A, Ts)
            entry = _modes_entry(m)
            entry["equilibrium_residual"] = equilibrium_residual(ctrl, hs, case, x)
            if dv == 0.0:
                A_fast = fast_jacobian(ctrl, hs, case)
                mf = modes(A_fast, Ts)
                slow = m.s[np.abs(m.s) < 100.0]
                entry["max_slow_mode_difference_vs_fast_jacobian_rad_s"] = float(
                    np.max(np.min(np.abs(slow[:, None] - mf.s[None, :]), axis=1)))
                entry["max_matrix_difference_vs_fast_jacobian"] = float(
                    np.max(np.abs(A_fast - lin.A)))
            out["modes"][f"{ctrl}_dm{dv:+.1f}"] = entry
    # stability map over the range, then boundaries beyond it
    dms = np.linspace(*MISMATCH_RANGE, grid)
    maps = {ctrl: stability_map(ctrl, hs, dms, dms) for ctrl in CONTROLLERS}
    out["stability_map"] = {
        "variations": [float(v) for v in dms],
        **{f"{ctrl}_max_spectral_radius": float(maps[ctrl].max()) for ctrl in CONTROLLERS},
        **{f"{ctrl}_all_stable": bool(maps[ctrl].max() < 1.0) for ctrl in CONTROLLERS},
        **{f"{ctrl}_min_one_minus_spectral_radius": float(1.0 - maps[ctrl].max())
           for ctrl in CONTROLLERS},
    }
    poles = estimator_poles(hs)
    bounds = {}
    for ctrl in CONTROLLERS:
        est = "indi" if ctrl == "indi" else "ndo"
        bounds[ctrl] = {
            "mass": stability_boundary(ctrl, hs, "mass", tol=boundary_tol),
            "inertia": stability_boundary(ctrl, hs, "inertia", tol=boundary_tol),
            "both": stability_boundary(ctrl, hs, "both", tol=boundary_tol),
            "mass_closed_form": discrete_boundary_closed_form(poles[f"{est}_force"]),
            "inertia_closed_form": discrete_boundary_closed_form(poles[f"{est}_torque"]),
        }
    out["boundaries"] = bounds
    if simulate:
        checks = {}
        for ctrl in CONTROLLERS:
            b = bounds[ctrl]["mass"]
            if b is None:
                continue
            # either side by 10 % of the remaining mass ratio 1 + b
            inside, outside = b + 0.1 * (1 + b), b - 0.1 * (1 + b)
            checks[ctrl] = {
                "stable_side_variation": inside, "unstable_side_variation": outside,
                "stable_side_growth": perturbation_growth(ctrl, hs, hover_case(inside, 0.0),
                                                          CHECK_STEPS),
                "unstable_side_growth": perturbation_growth(ctrl, hs, hover_case(outside, 0.0),
                                                            CHECK_STEPS),
                "steps": CHECK_STEPS,
            }
        out["boundary_checks"] = checks
    # disturbance-to-error responses
    resp = {}
    for ctrl in CONTROLLERS:
        for dv in MISMATCHES:
            lin = lin_models[(ctrl, dv)]
            entry = {}
            for kind in ("force", "torque"):
                ch = disturbance_channel(lin, kind, 0)
                for w in FREQUENCIES:
                    entry[f"{kind}_x_gain_at_{w:g}_rad_s"] = gain_at(ch, w)
            resp[f"{ctrl}_dm{dv:+.1f}"] = entry
    out["disturbance_response"] = resp
    if simulate:
        sims = {}
        for ctrl in CONTROLLERS:
            for dv in MISMATCHES:
                case = hover_case(dv, dv)
                entry = {}
                for w in FREQUENCIES:
                    entry[f"force_x_gain_at_{w:g}_rad_s"] = simulated_amplitude(
                        ctrl, hs, case, "force", 0, w, 1.0, settle_s=6.0)
                    entry[f"torque_x_gain_at_{w:g}_rad_s"] = simulated_amplitude(
                        ctrl, hs, case, "torque", 0, w, 1e-3, settle_s=40.0)
                sims[f"{ctrl}_dm{dv:+.1f}"] = entry
        out["disturbance_response_simulated"] = sims
    out["_maps"] = {ctrl: maps[ctrl].tolist() for ctrl in CONTROLLERS}
    return out


# ------------------------------------------------------------------ figures
def stability_map_figure(s: dict) -> Figure:
    """Spectral radius maps (both controllers) over mass and inertia variation."""
    v = np.asarray(s["stability_map"]["variations"]) * 100
    fig = Figure(figsize=(10, 4))
    axes = fig.subplots(1, 2)
    for ax, ctrl in zip(axes, CONTROLLERS):
        rho = np.asarray(s["_maps"][ctrl])
        im = ax.pcolormesh(v, v, np.log10(np.abs(rho - 1.0) + 1e-16) * np.sign(rho - 1.0),
                           shading="auto", cmap="coolwarm")
        ax.set_title(f"{NAMES[ctrl]}: sign(rho-1) log10|rho-1|")
        ax.set_xlabel("mass variation [%]")
        ax.set_ylabel("inertia variation [%]")
        fig.colorbar(im, ax=ax)
    fig.tight_layout()
    return fig


def disturbance_figure(settings: Settings = DEFAULT_SETTINGS) -> Figure:
    """Gain of d_ext force -> e_p and torque -> e_R (x axis), both controllers, +-20 %."""
    hs = hover_settings(settings)
    omega = np.logspace(-2, 3, 300)
    fig = Figure(figsize=(10, 4))
    axes = fig.subplots(1, 2)
    colors = {"indi": "C0", "ndi_ndo": "C3"}
    styles = {-0.2: ":", 0.0: "-", 0.2: "--"}
    for ctrl in CONTROLLERS:
        for dv in MISMATCHES:
            lin = linearize_loop(ctrl, hs, hover_case(dv, dv))
            for ax, kind in zip(axes, ("force", "torque")):
                ch = disturbance_channel(lin, kind, 0)
                g = [gain_at(ch, w) for w in omega]
                ax.loglog(omega, g, color=colors[ctrl], ls=styles[dv],
                          label=f"{NAMES[ctrl]}, dm = dJ = {dv:+.0%}")
    titles = ("force x -> position error x", "torque x -> attitude error x")
    for ax, title, unit in zip(axes, titles,
                               ("m/N", "1/(N m)")):
        for w in FREQUENCIES:
            ax.axvline(w, color="k", lw=0.6, ls=":")
        ax.set_title(title)
        ax.set_xlabel("frequency [rad/s]")
        ax.set_ylabel(f"gain [{unit}]")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    return fig


# ------------------------------------------------------------------ report section
def _fmt(x: float, digits: int = 3) -> str:
    if x == 0:
        return "0"
    if 1e-3 <= abs(x) < 1e5:
        return f"{x:.{digits}g}"
    return f"{x:.{digits - 1}e}"


def section_text(s: dict) -> str:
    """The Markdown of the linear section; every number comes from ``s`` (``summary``)."""
    f = _fmt
    lines = ["## Closed-loop linearisation about hover", ""]
    lo, hi = s["mismatch_range"]
    m0 = s["modes"]
    lines += [
        "Both loops are linearised with python-control about hover (reference held at a "
        "point) at the exact equilibrium (one update step moves it by at most "
        f"{f(max(v['equilibrium_residual'] for v in m0.values()))}). Discrete eigenvalues "
        "map to continuous ones by s = ln(z)/Ts; one-step modes (z = 0: the directions off "
        "the rotation group, the held inputs, delayed copies of states) are counted apart.",
        "",
        "| loop | dm = dJ | 1 - spectral radius | z = 0 modes "
        "| slowest modes s [rad/s] (damping) |",
        "|---|---|---|---|---|",
    ]
    for key, e in m0.items():
        ctrl, dv = key.split("_dm")
        slow = ", ".join(
            f"{f(m['real_rad_s'])}" + (f" +- {f(m['imag_rad_s'])}j" if m["imag_rad_s"] > 0 else "")
            + f" ({f(m['damping'])})" for m in e["slowest"][:4])
        lines.append(f"| {NAMES[ctrl]} | {f(float(dv))} | {f(e['one_minus_spectral_radius'])} | "
                     f"{e['n_zero_modes']} | {slow} |")
    dif = [e["max_slow_mode_difference_vs_fast_jacobian_rad_s"] for e in m0.values()
           if "max_slow_mode_difference_vs_fast_jacobian_rad_s" in e]
    difA = [e["max_matrix_difference_vs_fast_jacobian"] for e in m0.values()
            if "max_matrix_difference_vs_fast_jacobian" in e]
    lines += [
        "",
        "The slowest modes are the outer loop's (the gains K_p, K_v, K_R, K_Omega), the same "
        "for both controllers: the estimators only add fast modes. The modes slower than "
        "100 rad/s agree with those of a central-difference Jacobian of the fast engine's "
        f"step to {f(max(dif))} rad/s (largest matrix entry difference {f(max(difA))}).",
        "",
        "### Stability under mass and inertia mismatch",
        "",
    ]
    sm = s["stability_map"]
    for ctrl in CONTROLLERS:
        verdict = "stable everywhere" if sm[f"{ctrl}_all_stable"] else "unstable somewhere"
        lines.append(f"- {NAMES[ctrl]}: smallest 1 - spectral radius over dm, dJ in "
                     f"[{f(lo)}, {f(hi)}]: {f(sm[f'{ctrl}_min_one_minus_spectral_radius'])} "
                     f"({verdict}).")
    lines.append("")
    b = s["boundaries"]
    for ctrl in CONTROLLERS:
        bb = b[ctrl]
        def pct(v):
            return "none found" if v is None else f"{f(100 * v)} %"
        lines.append(
            f"- {NAMES[ctrl]} loses stability only for mass variation below "
            f"{pct(bb['mass'])} (closed form {pct(bb['mass_closed_form'])}), inertia below "
            f"{pct(bb['inertia'])} (closed form {pct(bb['inertia_closed_form'])}), both "
            f"together below {pct(bb['both'])}.")
    if "boundary_checks" in s:
        lines.append("")
        for ctrl, c in s["boundary_checks"].items():
            lines.append(
                f"- Time simulation over {c['steps']} steps, {NAMES[ctrl]}: a small "
                f"perturbation grows by a factor {f(c['unstable_side_growth'])} at "
                f"dm = {f(100 * c['unstable_side_variation'])} % and shrinks to "
                f"{f(c['stable_side_growth'])} of itself at "
                f"dm = {f(100 * c['stable_side_variation'])} %.")
    lines += ["", "### Disturbance to tracking error", "",
              "| loop | dm = dJ | force to e_p at 1 rad/s [m/N] | at 2 rad/s | "
              "torque to e_R at 1 rad/s [1/(N m)] | at 2 rad/s |",
              "|---|---|---|---|---|---|"]
    sim = s.get("disturbance_response_simulated", {})
    for key, e in s["disturbance_response"].items():
        ctrl, dv = key.split("_dm")
        cells = []
        for kind in ("force", "torque"):
            for w in FREQUENCIES:
                k = f"{kind}_x_gain_at_{w:g}_rad_s"
                cell = f(e[k])
                if key in sim:
                    cell += f" (sim {f(sim[key][k])})"
                cells.append(cell)
        lines.append(f"| {NAMES[ctrl]} | {f(float(dv))} | " + " | ".join(cells) + " |")
    r = s["disturbance_response"]
    ndo, indi = r["ndi_ndo_dm+0.0"], r["indi_dm+0.0"]
    ratio_f = ndo["force_x_gain_at_1_rad_s"] / indi["force_x_gain_at_1_rad_s"]
    ratio_t = ndo["torque_x_gain_at_1_rad_s"] / indi["torque_x_gain_at_1_rad_s"]
    lines += [
        "",
        f"At 1 rad/s a force disturbance leaves {f(ratio_f)} times more position error with "
        f"NDI+NDO than with INDI, a torque disturbance {f(ratio_t)} times more attitude "
        "error: the residual of a first-order estimator at low frequency is about "
        "omega over its bandwidth, and the observer's bandwidth is the lower one.",
        "",
        "**What it means for choosing a controller.** Neither loop is close to losing "
        "stability from mass or inertia mismatch at hover: the only boundaries are "
        "discrete-time ones near a vanishing mass or inertia, so the mismatch results of "
        "the campaign are a matter of performance, not of stability margins. The "
        "difference that matters is the bandwidth: with lambda set in rad/s next to "
        "cut-offs in Hz, NDI+NDO rejects slow disturbances and model errors several "
        "times worse. While tracking, a mass or inertia error acts as such a disturbance "
        "(the model error times the commanded acceleration, at the trajectory "
        "frequencies), so this is the mechanism to look for in the campaign's tracking "
        "RMS. An observer matched to the filter (lambda = 2 pi f_c) closes the gap, at "
        "the price of INDI's noise level (frequency section).",
        "",
    ]
    return "\n".join(lines)


def write_section(out_dir: Path, s: dict | None = None, *,
                  settings: Settings = DEFAULT_SETTINGS) -> Path:
    """Write ``out_dir/linear.md`` (computing the summary unless given); return its path."""
    s = summary(settings) if s is None else s
    return write_markdown(out_dir, "linear", section_text(s))


# ------------------------------------------------------------------ CLI
def configure(parser: argparse.ArgumentParser) -> None:
    """Options of ``indindo linear``."""
    add_output_options(parser, "linear")
    parser.add_argument("--grid", type=int, default=22,
                        help="points per axis of the stability map (default 22)")
    parser.add_argument("--no-simulate", action="store_true",
                        help="skip the time-simulation checks")


def run(args: argparse.Namespace) -> int:
    """Compute, write figures, the JSON and the Markdown section."""
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    s = summary(DEFAULT_SETTINGS, grid=int(args.grid), simulate=not args.no_simulate)
    stability_map_figure(s).savefig(out / "linear_stability_map.png", dpi=120)
    disturbance_figure(DEFAULT_SETTINGS).savefig(out / "linear_disturbance.png", dpi=120)
    path = write_section(out, s)
    data = {k: v for k, v in s.items() if k != "_maps"}
    data["stability_map"] = dict(s["stability_map"], spectral_radius=s["_maps"])
    write_json(args.json, data)
    print(f"linear: section {path}")
    return 0
