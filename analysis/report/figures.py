"""The report's figures (paper Figs. 2-7 and time histories).

Every function builds and returns a ``matplotlib.figure.Figure`` (never ``plt.show()``),
so the figures render with any backend, Agg included. Every figure takes the controllers
it shows (default the paper's pair, ``PAPER_CONTROLLERS``); each controller's colour and
label are its registry entry's (``diagrams.registry``: INDI blue, NDI+NDO red as in the
paper), the reference is black. Fig. 1 (the block diagrams) is in
``report.diagram_figure``.
"""

from __future__ import annotations

import math
from typing import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure

from indindo.blocks.exogenous import exogenous_sequences
from indindo.blocks.parameters import SENSOR_QUALITIES, Case, Settings, WindModel
from indindo.blocks.ndo import ndo_residual
from indindo.blocks.plant import RigidBody, rigid_body_derivative
from indindo.diagrams import registry
from indindo.diagrams.controllers import PAPER_CONTROLLERS
from indindo.diagrams.simulate import Run

from ..campaign.cases import DEFAULT_REFERENCE
from ..format import general

__all__ = ["GROUP_WIDTH", "LINE_STYLES", "NDO", "REFERENCE_COLOUR", "case_label", "colour",
           "fig_disturbance_estimate", "fig_energy", "fig_error_histories", "fig_rms_bars",
           "fig_trajectories", "fig_vehicle_demand", "fig_wind_scenarios", "fig_wrench_difference",
           "fig_wrench_difference_vs", "fig_wrench_histories", "label", "true_disturbance",
           "wind_samples"]

REFERENCE_COLOUR = "black"
#: the law whose disturbance estimate ``true_disturbance`` checks (its residual, S9)
_, NDO = PAPER_CONTROLLERS
#: line styles of the controllers' curves, in the order they are given
LINE_STYLES = ("-", "--", "-.", ":")
#: total width of one case's group of bars (x units; the cases sit 1 apart)
GROUP_WIDTH = 0.76


def colour(controller: str) -> str:
    """The registry colour of ``controller``."""
    return registry.get(controller).colour


def label(controller: str) -> str:
    """The registry label of ``controller``."""
    return registry.get(controller).label


def _checked(controllers: Sequence[str]) -> tuple[str, ...]:
    """The controllers as a tuple, each a registered key (else a ValueError naming it)."""
    chosen = tuple(controllers)
    if not chosen:
        raise ValueError(f"controllers must name at least one controller, got {controllers!r}")
    for key in chosen:
        registry.get(key)
    return chosen


def case_label(name: str) -> str:
    """``combined_stress`` -> ``Combined Stress``."""
    return name.replace("_", " ").title()


def _stride(n: int, max_points: int) -> int:
    """Step that keeps at most ``max_points`` of ``n`` samples (decimation for plots)."""
    return max(1, math.ceil(n / max_points))


def _summary_values(summary: Sequence[dict], cases: Sequence[str], controller: str,
                    metric: str) -> tuple[np.ndarray, np.ndarray]:
    """Means and standard deviations of ``metric`` over the cases (NaN when missing)."""
    rows = {(r["case"], r["controller"]): r for r in summary}
    mean = np.array([float(rows.get((c, controller), {}).get(metric, math.nan)) for c in cases])
    std = np.array([float(rows.get((c, controller), {}).get(f"{metric}_std", 0.0) or 0.0)
                    for c in cases])
    return mean, np.nan_to_num(std)


# ----------------------------------------------------------------- Fig. 2 wind
def wind_samples(wind: WindModel, settings: Settings, *, seed: int = 0,
                 max_points: int = 1500) -> np.ndarray:
    """Wind velocities of one realisation over the horizon, decimated, (n, 3) [m/s].

    The samples come from the same generator as the campaign (S4, S11 streams with
    ``case_index = 0``, ``rep = 0``), so the picture shows the process that is simulated.
    """
    n = settings.n_steps
    v_wind, _, _ = exogenous_sequences(wind, SENSOR_QUALITIES["ideal"], settings.sample_time,
                                       n, seed=seed, case_index=0, rep=0)
    return v_wind[::_stride(n, max_points)]


