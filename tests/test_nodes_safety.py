"""Bad input never reaches the link: bad parameters stop a node at start, naming them;
non-finite or out-of-range torques are zeroed or clipped, counted and logged.

The nodes run as installed processes; a Probe (an rclpy context of the test's own) stands
in for the missing nodes of the loop and sends the bad values.
"""

import json
import math
import subprocess

import numpy as np
import pytest
from probe import Probe
from ros_harness import NodeProcess, allocate_domain, executable, ros_env

from flexlink_bringup import graph
from flexlink_common import topics as tp

LIMIT = 10.0  # plant.yaml's torque_limit


def start(name, domain, log_dir, mode="lockstep", **params):
    s = graph.spec(name)
    return NodeProcess(s.package, s.executable, graph.ros_args(s, mode, params=params), domain,
                       log_dir)


BAD = [  # (node, extra ros args, text the message must contain)
    ("controller", ["-p", "controller:=nope"], "'nope'"),
    ("controller", ["-p", "controller:=pdc", "-p", "pdc.k_p:=-1.0"], "k_p"),
    ("controller", ["-p", "diftc.eta:=-2.0"], "eta"),
    ("controller", ["-p", "diftc.k_p:=1.0"], "diftc.k_p"),  # not a gain of diftc
    ("plant", ["-p", "plant.n_elements:=2"], "n_elements"),
    ("plant", ["-p", "plant.period:=-0.001"], "period"),
    ("plant", ["-p", "mode:=fast"], "mode"),
    ("plant", ["-p", "bogus:=1"], "bogus"),
    ("plant", ["--params-file", "/nonexistent/plant.yaml"], "/nonexistent/plant.yaml"),
    ("injector", ["-p", "faults.kind:=sometimes"], "sometimes"),
    ("injector", ["-p", "deadzone.d_r:=-1.0"], "d_r"),
    ("injector", ["-p", "faults.kind:=stuck", "-p", "faults.stuck.t_e:=[0.5]"], "t_s < t_e"),
]


def test_bad_parameters_stop_the_node_at_start_naming_them(tmp_path):
    """All at once (each ends before it talks to anyone); exit 2 and the name in the message."""
    with allocate_domain() as domain:
        procs = []
        for name, extra, _ in BAD:
            s = graph.spec(name)
            args = graph.ros_args(s, "realtime")
            if extra[0] == "--params-file":
                args = ["--ros-args", *extra]
            else:
                args += extra
            procs.append(subprocess.Popen([str(executable(s.package, s.executable)), *args],
                                          env=ros_env(domain), stdout=subprocess.PIPE,
                                          stderr=subprocess.STDOUT, text=True))
        results = [p.communicate(timeout=60) for p in procs]
    for (name, extra, text), p, (out, _) in zip(BAD, procs, results, strict=True):
        assert p.returncode == 2, (name, extra, out)
        assert text in out and "configuration error" in out, (name, extra, out)


BAD_TORQUES = [math.nan, math.inf, -math.inf, 1e6, -1e6, 0.3]


