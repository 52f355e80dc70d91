"""The batched closed loop: every member equals its own closed_loop.run (issue 11 item 1)."""

import numpy as np
import pytest

from flexlink_campaign.batch import LAWS, run_batch
from flexlink_faults.batch import BatchInjector
from flexlink_faults.deadzone import DeadZone, dead_zone
from flexlink_faults.injector import make_schedule
from flexlink_faults.schedules import hold_interval_states
from flexlink_sim.batch import BatchPlant
from flexlink_sim.params import LinkParams
from flexlink_sim.plant import PlantConfig
from flexlink_sim.sensors import RigSensorConfig
from flexlink_study.closed_loop import Scenario, run

TOL = 1e-12


def random_scenarios(n, duration, seed=0, controllers=None):
    """n scenarios, each with its own plant, sensors, dead-zone, faults and gains."""
    rng = np.random.default_rng(seed)
    controllers = controllers or sorted(LAWS)
    kinds = ["paper40", "random", "intervals", "none"]
    out = []
    for i in range(n):
        link = LinkParams(**{k: v * (1 + 0.2 * (rng.random() - 0.5))
                             for k, v in LinkParams().as_dict().items()})
        plant = PlantConfig(link=link, sensors="rig" if i % 2 else "ideal",
                            rig=RigSensorConfig(seed=i, noise_std_v=0.01 * rng.random()),
                            initial_state="paper" if i % 3 else "rest", xi0=0.05 * i,
                            torque_limit=1.28 if i % 4 == 1 else 10.0)
        t_s = float(rng.uniform(0.0, 0.3))
        faults = {"kind": kinds[i % 4], "random": {"seed": i, "horizon": duration},
                  "intervals": {"t_s": [t_s, t_s + 0.4], "t_e": [t_s + 0.3, t_s + 0.6004],
                                "phi": [float(rng.uniform(0.3, 1)), 0.6],
                                "bias": [float(rng.uniform(-0.1, 0.1)), 0.05],
                                "bias_kind": ["exp_decay", "sine"], "bias_rate": [0.5, 0.0],
                                "bias_frequency_hz": [0.0, 3.0]}}
        deadzone = {"enabled": i % 5 != 4, "rho_r": float(rng.uniform(0.1, 0.3)),
                    "d_l": float(rng.uniform(1.0, 1.2))}
        c = controllers[i % len(controllers)]
        gains = {"pdc": {"k_p": float(rng.uniform(4, 10))},
                 "bc": {"k": float(rng.uniform(0.05, 0.2))},
                 "ftc": {"k": float(rng.uniform(0.05, 0.2)),
                         "phi_omega": float(rng.uniform(0.05, 0.2))},
                 "diftc": {"k": float(rng.uniform(0.5, 1.5)),
                           "gamma": float(rng.uniform(0.6, 1.0))}}[c]
        out.append(Scenario(controller=c, gains=gains, plant=plant,
                            injector={"deadzone": deadzone, "faults": faults},
                            duration=duration, name=f"random{i}"))
    return out


def test_sixteen_random_scenarios_as_one_batch_equal_their_single_runs():
    scenarios = random_scenarios(16, duration=1.0)
    batch = run_batch(scenarios)
    assert set(batch.members) == set(LAWS)  # every batched controller took part
    for b, sc in enumerate(scenarios):
        single, member = run(sc), batch.run(b)
        for name in ("xi", "c_l", "varpi"):
            err = np.max(np.abs(getattr(single, name) - getattr(member, name)))
            assert err <= TOL, (b, sc.controller, name, err)
        np.testing.assert_array_equal(single.fault_active, member.fault_active)
        np.testing.assert_array_equal(single.t, member.t)
        assert set(single.state) == set(member.state)
        for name, v in single.state.items():
            np.testing.assert_allclose(member.state[name], v, rtol=0, atol=1e-9)


def test_a_member_does_not_depend_on_what_else_shares_the_batch():
    """Plant groups of one size: a history's runs give the same bits alone or with others."""
    scenarios = random_scenarios(8, duration=0.3, seed=4)
    pairs = [s for sc in scenarios for s in (sc, sc)]  # groups of 2 equal plants
    whole = run_batch(pairs, group=2)
    part = run_batch(pairs[4:8], group=2)
    for name in ("xi", "c_l", "varpi", "u"):
        np.testing.assert_array_equal(whole.series[name][:, 4:8], part.series[name])


def test_shared_plant_is_one_matrix_product():
    plant = BatchPlant([PlantConfig()] * 5)
    assert (plant.G, plant.m) == (1, 5)
    plant = BatchPlant([PlantConfig(), PlantConfig(xi0=0.1)] * 2)
    assert (plant.G, plant.m) == (4, 1)
    with pytest.raises(ValueError, match="groups of 2"):
        BatchPlant([PlantConfig(), PlantConfig(xi0=0.1)] * 2, group=2)
    with pytest.raises(ValueError, match="ZOH"):
        BatchPlant([PlantConfig(integrator="fd")])


