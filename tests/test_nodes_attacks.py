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


def _set_param(probe, node, name, value):
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter

    cli = probe.node.create_client(SetParameters, f"/flexlink/{node}/set_parameters")
    assert cli.wait_for_service(timeout_sec=10)
    req = SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
    fut = cli.call_async(req)
    assert probe.wait_until(fut.done, 10)
    return fut.result().results[0]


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
                r = _set_param(probe, "controller", "xi_d", bad)
                assert not r.successful and "xi_d" in r.reason
            assert _set_param(probe, "controller", "xi_d", math.pi / 4).successful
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
                      **{"plant.initial_state": "rest"})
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
