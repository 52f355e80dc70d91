"""tune: CMA-ES with the same budget per controller, held-out comparison, claims (item 4)."""

import json
import math

import pytest

from flexlink_campaign import tune
from flexlink_campaign.spec import parse_spec


def test_objective_is_what_the_docs_say():
    row = {"cl_settle_time_s": 2.0, "mean_abs_xi_e_8_10s_rad": 0.1, "total_variation_u_Nm": 12.8,
           "max_abs_cl_after_2s_m": 0.005, "bounded": True}
    assert tune.objective(row, math.pi / 4, 1.28) == pytest.approx(
        0.2 + 0.5 + 0.1 / (math.pi / 4) + 0.01 * 12.8 / (10 * 1.28))
    never = dict(row, cl_settle_time_s=math.inf)
    assert tune.objective(never, math.pi / 4, 1.28) == pytest.approx(
        1.0 + 0.5 + 0.1 / (math.pi / 4) + 0.01)
    worst_bounded = dict(never, max_abs_cl_after_2s_m=0.419, mean_abs_xi_e_8_10s_rad=100.0)
    assert tune.objective(dict(row, bounded=False), math.pi / 4, 1.28) > \
        tune.objective(dict(worst_bounded, mean_abs_xi_e_8_10s_rad=1.0), math.pi / 4, 1.28)


def test_gains_of_the_origin_are_the_papers():
    for c in tune.TUNED:
        assert tune.gains_of(c, [0.0] * len(tune.TUNED[c])) == tune.paper_gains(c)


def test_tune_small_budget_end_to_end(tmp_path):
    spec = parse_spec({**tune.DEFAULT_CAMPAIGN, "duration": 10.0})
    doc = tune.tune(spec, ["diftc", "ftc"], generations=2, popsize=4, n_train=1, n_test=2,
                    torque_limit=1.28, seed=3, out=tmp_path)
    # the same budget for each controller: the paper's point, then generations x popsize
    for c in ("diftc", "ftc"):
        assert len(doc["evaluated"][c]) == 1 + 2 * 4
        best = min(p["J"] for p in doc["evaluated"][c])
        assert doc["tuned"][c]["best_J_train"] == best <= doc["tuned"][c]["paper_J_train"]
        assert doc["held_out"][c]["tuned"]["runs"] == 2
    # 2 controllers x (1 + 8 candidates) x 1 history + held-out 2 x 2 x 2
    assert doc["runs_simulated"] == 2 * 9 + 2 * 2 * 2
    saved = json.loads((tmp_path / "tune.json").read_text())
    assert saved["torque_limit"] == 1.28
    # the claims about DIFTC and FTC (5 needs PDC and BC as well)
    assert [v["claim"] for v in saved["claims"]["tuned"]] == [1, 2, 3, 4, 6]
    assert all(isinstance(v["holds"], bool) for v in saved["claims"]["paper"])
    assert (tmp_path / "figures" / "tradeoff.png").stat().st_size > 10_000
    assert (tmp_path / "figures" / "tuned_vs_paper.png").stat().st_size > 10_000
    assert "claims" in (tmp_path / "tune.md").read_text()


def test_bad_arguments_are_refused(capsys):
    assert tune.main(["--controllers", "lqr"]) == 2
    assert "unknown controller" in capsys.readouterr().err
    assert tune.main(["--popsize", "0"]) == 2
    assert tune.main(["--torque-limit", "-1"]) == 2
