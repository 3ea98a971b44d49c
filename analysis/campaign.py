"""The Monte Carlo campaign (MODEL.md S11, S12, S14) and the ``indindo campaign`` command.

Each case runs ``n_realisations`` realisations (1 when deterministic), each with both
controllers on the same wind and noise (common random numbers, seeded per
(seed, case index, realisation)). ``metrics.csv`` has one row per (case, controller,
rep); ``summary.csv`` the mean over realisations per (case, controller).
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from indindo.blocks.parameters import CASES, DEFAULT_SETTINGS, PAPER_CASES, Case, Settings
from indindo.diagrams.loops import CONTROLLERS
from indindo.diagrams.simulate import Run, simulate_control

from indindo.diagrams.metrics import METRICS, rms_wrench_difference, run_metrics

METRIC_COLUMNS = ("case", "controller", "rep", "rms_p", "rms_R", "rms_p_ss", "rms_R_ss",
                  "energy", "rms_dw", "diverged")
VALUE_COLUMNS = ("rms_p", "rms_R", "rms_p_ss", "rms_R_ss", "energy", "rms_dw")
SUMMARY_COLUMNS = (("case", "controller") + VALUE_COLUMNS + ("n_reps", "n_diverged")
                   + tuple(f"{c}_std" for c in VALUE_COLUMNS))


@dataclass(frozen=True)
class CampaignCase:
    """A case with its index for the random streams (its row in Table IV or file position)."""

    case: Case
    index: int


@dataclass
class CampaignResult:
    """Rows of ``metrics.csv`` and ``summary.csv`` plus the recorded runs."""

    rows: list[dict]
    summary: list[dict]
    runs: dict[tuple[str, str], Run] = field(default_factory=dict)  # (case, controller)
    settings: Settings = DEFAULT_SETTINGS
    seed: int = 0
    engine: str = "fast"
    wall_time: float = 0.0
    n_lanes: int = 0
    #: seed actually used per case (a scenario file's own ``seed`` wins over ``seed``)
    case_seeds: dict[str, int] = field(default_factory=dict)

    def summary_for(self, case: str, controller: str) -> dict:
        for row in self.summary:
            if row["case"] == case and row["controller"] == controller:
                return row
        raise KeyError(f"no summary row for case {case!r}, controller {controller!r}")


def paper_cases(names: Sequence[str] | None = None) -> list[CampaignCase]:
    """The paper's cases (Table IV), optionally a subset by name, with their row indices."""
    if not names:
        return [CampaignCase(c, i) for i, c in enumerate(PAPER_CASES)]
    out = []
    index = {c.name: i for i, c in enumerate(PAPER_CASES)}
    for name in names:
        if name not in CASES:
            raise ValueError(f"--cases: unknown case {name!r}; known: {', '.join(CASES)}")
        out.append(CampaignCase(CASES[name], index[name]))
    return out


def realisations(case: Case, reps: int | None) -> int:
    """Realisations of a case: 1 when deterministic (S11), else ``reps`` or its own."""
    if reps is not None and (int(reps) != reps or reps < 1):
        raise ValueError(f"reps must be an integer >= 1, got {reps!r}")
    if case.is_deterministic:
        return 1
    return int(reps) if reps is not None else case.n_realisations


class Progress:
    """A progress bar with elapsed time and ETA on stderr."""

    def __init__(self, label: str, stream=None, width: int = 30):
        self.label, self.stream, self.width = label, stream or sys.stderr, width
        self.start = time.perf_counter()
        self._last_decile = -1

    def __call__(self, done: int, total: int) -> None:
        frac = done / total if total else 1.0
        elapsed = time.perf_counter() - self.start
        eta = elapsed / frac - elapsed if frac > 0 else float("nan")
        bar = "#" * int(frac * self.width)
        line = (f"{self.label} [{bar:<{self.width}}] {100 * frac:5.1f}%  "
                f"{elapsed:6.1f} s elapsed, ETA {eta:6.1f} s")
        if self.stream.isatty():
            self.stream.write("\r" + line + ("\n" if done >= total else ""))
        elif int(frac * 10) > self._last_decile:  # a log file gets one line per 10 %
            self._last_decile = int(frac * 10)
            self.stream.write(line + "\n")
        self.stream.flush()


