"""``indindo report``: one command reproduces the paper's figures and checks its claims.

It runs the campaign (six cases x realisations, both controllers), the same campaign
once per ablation (one modelling choice changed at a time), the analyses of the other
modules that exist (``analysis.symbolic``, ``analysis.frequency``, ``analysis.linear``),
and writes a self-contained Markdown report::

    OUT/report.md            links everything below
    OUT/data/                metrics.csv, summary.csv (S14), summary.md, claims.csv,
                             ablations.csv, ablation_claims.csv
    OUT/figures/             fig1 ... fig7 (the paper's numbers) and the time histories
                             (PNG, some SVG)
    OUT/diagrams/            connection tables of both loops
    OUT/analyses/            the sections written by the other analysis modules
    OUT/run_info.md          wall times, git commit, output folder: the only file that
                             varies between two runs of the same code, settings and seed

Every number in the report is computed by this run. ``--quick`` (0.5 s horizon, two
realisations) exists for tests.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import inspect
import math
import platform
import re
import shlex
import subprocess
import time
import traceback
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from indindo.blocks.exogenous import exogenous_sequences
from indindo.blocks.parameters import DEFAULT_SETTINGS, WIND_MODELS, ObserverGains, Settings
from indindo.diagrams.loops import make_indi_loop, make_ndi_ndo_loop

from .campaign import (CampaignCase, CampaignResult, Progress, add_campaign_arguments,
                       add_limit_arguments, cases_and_settings, limits_from_args, run_campaign,
                       write_csv, write_tables)
from .claims import (EQUIVALENCE_TOLERANCE, HOLDS, NOT_EVALUATED, ClaimResult,
                     claims_markdown, evaluate_claims)
from .outputs import atomic_savefig, atomic_write

DPI = 120            # keeps the committed report small (figures ~50-300 kB each)
RECORD_EVERY = 10    # recorded trajectories keep every 10th step (1 ms)
QUICK_DURATION = 0.5     # [s] horizon of --quick
QUICK_REPS = 2
DEFAULT_HISTORY_CASE = "combined_stress"
RUN_INFO = "run_info.md"  # the one file with what varies between runs (wall times, commit)
MODEL_REFERENCE = "docs/MODEL.md"
CLAIMS_COLUMNS = ("variant", "key", "verdict", "statement", "source", "evidence")
ABLATION_COLUMNS = ("variant", "case", "controller", "metric", "base", "value", "ratio")
METRIC_NAMES = {"rms_p": "RMS_p [m]", "rms_R": "RMS_R", "rms_p_ss": "RMS_p_ss [m]",
                "rms_R_ss": "RMS_R_ss", "energy": "E_w [N^2 s]", "rms_dw": "RMS_dw"}


@dataclass(frozen=True)
class Variant:
    """An ablation: the base settings with one modelling choice changed."""

    key: str
    label: str
    apply: Callable[[Settings], Settings]


VARIANTS: tuple[Variant, ...] = (
    Variant("no_sync", "synchronize = false (INDI uses w_f = w_k-1, MODEL.md S8)",
            lambda s: s.with_options(synchronize=False)),
    Variant("observer_matched",
            "observer matched to the filters, lambda = 2 pi f_c (MODEL.md S9)",
            lambda s: replace(s, observer=ObserverGains.matched_to(s.filters))),
    Variant("noisy_feedback",
            "noisy_state_feedback = true (gyro in MODEL.md S7 and the model terms, S5)",
            lambda s: s.with_options(noisy_state_feedback=True)),
)

#: (module, title, file it writes) of the other analyses included when present
SECTIONS: tuple[tuple[str, str, str], ...] = (
    ("indindo.analysis.symbolic", "Nominal equivalence, symbolic", "equivalence.md"),
    ("indindo.analysis.frequency", "Observer vs filter in the frequency domain",
     "frequency.md"),
    ("indindo.analysis.linear", "Closed-loop linearisation", "linear.md"),
)


# ------------------------------------------------------------------ helpers
def _fmt(x: float, digits: int = 4) -> str:
    if not isinstance(x, (int, float)) or isinstance(x, bool):
        return str(x)
    if not math.isfinite(x):
        return "nan"
    if x == 0:
        return "0"
    return f"{x:.{digits}g}" if 1e-3 <= abs(x) < 1e5 else f"{x:.{digits - 1}e}"


def _flatten(obj, prefix: str = "") -> dict[str, object]:
    """Dataclass fields as ``{"options.synchronize": True, ...}``."""
    out: dict[str, object] = {}
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        name = f"{prefix}{f.name}"
        if dataclasses.is_dataclass(value):
            out.update(_flatten(value, name + "."))
        else:
            out[name] = value
    return out


def settings_rows(settings: Settings) -> list[tuple[str, str, str, str]]:
    """(parameter, value in force, model default, "default" | "override") per setting."""
    now, ref = _flatten(settings), _flatten(DEFAULT_SETTINGS)
    return [(k, repr(v), repr(ref.get(k)), "default" if v == ref.get(k) else "**override**")
            for k, v in now.items()]


def _versions() -> dict[str, str]:
    """Versions of Python and the libraries the results depend on."""
    import control
    import matplotlib
    import numba
    out = {"python": platform.python_version(), "control": control.__version__,
           "numpy": np.__version__, "numba": numba.__version__,
           "matplotlib": matplotlib.__version__}
    try:
        from importlib.metadata import version
        out["indindo"] = version("indindo")
    except Exception:  # not installed as a package: the report still runs
        out["indindo"] = "unknown"
    return out


def _git_commit() -> str:
    """Short commit of the code at run time ("unknown" outside a git checkout)."""
    try:
        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                             text=True, timeout=10, cwd=Path(__file__).parent)
        return rev.stdout.strip() or "unknown"
    except Exception:
        return "unknown"


def _save(fig, path: Path, *, svg: bool = False) -> list[Path]:
    """PNG (and optionally SVG) of a figure, reproducible bytes; the figure is released."""
    paths = [atomic_savefig(fig, path.with_suffix(".png"), dpi=DPI)]
    if svg:
        paths.append(atomic_savefig(fig, path.with_suffix(".svg")))
    fig.clear()
    return paths


# ------------------------------------------------------------------ tables
def summary_markdown(summary: Sequence[dict]) -> str:
    """The S14 summary as Markdown: mean +- standard deviation over realisations."""
    cols = ("rms_p", "rms_R", "rms_p_ss", "rms_R_ss", "energy", "rms_dw")
    head = "| case | controller | realisations | diverged | " + " | ".join(
        METRIC_NAMES[c] for c in cols) + " |"
    lines = [head, "|" + "---|" * (4 + len(cols))]
    for s in summary:
        cells = []
        for c in cols:
            std = s.get(f"{c}_std", 0.0)
            cells.append(_fmt(s[c]) + (f" ± {_fmt(std, 2)}" if s["n_reps"] > 1 else ""))
        lines.append(f"| {s['case']} | {s['controller']} | {s['n_reps']} | {s['n_diverged']} | "
                     + " | ".join(cells) + " |")
    return "\n".join(lines)


def ablation_rows(base: CampaignResult, variants: dict[str, CampaignResult]) -> list[dict]:
    """Long table: one row per (variant, case, controller, metric) with base and ratio."""
    rows = []
    for key, res in variants.items():
        for s in base.summary:
            v = res.summary_for(s["case"], s["controller"])
            for m in METRIC_NAMES:
                b, x = float(s[m]), float(v[m])
                rows.append({"variant": key, "case": s["case"], "controller": s["controller"],
                             "metric": m, "base": b, "value": x,
                             "ratio": x / b if b else math.nan})
    return rows


def ablation_markdown(base: CampaignResult, variants: dict[str, CampaignResult],
                      labels: dict[str, str]) -> str:
    """Per metric: base value and each variant's value (ratio to base) per case/controller."""
    out = []
    keys = list(variants)
    for m, name in METRIC_NAMES.items():
        out.append(f"#### {name}\n")
        out.append("| case | controller | base | " + " | ".join(keys) + " |")
        out.append("|---|---|---|" + "---|" * len(keys))
        for s in base.summary:
            cells = []
            for k in keys:
                v = float(variants[k].summary_for(s["case"], s["controller"])[m])
                b = float(s[m])
                ratio = f" (×{_fmt(v / b, 3)})" if b and math.isfinite(v / b) else ""
                cells.append(_fmt(v) + ratio)
            out.append(f"| {s['case']} | {s['controller']} | {_fmt(float(s[m]))} | "
                       + " | ".join(cells) + " |")
        out.append("")
    legend = "; ".join(f"`{k}`: {labels[k]}" for k in keys)
    return f"Variants: {legend}.\n\n" + "\n".join(out)


