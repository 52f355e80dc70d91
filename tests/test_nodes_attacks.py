"""Attacks on the running nodes (issue 14), each sent by a probe, with what got through
counted: outliers that poisoned DIFTC, huge finite values that crashed it, bad stamps that
crashed a relay or latched the plant's watchdog, out-of-range runtime parameters, a command
of -1.7e308 through the injector. Deterministic: one sample at a time, answers counted."""

import math

import numpy as np
import pytest
from probe import Probe
from ros_harness import allocate_domain
from test_nodes_safety import start

from flexlink_common import topics as tp
from flexlink_control.base import Sample
from flexlink_control.factory import make_controller

MS = 1_000_000


def restamp(msg, t_ns):
    """A crafted stamp (the library refuses to make a negative one)."""
    msg.header.stamp.sec, msg.header.stamp.nanosec = t_ns // 10**9, t_ns % 10**9
    return msg


@pytest.mark.parametrize("controller", ["diftc", "ftc"])
def test_controller_outliers_and_bad_stamps(tmp_path, controller):
    """xi_dot = 100 rad/s took omega_hat 0.81 -> 514 (u 55-60 N m for 2 s); 1e100 made the
    states NaN for ever; 1e300 crashed the law; a stamp of -5 s crashed the node; a far-future
    stamp latched it. Each is refused; the good samples are answered exactly as a law that
    never saw the bad ones."""
    good = lambda k: (0.3 + 0.001 * k, 0.2, 0.01)  # noqa: E731
    attacks = {5: ("value", (0.3, 100.0, 0.01)), 9: ("value", (1e100, 0.2, 0.01)),
               13: ("value", (0.3, 1e300, 0.01)), 17: ("value", (0.3, 0.2, 1e300)),
               21: ("stamp", -5_000_000_000), 25: ("stamp", (2**31 - 1) * 10**9)}
    with allocate_domain() as domain, Probe(domain) as probe:
        commands = probe.record(tp.TORQUE_COMMAND)
        ctrl = start("controller", domain, tmp_path, mode="realtime", controller=controller)
        try:
            assert ctrl.wait_for_output("taking joint_states", 30), ctrl.output()
            pub = probe.publisher(tp.JOINT_STATES)
            assert probe.wait_until(lambda: pub.get_subscription_count() >= 1, 10)
            expect = []  # (stamp, kind) of every message that must be answered
            for k in range(40):
                kind, what = attacks.get(k, ("good", None))
                t_ns, values = k * MS, good(k)
                if kind == "value":
                    values = what
                elif kind == "stamp":
                    t_ns = what
                pub.publish(restamp(tp.joint_states_msg(tp.SensorSample(0, *values, 0.0)), t_ns))
                if kind != "stamp":  # a refused stamp gets no answer (counted at the end)
                    expect.append((t_ns, kind, values))
                    n = len(expect)
                    assert probe.wait_until(lambda n=n: len(commands) >= n, 10), k
                else:  # the input keeps only the newest sample: wait until this one was seen
                    said = "refused: negative" if t_ns < 0 else "refused: future"
                    assert ctrl.wait_for_output(said, 10), ctrl.output()
            # runtime sets out of range are refused (xi_d = 1e6 gave u = 1.55e38)
            for bad in (1e6, 1e300, -7.0):
                r = probe.set_parameter("controller", "xi_d", bad, timeout=10)
                assert not r.successful and "xi_d" in r.reason
            assert probe.set_parameter("controller", "xi_d", math.pi / 4, timeout=10).successful
        finally:
            assert ctrl.stop() == 0, ctrl.output()
    out = ctrl.log_path.read_text()
    got = [tp.torque_value(m) for _, m in commands]
    assert [t for t, _ in got] == [t for t, _, _ in expect]
    ref = make_controller(controller, sample_period=1e-3)
    for (t_ns, u), (_, kind, values) in zip(got, expect, strict=True):
        assert math.isfinite(u) and abs(u) <= 10.0
        if kind == "value":
            assert u == 0.0  # refused before the law
        else:
            assert u == ref.update(Sample(t_ns / 1e9, *values, t_ns)).u
    assert ref.omega_hat < 1.0 + 1e-3  # the law the node ran never left its nominal range
    assert "implausible sample" in out and "refused: negative" in out and "refused: future" in out
    assert "Traceback" not in out


