"""Real time: the plant ticks on its own; killing the injector trips the watchdog (zero
torque within the watchdog time), restarting it resumes the loop.

Wall-clock durations are never asserted: the test waits for answers (a probe counts
torque_applied), and bounds are counted in the plant's own ticks.
"""

import json

import numpy as np
from probe import Probe
from ros_harness import NodeProcess, allocate_domain

from flexlink_bringup import graph
from flexlink_common import topics as tp

WATCHDOG = 0.1  # s
WATCHDOG_TICKS = 100
PERIOD_NS = 1_000_000
ANSWERS = 300  # torque_applied seen by a probe before the kill, and again after the restart


def start(name, domain, log_dir, tag=None, **params):
    s = graph.spec(name)
    return NodeProcess(s.package, s.executable, graph.ros_args(s, "realtime", params=params),
                       domain, log_dir, tag=tag)


def test_killing_the_injector_trips_the_watchdog_and_restarting_it_resumes(tmp_path):
    samples = tmp_path / "samples.npz"
    with allocate_domain() as domain, Probe(domain) as probe:
        applied = probe.record(tp.TORQUE_APPLIED)
        injector = start("injector", domain, tmp_path)
        controller = start("controller", domain, tmp_path)
        # trips off: under load real-time DIFTC can run away (issue 10) and trip the plant
        # (its own test is in test_nodes_attacks); this one is about the watchdog
        plant = start("plant", domain, tmp_path, samples_file=str(samples),
                      watchdog_timeout=WATCHDOG, **{"trips.enabled": False})
        procs = [injector, controller, plant]
        try:
            assert plant.wait_for_output("graph matched", 60), plant.output()
            assert injector.wait_for_output("taking torque_command", 30)
            controller_log = controller.output()
            assert "taking joint_states" in controller_log
            # the whole loop runs: counted in answers, not in seconds (a busy machine is
            # slower, not different)
            assert probe.wait_until(lambda: len(applied) >= ANSWERS, 120), len(applied)
            injector.kill()
            assert plant.wait_for_output("watchdog: no torque_applied", 30), plant.output()
            again = start("injector", domain, tmp_path, tag="injector-again")
            procs.append(again)
            assert plant.wait_for_output("watchdog released", 60), plant.output()
            assert again.wait_for_output("taking torque_command", 5)
            n = len(applied)
            assert probe.wait_until(lambda: len(applied) >= n + ANSWERS, 120), len(applied)
            assert plant.stop() == 0, plant.log_path.read_text()
            for p in (controller, again):
                assert p.stop() == 0, p.log_path.read_text()
        finally:
            for p in procs:
                p.kill()
    d = np.load(samples)
    tripped, on_time, varpi = d["tripped"], d["on_time"], d["varpi"][: len(d["tripped"])]
    assert tripped.any() and np.all(varpi[tripped] == 0.0)
    # the outage: the longest run of tripped ticks (a loaded machine may add short ones)
    edges = np.flatnonzero(np.diff(np.concatenate(([0], tripped.astype(int), [0]))))
    runs = list(zip(edges[::2], edges[1::2] - 1, strict=True))
    first, last = max(runs, key=lambda r: r[1] - r[0])
    # each answer the plant took, as the period in which it arrived (the plant's ticks)
    arrived = (d["latency_stamp_ns"] + d["latency_ns"]) / PERIOD_NS
    before = arrived[arrived < first]
    assert len(before) > ANSWERS // 3  # the loop was whole before the kill
    # zero torque within the watchdog time of the last answer taken: tick i-1 did not trip,
    # so its time (>= its deadline, i periods from the start) was within the watchdog of it
    assert first <= before.max() + WATCHDOG_TICKS + 1
    after = arrived[arrived > last + 1]
    assert len(after) > ANSWERS // 3  # the loop resumed: answers taken again
    assert np.all(np.isfinite(d["xi"])) and np.all(np.isfinite(d["c_l"]))
    stats = json.loads(str(d["stats"]))
    assert stats["trips"] == len(runs) and stats["late"] >= last - first + 1
    assert stats["on_time"] + stats["late"] == len(on_time)