def run_campaign(cases: Sequence[CampaignCase], settings: Settings = DEFAULT_SETTINGS, *,
                 reps: int | None = None, seed: int = 0, engine: str = "fast",
                 record: Sequence[str] | bool = False, record_every: int = 10,
                 progress: Callable[[int, int], None] | None = None) -> CampaignResult:
    """Run every realisation of every case with both controllers.

    Parameters
    ----------
    cases : cases with their stream indices (``paper_cases()`` or a scenario file's).
    settings : shared model settings (horizon, options, gains, ...).
    reps : realisations per stochastic case (default: each case's ``reps``).
    seed : campaign seed; a case's own ``seed`` overrides it.
    engine : "fast" (numba lanes) or "control" (python-control, slow reference).
    record : case names (or True for all) whose realisation 0 is kept as a trajectory.
    record_every : keep every m-th step of recorded trajectories (fast engine).
    progress : ``progress(done, total)`` callback.
    """
    if engine not in ("fast", "control"):
        raise ValueError(f"engine must be 'fast' or 'control', got {engine!r}")
    if int(seed) != seed or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    names = [cc.case.name for cc in cases]
    if len(set(names)) != len(names):
        raise ValueError(f"case names must be unique, got {names}")
    want = set(names) if record is True else set(record or ())
    t0 = time.perf_counter()
    plan = []  # (case, index, rep, seed, controller)
    case_seeds: dict[str, int] = {}
    for cc in cases:
        case_seed = cc.case.seed if cc.case.seed is not None else seed
        case_seeds[cc.case.name] = int(case_seed)
        for r in range(realisations(cc.case, reps)):
            for controller in CONTROLLERS:
                plan.append((cc, r, case_seed, controller))

    per_lane: list[tuple[dict, float | None]] = []
    pair_dw: dict[tuple[str, int], float] = {}
    runs: dict[tuple[str, str], Run] = {}
    if engine == "fast":
        from indindo.diagrams.fast import Lane, run_lanes  # numba compile only when used

        lanes = [Lane(ctrl, cc.case, cc.index, r, s, record=(r == 0 and cc.case.name in want))
                 for cc, r, s, ctrl in plan]
        res = run_lanes(lanes, settings, record_every=record_every, progress=progress)
        per_lane = list(zip(res.metrics, res.diverged_at))
        for (a, _b), value in res.pair_rms_dw.items():
            pair_dw[(lanes[a].case.name, lanes[a].rep)] = value
        for i, run in res.runs.items():
            runs[(lanes[i].case.name, lanes[i].controller)] = run
    else:
        wrenches: dict[tuple[str, int, str], np.ndarray] = {}
        for j, (cc, r, s, ctrl) in enumerate(plan):
            run = simulate_control(ctrl, cc.case, settings, seed=s, case_index=cc.index, rep=r)
            m = run_metrics(run["e_p"], run["e_R"], run["w"], sample_time=settings.sample_time,
                            steady_state_start=settings.steady_state_start)
            if run.diverged_at is not None:
                m = {k: math.nan for k in m}
            per_lane.append((m, run.diverged_at))
            wrenches[(cc.case.name, r, ctrl)] = None if run.diverged_at is not None else run["w"]
            if r == 0 and cc.case.name in want:
                runs[(cc.case.name, ctrl)] = run
            if progress is not None:
                progress(j + 1, len(plan))
        for (name, r, ctrl), w in wrenches.items():
            if ctrl == "indi":
                w_ndo = wrenches.get((name, r, "ndi_ndo"))
                pair_dw[(name, r)] = (math.nan if w is None or w_ndo is None
                                      else rms_wrench_difference(w, w_ndo))

    rows = []
    for (cc, r, _s, ctrl), (m, t_div) in zip(plan, per_lane):
        row = {"case": cc.case.name, "controller": ctrl, "rep": r}
        row.update({k: m[k] for k in METRICS})
        row["rms_dw"] = pair_dw.get((cc.case.name, r), math.nan)
        row["diverged"] = "" if t_div is None else f"{t_div:.6g}"
        rows.append(row)
    return CampaignResult(rows, summarise(rows), runs, settings, seed, engine,
                          time.perf_counter() - t0, len(plan), case_seeds)


def summarise(rows: Sequence[dict]) -> list[dict]:
    """Mean (and standard deviation) over realisations per (case, controller) (S14).

    Diverged runs have NaN metrics; the means are over the runs that completed, and
    ``n_diverged`` counts the others, so a divergence is never hidden.
    """
    groups: dict[tuple[str, str], list[dict]] = {}
    for row in rows:
        groups.setdefault((row["case"], row["controller"]), []).append(row)
    out = []
    for (case, ctrl), group in groups.items():
        s = {"case": case, "controller": ctrl}
        for col in VALUE_COLUMNS:
            vals = np.array([g[col] for g in group], dtype=float)
            ok = vals[np.isfinite(vals)]
            s[col] = float(ok.mean()) if ok.size else math.nan
            s[f"{col}_std"] = float(ok.std(ddof=1)) if ok.size > 1 else 0.0 if ok.size else math.nan
        s["n_reps"] = len(group)
        s["n_diverged"] = sum(1 for g in group if g["diverged"] != "")
        out.append(s)
    return out


