"""The studies' figures (MODEL.md S17): the trade-off maps and front, the bandwidth x r_cp
ratio maps, the verdict heat map, the mismatch map with the linear stability boundary."""

from __future__ import annotations

import numpy as np
from matplotlib.colors import BoundaryNorm, ListedColormap, TwoSlopeNorm
from matplotlib.figure import Figure

from indindo.diagrams import registry

from ..claims import VERDICTS
from ..format import general, number, percent
from ..studies.reductions import (InteractionMaps, MismatchMaps, TradeoffTables, VerdictTable,
                                  tradeoff_map)

__all__ = ["METRIC_TEXT", "VERDICT_COLOURS", "interaction_figure", "mismatch_figure",
           "tradeoff_front_figure", "tradeoff_map_figure", "verdict_figure"]

#: a verdict's colour in the heat map (order of VERDICTS)
VERDICT_COLOURS = {"holds": "#4daf4a", "holds but negligible": "#c7e9c0",
                   "does not hold": "#fdae61", "reversed": "#d7191c",
                   "not evaluated": "#d9d9d9"}
METRIC_TEXT = {"rms_R": "RMS_R", "rms_p_ss": "RMS_p_ss", "rms_p": "RMS_p",
               "rms_R_ss": "RMS_R_ss"}


def _label(key: str) -> str:
    return registry.get(key).label


def _panel(fig, ax, xs, ys, z, title, *, centre=None, log=False, cmap="viridis"):
    """One map: bandwidth factor (x) against cut-off scale (y), one cell per level (the
    levels are geometric, so cells in index space)."""
    finite = z[np.isfinite(z)]
    kwargs: dict = {"cmap": cmap, "shading": "nearest"}
    if centre is not None and finite.size and finite.min() < centre < finite.max():
        kwargs["norm"] = TwoSlopeNorm(vcenter=centre, vmin=finite.min(), vmax=finite.max())
        kwargs["cmap"] = "RdBu_r"
    shown = np.log10(np.where(z > 0, z, np.nan)) if log else z
    ix, iy = np.arange(xs.size), np.arange(ys.size)
    im = ax.pcolormesh(ix, iy, shown, **kwargs)
    for j in iy:
        for i in ix:
            if np.isfinite(z[j, i]):
                ax.text(i, j, number(z[j, i], 2), ha="center", va="center", fontsize=5.5)
    ax.set_xticks(ix, [general(x, 2) for x in xs], fontsize=6)
    ax.set_yticks(iy, [general(y) for y in ys], fontsize=6)
    ax.set_title(title, fontsize=7)
    fig.colorbar(im, ax=ax).ax.tick_params(labelsize=6)

