"""The README's study tables are what the code computes, to every digit they print.

Runs every entry of the shipped study.yaml (the paper's scenario for each controller, the
FD-rate run and the departures, 10 s each) and checks that the README holds the two tables
exactly as :func:`flexlink_study.metrics.markdown_table` prints them. A change to the model,
a law, the faults or a metric that moves any printed digit fails here until the README (and
its verdicts) are brought up to date.
"""

from pathlib import Path

import pytest

from flexlink_study.metrics import compute_metrics, markdown_table
from flexlink_study.study import DEFAULT_CONFIG, load_study, run_entry

README = Path(__file__).resolve().parents[1] / "README.md"


@pytest.fixture(scope="module")
def rows():
    entries, duration, xi_d = load_study(DEFAULT_CONFIG)
    out = {}
    for e in entries:
        run = run_entry(e, duration, xi_d, show_progress=False)
        out[e["label"]] = (compute_metrics(run), bool(e.get("departure")))
    return out


def test_readme_holds_the_paper_scenario_table(rows):
    table = markdown_table({k: m for k, (m, dep) in rows.items() if not dep})
    assert table in README.read_text(encoding="utf-8"), "README table out of date:\n" + table


def test_readme_holds_the_departures_table(rows):
    table = markdown_table({k: m for k, (m, dep) in rows.items() if dep})
    assert table in README.read_text(encoding="utf-8"), "README table out of date:\n" + table