def test_injector_huge_command_and_negative_stamp(tmp_path):
    """A torque_command of -1.7e308 left the injector as -inf; one stamped -1 s crashed it."""
    with allocate_domain() as domain, Probe(domain) as probe:
        applied = probe.record(tp.TORQUE_APPLIED)
        inj = start("injector", domain, tmp_path, mode="realtime")
        try:
            assert inj.wait_for_output("taking torque_command", 30), inj.output()
            pub = probe.publisher(tp.TORQUE_COMMAND)
            assert probe.wait_until(lambda: pub.get_subscription_count() >= 1, 10)
            sent = [(0, 0.5), (MS, -1.7e308), (2 * MS, 1.7e308), (-10**9, 0.5), (3 * MS, 1e300),
                    (4 * MS, 0.2)]
            for t_ns, u in sent:
                pub.publish(restamp(tp.torque_msg(0, u), t_ns))
                if t_ns < 0:
                    assert inj.wait_for_output("refused: negative", 10), inj.output()
                else:
                    assert probe.wait_until(
                        lambda t=t_ns: any(tp.torque_value(m)[0] == t for _, m in applied), 10)
        finally:
            assert inj.stop() == 0, inj.output()
    values = [tp.torque_value(m) for _, m in applied]
    assert [t for t, _ in values] == [0, MS, 2 * MS, 3 * MS, 4 * MS]
    assert all(math.isfinite(v) and abs(v) <= 10.0 for _, v in values)
    out = inj.log_path.read_text()
    assert "Traceback" not in out and "negative" in out


def test_one_far_future_torque_applied_does_not_latch_the_plants_watchdog(tmp_path):
    """One torque_applied stamped 2^31 s made every real torque "stale" and the watchdog held
    zero for the rest of the run. The probe plays the injector (0.3 N m for every sample) and
    sends the rogue stamp once: the real torques keep being applied."""
    n = 1500
    samples = tmp_path / "samples.npz"
    with allocate_domain() as domain, Probe(domain) as probe:
        pub = probe.publisher(tp.TORQUE_APPLIED)
        sent_rogue = []

        def answer(msg):
            t_ns = tp.ns_from_stamp(msg.header.stamp)
            pub.publish(tp.torque_msg(t_ns, 0.3))
            if t_ns == 300 * MS:
                pub.publish(tp.torque_msg((2**31 - 1) * 10**9, 0.3))
                pub.publish(restamp(tp.torque_msg(0, 0.3), -5 * 10**9))
                sent_rogue.append(t_ns)

        probe.on(tp.JOINT_STATES, answer)
        plant = start("plant", domain, tmp_path, mode="realtime", duration=(n - 1) * 1e-3,
                      samples_file=str(samples), min_subscribers=1,
                      **{"plant.initial_state": "rest", "trips.enabled": False})
        try:
            plant.proc.wait(timeout=120)
        finally:
            plant.kill()
    out = plant.log_path.read_text()
    assert plant.proc.returncode == 0, out
    assert sent_rogue
    varpi = np.load(samples)["varpi"]
    after = varpi[400:]
    # before the fix: zero from the rogue stamp to the end; now the probe's torque holds,
    # but for watchdog periods the loaded machine may cause (counted, not timed)
    assert np.count_nonzero(after == 0.3) > 0.5 * len(after), np.count_nonzero(after == 0.3)
    assert "future" in out


def _plant_against(tmp_path, domain, probe, torque, n=3000, writers=1, **params):
    """A lockstep plant whose torque_applied the probe plays (``writers`` publishers, each
    answering every sample with ``torque``); returns the plant process, status messages."""
    pubs = [probe.publisher(tp.TORQUE_APPLIED) for _ in range(writers)]
    status = probe.record(tp.PLANT_STATUS)

    def answer(msg):
        t_ns = tp.ns_from_stamp(msg.header.stamp)
        for pub in pubs:
            pub.publish(tp.torque_msg(t_ns, torque))

    probe.on(tp.JOINT_STATES, answer)
    plant = start("plant", domain, tmp_path, duration=(n - 1) * 1e-3, min_subscribers=1,
                  **{"plant.initial_state": "rest", **params})
    try:
        plant.proc.wait(timeout=120)
    finally:
        plant.kill()
    probe.wait_until(lambda: len(status) > 0, 5)
    return plant, status