def _fmt(value) -> str:
    if isinstance(value, float):
        return "nan" if math.isnan(value) else repr(value)
    return str(value)


def write_csv(path: Path, rows: Sequence[dict], columns: Sequence[str]) -> Path:
    """Write rows with the given columns (floats at full precision)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(columns)
        for row in rows:
            writer.writerow([_fmt(row[c]) for c in columns])
    return path


def write_tables(result: CampaignResult, out: Path) -> tuple[Path, Path]:
    """``metrics.csv`` and ``summary.csv`` (S14) in ``out``."""
    out = Path(out)
    return (write_csv(out / "metrics.csv", result.rows, METRIC_COLUMNS),
            write_csv(out / "summary.csv", result.summary, SUMMARY_COLUMNS))


def format_summary(summary: Sequence[dict]) -> str:
    """The summary as a fixed-width text table."""
    head = (f"{'case':<16} {'controller':<8} {'reps':>4} {'div':>3} {'rms_p [m]':>11} "
            f"{'rms_R':>11} {'rms_p_ss':>11} {'rms_R_ss':>11} {'energy':>11} {'rms_dw':>11}")
    lines = [head, "-" * len(head)]
    for s in summary:
        lines.append(f"{s['case']:<16} {s['controller']:<8} {s['n_reps']:>4} "
                     f"{s['n_diverged']:>3} {s['rms_p']:>11.4e} {s['rms_R']:>11.4e} "
                     f"{s['rms_p_ss']:>11.4e} {s['rms_R_ss']:>11.4e} {s['energy']:>11.5g} "
                     f"{s['rms_dw']:>11.4e}")
    return "\n".join(lines)


# -------------------------------------------------------------------- the CLI
def add_campaign_arguments(parser: argparse.ArgumentParser) -> None:
    """Options shared by ``campaign`` and ``report``."""
    parser.add_argument("--cases", help="comma-separated paper case names (default: all six)")
    parser.add_argument("--scenarios", type=Path, help="a TOML scenario file (MODEL.md S13)")
    parser.add_argument("--reps", type=int, help="realisations per stochastic case (default 20)")
    parser.add_argument("--duration", type=float, help="horizon T [s] (default 10)")
    parser.add_argument("--seed", type=int, default=0, help="campaign seed (default 0)")
    parser.add_argument("--engine", choices=("fast", "control"), default="fast")
    parser.add_argument("--no-sync", action="store_true",
                        help="INDI with w_f = w_k-1 (MODEL.md S8 option synchronize = false)")


def configure(parser: argparse.ArgumentParser) -> None:
    add_campaign_arguments(parser)
    parser.add_argument("--out", type=Path, default=Path("out/campaign"),
                        help="folder for metrics.csv and summary.csv (default out/campaign)")


def cases_and_settings(args: argparse.Namespace) -> tuple[list[CampaignCase], Settings]:
    """Resolve ``--cases`` / ``--scenarios`` / ``--duration`` / ``--no-sync``."""
    if args.scenarios and args.cases:
        raise ValueError("give either --cases or --scenarios, not both")
    if args.scenarios:
        from .scenarios import load_scenarios
        cases = [CampaignCase(c, i) for i, c in enumerate(load_scenarios(args.scenarios))]
    else:
        names = [n.strip() for n in args.cases.split(",") if n.strip()] if args.cases else None
        cases = paper_cases(names)
    settings = DEFAULT_SETTINGS
    if args.duration is not None:
        settings = replace(settings, duration=args.duration)
    if args.no_sync:
        settings = settings.with_options(synchronize=False)
    return cases, settings


def run(args: argparse.Namespace) -> int:
    cases, settings = cases_and_settings(args)
    result = run_campaign(cases, settings, reps=args.reps, seed=args.seed, engine=args.engine,
                          progress=Progress(f"campaign ({args.engine})"))
    metrics_path, summary_path = write_tables(result, args.out)
    print(format_summary(result.summary))
    print(f"\n{result.n_lanes} runs of {settings.n_steps} steps, engine {args.engine}, "
          f"seed {args.seed}: {result.wall_time:.1f} s")
    print(f"wrote {metrics_path} and {summary_path}")
    n_div = sum(s["n_diverged"] for s in result.summary)
    if n_div:
        print(f"warning: {n_div} run(s) diverged (metrics NaN, see the 'diverged' column)")
    return 0
