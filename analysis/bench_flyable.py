"""``indindo bench``'s flyable figures: the cost of a lane-step in the flyable campaign
beside the paper's (MODEL.md S22).

The flyable campaign (``campaign.flyable.flyable_set``: the realistic vehicle, winds within
its capability, the slowed Lissajous) and the paper's campaign (the paper model, its six
cases) are run in the same process with the same laws, realisations and seed, alternated
``rounds`` times, the kernels compiled before the clock starts. A lane-step's cost is the
stepping wall time (``CampaignResult.wall_time``) over the lanes times the steps; the
fastest round of each is kept (the least disturbed by other load), and their ratio is the
price of flying the realistic vehicle.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Sequence

from indindo.blocks.parameters import DEFAULT_SETTINGS, Settings

from .format import fixed

__all__ = ["FLYABLE_BENCH_REPS", "flyable_cost", "report"]

#: realisations per stochastic case in the bench's two campaigns
FLYABLE_BENCH_REPS = 5


def _campaigns(settings: Settings) -> dict:
    from .campaign import paper_cases
    from .campaign.flyable import flyable_set

    fly = flyable_set(settings)
    return {"paper": (paper_cases(), settings),
            "flyable": (list(fly.cases), fly.settings)}


def _shortened(settings: Settings, duration: float) -> Settings:
    return replace(settings, duration=duration,
                   steady_state_start=min(settings.steady_state_start, duration / 2))


def flyable_cost(controllers: Sequence[str] | None = None, reps: int = FLYABLE_BENCH_REPS,
                 rounds: int = 3, settings: Settings = DEFAULT_SETTINGS,
                 duration: float | None = None) -> dict:
    """Microseconds per lane-step of the flyable campaign and of the paper's, alternated.

    Parameters
    ----------
    controllers : the laws of both campaigns (default: every registered law).
    reps : realisations per stochastic case.
    rounds : alternations; the fastest of each campaign is kept.
    settings : the paper's settings (the flyable set is built from them).
    duration : horizon of both campaigns [s] (default: the settings', the paper's 10 s).

    Returns
    -------
    ``{"campaigns": {name: {"lanes", "n_steps", "wall_s", "us_per_lane_step", "diverged",
    "lost"}}, "flyable_over_paper": ratio, "reps", "rounds", "controllers"}``.
    """
    from indindo.diagrams import registry

    from .campaign import run_campaign

    if isinstance(rounds, bool) or int(rounds) != rounds or rounds < 1:
        raise ValueError(f"rounds must be an integer >= 1, got {rounds!r}")
    laws = tuple(registry.keys() if controllers is None else controllers)
    campaigns = _campaigns(settings)
    if duration is not None:
        campaigns = {name: (cases, _shortened(s, duration))
                     for name, (cases, s) in campaigns.items()}
    for cases, s in campaigns.values():  # compile before the clock starts
        run_campaign(cases, _shortened(s, 0.002),
                     controllers=laws, reference=laws[0], reps=1)
    best: dict[str, dict] = {}
    for _ in range(rounds):
        for name, (cases, s) in campaigns.items():
            result = run_campaign(cases, s, controllers=laws, reference=laws[0], reps=reps)
            lane_steps = result.n_lanes * s.n_steps
            row = {"lanes": result.n_lanes, "n_steps": s.n_steps, "wall_s": result.wall_time,
                   "us_per_lane_step": result.wall_time / lane_steps * 1e6,
                   "diverged": sum(bool(r["diverged"]) for r in result.rows),
                   "lost": sum(bool(r.get("lost", False)) for r in result.rows)}
            if name not in best or row["us_per_lane_step"] < best[name]["us_per_lane_step"]:
                best[name] = row
    return {"campaigns": best, "controllers": list(laws), "reps": reps, "rounds": rounds,
            "flyable_over_paper": (best["flyable"]["us_per_lane_step"]
                                   / best["paper"]["us_per_lane_step"])}


def report(info: dict, **kwargs) -> None:
    """Measure ``flyable_cost`` into ``info["flyable_cost"]`` and print bench section 8."""
    cost = flyable_cost(**kwargs)
    info["flyable_cost"] = cost
    n_laws = len(cost["controllers"])
    print(f"\n8. the flyable campaign (MODEL.md S22) beside the paper's: {n_laws} laws, "
          f"{cost['reps']} realisations per stochastic case, fastest of {cost['rounds']}, "
          f"alternated:")
    for name, row in cost["campaigns"].items():
        print(f"   {name:<8} {row['lanes']:4d} runs x {row['n_steps']} steps in "
              f"{fixed(row['wall_s'], 2):>6} s: {fixed(row['us_per_lane_step'], 3):>7} us per "
              f"lane-step ({row['diverged']} diverged, {row['lost']} lost)")
    print(f"   flyable / paper per lane-step: x{fixed(cost['flyable_over_paper'], 2)}")
