"""The paper's figures (Figs. 1-7 and the time histories) and the S14 summary table."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Sequence

import numpy as np

from indindo.blocks.exogenous import exogenous_sequences
from indindo.blocks.parameters import WIND_MODELS
from indindo.diagrams import registry
from indindo.diagrams.loops import make_loop

from ..campaign.run import write_tables
from ..claims import EQUIVALENCE_TOLERANCE
from ..format import measured, number, scientific
from ..outputs import atomic_write
from .context import (METRIC_NAMES, ReportContext, SectionOutput, count_word, img,
                             save_figure, section)

__all__ = ["LINE_STYLE_NAMES", "SUMMARY_COLUMNS", "disturbance_rms", "nominal_dw_sentence",
           "summary_csv_path", "summary_markdown", "write_connection_tables",
           "write_figures_section", "write_paper_figures", "write_summary"]

LINE_STYLE_NAMES = {"-": "solid", "--": "dashed", "-.": "dash-dotted", ":": "dotted"}
#: the columns of the S14 summary table
SUMMARY_COLUMNS = ("rms_p", "rms_R", "rms_p_ss", "rms_R_ss", "energy", "rms_dw")


# ------------------------------------------------------------------ numbers
def disturbance_rms(d_hat: np.ndarray, d_true: np.ndarray, t: np.ndarray,
                    steady_state_start: float) -> dict[str, object]:
    """RMS of the NDO's estimation error and of the true disturbance, force and torque.

    Parameters
    ----------
    d_hat, d_true : (n, 6) estimated and true lumped disturbance (force, then torque).
    t : (n,) sample times [s].
    steady_state_start : t_ss [s]; the window is t >= t_ss (the whole horizon when empty).

    Returns
    -------
    dict with ``force_err``, ``force_true``, ``torque_err``, ``torque_true`` (RMS over the
    window of the Euclidean norm of the three components) and ``window`` (its name).
    """
    err = d_hat - d_true
    k_ss = t >= steady_state_start
    win = k_ss if k_ss.any() else np.ones_like(k_ss)

    def rms(x: np.ndarray) -> float:
        return float(np.sqrt(np.mean(np.sum(x[win] ** 2, axis=1))))
    return {"force_err": rms(err[:, :3]), "force_true": rms(d_true[:, :3]),
            "torque_err": rms(err[:, 3:]), "torque_true": rms(d_true[:, 3:]),
            "window": "t >= t_ss" if k_ss.any() else "whole horizon"}


def _rows_of(summary: Sequence[dict], controllers: Sequence[str] | None) -> list[dict]:
    """The summary rows of ``controllers`` (all rows for None), in the summary's order."""
    return [r for r in summary if controllers is None or r["controller"] in controllers]


def summary_markdown(summary: Sequence[dict], controllers: Sequence[str] | None = None) -> str:
    """The S14 summary as Markdown: mean +- standard deviation over realisations.

    ``controllers`` keeps the rows of those controllers only (default: every row).
    """
    cols = SUMMARY_COLUMNS
    head = "| case | controller | realisations | diverged | " + " | ".join(
        METRIC_NAMES[c] for c in cols) + " |"
    lines = [head, "|" + "---|" * (4 + len(cols))]
    for s in _rows_of(summary, controllers):
        cells = []
        for c in cols:
            std = s.get(f"{c}_std", 0.0)
            cells.append(measured(s[c]) + (f" ± {measured(std, 2)}" if s["n_reps"] > 1 else ""))
        lines.append(f"| {s['case']} | {s['controller']} | {s['n_reps']} | {s['n_diverged']} | "
                     + " | ".join(cells) + " |")
    return "\n".join(lines)


def nominal_dw_sentence(rms_dw: float, claim: int | None) -> str:
    """The nominal RMS_dw and which side of the equivalence threshold it lies."""
    if not math.isfinite(rms_dw):
        return f"Nominal value: RMS_dw = {number(rms_dw)} (the nominal runs did not complete)."
    side = "below" if rms_dw <= EQUIVALENCE_TOLERANCE else "above"
    return (f"Nominal value: RMS_dw {measured(rms_dw)}, {side} the threshold "
            f"{scientific(EQUIVALENCE_TOLERANCE, 0)} of rounding-level agreement"
            + (f" (claim {claim})." if claim else "."))


def _curve_legend(controllers: Sequence[str]) -> str:
    """``INDI blue (solid), NDI+NDO red (dashed)``: the colours and styles of Fig. 3."""
    from .figures import LINE_STYLES

    parts = []
    for j, k in enumerate(controllers):
        e = registry.get(k)
        style = LINE_STYLES[min(j, len(LINE_STYLES) - 1)]
        parts.append(f"{e.label} {e.colour.removeprefix('tab:')} ({LINE_STYLE_NAMES[style]})")
    return ", ".join(parts)