def tradeoff_map_figure(tables: TradeoffTables, case: str) -> Figure:
    """Per law (rows): RMS_R and RMS_p_ss ratios to the reference, RMS_dw against it, the
    noise-induced variance of its estimate, over bandwidth factor x cut-off scale."""
    laws = tables.laws
    fig = Figure(figsize=(12, 2.6 * len(laws)), layout="constrained")
    axes = np.atleast_2d(fig.subplots(len(laws), 4))
    ref = _label(tables.reference)
    columns = (("ratio_rms_R", f"RMS_R / {ref}", 1.0, False),
               ("ratio_rms_p_ss", f"RMS_p_ss / {ref}", 1.0, False),
               ("rms_dw_vs_ref", f"RMS_dw vs {ref} (log10)", None, True),
               ("noise_variance", "noise-induced variance [N², (N m)²]", None, False))
    for row, law in zip(axes, laws):
        for ax, (col, title, centre, log) in zip(row, columns):
            xs, ys, z = tradeoff_map(tables, case, law, col)
            _panel(fig, ax, xs, ys, z, f"{_label(law)}: {title}", centre=centre, log=log)
        row[0].set_ylabel("cut-off scale s", fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("bandwidth factor k = λ / (2π f_c)", fontsize=7)
    fig.suptitle(f"{case}: each law against {ref}", fontsize=9)
    return fig

def interaction_figure(maps: InteractionMaps) -> Figure:
    """Per observer law (rows) and case (columns): the paired ratio law / reference of the
    orientation error over bandwidth factor (x) x r_cp scale (y), diverging at 1."""
    laws, cases = maps.laws, maps.cases
    fig = Figure(figsize=(4.2 * len(cases), 2.8 * len(laws)), layout="constrained")
    axes = np.array(fig.subplots(len(laws), len(cases), squeeze=False))
    ref = _label(maps.reference)
    for row, law in zip(axes, laws):
        for ax, case in zip(row, cases):
            _panel(fig, ax, maps.bandwidth_factors, maps.cp_scales, maps.ratio[(case, law)],
                   f"{_label(law)} / {ref}, {METRIC_TEXT[maps.metric]}, {case}", centre=1.0)
            ax.set_xlabel("bandwidth factor k = λ / (2π f_c)", fontsize=7)
            ax.set_ylabel("r_cp / default", fontsize=7)
    return fig


def tradeoff_front_figure(tables: TradeoffTables) -> Figure:
    """Per case: tracking error against the noise-induced variance and against energy,
    every law and grid point; the trade-off front filled, the rest hollow."""
    cases = tables.cases
    fig = Figure(figsize=(10, 3.2 * len(cases)), layout="constrained")
    axes = np.atleast_2d(fig.subplots(len(cases), 2))
    metric = METRIC_TEXT[tables.front_metric]
    for row, case in zip(axes, cases):
        for ax, xcol, xlabel in ((row[0], "noise_variance", "noise-induced variance"),
                                 (row[1], "energy", "energy E_w")):
            for law in (tables.reference,) + tables.laws:
                mine = [r for r in tables.rows if r["case"] == case and r["controller"] == law]
                x = np.array([r[xcol] for r in mine])
                y = np.array([r[tables.front_metric] for r in mine])
                on = np.array([r["on_front"] for r in mine], dtype=bool)
                colour = registry.get(law).colour
                ax.scatter(x[~on], y[~on], s=18, facecolors="none", edgecolors=colour)
                ax.scatter(x[on], y[on], s=24, color=colour, label=_label(law))
            ax.set_xscale("symlog", linthresh=1e-6) if xcol == "noise_variance" else None
            ax.set_xlabel(xlabel, fontsize=7)
            ax.set_ylabel(metric, fontsize=7)
            ax.tick_params(labelsize=6)
            ax.set_title(f"{case}", fontsize=8)
        row[0].legend(fontsize=6)
    return fig

def verdict_figure(table: VerdictTable) -> Figure:
    """Heat map of the verdicts (claims x points), each cell annotated with the effect."""
    n_c, n_p = table.codes.shape
    fig = Figure(figsize=(2.5 + 0.55 * n_p, 1.2 + 0.28 * n_c), layout="constrained")
    ax = fig.add_subplot()
    cmap = ListedColormap([VERDICT_COLOURS[v] for v in VERDICTS])
    norm = BoundaryNorm(np.arange(len(VERDICTS) + 1) - 0.5, cmap.N)
    im = ax.imshow(table.codes, cmap=cmap, norm=norm, aspect="auto")
    for i in range(n_c):
        for j in range(n_p):
            eff = table.effects[i, j]
            if np.isfinite(eff):
                ax.text(j, i, percent(eff, 0, tiny=False, unit=""), ha="center", va="center",
                        fontsize=5)
    ax.set_xticks(range(n_p), table.labels, rotation=60, ha="right", fontsize=6)
    ax.set_yticks(range(n_c), table.claims, fontsize=6)
    bar = fig.colorbar(im, ax=ax, ticks=range(len(VERDICTS)))
    bar.ax.set_yticklabels(VERDICTS, fontsize=6)
    ax.set_title("Verdict of each claim at each point (effect in %)", fontsize=8)
    return fig

def mismatch_figure(maps: MismatchMaps, linear: dict | None) -> Figure:
    """Relative INDI - NDI+NDO of each mapped metric over mass x inertia variation, the
    zero contour dashed, the linear stability boundary (rho = 1) of each law solid."""
    fig = Figure(figsize=(10, 4), layout="constrained")
    axes = fig.subplots(1, len(maps.relative))
    dm, dJ = 100 * maps.dm, 100 * maps.dJ
    for ax, (metric, rel) in zip(np.atleast_1d(axes), maps.relative.items()):
        finite = rel[np.isfinite(rel)]
        lim = float(np.max(np.abs(finite))) if finite.size else 1.0
        im = ax.pcolormesh(dm, dJ, 100 * rel, cmap="RdBu_r", shading="nearest",
                           vmin=-100 * lim, vmax=100 * lim)
        if finite.size and finite.min() < 0 < finite.max():
            ax.contour(dm, dJ, rel, levels=[0.0], colors="k", linestyles="--", linewidths=1)
        if linear is not None:
            for ctrl, rho in linear["rho"].items():
                if np.nanmin(rho) < 1.0 < np.nanmax(rho):
                    ax.contour(dm, dJ, rho, levels=[1.0], colors=registry.get(ctrl).colour,
                               linewidths=1.5)
        ax.set_xlabel("mass variation [%]", fontsize=8)
        ax.set_ylabel("inertia variation [%]", fontsize=8)
        ax.set_title(f"({METRIC_TEXT[metric]}(INDI) - {METRIC_TEXT[metric]}(NDI+NDO)) / "
                     f"NDI+NDO [%]", fontsize=8)
        fig.colorbar(im, ax=ax)
    return fig