def fig_wind_scenarios(winds: Mapping[str, WindModel], settings: Settings, *,
                       seed: int = 0) -> Figure:
    """Fig. 2: sampled wind velocities (blue points) and the mean (red vector), 3-D.

    Parameters
    ----------
    winds : wind models by name (e.g. ``WIND_MODELS``).
    settings : gives the sampling period and horizon of the sampled process.
    seed : campaign seed of the sampled streams.
    """
    n = len(winds)
    fig = Figure(figsize=(3.2 * n, 3.6), layout="constrained")
    for i, (name, wind) in enumerate(winds.items()):
        ax = fig.add_subplot(1, n, i + 1, projection="3d")
        v = wind_samples(wind, settings, seed=seed)
        mu = np.asarray(wind.mean, dtype=float)
        ax.scatter(v[:, 0], v[:, 1], v[:, 2], s=2, color="tab:blue", alpha=0.35, depthshade=False)
        ax.quiver(0, 0, 0, *mu, color="tab:red", linewidth=2, arrow_length_ratio=0.12)
        ax.scatter([0], [0], [0], color="black", s=6)
        lim = max(1.0, float(np.abs(v).max()), float(np.abs(mu).max())) * 1.05
        ax.set(xlim=(-lim, lim), ylim=(-lim, lim), zlim=(-lim, lim))
        ax.set_xlabel("$v_x$ [m/s]", fontsize=7, labelpad=-2)
        ax.set_ylabel("$v_y$ [m/s]", fontsize=7, labelpad=-2)
        ax.set_zlabel("$v_z$ [m/s]", fontsize=7, labelpad=-2)
        ax.tick_params(labelsize=6, pad=0)
        ax.set_title(f"{case_label(name)}\n$|\\mu|$ = {general(np.linalg.norm(mu), 3)} m/s, "
                     f"D = {general(wind.drag)} N s/m", fontsize=8)
    return fig


# ------------------------------------------------------------ Fig. 3 3-D paths
def fig_trajectories(runs: Mapping[tuple[str, str], Run], cases: Sequence[str], *,
                     controllers: Sequence[str] = PAPER_CONTROLLERS,
                     max_points: int = 1500) -> Figure:
    """Fig. 3: 3-D paths of one realisation per case and controller, reference black.

    The first controller is drawn solid, the next ones dashed, dash-dotted, dotted. The
    reference is recovered from the recorded run as ``p_r = p - e_p``.
    """
    controllers = _checked(controllers)
    cols = 3
    rows = math.ceil(len(cases) / cols)
    fig = Figure(figsize=(11, 3.6 * rows), layout="constrained")
    for i, case in enumerate(cases):
        ax = fig.add_subplot(rows, cols, i + 1, projection="3d")
        ref_drawn = False
        for j, ctrl in enumerate(controllers):
            run = runs.get((case, ctrl))
            if run is None:
                continue
            k = _stride(len(run.t), max_points)
            p = run["p"][::k]
            if not ref_drawn:
                pr = (run["p"] - run["e_p"])[::k]
                ax.plot(pr[:, 0], pr[:, 1], pr[:, 2], color=REFERENCE_COLOUR, lw=1.0,
                        label="reference")
                ref_drawn = True
            ax.plot(p[:, 0], p[:, 1], p[:, 2], color=colour(ctrl), lw=0.9,
                    ls=LINE_STYLES[min(j, len(LINE_STYLES) - 1)], label=label(ctrl))
        ax.set_title(case_label(case), fontsize=9)
        ax.set_xlabel("x [m]", fontsize=7, labelpad=-2)
        ax.set_ylabel("y [m]", fontsize=7, labelpad=-2)
        ax.set_zlabel("z [m]", fontsize=7, labelpad=-2)
        ax.tick_params(labelsize=6, pad=0)
        if i == 0:
            ax.legend(fontsize=7, loc="upper left")
    return fig


