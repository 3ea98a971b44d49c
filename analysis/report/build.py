"""The report: one run reproduces the paper's figures and checks its claims.

``build_report`` (``indindo report``, ``analysis.commands.report``) runs the campaign once
(six cases x realisations) with the paper's controllers (``--controllers``, default the
paper's pair) and every law compared (``--laws``, default every registered controller) on
the same wind and noise, the campaign once per ablation (one modelling choice changed at
a time, the paper's controllers only), the paper's pair at 50 realisations (the claims'
verdicts at 5, 10, 20 and 50 realisations, ``report.claims.run_more_realisations``), the
three sweep studies (``analysis.studies``, MODEL.md S17: the robustness-bandwidth
trade-off, what decides each verdict, the mass x inertia mismatch map; ``--studies``
picks their sizes, on one Dask client), the analyses
(``analysis.symbolic``, ``analysis.frequency``, ``analysis.linear``), and writes a
self-contained Markdown report::

    OUT/report.md            links everything below
    OUT/data/                metrics.csv, summary.csv (S14), summary.md, claims.csv,
                             claims_by_realisations.csv, ablations.csv,
                             ablation_<variant>/ (each variant's tables),
                             study_*.csv (the studies' tables)
    OUT/figures/             fig1 ... fig7 (the paper's numbers), the time histories,
                             laws_* (every law compared) and study_* (PNG, some SVG)
    OUT/diagrams/            connection tables of both loops
    OUT/analyses/            the analyses' sections
    OUT/run_info.md          wall times, git commit, output folder: the only file that
                             varies between two runs of the same code, settings and seed

Every number in the report is computed by this run. The paper's claims are checked on
the paper's pair only (``analysis.claims``); with common random numbers its numbers are
those of a campaign of the pair alone. ``--quick`` (0.5 s horizon, two realisations, the
studies' ``quick`` preset run in this process) exists for tests.

The studies' sweeps are bitwise the same whatever the number of workers or the order in
which tasks finish (``studies.sweep``), so the options that say where they run
(``--scheduler``, ``--workers``) and where their resumable Zarr stores go (``--sweep-dir``;
default: in memory only) change no byte of the report: they are shown in ``run_info.md``
only.

Two CPU kinds (vector widths, FMA) give numbers that differ at about 1e-11 relative;
report.md is the same on both: computed values print through ``format.measured`` and its
kin, which print a magnitude below ``format.ABSOLUTE_FLOOR`` (a relative difference below
``format.RELATIVE_FLOOR``) as ``< floor``, differences within those floors read "equal
within rounding" (``claim_parts.within_rounding``), and the file list gives no sizes. The
data files may differ in their last bits.

``build_report`` is the orchestrator: it runs the campaigns and the other modules'
analyses once, freezes their results in a ``ReportContext`` (``report.context``) and calls
the section writers of ``WRITERS`` in report order; each writer
(``write_<section>(ctx) -> SectionOutput``, in a module of ``analysis.report``) writes its
own tables and figures and returns its Markdown lines and files. A new section is one
such function and one ``ReportSection`` entry in ``WRITERS``.
"""

from __future__ import annotations

import contextlib
import time
from dataclasses import replace
from pathlib import Path
from typing import Sequence

from indindo.blocks.parameters import Settings
from indindo.diagrams import registry
from indindo.diagrams.controllers import PAPER_CONTROLLERS

from ..campaign.cases import DEFAULT_REFERENCE, CampaignCase
from ..campaign.run import run_campaign
from ..claims import evaluate_claims
from ..outputs import atomic_write, check_out_dir
from ..progress import Progress
from ..studies.designs import PRESETS as STUDY_PRESETS
from .ablations import VARIANTS, run_ablations, write_ablations, write_realistic_vehicle
from .analyses import SECTIONS, write_analyses, write_sections
from .claims import inertia_variations, run_more_realisations, write_claims
from .context import ReportContext, ReportSection, SectionOutput
from .files import write_files
from .findings import write_findings
from .flyable import write_flyable
from .laws import write_laws
from .margins import write_margins
from .paper import write_figures_section, write_summary
from .setup import write_setup
from .studies import (study_wall_times, write_study_mismatch, write_study_tradeoff,
                      write_study_verdicts)
from .vehicle import write_vehicle

