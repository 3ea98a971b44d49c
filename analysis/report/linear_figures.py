"""The linear analysis' figures (``analysis.linear``): the spectral-radius maps over mass
and inertia variation, the disturbance-to-error gains of every law."""

from __future__ import annotations

from typing import Sequence

import numpy as np
from matplotlib.figure import Figure

from indindo.blocks.parameters import DEFAULT_SETTINGS, Settings
from indindo.diagrams import registry
from indindo.diagrams.loops import CONTROLLERS

from ..format import percent
from ..linear import (FREQUENCIES, MISMATCHES, disturbance_channel, gain_at, hover_case,
                      hover_settings, linearize_loop)
from .linear import law_label

__all__ = ["disturbance_figure", "stability_map_figure"]


def stability_map_figure(s: dict) -> Figure:
    """Spectral radius maps (both controllers) over mass and inertia variation."""
    v = np.asarray(s["stability_map"]["variations"]) * 100
    fig = Figure(figsize=(10, 4))
    axes = fig.subplots(1, 2)
    for ax, ctrl in zip(axes, CONTROLLERS):
        rho = np.asarray(s["_maps"][ctrl])
        im = ax.pcolormesh(v, v, np.log10(np.abs(rho - 1.0) + 1e-16) * np.sign(rho - 1.0),
                           shading="auto", cmap="coolwarm")
        ax.set_title(f"{law_label(s, ctrl)}: sign(rho-1) log10|rho-1|")
        ax.set_xlabel("mass variation [%]")
        ax.set_ylabel("inertia variation [%]")
        fig.colorbar(im, ax=ax)
    fig.tight_layout()
    return fig


def disturbance_figure(settings: Settings = DEFAULT_SETTINGS, *,
                       controllers: Sequence[str] | None = None) -> Figure:
    """Gain of d_ext force -> e_p and torque -> e_R (x axis), every law, +-20 %.

    Colours and labels are the registry entries'; ``controllers`` defaults to every
    registered law.
    """
    laws = list(registry.keys() if controllers is None else controllers)
    entries = [registry.get(c) for c in laws]
    hs = hover_settings(settings)
    omega = np.logspace(-2, 3, 300)
    fig = Figure(figsize=(10, 4.5))
    axes = fig.subplots(1, 2)
    styles = {-0.2: ":", 0.0: "-", 0.2: "--"}
    for entry in entries:
        for dv in MISMATCHES:
            lin = linearize_loop(entry.key, hs, hover_case(dv, dv))
            for ax, kind in zip(axes, ("force", "torque")):
                ch = disturbance_channel(lin, kind, 0)
                g = [gain_at(ch, w) for w in omega]
                ax.loglog(omega, g, color=entry.colour, ls=styles[dv],
                          label=f"{entry.label}, dm = dJ = "
                                f"{percent(dv, 0, tiny=False, unit='%')}")
    titles = ("force x -> position error x", "torque x -> attitude error x")
    for ax, title, unit in zip(axes, titles,
                               ("m/N", "1/(N m)")):
        for w in FREQUENCIES:
            ax.axvline(w, color="k", lw=0.6, ls=":")
        ax.set_title(title)
        ax.set_xlabel("frequency [rad/s]")
        ax.set_ylabel(f"gain [{unit}]")
    axes[0].legend(fontsize=6, ncol=2)
    fig.tight_layout()
    return fig
