"""The section "On a vehicle that could fly": every law on the flyable case set (MODEL.md S22).

The writer runs its own campaign: every compared law on the realistic vehicle with the
flyable cases (``campaign.flyable.flyable_set``), the report's ``--reps`` or else
``FLYABLE_REPS`` realisations per stochastic case, the report's seed. It writes that
campaign's tables under ``data/flyable/`` (``metrics.csv``, ``summary.csv``,
``claims.csv``) and reads the paper's claims there beside the base campaign's verdicts.
Every sentence is computed from the two campaigns: how many runs diverged or were lost,
how often a rotor sat at a limit against ``AT_LIMIT_GOAL``, which claims keep their
verdict, and what the laws that read the velocity or rate read there (the estimate, on the
flyable vehicle's state estimation, MODEL.md S19.5).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Sequence

from indindo.diagrams import registry

from ..campaign.flyable import FLYABLE_SUFFIX, FlyableSet, flyable_set
from indindo.diagrams.metrics import OFF_TRACK_DISTANCE

from ..campaign.run import LOST_AFTER, CampaignResult, run_campaign, write_tables
from ..claims import DEFAULT_THRESHOLDS, ClaimResult, evaluate_claims
from ..format import measured
from ..outputs import write_csv
from .context import ReportContext, SectionOutput, count_word, section
from .flyable_causes import (CAUSE_REPS, CAUSES, cause_campaign, cause_lines, cause_rows,
                             equivalence_by_option, equivalence_lines)

__all__ = ["AT_LIMIT_GOAL", "FLYABLE_REPS", "FLYABLE_FOLDER", "FlyableOutcome", "run_flyable",
           "paper_named", "verdict_changes", "limit_rows", "missing_pairs", "flyable_lines",
           "write_flyable"]

#: realisations per stochastic flyable case (the realistic vehicle steps more slowly than
#: the paper's model; the section says how many it read)
FLYABLE_REPS = 10
#: a rotor may sit at a limit in at most this fraction of a run's steps
AT_LIMIT_GOAL = 0.05
#: the section's tables, under the report's ``data/``
FLYABLE_FOLDER = "flyable"
#: the true-state and the accelerometer entries of ``registry.READS``
_TRUE_STATE, _ACCELEROMETER = "true velocity or rate", "accelerometer"


@dataclass(frozen=True)
class FlyableOutcome:
    """The flyable set, its campaign and the paper's claims read on it."""

    flyable: FlyableSet
    result: CampaignResult
    claims: tuple[ClaimResult, ...]
    #: the missing pairs with each cause removed (``flyable_causes.cause_rows``)
    causes: tuple[dict, ...] = ()
    cause_reps: int = CAUSE_REPS
    #: the paper pair's nominal RMS_dw per vehicle option (``equivalence_by_option``)
    equivalence: tuple[dict, ...] = ()


def paper_named(rows: Sequence[dict]) -> list[dict]:
    """``rows`` with each flyable case named as the paper case it comes from (the claims
    name the paper's cases)."""
    return [dict(r, case=str(r["case"]).removesuffix(FLYABLE_SUFFIX)) for r in rows]


def run_flyable(ctx: ReportContext, reps: int | None = None) -> FlyableOutcome:
    """Every compared law (the paper's and ``ctx.laws``) on the flyable set of the report's
    settings, with the report's seed; the claims read on its rows. ``reps``: realisations
    per stochastic case (default the report's ``--reps`` when given, else
    ``FLYABLE_REPS``)."""
    if reps is None:
        reps = ctx.reps if ctx.reps is not None else FLYABLE_REPS
    fly = flyable_set(ctx.settings)
    laws = tuple(dict.fromkeys((*ctx.controllers, *ctx.laws)))
    result = run_campaign(list(fly.cases), fly.settings, controllers=laws,
                          reference=ctx.reference, reps=reps, seed=ctx.seed, engine=ctx.engine,
                          progress=ctx.bar("flyable"), **ctx.limits)
    claims = evaluate_claims(paper_named(result.rows), duration=fly.settings.duration)
    # why pairs miss a goal, and what keeps the paper's pair apart (flyable_causes)
    pairs = missing_pairs(limit_rows(result.summary))
    cause_reps = min(reps, CAUSE_REPS)
    variants = cause_campaign(fly, sorted({case for case, _ in pairs}), laws, ctx.reference,
                              reps=cause_reps, seed=ctx.seed, engine=ctx.engine,
                              progress=ctx.bar("flyable, causes"), limits=ctx.limits)
    equivalence = equivalence_by_option(fly, ctx.controllers, seed=ctx.seed, engine=ctx.engine,
                                        limits=ctx.limits) if len(ctx.controllers) > 1 else []
    return FlyableOutcome(fly, result, tuple(claims),
                          tuple(cause_rows(result.summary, variants, pairs)), cause_reps,
                          tuple(equivalence))