# ------------------------------------------------------------ Figs. 4-5 RMS bars
def _grouped_bars(ax, summary, cases, metric, controllers, *, log=False, annotate=True):
    """One bar per controller and case, the controllers side by side within a case."""
    x = np.arange(len(cases))
    width = GROUP_WIDTH / len(controllers)
    for j, ctrl in enumerate(controllers):
        mean, std = _summary_values(summary, cases, ctrl, metric)
        pos = x + (j - (len(controllers) - 1) / 2) * width
        lower = np.minimum(std, mean * 0.999) if log else std  # a log axis stops above 0
        ax.bar(pos, mean, width, yerr=[lower, std] if log else std, capsize=2.5,
               color=colour(ctrl), label=label(ctrl), error_kw={"elinewidth": 0.8})
        if annotate:
            for xi, m, sd in zip(pos, mean, std):
                if math.isfinite(m):
                    ax.annotate(general(m, 3), (xi, m + sd), xytext=(0, 2),
                                textcoords="offset points", ha="center", va="bottom",
                                fontsize=5.5, rotation=90)
    ax.set_xticks(x, [case_label(c) for c in cases], rotation=30, ha="right", fontsize=7)
    ax.tick_params(axis="y", labelsize=7)
    if log:
        ax.set_yscale("log")
    ax.grid(axis="y", alpha=0.3)


def _bars_width(base: float, n_controllers: int) -> float:
    """Figure width [in]: ``base`` for the paper's pair, wider for more bars per case."""
    return base * max(1.0, n_controllers / 2) ** 0.5


def fig_rms_bars(summary: Sequence[dict], cases: Sequence[str], *,
                 steady_state: bool = False,
                 controllers: Sequence[str] = PAPER_CONTROLLERS) -> Figure:
    """Figs. 4 / 5: position and orientation RMS per case and controller.

    Bars are means over realisations, error bars one standard deviation over them
    (none for a deterministic case, which has one realisation).

    Parameters
    ----------
    summary : summary rows (``CampaignResult.summary``).
    cases : case names in plotting order.
    steady_state : plot ``rms_*_ss`` (Fig. 5) instead of the full horizon (Fig. 4).
    controllers : registry keys, bars side by side in this order.
    """
    controllers = _checked(controllers)
    suffix = "_ss" if steady_state else ""
    fig = Figure(figsize=(_bars_width(10, len(controllers)), 3.8), layout="constrained")
    axes = fig.subplots(1, 2)
    for ax, (metric, title, unit) in zip(axes, (("rms_p", "position", "m"),
                                                ("rms_R", "orientation", "-"))):
        _grouped_bars(ax, summary, cases, metric + suffix, controllers,
                      annotate=len(controllers) <= 3)
        ax.set_ylabel(f"RMS {title} error [{unit}]", fontsize=8)
        ax.set_title(f"{title.capitalize()} RMS, "
                     + ("steady state ($t \\geq t_{ss}$)" if steady_state else "full horizon"),
                     fontsize=9)
        ymax = ax.get_ylim()[1]
        ax.set_ylim(0, ymax * 1.15)  # room for the printed values
    axes[0].legend(fontsize=7)
    return fig


# ------------------------------------------------------------ Fig. 6 RMS_dw
def fig_wrench_difference(summary: Sequence[dict], cases: Sequence[str]) -> Figure:
    """Fig. 6: RMS of the paper pair's wrench difference (``rms_dw``) per case, log scale.

    Each case's mean is printed above its bar.
    """
    first, second = PAPER_CONTROLLERS
    mean, std = _summary_values(summary, cases, first, "rms_dw")
    fig = Figure(figsize=(6.5, 3.6), layout="constrained")
    ax = fig.add_subplot()
    x = np.arange(len(cases))
    lower = np.minimum(std, mean * 0.999)  # a log axis cannot show a bar below zero
    ax.bar(x, mean, 0.6, yerr=[lower, std], capsize=3, color="tab:purple")
    for xi, m in zip(x, mean):
        if math.isfinite(m) and m > 0:
            ax.annotate(general(m, 3), (xi, m), xytext=(0, 3), textcoords="offset points",
                        ha="center", fontsize=7)
    ax.set_yscale("log")
    ax.set_xticks(x, [case_label(c) for c in cases], rotation=30, ha="right", fontsize=8)
    ax.set_ylabel("RMS$_{\\Delta w}$ [N, N m]", fontsize=8)
    ax.set_title(f"RMS of the wrench difference {label(first)} - {label(second)}", fontsize=9)
    ax.grid(axis="y", alpha=0.3, which="both")
    return fig