def test_bad_torque_applied_is_never_applied(tmp_path):
    """The probe plays the injector and answers samples with NaN, ±inf and ±1e6 N·m."""
    n = 121
    samples = tmp_path / "samples.npz"
    with allocate_domain() as domain, Probe(domain) as probe:
        pub = probe.publisher(tp.TORQUE_APPLIED)

        def answer(msg):
            t_ns = tp.ns_from_stamp(msg.header.stamp)
            pub.publish(tp.torque_msg(t_ns, BAD_TORQUES[(t_ns // 1_000_000) % 6]))

        probe.on(tp.JOINT_STATES, answer)
        plant = start("plant", domain, tmp_path, duration=(n - 1) * 1e-3,
                      samples_file=str(samples))
        try:
            plant.proc.wait(timeout=60)
        finally:
            plant.kill()
    out = plant.log_path.read_text()
    assert plant.proc.returncode == 0, out
    d = np.load(samples)
    assert len(d["xi"]) == n and np.all(np.isfinite(d["xi"])) and np.all(np.isfinite(d["c_l"]))
    varpi = d["varpi"]
    assert np.all(np.isfinite(varpi)) and np.max(np.abs(varpi)) <= LIMIT
    sent = [BAD_TORQUES[k % 6] for k in range(n)]
    expected = [0.0 if not math.isfinite(v) else max(-LIMIT, min(LIMIT, v)) for v in sent]
    assert varpi.tolist() == expected
    stats = json.loads(str(d["stats"]))
    assert stats["nonfinite"] == sum(not math.isfinite(v) for v in sent)
    assert stats["clipped"] == sum(math.isfinite(v) and abs(v) > LIMIT for v in sent)
    assert "nonfinite" in out and "clipped" in out


def test_bad_torque_command_is_never_applied(tmp_path):
    """The probe plays the controller; the injector zeroes non-finite commands and keeps
    what it applies inside the actuator's range (torque_limit), before the plant's own clip."""
    n = 121
    samples = tmp_path / "samples.npz"
    with allocate_domain() as domain, Probe(domain) as probe:
        pub = probe.publisher(tp.TORQUE_COMMAND)
        applied = probe.record(tp.TORQUE_APPLIED)

        def answer(msg):
            t_ns = tp.ns_from_stamp(msg.header.stamp)
            pub.publish(tp.torque_msg(t_ns, BAD_TORQUES[(t_ns // 1_000_000) % 6]))

        probe.on(tp.JOINT_STATES, answer)
        injector = start("injector", domain, tmp_path, **{"faults.enabled": False})
        plant = start("plant", domain, tmp_path, duration=(n - 1) * 1e-3,
                      samples_file=str(samples), min_subscribers=1)
        try:
            plant.proc.wait(timeout=60)
            assert injector.stop() == 0
        finally:
            plant.kill()
            injector.kill()
        probe.wait_until(lambda: len(applied) >= n, 5)
    inj_out = injector.log_path.read_text()
    assert plant.proc.returncode == 0, plant.log_path.read_text()
    got = [tp.torque_value(m) for _, m in applied]  # (stamp, value) of every answer
    values = [v for _, v in got]
    # every sample answered; a sample the plant re-sent (lockstep_resend, a slow start) is
    # answered again with the injector's cached answer, the same value
    by_stamp: dict[int, set[float]] = {}
    for t_ns, v in got:
        by_stamp.setdefault(t_ns, set()).add(v)
    assert sorted(by_stamp) == [k * 1_000_000 for k in range(n)], len(got)
    assert all(len(vs) == 1 for vs in by_stamp.values())
    assert all(math.isfinite(v) for v in values)
    assert max(abs(v) for v in values) <= LIMIT
    d = np.load(samples)
    assert np.all(np.isfinite(d["varpi"])) and np.max(np.abs(d["varpi"])) <= LIMIT
    assert np.all(np.isfinite(d["xi"])) and np.all(np.isfinite(d["c_l"]))
    nonfinite = sum(not math.isfinite(BAD_TORQUES[k % 6]) for k in range(n))
    assert "non-finite torque_command" in inj_out and f"'nonfinite': {nonfinite}" in inj_out
    assert "clipped" not in json.loads(str(d["stats"]))  # nothing out of range reached it


@pytest.fixture
def controller_alone(tmp_path):
    with allocate_domain() as domain, Probe(domain) as probe:
        commands = probe.record(tp.TORQUE_COMMAND)
        states = probe.record(tp.CONTROLLER_STATE)
        ctrl = start("controller", domain, tmp_path, mode="realtime", controller="bc",
                     sample_timeout=0.3)
        try:
            assert ctrl.wait_for_output("taking joint_states", 30), ctrl.output()
            yield probe, ctrl, commands, states
        finally:
            ctrl.stop()


def test_controller_survives_bad_samples_and_silence_and_takes_xi_d(controller_alone):

    from flexlink_control.base import Sample
    from flexlink_control.factory import make_controller

    probe, ctrl, commands, states = controller_alone
    pub = probe.publisher(tp.JOINT_STATES)
    assert probe.wait_until(lambda: pub.get_subscription_count() >= 1, 10)
    good = [(0.01 * k, 0.1, 0.001 * k) for k in range(20)]
    bad = {3: (math.nan, 0.1, 0.0), 7: (0.0, math.inf, 0.0), 11: (0.0, 0.0, -math.inf)}
    sent = []
    for k in range(20):
        xi, xi_dot, c_l = bad.get(k, good[k])
        sent.append((k, xi, xi_dot, c_l))
        # one at a time, as the lockstep plant does (the controller keeps only the newest)
        pub.publish(tp.joint_states_msg(tp.SensorSample(k * 1_000_000, xi, xi_dot, c_l, 0.0)))
        assert probe.wait_until(lambda k=k: len(commands) > k, 10)
    ref = make_controller("bc", sample_period=1e-3)
    for (k, xi, xi_dot, c_l), (_, msg) in zip(sent, commands, strict=True):
        t_ns, u = tp.torque_value(msg)
        assert t_ns == k * 1_000_000
        if k in bad:
            assert u == 0.0
        else:  # the bad samples did not poison the law
            assert u == ref.update(Sample(k * 1e-3, xi, xi_dot, c_l)).u
    assert probe.wait_until(lambda: len(states) >= 17, 5)
    assert sorted(tp.ns_from_stamp(m.header.stamp) // 1_000_000 for _, m in states) == [
        k for k in range(20) if k not in bad]
    assert "unusable sample" in ctrl.output()

    # silence, said once; then samples again, said once
    assert ctrl.wait_for_output("no joint_states for", 10)
    pub.publish(tp.joint_states_msg(tp.SensorSample(20_000_000, 0.0, 0.0, 0.0, 0.0)))
    assert ctrl.wait_for_output("joint_states resumed", 10)
    assert ctrl.output().count("no joint_states for") == 1

    # xi_d while running: a number is taken, the rest refused
    def set_param(name, value):
        return probe.set_parameter("controller", name, value, timeout=10)

    assert set_param("xi_d", 0.5).successful
    assert not set_param("xi_d", math.nan).successful
    assert not set_param("xi_d", "north").successful
    r = set_param("controller", "pdc")
    # read-only by its descriptor (controller_params.RUNTIME): rclpy refuses it, naming it
    assert not r.successful and "read-only parameter: controller" in r.reason
    n_states = len(states)
    pub.publish(tp.joint_states_msg(tp.SensorSample(21_000_000, 0.0, 0.0, 0.0, 0.0)))
    assert probe.wait_until(lambda: len(states) > n_states, 10)
    assert tp.named_values(states[-1][1])[1]["xi_d"] == 0.5
