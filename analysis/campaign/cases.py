"""What a campaign runs: its cases with their stream indices, realisations, horizon and
controllers, each checked before any work (MODEL.md S11)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

from indindo.blocks.parameters import CASES, PAPER_CASES, Case, Settings
from indindo.diagrams import registry
from indindo.diagrams.metrics import steady_state_index

__all__ = ["DEFAULT_REFERENCE", "PAPER_PAIR", "CampaignCase", "check_controllers",
           "check_horizon", "paper_cases", "realisations", "steady_state_note"]

#: the pair whose wrench difference is the S12 ``rms_dw``
PAPER_PAIR = ("indi", "ndi_ndo")
DEFAULT_REFERENCE = "indi"


@dataclass(frozen=True)
class CampaignCase:
    """A case with its index for the random streams (its row in Table IV or file position)."""

    case: Case
    index: int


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


def check_horizon(settings: Settings, option: str = "duration") -> int:
    """The horizon in steps; a horizon shorter than one sample is an error.

    Raises
    ------
    ValueError
        ``duration: 1e-09 s is shorter than one sample (sample_time = 0.0001 s)``, the
        ``option`` named (``--duration`` on the command line).
    """
    n_steps = settings.n_steps
    if n_steps < 1:
        raise ValueError(f"{option}: {settings.duration!r} s is shorter than one sample "
                         f"(sample_time = {settings.sample_time!r} s)")
    return n_steps


def steady_state_note(settings: Settings) -> str | None:
    """Why the steady-state metrics are empty, or None when their window has samples."""
    n_steps = check_horizon(settings)
    if n_steps > steady_state_index(settings.steady_state_start, settings.sample_time):
        return None
    return (f"rms_p_ss and rms_R_ss are NaN (force_ss and torque_ss too): the horizon "
            f"T = {settings.duration!r} s ends "
            f"before the steady-state window starts (t_ss = {settings.steady_state_start!r} s)")


def check_controllers(controllers: str | Sequence[str],
                      reference: str = DEFAULT_REFERENCE) -> tuple[str, ...]:
    """The chosen controllers as a tuple of registered keys, the reference among them.

    ``controllers`` is a sequence of keys or ``"a,b,..."`` (``registry.parse_controllers``).

    Raises
    ------
    ValueError
        An unknown or repeated key (naming it and the known ones), or a reference that
        is not among the controllers.
    """
    if isinstance(controllers, str):
        chosen = registry.parse_controllers(controllers)
    else:
        chosen = registry.parse_controllers(",".join(map(str, controllers)))
    registry.get(reference)
    if reference not in chosen:
        raise ValueError(f"reference: {reference!r} is not among the controllers "
                         f"{','.join(chosen)}")
    return chosen
