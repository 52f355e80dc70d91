"""Driver safety and one control tick (flexlink_hardware.safety, .core, .wiring, .config)."""

import math

import pytest

from flexlink_hardware import motor
from flexlink_hardware.config import DriverConfig, config_with, defaults
from flexlink_hardware.core import DriverCore, SamplePhase
from flexlink_hardware.motor import MotorParams
from flexlink_hardware.safety import SafetyConfig, TripLatch, limit_violation
from flexlink_hardware.wiring import Amplifier, Channels, Encoder, Gauge, Wiring
from flexlink_sim.sensors import Measurement

MS = 1_000_000  # ns
SAFETY = SafetyConfig(voltage_limit=10.0, torque_limit=1.0, watchdog_timeout=0.05,
                      deflection_limit=0.02, angle_limit=1.0)


def make_core(amplifier=None, safety=SAFETY):
    wiring = Wiring(Channels(), amplifier or Amplifier(), Encoder(), Gauge())
    core = DriverCore(wiring, MotorParams(), safety, MS, 50.0)
    core.start(gauge_offset=0.1, now_ns=0)
    return core


def m(xi=0.0, xi_dot=0.0, c_l=0.0):
    return Measurement(xi, xi_dot, c_l, 0.0)


def tick(core, meas=None, answer=None, late=False):
    """One sample: the torque ``answer`` received for it (or, late, for the one before),
    then the actuation, at sample time (now = k ms)."""
    now = core.t_ns()
    if answer is not None:
        stamp = core.t_ns(core.k - 1) if late else core.t_ns()
        core.receive(stamp, answer, now)
    return core.actuate(now, meas or m())


# -- wiring ---------------------------------------------------------------------------
def test_conversions_are_inverses():
    enc = Encoder(counts_per_rev=4096, sign=-1)
    assert enc.angle(1024) == pytest.approx(-math.pi / 2)
    for xi in (0.0, 0.3, -1.7, 2 * math.pi):
        assert abs(enc.angle(enc.counts(xi)) - xi) <= enc.rad_per_count / 2
    g = Gauge(rad_per_volt=0.0606, link_length=0.419, sign=-1)
    assert g.m_per_volt == pytest.approx(0.419 * 0.0606)
    assert g.deflection(g.volts(0.012, 0.3), 0.3) == pytest.approx(0.012)
    assert g.deflection(0.3 + 1.0, 0.3) == pytest.approx(-0.419 * 0.0606)
    a = Amplifier(gain=3.0, sign=-1)
    assert a.daq_volts(6.0) == pytest.approx(-2.0)
    assert a.motor_volts(a.daq_volts(4.2)) == pytest.approx(4.2)


def test_measure_removes_offset_and_scales():
    core = make_core()
    s = core.measure(512, 0.1 + 0.5)
    assert s.xi == pytest.approx(2 * math.pi * 512 / 4096)
    assert s.c_l == pytest.approx(0.5 * 0.419 * 0.0606)
    assert s.xi_dot == 0.0  # no difference yet
    s2 = core.measure(513, 0.6)
    assert s2.xi_dot > 0.0


# -- safety pieces --------------------------------------------------------------------
def test_limit_violation():
    assert limit_violation(SAFETY, 0.5, 0.01) is None
    assert limit_violation(SAFETY, 0.5, -0.03)[0] == "deflection"
    assert limit_violation(SAFETY, -1.2, 0.0)[0] == "angle"
    assert limit_violation(SAFETY, math.nan, 0.0)[0] == "nonfinite"


def test_trip_latch():
    latch = TripLatch()
    assert latch.trip("angle", "x") and latch.tripped and latch.reason == "angle"
    assert not latch.trip("deflection", "y") and latch.reason == "angle"
    latch.reset()
    assert not latch.tripped and latch.count == 1
    with pytest.raises(ValueError):
        latch.trip("boredom", "")


# -- the tick -------------------------------------------------------------------------
def test_no_command_yet_means_zero_volts():
    core = make_core()
    a, events = tick(core)
    assert a.daq_volts == 0.0 and a.mode == "waiting"
    assert events == [] and core.status_values()["watchdog"] == 1.0


