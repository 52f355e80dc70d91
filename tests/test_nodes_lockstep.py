"""Lockstep through the three node processes equals the offline study, sample for sample.

The installed plant, controller and injector run as processes over DDS on a domain of
their own, with the shipped parameter files, in lockstep for DURATION s of sample time
(past the first fault interval (0, 1) of scenario (40) and both its ends). The plant
writes every sample it published; flexlink_study.closed_loop.run gives the same scenario
offline; ξ and c_l must agree to 1e-9 at every sample (in fact they are bit-identical).
"""

import math

import numpy as np
import pytest
from probe import Probe
from ros_harness import NodeProcess, allocate_domain

from flexlink_bringup import graph
from flexlink_common import topics as tp
from flexlink_study.closed_loop import Scenario, run

DURATION = 1.25
PERIOD_NS = 1_000_000
N = round(DURATION * 1e9 / PERIOD_NS) + 1


def start(name, domain, log_dir, mode="lockstep", tag=None, **params):
    s = graph.spec(name)
    return NodeProcess(s.package, s.executable, graph.ros_args(s, mode, params=params), domain,
                       log_dir, tag=tag)


def run_lockstep(tmp_path, domain, controller, **plant_params):
    """Start injector, controller, plant; wait for the plant to end; stop the others."""
    samples = tmp_path / "samples.npz"
    procs = [start("injector", domain, tmp_path),
             start("controller", domain, tmp_path, controller=controller),
             start("plant", domain, tmp_path, duration=DURATION, samples_file=str(samples),
                   **plant_params)]
    try:
        plant = procs[-1]
        plant.proc.wait(timeout=120)
        assert plant.proc.returncode == 0, plant.output()
        for p in procs[:-1]:
            assert p.stop() == 0, p.log_path.read_text()
    finally:
        for p in procs:
            p.kill()
    return np.load(samples), {p.tag: p.log_path.read_text() for p in procs}


def assert_equals_offline(d, controller):
    ref = run(Scenario(controller=controller, duration=DURATION))
    assert len(ref.t) == N and len(d["t_ns"]) == N
    assert ref.fault_active.any() and not ref.fault_active.all()  # both ends of (0, 1)
    np.testing.assert_array_equal(d["t_ns"], np.arange(N) * PERIOD_NS)
    assert np.max(np.abs(d["xi"] - ref.xi)) <= 1e-9
    assert np.max(np.abs(d["c_l"] - ref.c_l)) <= 1e-9
    assert np.max(np.abs(d["varpi"] - ref.varpi)) <= 1e-9
    return ref


@pytest.mark.parametrize("controller", ["pdc", "bc", "ftc"])
def test_lockstep_graph_equals_offline_study(tmp_path, controller):
    with allocate_domain() as domain:
        d, logs = run_lockstep(tmp_path, domain, controller)
    assert_equals_offline(d, controller)
    assert "resent" not in str(d["stats"]), logs["plant"]


def test_lockstep_diftc_loses_and_duplicates_nothing(tmp_path):
    """DIFTC, with a probe on every loop topic: each stamp exactly once, values as offline."""
    with allocate_domain() as domain, Probe(domain) as probe:
        seen = {t: probe.record(t) for t in (tp.TORQUE_COMMAND, tp.TORQUE_APPLIED,
                                             tp.CONTROLLER_STATE, tp.FAULT_STATE)}
        procs = []
        try:
            procs = [start("injector", domain, tmp_path), start("controller", domain, tmp_path)]
            assert probe.wait_until(lambda: all(
                s.get_publisher_count() >= 1 for s in probe.node.subscriptions), 30)
            # the plant waits for this second joint_states subscriber
            seen[tp.JOINT_STATES] = probe.record(tp.JOINT_STATES)
            d, logs = run_lockstep_with(procs, tmp_path, domain)
        finally:
            for p in procs:
                p.kill()
        probe.wait_until(lambda: all(len(v) >= N for v in seen.values()), 10)
        assert {t: len(v) for t, v in seen.items()} == dict.fromkeys(seen, N)
    ref = assert_equals_offline(d, "diftc")
    assert_topics_as_offline(seen, ref)
    xi_d = {tp.named_values(m)[1]["xi_d"] for _, m in seen[tp.CONTROLLER_STATE]}
    assert xi_d == {math.pi / 4}


def assert_topics_as_offline(seen, ref):
    """Each topic a probe recorded carries every stamp once, with the offline values."""
    for topic, msgs in seen.items():
        stamps = [tp.ns_from_stamp(m.header.stamp) for _, m in msgs]
        assert stamps == list(range(0, N * PERIOD_NS, PERIOD_NS)), topic
    u = np.array([tp.named_values(m)[1]["u"] for _, m in seen[tp.CONTROLLER_STATE]])
    U = np.array([tp.named_values(m)[1]["U"] for _, m in seen[tp.FAULT_STATE]])
    cmd = np.array([tp.torque_value(m)[1] for _, m in seen[tp.TORQUE_COMMAND]])
    assert np.array_equal(u, ref.u) and np.array_equal(cmd, ref.u)
    assert np.array_equal(U, ref.U)
    if tp.TORQUE_APPLIED in seen:
        applied = np.array([tp.torque_value(m)[1] for _, m in seen[tp.TORQUE_APPLIED]])
        assert np.array_equal(applied, ref.varpi)
    if tp.JOINT_STATES in seen:
        xi = np.array([tp.sensor_sample(m).xi for _, m in seen[tp.JOINT_STATES]])
        assert np.array_equal(xi, ref.xi)


def run_lockstep_with(procs, tmp_path, domain):
    samples = tmp_path / "samples.npz"
    plant = start("plant", domain, tmp_path, duration=DURATION, samples_file=str(samples),
                  min_subscribers=2)
    procs.append(plant)
    plant.proc.wait(timeout=120)
    assert plant.proc.returncode == 0, plant.output()
    for p in procs[:-1]:
        assert p.stop() == 0, p.log_path.read_text()
    return np.load(samples), {p.tag: p.log_path.read_text() for p in procs}


def test_lockstep_survives_an_injector_restart_and_still_equals_offline(tmp_path):
    """Kill the injector mid-run: the plant re-sends the unanswered sample until a new
    injector answers it; the controller answers the repeat without stepping twice, so the
    run is still the offline one, sample for sample."""
    samples = tmp_path / "samples.npz"
    with allocate_domain() as domain:
        injector = start("injector", domain, tmp_path)
        procs = [injector, start("controller", domain, tmp_path)]
        plant = start("plant", domain, tmp_path, duration=DURATION, samples_file=str(samples),
                      lockstep_resend=0.2)
        procs.append(plant)
        try:
            assert plant.wait_for_output("graph matched", 60), plant.output()
            injector.wait_for_output("never printed", 0.3)
            injector.kill()
            assert plant.wait_for_output("published again", 30) or plant.proc.poll() == 0
            procs.append(start("injector", domain, tmp_path, tag="injector-again"))
            plant.proc.wait(timeout=120)
            assert plant.proc.returncode == 0, plant.log_path.read_text()
            for p in procs[1:]:
                if p is not plant:
                    assert p.stop() == 0, p.log_path.read_text()
        finally:
            for p in procs:
                p.kill()
    d = np.load(samples)
    assert_equals_offline(d, "diftc")
    stats = str(d["stats"])
    if plant.log_path.read_text().count("published again"):
        assert "resent" in stats