def fig_wrench_difference_vs(summary: Sequence[dict], cases: Sequence[str],
                             controllers: Sequence[str],
                             reference: str = DEFAULT_REFERENCE) -> Figure:
    """RMS of each controller's wrench difference to ``reference`` per case, log scale.

    Plots the summary column ``rms_dw_vs_<reference>`` (``RMS(w_X - w_reference)`` over a
    realisation, mean and standard deviation over realisations) for every controller but
    the reference itself (whose difference is 0).

    Parameters
    ----------
    summary : summary rows of a campaign run with this ``reference``.
    cases : case names in plotting order.
    controllers : registry keys, bars side by side in this order.
    reference : the reference controller of the campaign.
    """
    controllers = _checked(controllers)
    registry.get(reference)
    shown = tuple(c for c in controllers if c != reference)
    if not shown:
        raise ValueError(f"controllers must hold a controller besides the reference "
                         f"{reference!r}, got {controllers!r}")
    fig = Figure(figsize=(_bars_width(6.5, len(shown)), 3.6), layout="constrained")
    ax = fig.add_subplot()
    _grouped_bars(ax, summary, cases, f"rms_dw_vs_{reference}", shown, log=True,
                  annotate=len(shown) <= 3)
    ax.set_ylabel(f"RMS$_{{\\Delta w}}$ vs {label(reference)} [N, N m]", fontsize=8)
    ax.set_title(f"RMS of the wrench difference to {label(reference)}", fontsize=9)
    ax.grid(axis="y", alpha=0.3, which="both")
    ax.legend(fontsize=7)
    return fig


# ------------------------------------------------------------ Fig. 7 energy
def fig_energy(summary: Sequence[dict], cases: Sequence[str], *,
               controllers: Sequence[str] = PAPER_CONTROLLERS) -> Figure:
    """Fig. 7: wrench energy ``E_w = Ts sum |w_k|^2`` per case and controller (log scale)."""
    controllers = _checked(controllers)
    fig = Figure(figsize=(_bars_width(6.5, len(controllers)), 3.6), layout="constrained")
    ax = fig.add_subplot()
    _grouped_bars(ax, summary, cases, "energy", controllers, log=True,
                  annotate=len(controllers) <= 3)
    ax.set_ylabel("$E_w$ [N$^2$ s]", fontsize=8)
    ax.set_title("Energy of the commanded wrench", fontsize=9)
    ax.legend(fontsize=7)
    ax.set_ylim(top=ax.get_ylim()[1] * 3)
    return fig