def test_hold_interval_states_equal_the_schedules_interval_by_interval():
    period = 1_000_000
    n = 6001
    configs = [{"kind": "paper40"}, {"kind": "paper40", "paper40": {"horizon": 3.0005}},
               {"kind": "random", "random": {"seed": 3, "horizon": 6.0}},
               {"kind": "intervals", "intervals": {
                   "t_s": [0.1005, 2.0, 3.0000004], "t_e": [1.9, 3.0000004, 20.0],
                   "phi": [0.3, 0.5, 0.7], "bias": [0.1, -0.2, 0.05],
                   "bias_kind": ["exp_decay", "sine", "constant"], "bias_rate": [0.5, 0, 0],
                   "bias_frequency_hz": [0, 3.3, 0]}},
               {"kind": "none"}]
    for cfg in configs:
        schedule = make_schedule(cfg)
        active, phi, U_f = hold_interval_states(schedule, n, period)
        ref = [schedule.apply(k * period, (k + 1) * period, 1.0)[1] for k in range(n)]
        np.testing.assert_array_equal(active, [f.active for f in ref])
        np.testing.assert_allclose(phi, [f.phi for f in ref], rtol=0, atol=1e-15)
        np.testing.assert_allclose(U_f, [f.U_f for f in ref], rtol=0, atol=1e-15)


def test_stuck_actuator_is_refused_by_the_batch():
    with pytest.raises(ValueError, match="stateless"):
        BatchInjector([{"faults": {"kind": "stuck"}}], 1e-3, 10)


def test_dead_zone_on_arrays_equals_floats_and_keeps_nan():
    dz = DeadZone(d_r=1.1, d_l=0.9, rho_r=0.2, rho_l=-0.3)
    u = np.array([-1.0, -0.3, -0.1, 0.0, 0.1999, 0.2, 0.7, np.nan])
    out = dead_zone(u, dz.d_r, dz.d_l, dz.rho_r, dz.rho_l)
    ref = np.array([dz(float(v)) for v in u])
    np.testing.assert_array_equal(out, ref)
    # identity parameters: a member without a dead-zone gets u itself
    np.testing.assert_array_equal(dead_zone(u[:-1], 1.0, 1.0, 0.0, 0.0), u[:-1])


def test_the_batch_counts_each_members_torques_brought_into_its_range():
    """clipped/nonfinite count the samples whose varpi (what the plant gets) left the range:
    the injector clips it to the plant's limit, so the plant never sees one to count."""
    bias = {"deadzone": {"enabled": False},
            "faults": {"kind": "intervals", "intervals": {
                "t_s": [0.0], "t_e": [1.0], "phi": [1.0], "bias": [0.4],
                "bias_kind": ["constant"]}}}
    inj = BatchInjector([bias, {"deadzone": {"enabled": False}, "faults": {"kind": "none"}}],
                        1e-3, 3, [0.5, 0.5])
    for k, u in enumerate(([0.3, 0.3], [0.05, 0.7], [-0.3, np.nan])):
        varpi, _, _ = inj.apply(k, np.array(u))
        assert np.all(np.abs(varpi) <= 0.5) and np.all(np.isfinite(varpi))
    # member 0: 0.3 + 0.4 over the limit at k = 0 only (0.45 and 0.1 are inside); member 1:
    # u is limited before the dead-zone and nan made 0 there, so its varpi never left it
    assert list(inj.clipped) == [1, 0] and list(inj.nonfinite) == [0, 0]
    # a run: a 0.5 N m bias on [0, 0.5) s over commands already at the 1.28 N m limit
    sc = [Scenario(controller=c, plant=PlantConfig(torque_limit=1.28), duration=1.0,
                   injector={"deadzone": {"enabled": False}, "faults": {
                       "kind": "intervals", "intervals": {"t_s": [0.0], "t_e": [0.5],
                                                          "phi": [1.0], "bias": [0.5]}}})
          for c in ("pdc", "bc", "ftc", "diftc")]
    res = run_batch(sc)
    for b in range(len(sc)):
        member = res.run(b)
        over = np.abs(member.U + 0.5 * (res.t < 0.5)) > 1.28  # varpi before the range
        assert res.clipped[b] == np.count_nonzero(over), sc[b].controller
        assert np.all(np.abs(member.varpi[over]) == 1.28) and res.nonfinite[b] == 0
    assert res.clipped[:3].min() > 0  # (PDC, BC and FTC do reach it)