def test_torque_to_voltage_with_back_emf_and_amplifier():
    core = make_core(Amplifier(gain=2.0, sign=-1))
    a, events = tick(core, m(xi_dot=1.5), answer=0.4)
    assert a.mode == "drive" and a.on_time
    V = motor.voltage(MotorParams(), 0.4, 1.5)
    assert a.motor_volts == pytest.approx(V)
    assert a.daq_volts == pytest.approx(-V / 2.0)
    assert a.torque == pytest.approx(0.4)
    assert core.applied == pytest.approx(0.4)  # what the next sample reports
    assert events == []


def test_torque_limit_and_nonfinite_use_the_plants_rule():
    core = make_core()
    a, _ = tick(core, answer=3.0)
    assert a.torque == pytest.approx(1.0)
    a, _ = tick(core, answer=math.nan)
    assert a.daq_volts == 0.0 and a.mode == "drive"
    v = core.status_values()
    assert v["torque_clipped"] == 1.0 and v["torque_nonfinite"] == 1.0


def test_voltage_limit_reports_the_torque_really_applied():
    safety = SafetyConfig(voltage_limit=5.0, torque_limit=1.0, watchdog_timeout=0.05,
                          deflection_limit=0.02, angle_limit=1.0)
    core = make_core(safety=safety)
    a, ev = tick(core, m(xi_dot=3.0), answer=0.9)
    assert a.motor_volts == 5.0 and [e.kind for e in ev] == ["voltage_clipped"]
    assert a.torque == pytest.approx(motor.torque(MotorParams(), 5.0, 3.0))
    assert a.torque < 0.9


def test_watchdog_expires_and_recovers():
    core = make_core()
    a, _ = tick(core, answer=0.3)
    assert a.mode == "drive"
    kinds = []
    for _ in range(200):  # the command is never refreshed
        a, ev = tick(core)
        kinds += [e.kind for e in ev]
        if a.mode == "watchdog":
            break
    assert a.mode == "watchdog" and a.daq_volts == 0.0
    assert core.k == pytest.approx(52, abs=1)  # 50 ms after the last command
    assert kinds == ["watchdog"] and core.status_values()["watchdog_trips"] == 1.0
    assert core.receive(core.t_ns(), 0.3, core.t_ns()) == ("ok", True)  # recovered
    a, ev = core.actuate(core.t_ns(), m())
    assert a.mode == "drive" and ev == []


def test_a_repeated_stamp_is_stale_and_does_not_feed_the_watchdog():
    core = make_core()
    tick(core, answer=0.3)
    for _ in range(100):
        core.receive(0, 0.3, core.t_ns())  # re-sent: the stamp of sample 0 again
        a, _ = core.actuate(core.t_ns(), m())
    assert a.mode == "watchdog"
    assert core.status_values()["stale"] == 100.0


def test_on_time_and_late_are_counted():
    core = make_core()
    tick(core, answer=0.1)                # answer to sample 0 in time
    tick(core, answer=0.1, late=True)     # sample 1 gets the answer to sample 0: late
    assert not core.answered()
    core.receive(core.t_ns(), 0.1, core.t_ns())
    assert core.answered()
    a, _ = core.actuate(core.t_ns(), m())
    v = core.status_values()
    assert (v["on_time"], v["late"]) == (2.0, 1.0) and a.on_time


def test_over_deflection_trips_and_stays_tripped_until_reset():
    core = make_core()
    a, _ = tick(core, m(c_l=0.01), answer=0.5)
    assert a.mode == "drive"
    a, ev = tick(core, m(c_l=0.025), answer=0.5)
    assert a.mode == "tripped" and a.daq_volts == 0.0
    assert [e.kind for e in ev] == ["trip"] and "deflection" in ev[0].detail
    # back inside the limits, commands still arriving: stays tripped
    for _ in range(50):
        a, ev = tick(core, m(c_l=0.0), answer=0.5)
        assert a.mode == "tripped" and a.daq_volts == 0.0 and ev == []
    status = core.status_values()
    assert status["tripped"] == 1.0 and status["trip_deflection"] == 1.0
    ok, msg = core.reset_trip()  # inside for 50 ms only: reset_hold is 0.5 s
    assert not ok and "reset_hold" in msg
    for _ in range(450):
        a, _ = tick(core, m(c_l=0.0), answer=0.5)
        assert a.mode == "tripped"
    ok, msg = core.reset_trip()
    assert ok, msg
    a, _ = tick(core, m(c_l=0.0), answer=0.5)
    assert a.mode == "drive" and a.daq_volts != 0.0
    assert core.status_values()["trips"] == 1.0