# ------------------------------------------------------------ wrench vs capability
def fig_vehicle_demand(summary: Sequence[dict], cases: Sequence[str], capability: dict, *,
                       controllers: Sequence[str] = PAPER_CONTROLLERS) -> Figure:
    """Demanded wrench per case against what the reference vehicle can produce (S16).

    Left: peak (solid bars) and steady-state mean (hatched) of ``|F_b|`` per case and
    controller, with the largest thrust along body z (``capability["thrust_max"]``) and
    the hover thrust ``m_n g`` as lines. Right: the same for ``|tau_b|``, with the
    smallest largest torque about a body axis at hover (``capability["torque_min"]``).
    Log scale; a missing column leaves its bars out.

    Parameters
    ----------
    summary : summary rows with ``force_peak``, ``force_ss``, ``torque_peak``, ``torque_ss``.
    cases : case names in plotting order.
    capability : ``report.vehicle.vehicle_capability`` of the platform.
    controllers : registry keys, bars side by side in this order.
    """
    controllers = _checked(controllers)
    fig = Figure(figsize=(_bars_width(10, len(controllers)), 3.8), layout="constrained")
    axes = fig.subplots(1, 2)
    x = np.arange(len(cases))
    width = GROUP_WIDTH / len(controllers)
    panels = (("force", "$|F_b|$ [N]", (("thrust_max", "largest thrust along body z", "-"),
                                         ("hover_thrust", "hover thrust $m_n g$", ":"))),
              ("torque", r"$|\tau_b|$ [N m]",
               (("torque_min", "largest torque about every axis at hover", "-"),)))
    for ax, (what, unit, lines) in zip(axes, panels):
        for j, ctrl in enumerate(controllers):
            pos = x + (j - (len(controllers) - 1) / 2) * width
            peak, _ = _summary_values(summary, cases, ctrl, f"{what}_peak")
            steady, _ = _summary_values(summary, cases, ctrl, f"{what}_ss")
            ax.bar(pos, peak, width, color=colour(ctrl), alpha=0.45,
                   label=f"{label(ctrl)} peak")
            ax.bar(pos, steady, width * 0.6, color=colour(ctrl), hatch="///",
                   edgecolor="white", label=f"{label(ctrl)} steady state")
        for key, text, style in lines:
            ax.axhline(capability[key], color="black", ls=style, lw=1.0, label=text)
        ax.set_xticks(x, [case_label(c) for c in cases], rotation=30, ha="right", fontsize=7)
        ax.tick_params(axis="y", labelsize=7)
        ax.set_yscale("log")
        ax.grid(axis="y", alpha=0.3)
        ax.set_ylabel(f"demanded {unit}", fontsize=8)
        # three decades below the capability: a demand at rounding level (a nominal torque)
        # would otherwise stretch the axis over fifteen; room above for the legend
        line = capability[lines[0][0]]
        tallest = np.nanmax([line] + [float(r.get(f"{what}_peak", math.nan)) for r in summary
                                      if r["controller"] in controllers and r["case"] in cases])
        ax.set_ylim(line * 1e-3, tallest * 30.0)
        ax.legend(fontsize=6, ncol=2, loc="upper left")
    tw = capability["thrust_to_weight"]
    axes[0].set_title(f"Body force demanded vs a thrust-to-weight {general(tw)} vehicle",
                      fontsize=9)
    axes[1].set_title("Body torque demanded vs the same vehicle", fontsize=9)
    return fig


# ------------------------------------------------------------ time histories
def true_disturbance(run: Run, case: Case, settings: Settings, v_wind: np.ndarray) -> np.ndarray:
    """The lumped disturbance the NDO estimates, from the recorded state and wind, (n, 6).

    With the nominal model ``(m_n, J_n)`` the observer's residual (S9) converges to

        d_F   = (m_n / m) (R F_b + f_wind) - R F_b                        (world) [N]
        d_tau = J_n J^-1 (tau_b + tau_wind - Omega x J Omega)
                + Omega x J_n Omega - tau_b                               (body) [N m]

    with the drag force ``f_wind = -D (v - v_wind)`` and its moment
    ``tau_wind = r_cp x R^T f_wind`` (S3): the wind plus the mass / inertia mismatch
    terms, and without the sensor bias and noise. It is evaluated exactly where the
    residual of step k is: at ``x_k`` under the wrench and wind held over the previous
    step (``w_applied`` recorded at sample k is the plant's ``F u_k-1``; the wind is
    ``v_wind,k-1``, with ``v_wind,-1 = v_wind,0``, S10). With ideal sensors the force
    channel equals the residual to rounding; the torque channel differs only by the
    backward difference of the gyro. Computed as the NDO residual (``ndo_residual``) of the
    exact accelerations of the plant's own derivative (``rigid_body_derivative``).

    Parameters
    ----------
    run : recorded run with ``p, v, R, Omega, w_applied`` at times ``run.t``.
    case : its case (true mass, inertia, drag).
    settings : nominal platform, centre of pressure, sample time.
    v_wind : (N, 3) wind of the realisation at every control step [m/s].
    """
    # the plant's own derivative gives the exact accelerations, the NDO's own residual
    # turns them into the disturbance: no second copy of either law
    k = np.rint(run.t / settings.sample_time).astype(int)
    body = RigidBody.from_case(settings.platform, case, settings.options)
    mass, J, J_inv, drag, r_cp, g = body.arrays()
    m_n, J_n = settings.platform.mass, settings.platform.inertia_matrix
    wind = np.asarray(v_wind, dtype=float)[np.maximum(k - 1, 0)]
    state = np.hstack([run["p"], run["v"], run["R"], run["Omega"]])
    wa = np.ascontiguousarray(run["w_applied"], dtype=float)
    out = np.empty((len(k), 6))
    dx = np.empty(18)
    no_ext = np.zeros(6)
    for i in range(len(k)):
        rigid_body_derivative(state[i], wa[i, :3], wa[i, 3:], wind[i], no_ext, mass, J, J_inv,
                              drag, r_cp, g, dx)
        ndo_residual(dx[3:6], state[i, 15:18], dx[15:18], state[i, 6:15], wa[i], m_n, J_n,
                     settings.platform.gravity, out[i])
    return out


