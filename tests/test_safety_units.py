"""The pure safety rules, attack by attack (issue 14): stamps at a relay and at the plant's
torque hold, plausibility of samples, the injector's range. No ROS, no times: counts."""

import math

import pytest

from flexlink_common.liveness import (
    BACKWARDS,
    FUTURE,
    NEGATIVE,
    NEW,
    REPEAT,
    RESTART,
    StampGate,
)
from flexlink_common.plausibility import Plausibility, PlausibilityBounds
from flexlink_common.torque_hold import TorqueHold
from flexlink_faults.injector import make_injector
from flexlink_sim.plant import sanitize_torque

MS = 1_000_000


def run_gate(stamps):
    gate = StampGate()
    kinds = []
    for t in stamps:
        k = gate.classify(t)
        kinds.append(k)
        if k in (NEW, RESTART):
            gate.answered(t, t)
    return kinds, gate


def test_negative_far_future_backwards_stamps_are_refused_and_never_latch():
    kinds, gate = run_gate([0, MS, -5_000_000_000, 2 * MS, 2**31 * 10**9, 3 * MS, MS, 4 * MS,
                            4 * MS])
    assert kinds == [NEW, NEW, NEGATIVE, NEW, FUTURE, NEW, BACKWARDS, NEW, REPEAT]
    assert gate.last_ns == 4 * MS  # the bad stamps never moved the timeline
    assert gate.counts[NEGATIVE] == gate.counts[FUTURE] == gate.counts[BACKWARDS] == 1


def test_a_first_rogue_stamp_cannot_latch_either():
    """A far-future stamp that came first is followed by the real timeline: the second
    real stamp confirms the jump back (a restart), so the relay follows the real plant."""
    kinds, gate = run_gate([2**31 * 10**9, 5 * MS, 6 * MS, 7 * MS])
    assert kinds == [NEW, BACKWARDS, RESTART, NEW] and gate.last_ns == 7 * MS


def test_restart_to_zero_and_a_confirmed_jump_are_followed():
    kinds, _ = run_gate([0, MS, 2 * MS, 0, MS])
    assert kinds == [NEW, NEW, NEW, RESTART, NEW]
    kinds, gate = run_gate([0, MS, 5 * 10**9, 5 * 10**9 + MS])  # a real 5 s jump ahead
    assert kinds == [NEW, NEW, FUTURE, NEW] and gate.last_ns == 5 * 10**9 + MS


def test_torque_hold_compares_against_the_plants_clock():
    """One torque_applied stamped 2^31 s made every real torque after it stale, the watchdog
    held zero for the rest of the run: now it is refused and the real ones are applied."""
    hold = TorqueHold(lambda v: sanitize_torque(v, 10.0), watchdog_ns=100 * MS)
    hold.start(0)
    applied = []
    for k in range(200):
        clock = k * MS
        if k == 50:
            assert hold.receive(2**31 * 10**9, 1.0, clock, clock)[0] == "future"
            assert hold.receive(-10**9, 1.0, clock, clock)[0] == "negative"
        assert hold.receive(clock, 0.3, clock, clock)[0] == "ok"
        tick = hold.tick(clock, clock + MS // 2)
        applied.append(tick.varpi)
    assert applied == [0.3] * 200
    assert hold.counts["future"] == 1 and hold.counts["negative"] == 1
    assert hold.counts["trips"] == 0 and hold.counts["stale"] == 0


BOUNDS = PlausibilityBounds()


@pytest.mark.parametrize("field, value", [
    ("xi_dot", 100.0), ("xi", 1e100), ("c_l", 1e300), ("xi_dot", -1.7e308), ("xi", math.nan),
    ("xi", 0.3 + 400 * 2 * math.pi / 4096),  # a 400-count encoder glitch
])
def test_one_outlier_is_refused_and_the_next_sample_accepted(field, value):
    p = Plausibility(BOUNDS, MS)
    sample = {"xi": 0.3, "xi_dot": 0.2, "c_l": 0.01}
    assert p.check(0, **sample) == ""
    why = p.check(MS, **{**sample, field: value})
    assert why and field in why
    assert p.check(2 * MS, **sample) == ""
    assert p.refused == 1 and p.consecutive == 0


def test_a_real_change_is_accepted_once_the_elapsed_time_allows_it():
    p = Plausibility(BOUNDS, MS)
    assert p.check(0, 0.0, 0.0, 0.0) == ""
    refused = [bool(p.check(k * MS, 0.35, 0.0, 0.0)) for k in range(1, 6)]
    assert refused == [True, True, True, False, False]  # 0.35 rad needs 4 samples at 0.1


def test_nominal_runs_are_never_refused():
    """The paper's runs of every controller, ideal and rig sensors, stay inside the bounds."""
    from flexlink_sim.plant import PlantConfig
    from flexlink_study.closed_loop import Scenario, run

    for sensors in ("ideal", "rig"):
        for controller in ("diftc", "pdc", "bc", "ftc"):
            r = run(Scenario(controller=controller, duration=3.0,
                             plant=PlantConfig(sensors=sensors)))
            p = Plausibility(BOUNDS, MS)
            for k in range(len(r.t)):
                assert p.check(k * MS, r.xi[k], r.xi_dot[k], r.c_l[k]) == "", (sensors,
                                                                             controller, k)


@pytest.mark.parametrize("u", [-1.7e308, 1.7e308, 1e300, -1e12, math.inf, math.nan])
def test_injector_output_is_finite_and_in_range(u):
    """A torque_command of -1.7e308 left the injector as -inf."""
    for config in ({}, {"faults": {"kind": "stuck"}}, {"deadzone": {"enabled": False}}):
        inj = make_injector(config, 1e-3, 2.0)
        for k in range(2000):
            a = inj.apply(k * MS, u if k % 3 == 0 else 0.5)
            assert math.isfinite(a.varpi) and abs(a.varpi) <= 2.0
