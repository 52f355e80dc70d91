"""Fault schedules (16), (40), the stuck actuator, and the injector (model.md section 4).

Every schedule answers for a hold interval [t_k, t_k+1) (integer ns): the torque the actuator
delivers over it with U held, i.e. the interval's average of (16). Edges are tested in every
schedule: an interval just before, across, at and just after each fault boundary.
"""

import math

import pytest

from flexlink_faults.deadzone import DeadZone
from flexlink_faults.injector import DEFAULTS, Injector, make_injector, make_schedule
from flexlink_faults.schedules import (
    NO_FAULT,
    ConstantBias,
    ExpDecayBias,
    FaultInterval,
    FaultSchedule,
    FaultState,
    IntervalFaults,
    NoFaults,
    PaperFaults40,
    RandomRecurringFaults,
    SineBias,
    StuckActuator,
)

MS = 1_000_000  # 1 ms in ns: the paper's hold interval
S = 1_000_000_000


def hold(k: int, h: int = MS) -> tuple[int, int]:
    """The hold interval of sample k."""
    return k * h, (k + 1) * h


def test_no_faults():
    varpi, fault = NoFaults().apply(*hold(500), 0.7)
    assert varpi == 0.7 and fault == NO_FAULT


# ---- scenario (40) ------------------------------------------------------------------------