# ------------------------------------------------------------------ figures
def write_connection_tables(ctx: ReportContext, loops: dict) -> dict[str, tuple]:
    """``diagrams/``: python-control's connection table and the block-level connections of
    every loop; per loop title ``(txt path, md path, arrows, scalar connections, warnings)``."""
    from . import diagram_figure as dg

    stems = {registry.get(k).label: k for k in ctx.controllers}
    diag_dir = ctx.out / "diagrams"
    info = {}
    for title, loop in loops.items():
        stem = stems[title]
        table = dg.connection_table_text(loop)
        txt = atomic_write(diag_dir / f"connection_table_{stem}.txt", table)
        rows = dg.connection_rows(loop)
        md = atomic_write(
            diag_dir / f"connections_{stem}.md",
            f"# Connections of `{loop.name}` (from `connect_map` / `input_map`)\n\n"
            "| source block | destination block | signals (source -> destination) |\n"
            "|---|---|---|\n" + "\n".join(f"| {a} | {b} | {c} |" for a, b, c in rows) + "\n")
        warnings = [line.split(":", 1)[1].strip() for line in table.splitlines()
                    if line.startswith(dg.WARNING_PREFIX)]
        info[title] = (txt, md, len(rows), len(dg.connections(loop)), warnings)
    return info


def write_paper_figures(ctx: ReportContext) -> dict[str, object]:
    """Figs. 1-7, the connection tables and the time histories; their paths and the
    caption numbers (``dist_rms``) by key."""
    from . import diagram_figure as dg
    from . import figures as fg

    base, settings, controllers = ctx.base, ctx.settings, ctx.controllers
    fig_dir, names = ctx.figures, ctx.case_names
    info: dict[str, object] = {}
    nominal = next((cc.case for cc in ctx.cases if cc.case.name == "nominal"), ctx.cases[0].case)
    loops = {registry.get(k).label: make_loop(k, settings, nominal) for k in controllers}
    info["fig1"] = save_figure(dg.fig_block_diagrams(loops), fig_dir / "fig1_block_diagrams",
                               svg=True)
    info["connections"] = write_connection_tables(ctx, loops)
    info["fig2"] = save_figure(fg.fig_wind_scenarios(WIND_MODELS, settings, seed=ctx.seed),
                               fig_dir / "fig2_wind")
    info["fig3"] = save_figure(fg.fig_trajectories(base.runs, names, controllers=controllers),
                               fig_dir / "fig3_trajectories")
    info["fig4"] = save_figure(fg.fig_rms_bars(base.summary, names, controllers=controllers),
                               fig_dir / "fig4_rms_full", svg=True)
    info["fig5"] = save_figure(fg.fig_rms_bars(base.summary, names, steady_state=True,
                                               controllers=controllers),
                               fig_dir / "fig5_rms_steady", svg=True)
    info["fig6"] = save_figure(fg.fig_wrench_difference(base.summary, names),
                               fig_dir / "fig6_wrench_difference", svg=True)
    info["fig7"] = save_figure(fg.fig_energy(base.summary, names, controllers=controllers),
                               fig_dir / "fig7_energy", svg=True)

    # time histories of the chosen case, realisation 0
    case = ctx.history_case
    cc = next(c for c in ctx.cases if c.case.name == case)
    runs = {ctrl: base.runs[(case, ctrl)] for ctrl in controllers if (case, ctrl) in base.runs}
    info["hist_errors"] = save_figure(fg.fig_error_histories(runs, case),
                                      fig_dir / f"history_{case}_errors")
    info["hist_wrench"] = save_figure(fg.fig_wrench_histories(runs, case),
                                      fig_dir / f"history_{case}_wrench")
    if fg.NDO in runs:
        case_seed = base.case_seeds.get(case, ctx.seed)
        v_wind, _, _ = exogenous_sequences(cc.case.wind, cc.case.sensor, settings.sample_time,
                                           settings.n_steps, seed=case_seed,
                                           case_index=cc.index, rep=0)
        run = runs[fg.NDO]
        d_true = fg.true_disturbance(run, cc.case, settings, v_wind)
        info["dist_rms"] = disturbance_rms(run["d_hat"], d_true, run.t,
                                           settings.steady_state_start)
        info["hist_dist"] = save_figure(fg.fig_disturbance_estimate(run, d_true, case),
                                        fig_dir / f"history_{case}_disturbance")
    return info