__all__ = ["DEFAULT_HISTORY_CASE", "QUICK_DURATION", "QUICK_REPS", "RECORD_EVERY",
           "STUDY_CHOICES", "WRITERS", "build_report", "check_study_options", "quick_settings",
           "report_lines", "run_report_studies", "run_writers"]

RECORD_EVERY = 10    # recorded trajectories keep every 10th step (1 ms)
QUICK_DURATION = 0.5     # [s] horizon of --quick
QUICK_REPS = 2
#: ``--studies``: a preset of the studies (``studies.designs.PRESETS``), or none
STUDY_CHOICES = (*STUDY_PRESETS, "none")
DEFAULT_HISTORY_CASE = "combined_stress"

#: the sections of report.md, in report order: (key, writer). A writer reads the shared
#: ``ReportContext`` and returns its lines and files; the file list comes last
#: (``files.write_files``), after every writer has written its files.
WRITERS: tuple[ReportSection, ...] = (
    ReportSection("setup", write_setup),
    ReportSection("findings", write_findings),
    ReportSection("paper_figures", write_figures_section),
    ReportSection("summary", write_summary),
    ReportSection("claims", write_claims),
    ReportSection("vehicle", write_vehicle),
    ReportSection("ablations", write_ablations),
    ReportSection("realistic_vehicle", write_realistic_vehicle),
    ReportSection("flyable", write_flyable),
    ReportSection("laws", write_laws),
    ReportSection("study_tradeoff", write_study_tradeoff),
    ReportSection("study_verdicts", write_study_verdicts),
    ReportSection("study_mismatch", write_study_mismatch),
    ReportSection("analyses", write_analyses),
    ReportSection("margins", write_margins),
)


def run_writers(ctx: ReportContext, writers: Sequence[ReportSection] = WRITERS
                ) -> tuple[dict[str, SectionOutput], dict[str, float]]:
    """Call every writer in order; their outputs and wall times [s] by key.

    A writer that returns anything but a ``SectionOutput`` is a TypeError naming it.
    """
    keys = [w.key for w in writers]
    if len(set(keys)) != len(keys):
        raise ValueError(f"writers: keys must be distinct, got {keys}")
    outputs: dict[str, SectionOutput] = {}
    seconds: dict[str, float] = {}
    for w in writers:
        t0 = time.perf_counter()
        result = w.write(ctx)
        if not isinstance(result, SectionOutput):
            raise TypeError(f"writer {w.key!r} returned {type(result).__name__}, "
                            "not a SectionOutput")
        outputs[w.key] = result
        seconds[w.key] = time.perf_counter() - t0
    return outputs, seconds


def report_lines(outputs: dict[str, SectionOutput], files: SectionOutput) -> list[str]:
    """The lines of report.md: every section in ``WRITERS`` order, the file list last,
    and the findings right after the title (the first line of ``setup``)."""
    sections = dict(outputs)
    findings = sections.pop("findings", None)
    lines = [line for o in (*sections.values(), files) for line in o.lines]
    if findings is not None:
        at = 1 if "setup" in sections and sections["setup"].lines else 0
        lines[at:at] = findings.lines
    return lines


def _keys(name: str, keys: Sequence[str]) -> tuple[str, ...]:
    """Registered, distinct keys (else a one-line ValueError naming ``name``)."""
    keys = tuple(keys)
    try:
        chosen = registry.parse_controllers(",".join(keys))
    except ValueError as exc:
        raise ValueError(f"{name}: {exc}") from None
    if chosen != keys:  # a key with a comma or spaces in it
        raise ValueError(f"{name}: must be registered keys, got {keys!r}")
    return chosen