def missing_pairs(rows: Sequence[dict]) -> list[tuple[str, str]]:
    """``(case, law)`` of the ``limit_rows`` that miss a goal: a rotor at a limit too often,
    or a lost or diverged run."""
    return [(r["case"], r["controller"]) for r in rows
            if not r["meets_goal"] or r["n_lost"] or r["n_diverged"]]


def verdict_changes(paper: Sequence[ClaimResult],
                    flyable: Sequence[ClaimResult]) -> list[tuple[str, str, str]]:
    """``(key, paper verdict, flyable verdict)`` of every claim, in the claims' order."""
    on_fly = {c.key: c.verdict for c in flyable}
    return [(c.key, c.verdict, on_fly.get(c.key, "not evaluated")) for c in paper]


def limit_rows(summary: Sequence[dict], goal: float = AT_LIMIT_GOAL) -> list[dict]:
    """Per case and law: runs, diverged and lost runs and the mean fraction of steps a rotor
    sat at a limit (``frac_at_limit``), and whether that meets ``goal``."""
    out = []
    for r in summary:
        at_limit = float(r.get("frac_at_limit", math.nan))
        out.append({"case": r["case"], "controller": r["controller"],
                    "n_reps": int(r["n_reps"]), "n_diverged": int(r["n_diverged"]),
                    "n_lost": int(r.get("n_lost", 0)),
                    "frac_at_limit": at_limit,
                    "meets_goal": bool(math.isfinite(at_limit) and at_limit < goal)})
    return out


def _estimation_words(estimation) -> str:
    """The state estimation of the flyable vehicle in a few words (MODEL.md S19.5)."""
    sensor, position = estimation.sensor, estimation.position
    noise = (f"{measured(1e3 * sensor.position_noise_std, 3)} mm, "
             f"{measured(1e3 * sensor.attitude_noise_std, 3)} mrad")
    latency = (f"{count_word(sensor.latency_samples)} loop samples of latency"
               if sensor.latency_samples else "no latency")
    return (f"every law and the outer loop reading the state estimated from a "
            f"{measured(sensor.rate_hz, 3)} Hz pose sensor ({noise}, {latency}) and the IMU "
            f"(S19.5: a "
            f"Kalman filter on position and velocity driven by the accelerometer, "
            f"acc_variance {measured(position.acc_variance, 3)} (m/s^2)^2, and the gyro "
            f"corrected towards the pose sensor's attitude at "
            f"{measured(estimation.attitude.correction_gain, 3)} rad/s, its bias estimated "
            f"at {measured(estimation.attitude.bias_gain, 3)} 1/s^2), while the metrics read "
            f"the true state")


def _percent(x: float) -> str:
    return measured(100.0 * x, 3) + " %" if math.isfinite(x) else "n/a"