# ------------------------------------------------------------------ the sections
def write_figures_section(ctx: ReportContext) -> SectionOutput:
    """Figs. 1-7 and the time histories, each with its caption."""
    out, controllers, settings = ctx.out, ctx.controllers, ctx.settings
    info = write_paper_figures(ctx)
    L: list[str] = []
    L.append(f"## Fig. 1: the {count_word(len(controllers))} loop"
             f"{'s' if len(controllers) > 1 else ''}, drawn from the `ct.interconnect` "
             "systems\n")
    L.append(img(out, info["fig1"], "block diagrams"))
    L.append("\nBoxes are the blocks of `loop.syslist` (name, inputs / outputs / states); "
             "arrows are the non-zero entries of the loops' interconnection matrices, grouped "
             "per block pair and vector signal; green arrows are the exogenous inputs. "
             "The layout is computed from the graph (forward path on top, feedback path "
             "below).\n")
    files: list = []
    for title, (txt, md, n_edges, n_conn, warned) in info["connections"].items():
        files += [txt, md]
        L.append(f"- {title}: [block-level connections]({ctx.rel(md)}) "
                 f"({n_edges} arrows, {n_conn} scalar connections); "
                 f"[`ct.connection_table`]({ctx.rel(txt)}) output"
                 + (" (python-control builds it from signal names; for this explicitly "
                    f"connected loop it warns: \"{warned[0]}\")." if warned else "."))
    L.append("")

    L.append("## Fig. 2: wind scenarios\n")
    L.append(img(out, info["fig2"], "wind scenarios"))
    L.append(f"\nOne realisation of each wind process over the horizon ({settings.n_steps} "
             "steps, decimated for plotting): blue points are sampled wind velocities, the red "
             f"vector is the mean. Samples come from the campaign's own generator (MODEL.md "
             f"S4), seed {ctx.seed}.\n")

    L.append("## Fig. 3: 3-D trajectories\n")
    L.append(img(out, info["fig3"], "trajectories"))
    L.append("\nRealisation 0 of each case; " + _curve_legend(controllers)
             + ", reference black.\n")

    L.append("## Figs. 4 and 5: RMS tracking errors\n")
    L.append(img(out, info["fig4"], "full-horizon RMS"))
    L.append("")
    L.append(img(out, info["fig5"], "steady-state RMS"))
    L.append("\nBars: mean over realisations; error bars: one standard deviation over "
             "realisations (none for a deterministic case). Fig. 4 over the full horizon, "
             f"Fig. 5 over t >= {number(settings.steady_state_start)} s.\n")

    L.append("## Fig. 6: RMS wrench difference\n")
    L.append(img(out, info["fig6"], "wrench difference"))
    nom = next((s for s in ctx.base.summary if s["case"] == "nominal"), None)
    if nom is not None:
        L.append("\nLog scale. "
                 + nominal_dw_sentence(float(nom["rms_dw"]),
                                        ctx.claim_number.get("nominal_equivalence"))
                 + "\n")

    L.append("## Fig. 7: wrench energy\n")
    L.append(img(out, info["fig7"], "wrench energy"))
    L.append("\nE_w = Ts sum_k |w_k|^2 of the commanded wrench, mean over realisations, "
             "log scale.\n")

    L.append(f"## Time histories: {ctx.history_case}\n")
    L.append(img(out, info["hist_errors"], "errors"))
    L.append("")
    L.append(img(out, info["hist_wrench"], "wrench"))
    L.append("")
    if "hist_dist" in info:
        d = info["dist_rms"]
        L.append(img(out, info["hist_dist"], "disturbance estimate"))
        L.append("\nWhat is compared: the NDO estimate d_hat (red) against the lumped "
                 "disturbance its residual would measure with perfect sensors (black), computed "
                 "from the recorded state, the applied wrench and the realisation's wind: the "
                 "drag force -D (v - v_wind) and its moment about the centre of pressure, "
                 "scaled by the nominal-to-true mass and inertia ratios, plus the mismatch "
                 "terms (m_n/m - 1) R F_b and (J_n J^-1 - I) tau_b (formula in "
                 "`analysis.report.figures.true_disturbance`). Sensor bias and noise are not "
                 "part of the black curve, so they show up as estimation error. Over the "
                 f"{d['window']} window the RMS estimation error is "
                 f"{number(d['force_err'])} N for the force (RMS of the true force disturbance "
                 f"{number(d['force_true'])} N) and {number(d['torque_err'])} N m for the torque "
                 f"(true {number(d['torque_true'])} N m).\n")
    figures = [v for k, v in info.items() if k.startswith(("fig", "hist_"))]
    return section(L, files + figures)


def write_summary(ctx: ReportContext) -> SectionOutput:
    """``data/metrics.csv``, ``summary.csv``, ``summary.md`` and the S14 summary table."""
    metrics_csv, summary_csv = write_tables(ctx.base, ctx.data)
    summary_md = atomic_write(ctx.data / "summary.md",
                              summary_markdown(ctx.base.summary, ctx.controllers) + "\n")
    L = ["## Summary table (MODEL.md S14)\n",
         f"Mean ± standard deviation over realisations. Files: "
         f"[summary.csv]({ctx.rel(summary_csv)}), "
         f"[metrics.csv]({ctx.rel(metrics_csv)}) (one row per run).\n",
         summary_markdown(ctx.base.summary, ctx.controllers), ""]
    return section(L, [metrics_csv, summary_csv, summary_md])


def summary_csv_path(ctx: ReportContext) -> Path:
    """Where ``write_summary`` writes the base campaign's summary (other sections link it)."""
    return ctx.data / "summary.csv"
