"""The README's opening quotes the committed report's first three findings, as they are."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: how many findings the README quotes
QUOTED = 3


def report_findings(report: str, n: int = QUOTED) -> list[str]:
    """The first ``n`` items of the report's ``## Findings``, links rebased on the README."""
    section = report.split("## Findings", 1)[1].split("\n## ", 1)[0]
    items = [line for line in section.splitlines() if re.match(r"\d+\. ", line)]
    return [line.replace("](#", "](reports/report.md#") for line in items[:n]]


def test_the_readme_quotes_the_reports_first_findings():
    report = (ROOT / "reports" / "report.md").read_text()
    readme = (ROOT / "README.md").read_text()
    missing = [line[:60] for line in report_findings(report) if line not in readme]
    assert not missing, f"README lacks the report's findings starting {missing}"


def test_the_report_has_findings_to_quote():
    assert len(report_findings((ROOT / "reports" / "report.md").read_text())) == QUOTED