def flyable_lines(outcome: FlyableOutcome, paper_claims: Sequence[ClaimResult],
                  links: Mapping[str, str] | None = None,
                  goal: float = AT_LIMIT_GOAL) -> list[str]:
    """The section's Markdown lines (links: file name -> relative link)."""
    fly, res = outcome.flyable, outcome.result
    links = dict(links or {})
    rows = limit_rows(res.summary, goal)
    laws = list(dict.fromkeys(r["controller"] for r in rows))
    n_runs = sum(r["n_reps"] for r in rows)
    n_div = sum(r["n_diverged"] for r in rows)
    n_lost = sum(r["n_lost"] for r in rows)
    lost = [f"{r['case']} {registry.get(r['controller']).label} ({r['n_lost']})"
            for r in rows if r["n_lost"]]
    missed = [r for r in rows if not r["meets_goal"]]
    changes = verdict_changes(paper_claims, outcome.claims)
    kept = [k for k, a, b in changes if a == b]
    state_readers = [registry.get(k).label for k in laws
                     if _TRUE_STATE in registry.get(k).reads
                     and _ACCELEROMETER not in registry.get(k).reads]
    labels = ", ".join(registry.get(k).label for k in laws)
    estimation = fly.settings.vehicle.state_estimation
    L = ["## On a vehicle that could fly\n",
         f"The paper's cases ask more than a vehicle with rotor limits can give (see the "
         f"section above). Here every compared law ({labels}) "
         f"flies the flyable set of MODEL.md S22 on the realistic vehicle (S16)"
         + (f" with {_estimation_words(estimation)}" if estimation is not None else "")
         + ": each case "
         f"keeps its mismatch, its sensors and its draws; its wind is scaled so that hovering "
         f"in its mean with {measured(fly.design.gust_sigmas, 3)} standard deviations of its "
         f"gusts fits the rotor headroom, and one reference serves every case, the paper's "
         f"Lissajous "
         f"{measured(1.0 / fly.speed_factor, 4)} times slower (speed factor "
         f"{measured(fly.speed_factor, 4)}, set by `{fly.limiting_case or 'the cap'}`), "
         f"started on it (its position and velocity at t = 0). {res.n_lanes} runs, "
         f"{count_word(max(res.case_reps.values(), default=0))} realisations per stochastic "
         f"case, seed {res.seed}.\n",
         "| case | wind scale | mean wind [m/s] | peak demand / u_max |",
         "|---|---|---|---|"]
    for cc in fly.cases:
        paper = cc.case.name.removesuffix(FLYABLE_SUFFIX)
        mean = ", ".join(measured(v, 3) for v in cc.case.wind.mean)
        L.append(f"| {cc.case.name} | {measured(fly.wind_scales[paper], 4)} | ({mean}) | "
                 f"{measured(fly.peak_demand[cc.case.name], 3)} |")
    L += ["",
          f"Of the {n_runs} runs {count_word(n_div)} diverged and {count_word(n_lost)} "
          f"were lost (the position error above {measured(OFF_TRACK_DISTANCE, 3)} m for "
          f"{measured(LOST_AFTER, 3)} s in a row, MODEL.md S12)"
          + (f": {', '.join(lost)}" if lost else "") + ". A rotor sat at a limit in "
          + (f"fewer than {_percent(goal)} of the steps in every case and law."
             if not missed else
             f"at least {_percent(goal)} of the steps in {len(missed)} of {len(rows)} case "
             f"and law pairs: " + "; ".join(
                 f"{r['case']} {registry.get(r['controller']).label} {_percent(r['frac_at_limit'])}"
                 for r in missed) + "."),
          ""]
    causes = cause_lines(outcome.causes, goal, outcome.cause_reps)
    if causes:
        L += causes + [""]
    if outcome.equivalence:
        L += equivalence_lines(outcome.equivalence, laws,
                               DEFAULT_THRESHOLDS.equivalence_tolerance) + [""]
    L += [f"{len(kept)} of {len(changes)} claims keep their verdict on the flyable vehicle"
          + ("." if len(kept) == len(changes) else
             "; it changes for " + ", ".join(f"`{k}` ({a} -> {b})" for k, a, b in changes
                                            if a != b) + "."),
          ""]
    if state_readers and estimation is None:
        L.append(f"{', '.join(state_readers)} read the true velocity or rate and no "
                 "accelerometer, here as in the paper setting: they meet no accelerometer "
                 "bias, so a win of theirs in a case with bad sensors speaks of their "
                 "sensors, not of their estimators.\n")
    elif state_readers:
        L.append(f"{', '.join(state_readers)} read the velocity and the rate: here the "
                 "estimate and the gyro, so the accelerometer's bias and noise reach them "
                 "through the velocity estimate, as they reach the laws that read the IMU "
                 "directly; in the paper setting they read the true state.\n")
    L += ["| # | claim | paper setting | flyable |", "|---|---|---|---|"]
    L += [f"| {i} | `{k}` | {a} | {b} |" for i, (k, a, b) in enumerate(changes, 1)]
    files = ", ".join(f"[{name}]({link})" for name, link in links.items())
    if files:
        L.append(f"\nFiles: {files}.")
    return L


def write_flyable(ctx: ReportContext) -> SectionOutput:
    """Run the flyable campaign and write ``data/flyable/`` and the section."""
    outcome = run_flyable(ctx)
    folder = ctx.data / FLYABLE_FOLDER
    metrics, summary = write_tables(outcome.result, folder)
    claims_csv = write_csv(folder / "claims.csv",
                           [{"claim": k, "paper_verdict": a, "flyable_verdict": b}
                            for k, a, b in verdict_changes(ctx.claims, outcome.claims)],
                           ("claim", "paper_verdict", "flyable_verdict"))
    causes_csv = write_csv(folder / "causes.csv", [
        {"case": r["case"], "controller": r["controller"], "cause": cause,
         "frac_at_limit": fig["frac_at_limit"], "lost_share": fig["lost"]}
        for r in outcome.causes
        for cause, fig in (("none", r), *((c.key, r["without"][c.key]) for c in CAUSES
                                          if c.key in r["without"]))],
        ("case", "controller", "cause", "frac_at_limit", "lost_share"))
    equivalence_csv = write_csv(folder / "equivalence.csv", [
        {"option": r["option"], "rms_dw": r["rms_dw"], "diverged": int(r["diverged"])}
        for r in outcome.equivalence], ("option", "rms_dw", "diverged"))
    files = [metrics, summary, claims_csv, causes_csv, equivalence_csv]
    links = {p.name: ctx.rel(p) for p in files}
    return section(flyable_lines(outcome, ctx.claims, links), files)