def _history_axes(fig, nrows, ncols):
    axes = np.atleast_2d(fig.subplots(nrows, ncols, sharex=True))
    for ax in axes.flat:
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]", fontsize=8)
    return axes


def fig_error_histories(runs: Mapping[str, Run], case: str, *, max_points: int = 4000) -> Figure:
    """Position and attitude error components and norms for one case.

    ``runs`` maps registry keys to their runs; the curves follow its order.
    """
    fig = Figure(figsize=(11, 6), layout="constrained")
    axes = _history_axes(fig, 2, 4)
    for row, (sig, unit) in enumerate((("e_p", "m"), ("e_R", "-"))):
        for ctrl, run in runs.items():
            k = _stride(len(run.t), max_points)
            t, e = run.t[::k], run[sig][::k]
            for i in range(3):
                axes[row, i].plot(t, e[:, i], color=colour(ctrl), lw=0.7, label=label(ctrl))
                axes[row, i].set_title(f"${sig[0]}_{{{sig[2]}}}$[{i}] [{unit}]", fontsize=8)
            axes[row, 3].semilogy(t, np.linalg.norm(e, axis=1), color=colour(ctrl), lw=0.7,
                                  label=label(ctrl))
            axes[row, 3].set_title(f"$|{sig[0]}_{{{sig[2]}}}|$ [{unit}]", fontsize=8)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(f"Tracking errors, {case_label(case)}, realisation 0", fontsize=10)
    return fig


def fig_wrench_histories(runs: Mapping[str, Run], case: str, *,
                         max_points: int = 4000) -> Figure:
    """The six commanded wrench components for one case (``runs``: key -> run, in order)."""
    fig = Figure(figsize=(11, 5.5), layout="constrained")
    axes = _history_axes(fig, 2, 3)
    names = ("$F_x$ [N]", "$F_y$ [N]", "$F_z$ [N]",
             "$\\tau_x$ [N m]", "$\\tau_y$ [N m]", "$\\tau_z$ [N m]")
    for ctrl, run in runs.items():
        k = _stride(len(run.t), max_points)
        for i, ax in enumerate(axes.flat):
            ax.plot(run.t[::k], run["w"][::k, i], color=colour(ctrl), lw=0.6,
                    alpha=0.85, label=label(ctrl))
            ax.set_title(names[i], fontsize=8)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(f"Commanded body wrench $w_k$, {case_label(case)}, realisation 0",
                 fontsize=10)
    return fig


def fig_disturbance_estimate(run_ndo: Run, d_true: np.ndarray, case: str, *,
                             max_points: int = 4000) -> Figure:
    """NDO estimate ``d_hat`` (in NDI+NDO's colour) against the lumped disturbance of
    ``true_disturbance`` (the quantity the NDO's residual measures)."""
    fig = Figure(figsize=(11, 5.5), layout="constrained")
    axes = _history_axes(fig, 2, 3)
    names = ("$d_{F,x}$ [N] (world)", "$d_{F,y}$ [N] (world)", "$d_{F,z}$ [N] (world)",
             "$d_{\\tau,x}$ [N m] (body)", "$d_{\\tau,y}$ [N m] (body)",
             "$d_{\\tau,z}$ [N m] (body)")
    k = _stride(len(run_ndo.t), max_points)
    t = run_ndo.t[::k]
    for i, ax in enumerate(axes.flat):
        ax.plot(t, d_true[::k, i], color="black", lw=0.8, label="true (wind + mismatch)")
        ax.plot(t, run_ndo["d_hat"][::k, i], color=colour(NDO), lw=0.6, alpha=0.85,
                label="NDO estimate $\\hat d$")
        ax.set_title(names[i], fontsize=8)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(f"Disturbance estimate of {label(NDO)}, {case_label(case)}, "
                 "realisation 0",
                 fontsize=10)
    return fig