@pytest.mark.parametrize("o", [1, 3, 5, 7])
def test_paper40_covers_each_fault_interval_wholly(o):
    s = PaperFaults40()
    first, last = (o - 1) * 1000, o * 1000 - 1  # the samples whose hold lies in (o-1, o)
    for k in (first, first + 1, (first + last) // 2, last):
        varpi, fault = s.apply(*hold(k), 0.8)
        a, b = k * 1e-3, (k + 1) * 1e-3
        mean_bias = 0.1 * (math.exp(-0.2 * a) - math.exp(-0.2 * b)) / (0.2 * (b - a))
        assert fault.active and fault.fraction == 1.0 and fault.phi == 0.5
        assert fault.U_f == pytest.approx(mean_bias, rel=1e-12)
        assert varpi == pytest.approx(0.5 * 0.8 + mean_bias, rel=1e-12)
    for k in (first - 1, last + 1, last + 500):  # the holds around it: healthy
        if k >= 0:
            assert s.apply(*hold(k), 0.8) == (0.8, NO_FAULT)


def test_paper40_first_hold_interval_is_faulted():
    """The defect this replaces: the sample at t = 0 went through unfaulted."""
    varpi, fault = PaperFaults40().apply(*hold(0), 2.0)
    assert fault.active and varpi == pytest.approx(1.0 + 0.1, rel=1e-4)


def test_paper40_hold_interval_across_an_edge_is_faulted_by_its_fraction():
    s = PaperFaults40()
    # [0.9995, 1.0005): half inside (0, 1), half healthy
    fault = s.state_over(S - MS // 2, S + MS // 2)
    assert fault.fraction == pytest.approx(0.5) and fault.phi == pytest.approx(0.75)
    assert fault.U_f == pytest.approx(0.5 * 0.1 * math.exp(-0.2 * 0.99975), rel=1e-6)
    # [1.9995, 2.0005): half inside (2, 3)
    fault = s.state_over(2 * S - MS // 2, 2 * S + MS // 2)
    assert fault.fraction == pytest.approx(0.5)
    # a 3 s hold covers (0, 1) and (2, 3): two thirds faulted
    assert s.state_over(0, 3 * S).fraction == pytest.approx(2 / 3)


def test_paper40_hand_value_and_negative_time():
    varpi, fault = PaperFaults40().apply(2500 * MS, 2501 * MS, -1.0)
    assert varpi == pytest.approx(0.5 * -1.0 + 0.1 * math.exp(-0.5), rel=1e-4)
    assert not PaperFaults40().apply(-2 * MS, -MS, 1.0)[1].active


def test_paper40_horizon():
    s = PaperFaults40(horizon=3.0)
    assert s.apply(*hold(2500), 1.0)[1].active and not s.apply(*hold(4500), 1.0)[1].active
    s = PaperFaults40(horizon=2.5)  # the horizon cuts (2, 3) at 2.5
    assert s.apply(*hold(2499), 1.0)[1].active and not s.apply(*hold(2500), 1.0)[1].active


# ---- intervals ----------------------------------------------------------------------------


def test_interval_is_half_open_on_hold_intervals():
    s = IntervalFaults([FaultInterval(1.0, 2.0, 0.25, ConstantBias(0.05))])
    assert s.apply(*hold(999), 1.0) == (1.0, NO_FAULT)
    assert s.apply(*hold(1000), 1.0) == (0.25 * 1.0 + 0.05, FaultState(True, 0.25, 0.05, 1.0))
    assert s.apply(*hold(1999), 1.0)[0] == 0.25 * 1.0 + 0.05
    assert s.apply(*hold(2000), 1.0) == (1.0, NO_FAULT)


def test_interval_onset_inside_a_hold_interval_counts_its_fraction():
    s = IntervalFaults([FaultInterval(1.0004, 2.0, 0.5, ConstantBias(0.1))])
    varpi, fault = s.apply(*hold(1000), 1.0)  # [1.000, 1.001): 0.6 of it faulted
    assert fault.fraction == pytest.approx(0.6)
    assert varpi == pytest.approx(0.4 * 1.0 + 0.6 * (0.5 * 1.0 + 0.1))


def test_several_intervals_unsorted_and_touching():
    s = IntervalFaults(
        [FaultInterval(3.0, 4.0, 0.5), FaultInterval(1.0, 2.0, 0.8), FaultInterval(2.0, 3.0, 0.6)]
    )
    assert [iv.t_s for iv in s.intervals] == [1.0, 2.0, 3.0]
    assert s.apply(*hold(500), 2.0)[0] == 2.0
    assert s.apply(*hold(1500), 2.0)[0] == 0.8 * 2.0
    assert s.apply(*hold(2000), 2.0)[0] == 0.6 * 2.0
    assert s.apply(*hold(3999), 2.0)[0] == 0.5 * 2.0
    assert s.apply(*hold(4000), 2.0)[0] == 2.0
    # a hold interval across the touching edge at 2 s: half of each
    fault = s.state_over(2 * S - MS // 2, 2 * S + MS // 2)
    assert fault.fraction == pytest.approx(1.0)
    assert fault.phi == pytest.approx(0.5 * 0.8 + 0.5 * 0.6)


def test_biases_and_their_hold_averages():
    assert ConstantBias(0.3)(12.0) == 0.3 and ConstantBias(0.3).mean(1.0, 2.0) == 0.3
    assert ExpDecayBias(0.1, 0.2)(2.0) == pytest.approx(0.1 * math.exp(-0.4))
    assert SineBias(0.2, 0.5, 0.1)(0.3) == pytest.approx(0.2 * math.sin(2 * math.pi * 0.15 + 0.1))
    for bias in (ExpDecayBias(0.1, 0.2), SineBias(0.2, 3.0, 0.1), ExpDecayBias(1.0, 0.0)):
        for a, b in ((0.0, 1e-3), (4.999, 5.0), (1.0, 3.5)):
            n = 20000  # midpoint rule, far finer than the interval
            ref = sum(bias(a + (i + 0.5) * (b - a) / n) for i in range(n)) / n
            assert bias.mean(a, b) == pytest.approx(ref, rel=1e-6, abs=1e-7)


@pytest.mark.parametrize(
    "args, match",
    [
        ((2.0, 1.0, 0.5), "t_s < t_e"),
        ((1.0, 1.0, 0.5), "t_s < t_e"),
        ((0.0, 1.0, 0.0), "phi"),
        ((0.0, 1.0, 1.5), "phi"),
        ((math.nan, 1.0, 0.5), "t_s"),
    ],
)
def test_fault_interval_validation(args, match):
    with pytest.raises(ValueError, match=match):
        FaultInterval(*args)


def test_overlap_refused():
    with pytest.raises(ValueError, match="overlap"):
        IntervalFaults([FaultInterval(0.0, 1.5, 0.5), FaultInterval(1.0, 2.0, 0.5)])


# ---- stuck actuator -----------------------------------------------------------------------


def test_stuck_actuator_freezes_last_output():
    s = StuckActuator([(1.0, 2.0), (3.0, 4.0)])
    assert s.apply(*hold(900), 0.4) == (0.4, NO_FAULT)
    assert s.apply(*hold(999), 0.6)[0] == 0.6
    varpi, fault = s.apply(*hold(1000), -5.0)
    assert varpi == 0.6 and fault == FaultState(True, 0.0, 0.6, 1.0)
    assert s.apply(*hold(1700), 9.0)[0] == 0.6
    assert s.apply(*hold(1999), 9.0)[0] == 0.6
    assert s.apply(*hold(2000), 0.1)[0] == 0.1  # t_e: released
    assert s.apply(*hold(2900), -0.2)[0] == -0.2
    assert s.apply(*hold(3500), 7.0)[0] == -0.2  # second fault freezes the new last value
    s.reset()
    assert s.apply(*hold(1500), 3.0)[0] == 0.0  # nothing returned before onset since reset


def test_stuck_onset_inside_a_hold_interval():
    s = StuckActuator([(1.00025, 2.0)])
    assert s.apply(*hold(999), 0.8)[0] == 0.8
    varpi, fault = s.apply(*hold(1000), 2.0)  # a quarter healthy, three quarters stuck
    assert fault.fraction == pytest.approx(0.75)
    assert varpi == pytest.approx(0.25 * 2.0 + 0.75 * 0.8)


def test_stuck_validation():
    with pytest.raises(ValueError, match="overlap"):
        StuckActuator([(0.0, 2.0), (1.0, 3.0)])
    with pytest.raises(ValueError, match="t_s < t_e"):
        StuckActuator([(2.0, 1.0)])


# ---- random recurring faults --------------------------------------------------------------


def _random(seed):
    return RandomRecurringFaults(
        seed, 30.0, gap=(0.3, 1.5), length=(0.1, 0.8), phi=(0.4, 0.9), bias=(-0.05, 0.05)
    )


def test_random_deterministic_per_seed_and_within_ranges():
    a, b, c = _random(7), _random(7), _random(8)
    assert a.intervals == b.intervals
    assert a.intervals != c.intervals
    assert len(a.intervals) > 5
    prev_end = 0.0
    for iv in a.intervals:
        assert 0.3 <= iv.t_s - prev_end <= 1.5
        assert 0.1 <= iv.t_e - iv.t_s <= 0.8
        assert 0.4 <= iv.phi <= 0.9 and -0.05 <= iv.bias.value <= 0.05
        assert iv.t_s < 30.0
        prev_end = iv.t_e
    iv = a.intervals[2]
    mid = 0.5 * (iv.t_s + iv.t_e)
    k = round(mid * 1000)
    assert a.apply(*hold(k), 1.0)[0] == pytest.approx(iv.phi + iv.bias.value)
    # the hold interval that holds the onset is faulted by the fraction after it
    k = math.floor(iv.t_s * 1000)
    f = (k + 1) - iv.t_s * 1000
    assert a.state_over(*hold(k)).fraction == pytest.approx(f, abs=1e-6)


def test_random_validation():
    with pytest.raises(ValueError, match="length"):
        RandomRecurringFaults(0, 10.0, length=(0.0, 1.0))
    with pytest.raises(ValueError, match="phi"):
        RandomRecurringFaults(0, 10.0, phi=(0.5, 1.2))
    with pytest.raises(ValueError, match="gap"):
        RandomRecurringFaults(0, 10.0, gap=(2.0, 1.0))
    with pytest.raises(ValueError, match="seed"):
        RandomRecurringFaults(-1, 10.0)


# ---- make_schedule / make_injector: the one schema ------------------------------------------


def test_make_schedule_kinds():
    assert isinstance(make_schedule({"kind": "none"}), NoFaults)
    p = make_schedule({"kind": "paper40", "paper40": {"phi": 0.7}})
    assert isinstance(p, PaperFaults40) and p.phi == 0.7 and p.horizon == math.inf
    s = make_schedule({"kind": "intervals", "intervals": {
        "t_s": [0.0, 1.0], "t_e": [1.0, 2.0], "phi": [0.5, 0.9], "bias": [0.1, 0.0],
        "bias_kind": ["sine", "constant"], "bias_frequency_hz": [2.0]}})
    assert s.intervals[0].bias == SineBias(0.1, 2.0) and s.intervals[1].bias == ConstantBias()
    r = make_schedule({"kind": "random", "random": {"seed": 5, "horizon": 20.0,
                                                    "gap": [0.5, 1.0]}})
    assert r.intervals == RandomRecurringFaults(5, 20.0, gap=(0.5, 1.0)).intervals
    st = make_schedule({"kind": "stuck", "stuck": {"t_s": [1.0], "t_e": [2.0]}})
    assert isinstance(st, StuckActuator) and st.intervals == [(1.0, 2.0)]
    for sched in (p, s, r, st):
        assert isinstance(sched, FaultSchedule)
    assert make_schedule({"enabled": False}) is None


@pytest.mark.parametrize(
    "config, match",
    [
        ({"kind": "sometimes"}, "sometimes"),
        ({"kind": "paper40", "paper40": {"phy": 0.5}}, "phy"),
        ({"kind": "none", "seed": 1}, "seed"),
        ({"kind": "random", "random": {"seed": -1}}, "seed"),
        ({"kind": "intervals", "intervals": {"t_s": [0.0, 1.0], "t_e": [1.0, 2.0, 3.0]}},
         "one length"),
        ({"kind": "intervals", "intervals": {"x": [0]}}, "'x'"),
        ({"kind": "intervals", "intervals": {"bias_kind": ["ramp"]}}, "ramp"),
        ({"kind": "intervals", "intervals": {"phi": []}}, "non-empty"),
        ({"kind": "stuck", "stuck": {"t_s": [3.0]}}, "t_s < t_e"),
        ({"kind": "paper40", "paper40": {"phi": True}}, "phi"),
        ("paper40", "mapping"),
    ],
)
def test_make_schedule_errors(config, match):
    with pytest.raises(ValueError, match=match):
        make_schedule(config)


def test_injector_deadzone_then_faults():
    inj = Injector(DeadZone(), PaperFaults40())
    out = inj.apply(500 * MS, 0.7)
    assert out.U == pytest.approx(0.5)
    assert out.varpi == pytest.approx(0.5 * 0.5 + 0.1 * math.exp(-0.1), rel=1e-4)
    assert out.fault.active
    out = inj.apply(1500 * MS, -0.1)  # inside the dead band, healthy
    assert (out.U, out.varpi, out.fault.active) == (0.0, 0.0, False)


def test_injector_hold_interval_is_its_period():
    inj = Injector(None, PaperFaults40(), period=0.1)  # [0.95, 1.05): half faulted
    assert inj.apply(950 * MS, 1.0).fault.fraction == pytest.approx(0.5)


def test_injector_parts_switched_off():
    assert Injector(None, None).apply(500 * MS, 0.1).varpi == 0.1
    out = Injector(None, PaperFaults40()).apply(500 * MS, 0.1)
    assert out.U == 0.1 and out.varpi == pytest.approx(0.05 + 0.1 * math.exp(-0.1), rel=1e-4)
    assert Injector(DeadZone(), None).apply(500 * MS, 0.1).varpi == 0.0


def test_injector_reset_reaches_schedule():
    inj = Injector(None, StuckActuator([(1.0, 2.0)]))
    inj.apply(500 * MS, 0.3)
    assert inj.apply(1500 * MS, 1.0).varpi == 0.3
    inj.reset()
    assert inj.apply(1500 * MS, 1.0).varpi == 0.0


def test_defaults_are_the_paper_actuator():
    inj = make_injector(DEFAULTS)
    assert inj.deadzone == DeadZone()
    assert repr(inj.schedule) == repr(PaperFaults40())
    assert repr(make_injector({})) == repr(inj)


def test_make_injector_switches_and_errors():
    inj = make_injector({"deadzone": {"enabled": False}, "faults": {"enabled": False}})
    assert inj.deadzone is None and inj.schedule is None
    inj = make_injector({"deadzone": {"d_r": 2.0}, "faults": {"kind": "none"}})
    assert inj.deadzone == DeadZone(d_r=2.0) and isinstance(inj.schedule, NoFaults)
    with pytest.raises(ValueError, match="actuator"):
        make_injector({"actuator": {}})
    with pytest.raises(ValueError, match="slope"):
        make_injector({"deadzone": {"slope": 1.0}})
    with pytest.raises(ValueError, match="enabled"):
        make_injector({"faults": {"enabled": "yes"}})
    with pytest.raises(ValueError, match="d_l"):
        make_injector({"deadzone": {"enabled": False, "d_l": -1.0}})
    with pytest.raises(ValueError, match="period"):
        make_injector({}, period=0.0)