def check_study_options(studies: str | None, *, scheduler: str | None = None,
                        workers: int | None = None, sweep_dir: Path | None = None,
                        out: Path | None = None) -> tuple[str | None, int | None]:
    """The studies' preset (None: no studies) and the workers to run them on.

    ``workers`` None with no ``scheduler`` becomes 0 (in this process) for the quick
    preset: its sweeps take less time than a cluster takes to start.

    Raises
    ------
    ValueError
        One line naming the option: ``--studies`` not in ``STUDY_CHOICES``, ``--workers``
        not an integer >= 0 (or 0 with a scheduler), ``--scheduler`` not a non-empty
        string, ``--sweep-dir`` not a writable folder or inside the report folder (its
        stores would be listed in the report and vary between runs).
    """
    if studies is not None and studies not in STUDY_CHOICES:
        raise ValueError(f"--studies must be one of {', '.join(STUDY_CHOICES)}, "
                         f"got {studies!r}")
    preset = None if studies in (None, "none") else studies
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 0):
        raise ValueError(f"--workers must be an integer >= 0, got {workers!r}")
    if scheduler is not None and (not isinstance(scheduler, str) or not scheduler.strip()):
        raise ValueError(f"--scheduler must be a scheduler address (tcp://host:8786), "
                         f"got {scheduler!r}")
    if scheduler is not None and workers == 0:
        raise ValueError("--workers: 0 runs the studies in this process, without a "
                         "cluster; give no --scheduler with it, got 0")
    if sweep_dir is not None:
        sweep_dir = check_out_dir(sweep_dir, "--sweep-dir")
        if out is not None and Path(sweep_dir).resolve().is_relative_to(Path(out).resolve()):
            raise ValueError(f"--sweep-dir: {str(sweep_dir)!r} lies inside the report folder "
                             f"{str(out)!r}; give a folder outside it")
    if workers is None and scheduler is None and preset == "quick":
        workers = 0
    return preset, workers


def run_report_studies(preset: str, *, scheduler: str | None = None,
                       workers: int | None = None, sweep_dir: Path | None = None,
                       progress: bool = True) -> tuple[dict, dict[str, float]]:
    """Run the three studies once on one Dask client; their results and wall times [s].

    The client is connected to ``scheduler`` (``workers``: how many of its workers, default
    all), else a new ``LocalCluster`` of ``workers`` processes (default one per core);
    ``workers=0`` runs the sweeps in this process, without a client. ``sweep_dir`` holds
    the sweeps' resumable Zarr stores (None: in memory only).
    """
    from ..studies.run import run_studies
    from ..studies.sweep import sweep_client

    t0 = time.perf_counter()
    seconds: dict[str, float] = {}
    with contextlib.ExitStack() as stack:
        client, use = None, 0
        if workers != 0:
            client = stack.enter_context(sweep_client(
                scheduler=scheduler, workers=None if scheduler is not None else workers))
            use = workers if scheduler is not None else None
            seconds["studies: Dask client start"] = time.perf_counter() - t0
        results = run_studies(sweep_dir, client=client, preset=preset,
                                progress=progress, workers=use)
    seconds.update({f"study `{k.removeprefix('study_')}`": t
                    for k, t in study_wall_times(results).items() if k != "studies"})
    seconds["studies, all of them"] = time.perf_counter() - t0
    return results, seconds