def test_a_diverging_run_trips_the_plant_and_ends_with_exit_3(tmp_path):
    """Under overload real-time DIFTC ran away (xi 28 rad, 202 rad) with nothing to stop it:
    the simulated plant now trips as the driver does, ends the run, and says so on
    plant_status (recorded)."""
    with allocate_domain() as domain, Probe(domain) as probe:
        plant, status = _plant_against(tmp_path, domain, probe, 0.3, mode="lockstep")
    out = plant.log_path.read_text()
    assert plant.proc.returncode == 3, out
    assert "TRIPPED (angle)" in out and "run ended early" in out
    # plant_status is created at the first event: a late-matching reader may miss it, so it
    # is checked when it came (the log line above is on /rosout, which a bag records)
    for _, msg in status:
        values = tp.named_values(msg)[1]
        assert values["tripped"] == 1.0 and values["trip_angle"] == 1.0


def test_held_torque_at_the_limit_trips_and_a_trip_can_hold_instead_of_ending(tmp_path):
    """trips.end_run false: zero torque from the trip on, the run goes on to its end."""
    samples = tmp_path / "samples.npz"
    with allocate_domain() as domain, Probe(domain) as probe:
        plant, status = _plant_against(
            tmp_path, domain, probe, 50.0, n=1500, mode="lockstep", samples_file=str(samples),
            **{"trips.end_run": False, "trips.angle_limit": 1e3,
               "trips.deflection_limit": 1e3, "plausibility.xi_max": 1e4,
               "plausibility.xi_dot_max": 1e4, "plausibility.c_l_max": 1e4,
               "plausibility.d_xi_max": 1e3, "plausibility.d_xi_dot_max": 1e3,
               "plausibility.d_c_l_max": 1e3})
    out = plant.log_path.read_text()
    assert plant.proc.returncode == 0, out
    assert "TRIPPED (torque)" in out and "zero torque until reset_trip" in out
    varpi = np.load(samples)["varpi"]
    k = int(np.argmax(varpi == 0.0))
    assert 499 <= k <= 501 and np.all(varpi[k:] == 0.0)  # 0.5 s at the limit, then nothing
    assert np.all(varpi[:k] == 10.0)  # clipped to the actuator's limit before


def test_a_second_torque_applied_writer_stops_the_plant_with_exit_4(tmp_path):
    """A second controller made the plant sit at +-10 N m and run_graph exited 0."""
    with allocate_domain() as domain, Probe(domain) as probe:
        plant, status = _plant_against(tmp_path, domain, probe, 0.01, writers=2,
                                       mode="lockstep", **{"trips.enabled": False})
    out = plant.log_path.read_text()
    assert plant.proc.returncode == 4, out
    assert out.count(f"publishers on {tp.TORQUE_APPLIED}") == 1  # said once
    assert all(tp.named_values(m)[1]["exit_code"] == 4.0 for _, m in status)


@pytest.mark.parametrize("node, topic", [("controller", tp.JOINT_STATES),
                                         ("injector", tp.TORQUE_COMMAND)])
def test_a_second_writer_on_a_relays_input_ends_it_with_exit_4(tmp_path, node, topic):
    """A second plant made the controller reset itself 2936 times; a second controller made
    the injector count 5875 repeats, with no warning. Two probe publishers each write their
    own timeline: the relay says so once and ends (exit 4); the plant's watchdog then zeroes
    the torque."""
    with allocate_domain() as domain, Probe(domain) as probe:
        probe.record(tp.TORQUE_COMMAND if node == "controller" else tp.TORQUE_APPLIED)
        proc = start(node, domain, tmp_path, mode="realtime")
        try:
            ready = "taking joint_states" if node == "controller" else "taking torque_command"
            assert proc.wait_for_output(ready, 30), proc.output()
            pubs = [probe.publisher(topic), probe.publisher(topic)]
            assert probe.wait_until(lambda: all(p.get_subscription_count() for p in pubs), 10)
            sent = 0
            while proc.proc.poll() is None and sent < 2000:
                for i, pub in enumerate(pubs):  # two timelines, 0.5 s apart
                    t_ns = (sent + 500 * i) * MS
                    msg = (tp.joint_states_msg(tp.SensorSample(t_ns, 0.3, 0.0, 0.0, 0.0))
                           if node == "controller" else tp.torque_msg(t_ns, 0.1))
                    pub.publish(msg)
                sent += 1
                probe.wait_until(lambda: False, 0.002)
            proc.proc.wait(timeout=10)
        finally:
            proc.kill()
    out = proc.log_path.read_text()
    assert proc.proc.returncode == 4, out
    assert out.count(f"2 publishers on {topic}") == 1


