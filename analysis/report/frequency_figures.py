"""The frequency analysis' figures (``analysis.frequency``): Bode plots of the estimators
and of every law's, the gain of the gap between INDI's implicit estimate and the NDO's."""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from indindo.blocks.parameters import DEFAULT_SETTINGS, Settings
from indindo.diagrams import registry

from ..frequency import (CHANNELS, ESTIMATORS, HALF_POWER, TRAJECTORY_FREQUENCIES, bandwidth,
                         disturbance_tfs, estimator_labels, estimator_tfs, frequency_value,
                         gap_tfs, law_estimators)

__all__ = ["bode_figure", "gap_figure", "law_bode_figure"]


def bode_figure(settings: Settings = DEFAULT_SETTINGS) -> Figure:
    """Bode plot of the four estimators, bandwidths marked, trajectory frequencies shaded."""
    tfs = estimator_tfs(settings)
    omega = np.logspace(-1, math.log10(0.5 * math.pi / settings.sample_time), 600)
    fig = Figure(figsize=(8, 6))
    ax_m, ax_p = fig.subplots(2, 1, sharex=True)
    names = dict(zip(ESTIMATORS, ("INDI implicit (LPF)", "NDO")))  # the paper's pair
    colours = dict(zip(ESTIMATORS, ("C0", "C3")))
    styles = {f"{est}_{ch}": (colours[est], ls) for est in ESTIMATORS
              for ch, ls in zip(CHANNELS, ("-", "--"))}
    labels = {f"{est}_{ch}": f"{names[est]}, {ch}" for est in ESTIMATORS for ch in CHANNELS}
    for key, tf in tfs.items():
        g = frequency_value(tf, omega)
        color, ls = styles[key]
        ax_m.semilogx(omega, 20 * np.log10(np.abs(g)), color=color, ls=ls, label=labels[key])
        ax_p.semilogx(omega, np.degrees(np.unwrap(np.angle(g))), color=color, ls=ls)
        bw = bandwidth(tf)
        ax_m.axvline(bw, color=color, ls=ls, lw=0.6)
    _finish_bode(fig, ax_m, ax_p, top_db=3, legend_size=8,
                 title="Residual to disturbance estimate (dt = Ts)")
    return fig


def _finish_bode(fig: Figure, ax_m, ax_p, *, top_db: float, legend_size: float,
                 title: str) -> None:
    """Trajectory frequencies, the half-power line, labels, legend and title of a Bode plot."""
    for w in TRAJECTORY_FREQUENCIES:
        for ax in (ax_m, ax_p):
            ax.axvline(w, color="k", lw=0.6, ls=":")
    ax_m.axhline(20 * math.log10(HALF_POWER), color="gray", lw=0.6)
    ax_m.set_ylabel("gain [dB]")
    ax_p.set_ylabel("phase [deg]")
    ax_p.set_xlabel("frequency [rad/s]")
    ax_m.set_ylim(-40, top_db)
    ax_m.legend(fontsize=legend_size)
    ax_m.set_title(title)
    fig.tight_layout()


def law_bode_figure(settings: Settings = DEFAULT_SETTINGS, controllers=None) -> Figure:
    """Bode plot, external wrench to estimate, of every law's estimator (registry colours
    and labels; force solid, torque dashed)."""
    tfs = disturbance_tfs(settings, controllers)
    labels = estimator_labels(controllers)
    omega = np.logspace(-1, math.log10(0.5 * math.pi / settings.sample_time), 600)
    fig = Figure(figsize=(8, 6))
    ax_m, ax_p = fig.subplots(2, 1, sharex=True)
    for law, est in law_estimators(controllers).items():
        entry = registry.get(law)
        for ch, ls in zip(CHANNELS, ("-", "--")):
            g = frequency_value(tfs[f"{est}_{ch}"], omega)
            ax_m.semilogx(omega, 20 * np.log10(np.abs(g)), color=entry.colour, ls=ls,
                          label=f"{entry.label}: {labels[est]}, {ch}")
            ax_p.semilogx(omega, np.degrees(np.unwrap(np.angle(g))), color=entry.colour, ls=ls)
    _finish_bode(fig, ax_m, ax_p, top_db=6, legend_size=6,
                 title="External wrench to estimate, every law (dt = Ts)")
    return fig


def gap_figure(settings: Settings = DEFAULT_SETTINGS) -> Figure:
    """Gain of the gap transfer ``G_lpf - G_obs`` per channel (residual to control gap)."""
    gaps = gap_tfs(settings)
    omega = np.logspace(-1, math.log10(0.5 * math.pi / settings.sample_time), 600)
    fig = Figure(figsize=(8, 4))
    ax = fig.subplots()
    for ch, ls in zip(CHANNELS, ("-", "--")):
        g = frequency_value(gaps[ch], omega)
        ax.loglog(omega, np.abs(g), ls=ls, color="C2", label=f"gap, {ch}")
    for w in TRAJECTORY_FREQUENCIES:
        ax.axvline(w, color="k", lw=0.6, ls=":")
    ax.set_xlabel("frequency [rad/s]")
    ax.set_ylabel("|G_lpf - G_obs| [-]")
    ax.set_title("Gap between INDI's implicit estimate and the NDO estimate")
    ax.legend()
    fig.tight_layout()
    return fig