def build_report(cases: Sequence[CampaignCase], settings: Settings, out: Path, *,
                 controllers: Sequence[str] = PAPER_CONTROLLERS,
                 laws: Sequence[str] | None = None, reference: str = DEFAULT_REFERENCE,
                 reps: int | None = None, seed: int = 0, engine: str = "fast",
                 history_case: str | None = None, ablations: bool = True,
                 sections: Sequence[tuple[str, str, str]] = SECTIONS,
                 command: str = "indindo report", progress: bool = True,
                 limits: dict | None = None, studies: str | None = "report",
                 scheduler: str | None = None, workers: int | None = None,
                 sweep_dir: Path | None = None, execution: str = "") -> Path:
    """Run the campaign, the ablations, the studies and the analyses; write ``out/report.md``.

    Everything that varies between two runs of the same code, settings and seed (wall
    times, the git commit, the output folder) goes to ``out/run_info.md`` only; every
    other file depends on nothing else, so a rerun rewrites it byte for byte.

    Parameters
    ----------
    cases : the cases with their stream indices (``paper_cases()``).
    settings : base model settings (model defaults or the user's overrides).
    out : output folder.
    controllers : the controllers of the paper's figures, tables and ablations (default
        the paper's pair); the claims read the paper's pair whatever is chosen.
    laws : the controllers of the comparison of every law (default every registered
        one; empty: no comparison). The base campaign runs ``controllers``, ``laws`` and
        ``reference`` together on the same wind and noise, once.
    reference : the controller every law's wrench is compared with (``rms_dw_vs_*``).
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
    studies : the preset of the three studies (``studies.designs``: ``"report"``,
        ``"cluster"``, ``"quick"``); None or ``"none"``: no studies.
    scheduler : address of a running Dask scheduler for the studies (default: a
        ``LocalCluster`` on this machine, started only when studies run).
    workers : the LocalCluster's worker processes (default one per core; for the quick
        preset 0, in this process), or with ``scheduler`` how many of its workers to use.
    sweep_dir : folder of the studies' resumable Zarr stores, outside ``out`` (default
        None: in memory only, nothing written).
    execution : the execution options as the command line gives them, for ``run_info.md``.

    Returns
    -------
    Path of ``report.md``.
    """
    t_start = time.perf_counter()
    # files older than this are an earlier run's (one second of slack for coarse mtimes)
    t_files = time.time() - 1.0
    out = Path(out)
    study_preset, workers = check_study_options(studies, scheduler=scheduler, workers=workers,
                                                sweep_dir=sweep_dir, out=out)
    controllers = _keys("controllers", controllers)
    laws = registry.keys() if laws is None else (_keys("laws", laws) if len(laws) else ())
    registry.get(reference)
    # one campaign for all: the pair's numbers equal those of a run of the pair alone
    # (common random numbers), and the ablations run the paper's controllers only
    run_controllers = tuple(dict.fromkeys((*controllers, *laws, reference)))
    ablation_reference = reference if reference in controllers else controllers[0]
    names = [cc.case.name for cc in cases]
    if history_case is None:
        history_case = DEFAULT_HISTORY_CASE if DEFAULT_HISTORY_CASE in names else names[-1]
    if history_case not in names:
        raise ValueError(f"--case: {history_case!r} is not among the cases run: {names}")
    if not settings.steady_state_start < settings.duration:
        raise ValueError(f"the horizon (duration = {settings.duration!r} s) must exceed "
                         f"steady_state_start = {settings.steady_state_start!r} s")
    out.mkdir(parents=True, exist_ok=True)

    def bar(label: str) -> Progress | None:
        return Progress(label) if progress else None

    limits = dict(limits or {})
    base = run_campaign(cases, settings, controllers=run_controllers, reference=reference,
                        reps=reps, seed=seed, engine=engine, record=True,
                        record_every=RECORD_EVERY, progress=bar("report: campaign"), **limits)
    variants, skipped = ({}, {}) if not ablations else run_ablations(
        cases, settings, controllers=controllers, laws=laws, reference=ablation_reference,
        reps=reps, seed=seed, engine=engine, progress=bar, limits=limits)
    # the paper's pair at more realisations, for the claims' verdicts by their number
    more = run_more_realisations(cases, base, progress=bar("report: more realisations"),
                                 limits=limits)
    study_results, study_seconds = ({}, {}) if study_preset is None else run_report_studies(
        study_preset, scheduler=scheduler, workers=workers, sweep_dir=sweep_dir,
        progress=progress)
    analyses = write_sections(out, settings, sections)
    inertia = inertia_variations(cases)
    ctx = ReportContext(
        out=out, cases=tuple(cases), settings=settings, controllers=controllers, laws=laws,
        reference=reference, reps=reps, seed=seed, engine=engine, history_case=history_case,
        command=command, base=base, variants=variants, skipped=skipped,
        labels={v.key: v.label for v in VARIANTS},
        claims=tuple(evaluate_claims(base.rows, duration=settings.duration,
                                     inertia_variations=inertia)),
        variant_claims={k: tuple(evaluate_claims(r.rows, duration=r.settings.duration,
                                                 inertia_variations=inertia))
                        for k, r in variants.items()},
        analyses=tuple(analyses), progress=progress, limits=limits, studies=study_results,
        studies_preset=study_preset, execution=execution, more_realisations=more)
    outputs, seconds = run_writers(ctx, WRITERS)

    # the run information is written before the file list, so that the list names it
    wall = {"base campaign": base.wall_time}
    wall.update({f"ablation `{k}`": r.wall_time for k, r in variants.items()})
    if more is not None:
        wall["claims: the pair at more realisations"] = more.campaign.wall_time
    wall.update(study_seconds)
    wall.update({f"section `{s['module']}`": s["seconds"] for s in analyses})
    wall.update({f"report section `{k}`": t for k, t in seconds.items()})
    wall["total, this report"] = time.perf_counter() - t_start
    files = write_files(ctx, t_files, wall)
    return atomic_write(out / "report.md", "\n".join(report_lines(outputs, files)) + "\n")


def quick_settings(settings: Settings) -> Settings:
    """The ``--quick`` horizon; t_ss scales with it so the steady-state window exists."""
    scale = QUICK_DURATION / settings.duration
    return replace(settings, duration=QUICK_DURATION,
                   steady_state_start=settings.steady_state_start * scale)