def test_a_stall_is_not_replayed(tmp_path):
    """After a 2 s SIGSTOP of the plant about 2000 missed ticks ran back to back (1 in 3
    runs diverged). The probe answers every sample with 0.1 N m; the plant is stopped for
    1 s: it re-anchors its deadlines (one late tick, not a thousand), applies zero torque
    until a fresh command, counts the stall and says so."""
    import json
    import os
    import signal

    n = 2000
    samples = tmp_path / "samples.npz"
    with allocate_domain() as domain, Probe(domain) as probe:
        pub = probe.publisher(tp.TORQUE_APPLIED)
        seen = []

        def answer(msg):
            t_ns = tp.ns_from_stamp(msg.header.stamp)
            seen.append(t_ns)
            pub.publish(tp.torque_msg(t_ns, 0.1))

        probe.on(tp.JOINT_STATES, answer)
        plant = start("plant", domain, tmp_path, mode="realtime", duration=(n - 1) * 1e-3,
                      samples_file=str(samples), min_subscribers=1,
                      **{"plant.initial_state": "rest", "trips.enabled": False,
                         "watchdog_timeout": 5.0})
        try:
            assert probe.wait_until(lambda: len(seen) > 300, 60)
            os.kill(plant.proc.pid, signal.SIGSTOP)
            probe.wait_until(lambda: False, 1.0)
            os.kill(plant.proc.pid, signal.SIGCONT)
            plant.proc.wait(timeout=120)
        finally:
            plant.kill()
    out = plant.log_path.read_text()
    assert plant.proc.returncode == 0, out
    assert "stall:" in out and "deadlines re-anchored" in out
    d = np.load(samples)
    stats = json.loads(str(d["stats"]))
    assert stats["stalls"] >= 1
    late = d["tick_late_ns"]
    # replayed, every missed tick would be late by up to the stall (hundreds of them)
    assert np.count_nonzero(late > 200 * MS) <= stats["stalls"], np.count_nonzero(late > 200 * MS)
    varpi = d["varpi"]
    k = int(np.argmax(late > 200 * MS))
    assert varpi[k] == 0.0  # the tick after the stall: zero torque, not the stale command


def test_a_starved_controller_integrates_real_gaps_and_holds_across_long_ones(tmp_path):
    """Issue 10: under load the controller warned that samples came 2-5 ms apart, then kept
    stepping its adaptive laws by the nominal period. The probe starves it deterministically
    (dropped samples, a burst, a 20-period hole): every answer equals the law integrating
    over the stamps' real gaps and holding across the hole (max_sample_gap, 5 periods)."""
    stamps = list(range(0, 50)) + list(range(52, 80, 3)) + list(range(80, 90)) \
        + list(range(110, 140))  # dropped (3-period gaps), then a 20-period hole
    with allocate_domain() as domain, Probe(domain) as probe:
        commands = probe.record(tp.TORQUE_COMMAND)
        ctrl = start("controller", domain, tmp_path, mode="realtime", controller="diftc")
        try:
            assert ctrl.wait_for_output("taking joint_states", 30), ctrl.output()
            pub = probe.publisher(tp.JOINT_STATES)
            assert probe.wait_until(lambda: pub.get_subscription_count() >= 1, 10)
            for i, k in enumerate(stamps):
                pub.publish(tp.joint_states_msg(tp.SensorSample(
                    k * MS, 0.3 + 0.002 * k, 0.5, 0.01, 0.0)))
                assert probe.wait_until(lambda i=i: len(commands) > i, 10), k
        finally:
            assert ctrl.stop() == 0, ctrl.output()
    ref = make_controller("diftc", sample_period=1e-3)
    nominal = make_controller("diftc", sample_period=1e-3)  # the old rule: one period a step
    differs = 0
    for i, (k, (_, msg)) in enumerate(zip(stamps, commands, strict=True)):
        t_ns, u = tp.torque_value(msg)
        assert t_ns == k * MS
        assert u == ref.update(Sample(k * 1e-3, 0.3 + 0.002 * k, 0.5, 0.01, k * MS)).u
        differs += u != nominal.update(Sample(i * 1e-3, 0.3 + 0.002 * k, 0.5, 0.01, i * MS)).u
    assert ref.held == 1 and differs > 0  # the hole was held; the gaps were not one period
    assert "hold across gaps" in ctrl.log_path.read_text()