def claims_grid(base: list[ClaimResult], variants: dict[str, list[ClaimResult]]) -> str:
    """Verdict of every claim under the base settings and each ablation."""
    keys = list(variants)
    lines = ["| # | claim | base | " + " | ".join(keys) + " |",
             "|---|---|---|" + "---|" * len(keys)]
    for i, b in enumerate(base):
        cells = []
        for k in keys:
            v = variants[k][i]
            cells.append(v.verdict + (" (changed)" if v.verdict != b.verdict else ""))
        lines.append(f"| {i + 1} | `{b.key}` | {b.verdict} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def claims_csv_rows(base: list[ClaimResult], variants: dict[str, list[ClaimResult]]) -> list[dict]:
    rows = []
    for name, results in {"base": base, **variants}.items():
        for r in results:
            rows.append({"variant": name, "key": r.key, "verdict": r.verdict,
                         "statement": r.statement, "source": r.source, "evidence": r.evidence})
    return rows


# ------------------------------------------------------------------ sections
def _include(md: str, prefix: str) -> str:
    """Demote headings one level and prefix relative links, for inclusion in report.md."""
    md = re.sub(r"^(#+)", lambda m: "#" + m.group(1), md, flags=re.M)

    def link(m: re.Match) -> str:
        target = m.group(2)
        if re.match(r"^([a-z]+:|/|#)", target):
            return m.group(0)
        return f"{m.group(1)}({prefix}/{target})"
    return re.sub(r"(!?\[[^\]]*\])\(([^)\s]+)\)", link, md)


def write_sections(out: Path, settings: Settings,
                   sections: Sequence[tuple[str, str, str]] = SECTIONS) -> list[dict]:
    """Run ``write_section`` of each analysis module that exists; never raise.

    Returns one dict per section: ``module, title, status ("included" | "missing" |
    "failed"), path, text, detail, seconds``.
    """
    out_dir = out / "analyses"
    results = []
    for module, title, filename in sections:
        t0 = time.perf_counter()
        entry = {"module": module, "title": title, "path": None, "text": "", "detail": ""}
        try:
            mod = importlib.import_module(module)
        except ImportError as exc:
            entry.update(status="missing", detail=f"module not available ({exc})")
        else:
            fn = getattr(mod, "write_section", None)
            if fn is None:
                entry.update(status="missing", detail="module has no write_section(out_dir)")
            else:
                try:
                    accepted = inspect.signature(fn).parameters
                    kwargs = {"settings": settings} if "settings" in accepted else {}
                    if "progress" in accepted:
                        kwargs["progress"] = Progress(f"report: {filename.removesuffix('.md')}")
                    path = Path(fn(out_dir, **kwargs))
                    entry.update(status="included", path=path,
                                 text=_include(path.read_text(), "analyses"))
                except Exception as exc:  # another module's bug must not sink the report
                    entry.update(status="failed", detail=f"{type(exc).__name__}: {exc}")
                    traceback.print_exc()
        entry["seconds"] = time.perf_counter() - t0
        results.append(entry)
    return results


# ------------------------------------------------------------------ figures
def write_figures(out: Path, base: CampaignResult, cases: Sequence[CampaignCase],
                  settings: Settings, history_case: str, seed: int) -> dict[str, object]:
    """All figures of the report; returns their paths and computed caption numbers.

    ``seed`` is the campaign seed (the wind figure's streams); the time histories use the
    seed the campaign actually used for their case (``base.case_seeds``).
    """
    from . import diagram_figure as dg
    from . import figures as fg

    fig_dir = out / "figures"
    names = [cc.case.name for cc in cases]
    info: dict[str, object] = {}
    nominal = next((cc.case for cc in cases if cc.case.name == "nominal"), cases[0].case)
    loops = {"INDI": make_indi_loop(settings, nominal),
             "NDI+NDO": make_ndi_ndo_loop(settings, nominal)}
    info["fig1"] = _save(dg.fig_block_diagrams(loops), fig_dir / "fig1_block_diagrams", svg=True)
    diag_dir = out / "diagrams"
    info["connections"] = {}
    for title, loop in loops.items():
        stem = "indi" if title == "INDI" else "ndi_ndo"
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
        info["connections"][title] = (txt, md, len(rows), len(dg.connections(loop)), warnings)
    info["fig2"] = _save(fg.fig_wind_scenarios(WIND_MODELS, settings, seed=seed),
                         fig_dir / "fig2_wind")
    info["fig3"] = _save(fg.fig_trajectories(base.runs, names), fig_dir / "fig3_trajectories")
    info["fig4"] = _save(fg.fig_rms_bars(base.summary, names), fig_dir / "fig4_rms_full",
                         svg=True)
    info["fig5"] = _save(fg.fig_rms_bars(base.summary, names, steady_state=True),
                         fig_dir / "fig5_rms_steady", svg=True)
    info["fig6"] = _save(fg.fig_wrench_difference(base.summary, names),
                         fig_dir / "fig6_wrench_difference", svg=True)
    info["fig7"] = _save(fg.fig_energy(base.summary, names), fig_dir / "fig7_energy", svg=True)

    # time histories of the chosen case, realisation 0
    cc = next(c for c in cases if c.case.name == history_case)
    runs = {ctrl: base.runs[(history_case, ctrl)] for ctrl in ("indi", "ndi_ndo")
            if (history_case, ctrl) in base.runs}
    info["hist_errors"] = _save(fg.fig_error_histories(runs, history_case),
                                fig_dir / f"history_{history_case}_errors")
    info["hist_wrench"] = _save(fg.fig_wrench_histories(runs, history_case),
                                fig_dir / f"history_{history_case}_wrench")
    if "ndi_ndo" in runs:
        case_seed = base.case_seeds.get(history_case, seed)
        v_wind, _, _ = exogenous_sequences(cc.case.wind, cc.case.sensor, settings.sample_time,
                                           settings.n_steps, seed=case_seed,
                                           case_index=cc.index, rep=0)
        run = runs["ndi_ndo"]
        d_true = fg.true_disturbance(run, cc.case, settings, v_wind)
        err = run["d_hat"] - d_true
        k_ss = run.t >= settings.steady_state_start
        win = k_ss if k_ss.any() else np.ones_like(k_ss)
        info["dist_rms"] = {
            "force_err": float(np.sqrt(np.mean(np.sum(err[win, :3] ** 2, axis=1)))),
            "force_true": float(np.sqrt(np.mean(np.sum(d_true[win, :3] ** 2, axis=1)))),
            "torque_err": float(np.sqrt(np.mean(np.sum(err[win, 3:] ** 2, axis=1)))),
            "torque_true": float(np.sqrt(np.mean(np.sum(d_true[win, 3:] ** 2, axis=1)))),
            "window": "t >= t_ss" if k_ss.any() else "whole horizon"}
        info["hist_dist"] = _save(fg.fig_disturbance_estimate(run, d_true, history_case),
                                  fig_dir / f"history_{history_case}_disturbance")
    return info


# ------------------------------------------------------------------ the report
def _img(out: Path, paths: Sequence[Path], alt: str) -> str:
    rel = [p.relative_to(out).as_posix() for p in paths]
    extra = " ".join(f"[{Path(r).suffix[1:].upper()}]({r})" for r in rel[1:])
    return f"![{alt}]({rel[0]})" + (f"\n\n{extra}" if extra else "")


def build_report(cases: Sequence[CampaignCase], settings: Settings, out: Path, *,
                 reps: int | None = None, seed: int = 0, engine: str = "fast",
                 history_case: str | None = None, ablations: bool = True,
                 sections: Sequence[tuple[str, str, str]] = SECTIONS,
                 command: str = "indindo report", progress: bool = True,
                 limits: dict | None = None) -> Path:
    """Run the campaign, the ablations and the analyses; write ``out/report.md``.

    Everything that varies between two runs of the same code, settings and seed (wall
    times, the git commit, the output folder) goes to ``out/run_info.md`` only; every
    other file depends on nothing else, so a rerun rewrites it byte for byte.

    Parameters
    ----------
    cases : the cases with their stream indices (``paper_cases()``).
    settings : base model settings (model defaults or the user's overrides).
    out : output folder.
    reps : realisations per stochastic case (default: each case's, 20).
    seed : campaign seed (a case's own ``seed`` wins; the report names those cases).
    engine : "fast" or "control".
    history_case : case of the time histories (default combined_stress, else the last).
    ablations : also run one campaign per ``VARIANTS`` entry.
    sections : analysis modules to include (module, title, file name).
    command : the command that made the run, printed in the report (without ``--out``,
        which is in ``run_info.md``).
    progress : show progress bars on stderr.
    limits : ``max_memory`` / ``max_lane_steps`` for every campaign (``run_campaign``).

    Returns
    -------
    Path of ``report.md``.
    """
    t_start = time.perf_counter()
    # files older than this are an earlier run's (one second of slack for coarse mtimes)
    t_files = time.time() - 1.0
    out = Path(out)
    names = [cc.case.name for cc in cases]
    if history_case is None:
        history_case = DEFAULT_HISTORY_CASE if DEFAULT_HISTORY_CASE in names else names[-1]
    if history_case not in names:
        raise ValueError(f"--case: {history_case!r} is not among the cases run: {names}")
    if not settings.steady_state_start < settings.duration:
        raise ValueError(f"the horizon (duration = {settings.duration!r} s) must exceed "
                         f"steady_state_start = {settings.steady_state_start!r} s")
    out.mkdir(parents=True, exist_ok=True)

    def bar(label):
        return Progress(label) if progress else None

    limits = dict(limits or {})
    base = run_campaign(cases, settings, reps=reps, seed=seed, engine=engine,
                        record=True, record_every=RECORD_EVERY, progress=bar("report: campaign"),
                        **limits)
    variants: dict[str, CampaignResult] = {}
    skipped: dict[str, str] = {}
    if ablations:
        for v in VARIANTS:
            s_v = v.apply(settings)
            if s_v == settings:
                skipped[v.key] = "identical to the base settings"
                continue
            variants[v.key] = run_campaign(cases, s_v, reps=reps, seed=seed, engine=engine,
                                           progress=bar(f"report: ablation {v.key}"),
                                           **limits)
    labels = {v.key: v.label for v in VARIANTS}

    data = out / "data"
    metrics_csv, summary_csv = write_tables(base, data)
    atomic_write(data / "summary.md", summary_markdown(base.summary) + "\n")
    claims = evaluate_claims(base.summary)
    var_claims = {k: evaluate_claims(r.summary) for k, r in variants.items()}
    claims_csv = write_csv(data / "claims.csv", claims_csv_rows(claims, var_claims),
                           CLAIMS_COLUMNS)
    abl_csv = None
    if variants:
        abl_csv = write_csv(data / "ablations.csv", ablation_rows(base, variants),
                            ABLATION_COLUMNS)
        for k, r in variants.items():
            write_tables(r, data / f"ablation_{k}")

    t_fig = time.perf_counter()
    info = write_figures(out, base, cases, settings, history_case, seed)
    t_fig = time.perf_counter() - t_fig
    secs = write_sections(out, settings, sections)

    n_steps = settings.n_steps
    claim_number = {r.key: i for i, r in enumerate(claims, 1)}
    L: list[str] = []
    L.append("# INDI vs NDI+NDO on a tilted hexarotor: reproduction report\n")
    L.append(f"Generated by `{command}`. Everything below, numbers and figures, is computed "
             "by that run; nothing is typed in by hand.\n")
    n_hold = sum(r.verdict == HOLDS for r in claims)
    n_open = sum(r.verdict == NOT_EVALUATED for r in claims)
    L.append(f"**{n_hold} of {len(claims)} checked claims of the paper hold** in this run"
             + (f" ({n_open} not evaluated)" if n_open else "")
             + " ([claims table](#claims)).\n")

    L.append("## Run\n")
    L.append("| item | value |\n|---|---|")
    run_items = seed_rows(seed, base.case_seeds)
    run_items += [
        ("engine", engine), ("horizon T", f"{_fmt(settings.duration)} s"),
        ("sampling period Ts", f"{_fmt(settings.sample_time)} s"), ("steps per run", n_steps),
        ("steady-state window", f"t >= {_fmt(settings.steady_state_start)} s"),
        ("realisations per stochastic case",
         reps if reps is not None else
         ", ".join(str(r) for r in sorted({cc.case.reps for cc in cases})) + " (the cases' own)"),
        ("runs in the base campaign", base.n_lanes),
    ]
    for k, r in variants.items():
        run_items.append((f"runs of ablation `{k}`", r.n_lanes))
    for k, why in skipped.items():
        run_items.append((f"ablation `{k}`", f"skipped: {why}"))
    for s in secs:
        run_items.append((f"section `{s['module']}`", s["status"]))
    run_items += [(f"version: {k}", v) for k, v in _versions().items()]
    run_items.append(("wall times, git commit, output folder",
                      f"[{RUN_INFO}]({RUN_INFO}) (the one file that varies between runs)"))
    L += [f"| {k} | {v} |" for k, v in run_items]
    L.append("")

    L.append("## Modelling choices in force\n")
    overrides = [r for r in settings_rows(settings) if r[3] != "default"]
    L.append((f"All settings are the model defaults ({MODEL_REFERENCE})." if not overrides else
              f"{len(overrides)} setting(s) differ from the model defaults ({MODEL_REFERENCE}), "
              "marked **override**.")
             + " Cases (paper Table IV, MODEL.md S11):\n")
    L.append("| case | stream index | dm | dJ | wind | sensor | realisations run |")
    L.append("|---|---|---|---|---|---|---|")
    reps_run = {s["case"]: s["n_reps"] for s in base.summary if s["controller"] == "indi"}
    for cc in cases:
        c = cc.case
        L.append(f"| {c.name} | {cc.index} | {c.mass_variation:+g} | {c.inertia_variation:+g} | "
                 f"{c.wind.name} | {c.sensor.name} | {reps_run.get(c.name, 0)} |")
    L.append("\n<details><summary>All settings (value in force, model default)</summary>\n")
    L.append("| setting | in force | model default | status |\n|---|---|---|---|")
    L += [f"| `{a}` | `{b}` | `{c}` | {d} |" for a, b, c, d in settings_rows(settings)]
    L.append("\n</details>\n")

    L.append("## Fig. 1: the two loops, drawn from the `ct.interconnect` systems\n")
    L.append(_img(out, info["fig1"], "block diagrams"))
    L.append("\nBoxes are the blocks of `loop.syslist` (name, inputs / outputs / states); "
             "arrows are the non-zero entries of the loops' interconnection matrices, grouped "
             "per block pair and vector signal; green arrows are the exogenous inputs. "
             "The layout is computed from the graph (forward path on top, feedback path "
             "below).\n")
    for title, (txt, md, n_edges, n_conn, warned) in info["connections"].items():
        L.append(f"- {title}: [block-level connections]({md.relative_to(out).as_posix()}) "
                 f"({n_edges} arrows, {n_conn} scalar connections); "
                 f"[`ct.connection_table`]({txt.relative_to(out).as_posix()}) output"
                 + (" (python-control builds it from signal names; for this explicitly "
                    f"connected loop it warns: \"{warned[0]}\")." if warned else "."))
    L.append("")

    L.append("## Fig. 2: wind scenarios\n")
    L.append(_img(out, info["fig2"], "wind scenarios"))
    L.append(f"\nOne realisation of each wind process over the horizon ({n_steps} steps, "
             "decimated for plotting): blue points are sampled wind velocities, the red "
             f"vector is the mean. Samples come from the campaign's own generator (MODEL.md "
             f"S4), seed {seed}.\n")

    L.append("## Fig. 3: 3-D trajectories\n")
    L.append(_img(out, info["fig3"], "trajectories"))
    L.append("\nRealisation 0 of each case; INDI blue (solid), NDI+NDO red (dashed), "
             "reference black.\n")

    L.append("## Figs. 4 and 5: RMS tracking errors\n")
    L.append(_img(out, info["fig4"], "full-horizon RMS"))
    L.append("")
    L.append(_img(out, info["fig5"], "steady-state RMS"))
    L.append("\nBars: mean over realisations; error bars: one standard deviation over "
             "realisations (none for a deterministic case). Fig. 4 over the full horizon, "
             f"Fig. 5 over t >= {_fmt(settings.steady_state_start)} s.\n")

    L.append("## Fig. 6: RMS wrench difference\n")
    L.append(_img(out, info["fig6"], "wrench difference"))
    nom = next((s for s in base.summary if s["case"] == "nominal"), None)
    if nom is not None:
        L.append("\nLog scale. " + _nominal_dw_sentence(float(nom["rms_dw"]),
                                                         claim_number.get("nominal_equivalence"))
                 + "\n")

    L.append("## Fig. 7: wrench energy\n")
    L.append(_img(out, info["fig7"], "wrench energy"))
    L.append("\nE_w = Ts sum_k |w_k|^2 of the commanded wrench, mean over realisations, "
             "log scale.\n")

    L.append(f"## Time histories: {history_case}\n")
    L.append(_img(out, info["hist_errors"], "errors"))
    L.append("")
    L.append(_img(out, info["hist_wrench"], "wrench"))
    L.append("")
    if "hist_dist" in info:
        d = info["dist_rms"]
        L.append(_img(out, info["hist_dist"], "disturbance estimate"))
        L.append("\nWhat is compared: the NDO estimate d_hat (red) against the lumped "
                 "disturbance its residual would measure with perfect sensors (black), computed "
                 "from the recorded state, the applied wrench and the realisation's wind: the "
                 "drag force -D (v - v_wind) and its moment about the centre of pressure, "
                 "scaled by the nominal-to-true mass and inertia ratios, plus the mismatch "
                 "terms (m_n/m - 1) R F_b and (J_n J^-1 - I) tau_b (formula in "
                 "`analysis.figures.true_disturbance`). Sensor bias and noise are not part of "
                 "the black curve, so they show up as estimation error. Over the "
                 f"{d['window']} window the RMS estimation error is "
                 f"{_fmt(d['force_err'])} N for the force (RMS of the true force disturbance "
                 f"{_fmt(d['force_true'])} N) and {_fmt(d['torque_err'])} N m for the torque "
                 f"(true {_fmt(d['torque_true'])} N m).\n")

    L.append("## Summary table (MODEL.md S14)\n")
    L.append(f"Mean ± standard deviation over realisations. Files: "
             f"[summary.csv]({summary_csv.relative_to(out).as_posix()}), "
             f"[metrics.csv]({metrics_csv.relative_to(out).as_posix()}) (one row per run).\n")
    L.append(summary_markdown(base.summary))
    L.append("")

    L.append("## Claims\n")
    own = claim_number.get("orientation_ndo_lower_without_mismatch")
    L.append("Each claim is a paraphrase of a result stated in the paper, checked by "
             "`analysis.claims` against the summary above. Where two means are compared, "
             "'s.e.' is the difference in units of its unpaired standard error over "
             "realisations (conservative: both controllers see the same wind and noise). "
             + (f"Claim {own} reads the paper as comparing NDI+NDO with itself across cases "
                "(see the claim's wording). " if own else "")
             + f"File: [claims.csv]({claims_csv.relative_to(out).as_posix()}).\n")
    L.append(claims_markdown(claims))
    L.append("")

    L.append("## Ablations: one modelling choice changed at a time\n")
    if variants:
        L.append("The same campaign (cases, seed, realisations) with one setting changed "
                 "from the base. Verdicts of every claim:\n")
        for k in variants:
            L.append(f"- `{k}`: {labels[k]}")
        L.append("")
        L.append(claims_grid(claims, var_claims))
        L.append("\nDeciding numbers per variant:\n")
        for k, res in var_claims.items():
            L.append(f"<details><summary><code>{k}</code></summary>\n")
            L.append(claims_markdown(res))
            L.append("\n</details>\n")
        L.append("### How each metric moves\n")
        L.append(f"Value under each variant and its ratio to the base. File: "
                 f"[ablations.csv]({abl_csv.relative_to(out).as_posix()}); per-variant "
                 "`metrics.csv` / `summary.csv` in `data/ablation_*`.\n")
        L.append(ablation_markdown(base, variants, labels))
    else:
        L.append("Not run (" + ("; ".join(f"{k}: {v}" for k, v in skipped.items())
                                 or "--no-ablations") + ").\n")

    L.append("## Analyses of the other modules\n")
    for s in secs:
        if s["status"] == "included":
            L.append(f"### {s['title']}\n")
            L.append(f"From `{s['module']}.write_section` "
                     f"([{s['path'].name}]({s['path'].relative_to(out).as_posix()})).\n")
            L.append(s["text"])
            L.append("")
        else:
            L.append(f"### {s['title']}\n")
            L.append(f"Not included: `{s['module']}` {s['status']}: {s['detail']}.\n")

    # the run information is written before the file list, so that the list names it
    wall = {"base campaign": base.wall_time}
    wall.update({f"ablation `{k}`": r.wall_time for k, r in variants.items()})
    wall["figures"] = t_fig
    wall.update({f"section `{s['module']}`": s["seconds"] for s in secs})
    wall["total, this report"] = time.perf_counter() - t_start
    atomic_write(out / RUN_INFO, run_info_markdown(command, out, _git_commit(), wall))

    L.append("## Files\n")
    L += files_markdown(out, since=t_files)
    return atomic_write(out / "report.md", "\n".join(L) + "\n")


def files_markdown(out: Path, since: float) -> list[str]:
    """The list of files of ``out`` written since ``since`` (``time.time()``), with sizes.

    A file an earlier run left in the folder (e.g. a figure since renamed) is counted,
    not listed as part of this report; ``report.md`` itself and hidden files are skipped.
    """
    files = [p for p in sorted(out.rglob("*"))
             if p.is_file() and p.name != "report.md" and not p.name.startswith(".")]
    lines, n_stale = [], 0
    for p in files:
        if p.stat().st_mtime < since:
            n_stale += 1
            continue
        rel = p.relative_to(out).as_posix()
        size = "varies between runs" if rel == RUN_INFO else f"{p.stat().st_size / 1024:.0f} kB"
        lines.append(f"- [{rel}]({rel}) ({size})")
    if n_stale:
        lines.append(f"\n{n_stale} other file(s) in this folder were not written by this run "
                     "and are not part of this report.")
    return lines


def seed_rows(seed: int, case_seeds: dict[str, int]) -> list[tuple[str, object]]:
    """Rows of the run table for the seeds actually used.

    One row when every case ran on the campaign seed; else the campaign seed and one
    row per case whose own seed (from its scenario file) won.
    """
    own = {name: s for name, s in case_seeds.items() if s != seed}
    rows: list[tuple[str, object]] = [("campaign seed (`--seed`)" if own else "seed", seed)]
    return rows + [(f"seed of case `{name}` (the case's own)", s) for name, s in own.items()]


def _nominal_dw_sentence(rms_dw: float, claim: int | None) -> str:
    """The nominal RMS_dw and which side of the equivalence threshold it lies."""
    if not math.isfinite(rms_dw):
        return f"Nominal value: RMS_dw = {_fmt(rms_dw)} (the nominal runs did not complete)."
    side = "below" if rms_dw <= EQUIVALENCE_TOLERANCE else "above"
    return (f"Nominal value: RMS_dw = {rms_dw:.3e}, {side} the threshold "
            f"{EQUIVALENCE_TOLERANCE:.0e} of rounding-level agreement"
            + (f" (claim {claim})." if claim else "."))


def run_info_markdown(command: str, out: Path, commit: str, wall: dict[str, float]) -> str:
    """``run_info.md``: what varies between two runs of the same code, settings and seed.

    Parameters
    ----------
    command : the command of the run (without ``--out``).
    out : the output folder, as given.
    commit : git commit of the code at run time.
    wall : wall time [s] per stage.
    """
    lines = ["# Run information (varies between runs)\n",
             "Wall times, the git commit and the output folder of the run that wrote this "
             "folder. No other file of the folder holds a time, a date, a host name or an "
             "absolute path.\n",
             "| item | value |", "|---|---|",
             f"| command | `{command} --out {shlex.quote(str(out))}` |",
             f"| git commit (at run time) | {commit} |"]
    lines += [f"| wall time: {k} | {v:.1f} s |" for k, v in wall.items()]
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------ CLI
def configure(parser: argparse.ArgumentParser) -> None:
    """Options of ``indindo report``."""
    add_campaign_arguments(parser)
    add_limit_arguments(parser)
    parser.add_argument("--out", type=Path, default=Path("out/report"),
                        help="output folder (default out/report; make report writes reports/)")
    parser.add_argument("--quick", action="store_true",
                        help=f"{QUICK_DURATION} s horizon and {QUICK_REPS} realisations "
                             "(for tests)")
    parser.add_argument("--case", default=None,
                        help=f"case of the time histories (default {DEFAULT_HISTORY_CASE})")
    parser.add_argument("--no-ablations", action="store_true",
                        help=f"skip the {len(VARIANTS)} ablation campaigns")
    parser.add_argument("--no-sections", action="store_true",
                        help="skip the analyses of the other modules")


def quick_settings(settings: Settings) -> Settings:
    """The ``--quick`` horizon; t_ss scales with it so the steady-state window exists."""
    scale = QUICK_DURATION / settings.duration
    return replace(settings, duration=QUICK_DURATION,
                   steady_state_start=settings.steady_state_start * scale)


def _shown(value: object) -> str:
    """An option value as the report prints it: a path relative, never absolute."""
    if isinstance(value, Path) and value.is_absolute():
        try:
            return value.relative_to(Path.cwd()).as_posix()
        except ValueError:
            return value.name
    return str(value)


def command_line(args: argparse.Namespace, command: str = "report") -> str:
    """The options in force as one command line, ``--out`` left out.

    Built from the parsed options (not ``sys.argv``), so the report reads the same
    whether it was started from a shell or through ``main([...])``.
    """
    parts = ["indindo", command]
    for name, value in vars(args).items():
        if name.startswith("_") or name in ("command", "out") or value is None or value is False:
            continue
        parts.append("--" + name.replace("_", "-"))
        if value is not True:
            parts.append(shlex.quote(_shown(value)))
    return " ".join(parts)


def run(args: argparse.Namespace) -> int:
    cases, settings = cases_and_settings(args)
    reps = args.reps
    if args.quick:
        settings = quick_settings(settings)
        reps = QUICK_REPS if reps is None else reps
    path = build_report(cases, settings, args.out, reps=reps, seed=args.seed,
                        engine=args.engine, history_case=args.case,
                        ablations=not args.no_ablations,
                        sections=() if args.no_sections else SECTIONS,
                        command=command_line(args), limits=limits_from_args(args))
    size = sum(p.stat().st_size for p in Path(args.out).rglob("*") if p.is_file())
    print(f"wrote {path} ({size / 1e6:.2f} MB in {args.out})")
    return 0
