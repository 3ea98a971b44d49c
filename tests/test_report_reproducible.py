"""The report's text is the same whatever CPU kind regenerates it: a quick report built
twice, the second time with every float of the campaigns' rows and summaries perturbed as
another CPU kind's vector widths and FMA perturb them, has the same ``report.md``."""

import math
from dataclasses import replace

import numpy as np
import pytest

from indindo.analysis.campaign.cases import paper_cases
from indindo.analysis.campaign.run import CampaignResult
from indindo.analysis.report import ablations, build, claims, flyable
from indindo.blocks.parameters import DEFAULT_SETTINGS

#: the relative difference of a number between two CPU kinds (AVX2 vs AVX-512), above
#: what is measured (about 1e-11)
RELATIVE = 1e-11
#: the absolute difference of a value at rounding level (a difference of two equal
#: computations, about 5e-15 here)
ABSOLUTE = 1e-16
#: values below this magnitude are at rounding level and get ``ABSOLUTE`` too
ROUNDING_LEVEL = 1e-12
#: columns that are counts or fractions of counted steps, exact on every CPU kind
COUNTED = ("n_", "frac_")


def perturbed_rows(rows: list[dict], rng: np.random.Generator) -> list[dict]:
    """Every finite float of ``rows`` times 1 +- ``RELATIVE`` (sign seeded), plus +-
    ``ABSOLUTE`` on those at rounding level (keeping their sign); other cells unchanged."""
    out = []
    for row in rows:
        new = {}
        for k, v in row.items():
            if (isinstance(v, (float, np.floating)) and math.isfinite(v)
                    and not k.startswith(COUNTED)):
                v = float(v) * (1.0 + RELATIVE * rng.choice((-1.0, 1.0)))
                if ABSOLUTE < abs(v) < ROUNDING_LEVEL:  # an exact zero stays zero
                    v = v + math.copysign(ABSOLUTE, v) * rng.choice((-1.0, 1.0))
            new[k] = v
        out.append(new)
    return out


def perturbed(result: CampaignResult, rng: np.random.Generator) -> CampaignResult:
    """``result`` with its rows and summary perturbed (``perturbed_rows``)."""
    return replace(result, rows=perturbed_rows(result.rows, rng),
                   summary=perturbed_rows(result.summary, rng))


def _build(out, settings, cases):
    return build.build_report(cases, settings, out, reps=2, ablations=True, sections=(),
                              studies=None, progress=False, history_case="extreme_wind")


@pytest.fixture(scope="module")
def settings():
    return replace(DEFAULT_SETTINGS, duration=0.2, steady_state_start=0.1)


def test_report_text_is_the_same_under_another_cpu_kinds_rounding(tmp_path, monkeypatch,
                                                                   settings):
    cases = tuple(paper_cases())
    plain = _build(tmp_path / "plain", settings, cases).read_text()
    rng = np.random.default_rng(20261223)
    for module in (build, ablations, flyable):
        real = module.run_campaign
        monkeypatch.setattr(module, "run_campaign",
                            lambda *a, _real=real, **k: perturbed(_real(*a, **k), rng))
    # on one CPU kind the further realisations repeat the base's bit for bit (a test of
    # report.claims); here only the base is perturbed, so that check is left out
    real_compare = claims.compare_rows
    monkeypatch.setattr(claims, "compare_rows",
                        lambda a, b: (real_compare(a, b)[0], 0))
    other = _build(tmp_path / "other", settings, cases).read_text()
    changed = [(n, a, b) for n, (a, b) in enumerate(zip(plain.splitlines(),
                                                         other.splitlines()), 1) if a != b]
    assert not changed and len(plain) == len(other), "report.md differs: " + "; ".join(
        f"line {n}: {_words(a, b)}" for n, a, b in changed)


def _words(a: str, b: str) -> str:
    """The words of two lines that differ, ``old -> new``."""
    wa, wb = a.split(" "), b.split(" ")
    pairs = [(x, y) for x, y in zip(wa, wb) if x != y]
    return ", ".join(f"{x} -> {y}" for x, y in pairs[:8])
