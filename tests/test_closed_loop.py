"""The closed loop offline (issue: the paper's simulation study): boundedness, adaptive
sets, the no-fault behaviour of BC and DIFTC, determinism, metrics."""

import math

import numpy as np
import pytest

from flexlink_control.gains import DiftcGains
from flexlink_study.closed_loop import Scenario, run
from flexlink_study.metrics import compute_metrics, settle_time, value_at

OFF = {"deadzone": {"enabled": False}, "faults": {"enabled": False}}


@pytest.fixture(scope="module")
def paper_runs():
    """3 s of the paper's scenario (dead-zone + faults (40)) for every controller."""
    return {c: run(Scenario(controller=c, duration=3.0)) for c in ("diftc", "pdc", "bc", "ftc")}


@pytest.mark.parametrize("controller", ["diftc", "pdc", "bc", "ftc"])
def test_every_controller_stays_bounded_on_the_paper_scenario(paper_runs, controller):
    r = paper_runs[controller]
    assert len(r) == 3001 and r.t[-1] == 3.0
    m = compute_metrics(r)
    assert m["bounded"]
    assert np.max(np.abs(r.c_l)) < 0.419 and np.max(np.abs(r.xi)) < 2 * math.pi
    # the faults of (40) were active on (0, 1) and (2, 3), healthy at t = 1 exactly
    assert r.fault_active[r.t == 0.5][0] and r.fault_active[r.t == 2.5][0]
    assert not r.fault_active[r.t == 1.0][0] and not r.fault_active[r.t == 1.5][0]


def test_diftc_adaptive_states_stay_in_their_sets(paper_runs):
    r = paper_runs["diftc"]
    box = DiftcGains().Omega
    sig = np.column_stack([r.state[f"sigma_hat_{i}"] for i in range(4)])
    assert np.all(sig >= np.array(box.lower)) and np.all(sig <= np.array(box.upper))
    assert np.all(r.state["omega_hat"] >= 0) and np.all(r.state["aleph_hat"] >= 0)
    # and they do adapt (the test would pass trivially on frozen states otherwise)
    assert np.ptp(r.state["omega_hat"]) > 1e-3 and np.ptp(sig[:, 0]) > 1e-4


def test_without_faults_and_dead_zone_bc_converges_to_the_reference():
    r = run(Scenario(controller="bc", injector=OFF, duration=10.0))
    xi_e = r.xi - r.xi_d
    assert abs(xi_e[-1]) < 1e-3
    assert np.max(np.abs(xi_e[r.t >= 8])) < 2e-3
    assert np.max(np.abs(r.c_l[r.t >= 8])) < 2e-3


def test_without_faults_diftc_drives_U_b_to_zero_and_xi_e_decays_as_U_b_zero_implies():
    """With U_b = η ξ̇ + δ ξ_e ≈ 0, ξ̇ = −(δ/η) ξ_e: ξ_e(t₂)/ξ_e(t₁) = exp(−(δ/η)(t₂−t₁))."""
    g = DiftcGains()
    r = run(Scenario(controller="diftc", injector=OFF, duration=10.0))
    xi_e = r.xi - r.xi_d
    U_b = r.state["U_b"]
    late = r.t >= 5.0
    # U_b is near zero: its mean is small against the δ ξ_e it would otherwise carry
    assert abs(np.mean(U_b[late])) < 0.05 * g.delta * np.mean(np.abs(xi_e[late]))
    ratio = value_at(r.t, xi_e, 10.0) / value_at(r.t, xi_e, 5.0)
    expected = math.exp(-(g.delta / g.eta) * 5.0)
    assert ratio == pytest.approx(expected, rel=0.03), (ratio, expected)


def test_same_scenario_and_seed_give_identical_results():
    inj = {"faults": {"kind": "random", "random": {"seed": 7, "horizon": 2.0}}}
    a = run(Scenario(controller="diftc", injector=inj, duration=2.0))
    b = run(Scenario(controller="diftc", injector=inj, duration=2.0))
    for name in ("xi", "c_l", "u", "varpi"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert a.fault_active.any()
    inj2 = {"faults": {"kind": "random", "random": {"seed": 8, "horizon": 2.0}}}
    c = run(Scenario(controller="diftc", injector=inj2, duration=2.0))
    assert not np.array_equal(a.varpi, c.varpi)


def test_stuck_actuator_is_what_diftc_cannot_handle():
    """Remark 7: a stuck actuator is outside DIFTC's fault model (16)."""
    inj = {"faults": {"kind": "stuck", "stuck": {"t_s": [0.5], "t_e": [3.0]}}}
    r = run(Scenario(controller="diftc", injector=inj, duration=3.0))
    during = (r.t >= 0.5) & (r.t < 3.0)
    assert np.ptp(r.varpi[during]) == 0.0  # ϖ frozen whatever u does
    assert np.ptp(r.u[during]) > 0.1


def test_the_controller_runs_at_the_fd_rate_in_the_continuous_setting():
    from flexlink_sim.plant import PlantConfig

    sc = Scenario(controller="diftc", duration=0.05,
                  plant=PlantConfig(integrator="fd", period=3.75e-5))
    r = run(sc)
    assert len(r) == round(0.05 / 3.75e-5) + 1
    assert r.t[1] == pytest.approx(3.75e-5)


def test_metric_helpers():
    t = np.linspace(0, 10, 1001)
    y = np.where(t < 3.0, 0.01, 0.0005)
    assert settle_time(t, y, 1e-3) == pytest.approx(3.0)
    assert settle_time(t, np.full_like(t, 0.01), 1e-3) is None
    assert settle_time(t, np.zeros_like(t), 1e-3) == 0.0
    assert value_at(t, t, 5.0) == pytest.approx(5.0)
    assert math.isnan(value_at(t[:100], t[:100], 5.0))
