"""What every section writer of ``indindo report`` shares: the context and the output types.

``report.build.build_report`` runs the campaigns (and the other modules' analyses) once,
freezes what they produced in a :class:`ReportContext` and calls the section writers of
``report.build.WRITERS`` in report order. A writer is one function::

    def write_<section>(ctx: ReportContext) -> SectionOutput

that reads the context, writes its own files under ``ctx.out`` (tables, figures) and returns
its Markdown lines and the paths of those files. Each section keeps its numbers in pure
functions (rows and dicts computed from the summaries, testable without files) apart from
the writer that turns them into prose, tables and figures.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from indindo.blocks.parameters import Settings
from indindo.diagrams.controllers import PAPER_CONTROLLERS

from ..campaign.cases import CampaignCase
from ..campaign.run import CampaignResult
from ..claims import ClaimResult
from ..outputs import atomic_savefig
from ..progress import Progress

__all__ = ["DPI", "METRIC_NAMES", "MODEL_REFERENCE", "RUN_INFO", "RealisationRows",
           "ReportContext", "ReportSection", "SectionOutput", "SectionWriter", "count_word",
           "img", "save_figure", "section"]

DPI = 120            # keeps the committed report small (figures ~50-300 kB each)
RUN_INFO = "run_info.md"  # the one file with what varies between runs (wall times, commit)
MODEL_REFERENCE = "docs/MODEL.md"
METRIC_NAMES = {"rms_p": "RMS_p [m]", "rms_R": "RMS_R", "rms_p_ss": "RMS_p_ss [m]",
                "rms_R_ss": "RMS_R_ss", "energy": "E_w [N^2 s]", "rms_dw": "RMS_dw"}
_COUNT_WORDS = ("no", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine")


@dataclass(frozen=True)
class RealisationRows:
    """The paper pair's rows at more realisations than the base campaign ran.

    Attributes
    ----------
    campaign : the pair's campaign at the largest of ``report.claims.REALISATION_COUNTS``
        realisations per stochastic case (the base's cases, settings, seed and engine).
    base_reps : the base's realisations per stochastic case (the smallest over them).
    checked : the values of ``report.claims.CLAIM_COLUMNS`` of the base's rows of the pair
        compared with this campaign's.
    differing : how many of them differ from the base's, bit for bit (0: with common
        random numbers realisation r is the same whatever the number run).
    """

    campaign: CampaignResult
    base_reps: int
    checked: int
    differing: int

    def rows(self, base_rows: Sequence[dict]) -> list[dict]:
        """The base's rows of the pair, then this campaign's realisations beyond the base's
        (case by case: a case of the base with more realisations keeps its own)."""
        pair = [r for r in base_rows if r["controller"] in PAPER_CONTROLLERS]
        reps: dict[str, int] = {}
        for r in pair:
            reps[r["case"]] = max(reps.get(r["case"], 0), int(float(r["rep"])) + 1)
        return pair + [r for r in self.campaign.rows
                       if int(float(r["rep"])) >= reps.get(r["case"], 0)]


@dataclass(frozen=True)
class ReportContext:
    """Everything the section writers read: the options, the campaigns and their verdicts.

    Attributes
    ----------
    out : the output folder (every path a writer prints is relative to it).
    cases : the cases with their stream indices, in run order.
    settings : the base settings.
    controllers : the controllers of the paper's figures, tables and ablations.
    laws : the controllers of the comparison of every law (empty: no comparison).
    reference : the controller every law's wrench is compared with (``rms_dw_vs_*``).
    reps : realisations per stochastic case (None: each case's own).
    seed : the campaign seed.
    engine : "fast" or "control".
    history_case : the case of the time histories.
    command : the command of the run (without ``--out``).
    base : the base campaign (``controllers``, ``laws`` and ``reference`` together).
    variants : the ablation campaigns by variant key, in ``VARIANTS`` order.
    skipped : variants not run, with the reason.
    labels : the label of every variant key.
    claims : the claims' verdicts on the base campaign.
    variant_claims : the claims' verdicts per ablation.
    analyses : one dict per other module's analysis (``report.analyses.write_sections``).
    progress : whether writers that run more campaigns show progress bars.
    limits : ``max_memory`` / ``max_lane_steps`` for any further campaign.
    studies : the three studies' results (``studies.run.run_studies``: ``tradeoff``,
        ``verdicts``, ``mismatch``, ``wall_time``); empty when they were not run.
    studies_preset : the studies' preset (``report``, ``cluster``, ``quick``), None: none.
    execution : the options that say where and how the run ran but change no number
        (``--scheduler``, ``--workers``, ``--sweep-dir``), for ``run_info.md`` only.
    more_realisations : the paper pair at more realisations than the base ran, for the
        claims' verdicts by number of realisations (None: not run; the base's only).
    """

    out: Path
    cases: tuple[CampaignCase, ...]
    settings: Settings
    controllers: tuple[str, ...]
    laws: tuple[str, ...]
    reference: str
    reps: int | None
    seed: int
    engine: str
    history_case: str
    command: str
    base: CampaignResult
    variants: Mapping[str, CampaignResult]
    skipped: Mapping[str, str]
    labels: Mapping[str, str]
    claims: tuple[ClaimResult, ...]
    variant_claims: Mapping[str, tuple[ClaimResult, ...]]
    analyses: tuple[dict, ...] = ()
    progress: bool = True
    limits: Mapping[str, object] = field(default_factory=dict)
    studies: Mapping[str, Any] = field(default_factory=dict)
    studies_preset: str | None = None
    execution: str = ""
    more_realisations: RealisationRows | None = None

    @property
    def case_names(self) -> list[str]:
        """The names of the cases run, in run order."""
        return [cc.case.name for cc in self.cases]

    @property
    def data(self) -> Path:
        """The folder of the tables (``out/data``)."""
        return self.out / "data"

    @property
    def figures(self) -> Path:
        """The folder of the figures (``out/figures``)."""
        return self.out / "figures"

    @property
    def claim_number(self) -> dict[str, int]:
        """The number of each claim in the claims table (1-based), by key."""
        return {r.key: i for i, r in enumerate(self.claims, 1)}

    def rel(self, path: Path) -> str:
        """``path`` relative to the output folder, as the report links it."""
        return Path(path).relative_to(self.out).as_posix()

    def bar(self, label: str) -> Progress | None:
        """A progress bar for a further campaign (None when progress is off)."""
        return Progress(label) if self.progress else None


@dataclass(frozen=True)
class SectionOutput:
    """What a section writer returns: its Markdown lines and the files it wrote.

    ``lines`` are joined with newlines into ``report.md`` in ``WRITERS`` order (a line may
    hold several lines of text); ``files`` are the paths under ``ReportContext.out`` the
    writer wrote (tables, figures), for the checks of the orchestrator and the tests.
    """

    lines: tuple[str, ...]
    files: tuple[Path, ...] = ()


SectionWriter = Callable[[ReportContext], SectionOutput]


@dataclass(frozen=True)
class ReportSection:
    """A section of ``report.md``: a key (wall times in ``run_info.md``) and its writer."""

    key: str
    write: SectionWriter


def section(lines: Sequence[str], files: Sequence[Path | Sequence[Path]] = ()) -> SectionOutput:
    """A ``SectionOutput`` from lines and files (a figure's list of paths is flattened)."""
    flat: list[Path] = []
    for f in files:
        flat += [Path(f)] if isinstance(f, (str, Path)) else [Path(p) for p in f]
    return SectionOutput(tuple(lines), tuple(flat))


# ------------------------------------------------------------------ text
def count_word(n: int) -> str:
    """``2`` -> ``two`` (digits from ten on)."""
    return _COUNT_WORDS[n] if 0 <= n < len(_COUNT_WORDS) else str(n)


def img(out: Path, paths: Sequence[Path], alt: str) -> str:
    """A figure embedded by its first file (PNG), its other formats linked after it."""
    rel = [p.relative_to(out).as_posix() for p in paths]
    extra = " ".join(f"[{Path(r).suffix[1:].upper()}]({r})" for r in rel[1:])
    return f"![{alt}]({rel[0]})" + (f"\n\n{extra}" if extra else "")


def save_figure(fig, path: Path, *, svg: bool = False) -> list[Path]:
    """PNG (and optionally SVG) of a figure, reproducible bytes; the figure is released."""
    paths = [atomic_savefig(fig, path.with_suffix(".png"), dpi=DPI)]
    if svg:
        paths.append(atomic_savefig(fig, path.with_suffix(".svg")))
    fig.clear()
    return paths