def test_reset_refused_while_outside_the_limits():
    core = make_core()
    tick(core, m(xi=1.5), answer=0.5)
    assert core.latch.reason == "angle"
    ok, msg = core.reset_trip()
    assert not ok and "angle" in msg
    assert core.latch.tripped


def test_trip_survives_a_new_run():
    core = make_core()
    tick(core, m(c_l=1.0))
    core.start(0.0, 0)
    assert core.latch.tripped
    tick(core)
    assert not core.reset_trip()[0]
    for _ in range(500):
        tick(core)
    assert core.reset_trip()[0]


def test_at_zero_volts_the_reported_torque_is_the_back_emf_brake():
    core = make_core()
    a, _ = tick(core, m(xi_dot=2.0))
    assert a.daq_volts == 0.0
    assert a.torque == pytest.approx(-MotorParams().torque_per_volt * 0.5376 * 2.0)


def test_sample_phase_from_the_reads():
    phase = SamplePhase(MS, relax_ns=1000)
    t0 = 5_000_000_000
    # reads return at or after their due time t0 + k ms (latency 20..300 µs)
    for k, latency in enumerate([200_000, 20_000, 300_000, 50_000, 20_000, 250_000]):
        due = phase.due(k, t0 + k * MS + latency)
        if k >= 1:  # from the least latency seen on, at most relaxed by 1 µs per sample
            assert t0 + k * MS + 20_000 <= due <= t0 + k * MS + 20_000 + k * 1000
    # a loop that fell behind: a late read does not move the phase (beyond the relaxation)
    assert phase.due(6, t0 + 6 * MS + 400 * MS) <= t0 + 6 * MS + 20_000 + 6000


# -- configuration --------------------------------------------------------------------
def cfg(**changes):
    return config_with(**changes)


def test_defaults_are_valid_and_card_id_may_be_an_int():
    c = cfg(card_id=1)
    assert c.card_id == "1" and not c.is_fake and c.period_ns == MS
    assert cfg(card_type="fake").is_fake


@pytest.mark.parametrize("key,value,match", [
    ("amplifier.sign", 2, "amplifier: sign"),
    ("amplifier.gain", 0.0, "amplifier: gain"),
    ("encoder.counts_per_rev", 0, "counts_per_rev"),
    ("channels.motor_output", -1, "motor_output"),
    ("channels.amplifier_enable", -2, "amplifier_enable"),
    ("gauge.rad_per_volt", -0.06, "rad_per_volt"),
    ("safety.watchdog_timeout", 0.0, "watchdog_timeout"),
    ("safety.voltage_limit", 12.0, "daq_range"),
    ("safety.torque_limit", 2.0, "stall torque"),
    ("period", 1.5e-9, "whole number of nanoseconds"),
    ("stamps", "wall", "stamps"),
    ("velocity_cutoff_hz", 600.0, "Nyquist"),
    ("card_type", "", "card_type"),
    ("card_id", 0.5, "card_id"),
    ("autostart", "yes", "autostart"),
    ("mode", "lockstep", "lockstep"),
    ("duration", -1.0, "duration"),
    ("min_subscribers", -1, "min_subscribers"),
    ("command_wait", 0.001, "command_wait"),
    ("fake.initial_state", "bent", "initial_state"),
    ("fake.link.EI", -1.0, "EI"),
    ("fake.fail_open", 1, "fail_open"),
])
def test_bad_values_are_refused_by_name(key, value, match):
    with pytest.raises(ValueError, match=match):
        cfg(**{key: value})


def test_unknown_keys_are_refused_by_name():
    d = defaults()
    d["safety"]["current_limit"] = 1.0
    with pytest.raises(ValueError, match="current_limit"):
        DriverConfig.from_mapping(d)
    d = defaults()
    d["gain"] = 1.0
    with pytest.raises(ValueError, match="gain"):
        DriverConfig.from_mapping(d)
