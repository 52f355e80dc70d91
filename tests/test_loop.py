"""The in-process loop (flexlink_bringup loop) as an installed process over DDS.

* lockstep: bit-identical to flexlink_study.closed_loop.run, and every loop topic carries
  each stamp exactly once, with the offline values;
* its bag is the three-process graph's bag: the same topics, types, counts and stamps;
* while it runs in real time, ``ros2 param set`` on /flexlink/controller and
  /flexlink/injector is applied between two ticks (one switch, at one sample, nothing
  lost), and a bad value is refused;
* a bad parameter stops it at start (exit 2), naming it.

No timing is asserted: counts, stamps and values only.
"""

import math

import numpy as np
import pytest
from probe import Probe
from ros_harness import NodeProcess, allocate_domain
from test_nodes_lockstep import (
    DURATION,
    PERIOD_NS,
    N,
    assert_equals_offline,
    assert_topics_as_offline,
)
from test_nodes_lockstep import start as start_node

from flexlink_common import topics as tp

LOOP_TOPICS = (tp.JOINT_STATES, tp.TORQUE_COMMAND, tp.TORQUE_APPLIED, tp.CONTROLLER_STATE,
               tp.FAULT_STATE)


def start_loop(domain, log_dir, *args, tag="loop"):
    return NodeProcess("flexlink_bringup", "loop", list(args), domain, log_dir, tag=tag)


def finish(proc, timeout=120):
    proc.proc.wait(timeout=timeout)
    assert proc.proc.returncode == 0, proc.output()
    return proc.output()


def test_lockstep_loop_equals_offline_and_publishes_every_sample_once(tmp_path):
    samples = tmp_path / "samples.npz"
    with allocate_domain() as domain, Probe(domain) as probe:
        seen = {t: probe.record(t) for t in LOOP_TOPICS}
        loop = start_loop(domain, tmp_path, "--mode", "lockstep", "--duration", str(DURATION),
                          "--samples-file", str(samples), "--min-subscribers", "2")
        try:
            out = finish(loop)
        finally:
            loop.kill()
        probe.wait_until(lambda: all(len(v) >= N for v in seen.values()), 10)
        assert {t: len(v) for t, v in seen.items()} == dict.fromkeys(seen, N), out
    d = np.load(samples)
    ref = assert_equals_offline(d, "diftc")
    assert np.array_equal(d["xi"], ref.xi) and np.array_equal(d["c_l"], ref.c_l)
    assert_topics_as_offline(seen, ref)


def bag_layout(path):
    """What a bag of the graph is made of: {topic: (type, count, header stamps)} of the
    contract's topics (/flexlink/..., /clock; not /rosout, whose text differs)."""
    from flexlink_common.cdr import stamp_ns
    from flexlink_record.reader import BagReader

    b = BagReader(path)
    assert not b.warnings, b.warnings
    wanted = [t for t in b.topics if t.startswith(tp.NAMESPACE + "/") or t == tp.CLOCK]
    stamps = {t: [] for t in wanted}
    for m in b.messages(wanted):
        stamps[m.topic].append(stamp_ns(m.data))  # every type here starts with a stamp
    return {t: (b.topics[t].type, b.topics[t].message_count, sorted(stamps[t]))
            for t in wanted}


def test_a_bag_of_the_loop_is_a_bag_of_the_three_process_graph(tmp_path):
    """Both layouts recorded in lockstep: same topics, types, counts, stamps."""
    layouts = {}
    for layout in ("three_process", "in_process"):
        d = tmp_path / layout
        d.mkdir()
        bag = d / "run.mcap"
        with allocate_domain() as domain:
            rec = NodeProcess("flexlink_record", "recorder", ["--output", str(bag)], domain, d)
            procs = [rec]
            try:
                assert rec.wait_for_output("ready", 60), rec.output()
                if layout == "in_process":
                    # the recorder is an observer: every topic waits for it
                    main = start_loop(domain, d, "--mode", "lockstep", "--duration", "0.3",
                                      "--observers", "1")
                    procs.append(main)
                else:
                    # each node waits for the recorder on its outputs (a 0.3 s lockstep run
                    # is over in ~50 ms: without the wait the bag missed its start)
                    procs += [start_node("injector", domain, d, observers=1),
                              start_node("controller", domain, d, observers=1)]
                    main = start_node("plant", domain, d, duration=0.3, min_subscribers=2,
                                      observers=1)
                    procs.append(main)
                finish(main)
                for p in procs[1:-1]:
                    assert p.stop() == 0, p.output()
                assert rec.stop(30) == 0, rec.output()
            finally:
                for p in procs:
                    p.kill()
        layouts[layout] = bag_layout(bag)
    a, b = layouts["three_process"], layouts["in_process"]
    loop_topics = {f"{tp.NAMESPACE}/{t}" for t in LOOP_TOPICS}
    assert loop_topics <= set(a)
    assert set(a) == set(b)
    for topic in a:
        assert a[topic][:2] == b[topic][:2], topic
        assert a[topic][2] == b[topic][2], topic


def test_parameters_set_while_the_real_time_loop_runs_apply_between_two_ticks(tmp_path):
    with allocate_domain() as domain, Probe(domain) as probe:
        states = probe.record(tp.CONTROLLER_STATE)
        faults = probe.record(tp.FAULT_STATE)
        js = probe.record(tp.JOINT_STATES)
        loop = start_loop(domain, tmp_path, "--mode", "realtime", "--duration", "4",
                          "--min-subscribers", "2",
                          "--param", "injector:faults.kind:=intervals",
                          "--param", "injector:faults.intervals.t_s:=[0.0]",
                          "--param", "injector:faults.intervals.t_e:=[100.0]")
        try:
            assert loop.wait_for_output("sample 0 goes out", 60), loop.output()
            assert probe.wait_until(lambda: len(states) > 200, 30)
            assert probe.set_parameter("controller", "xi_d", 0.25).successful
            r = probe.set_parameter("controller", "xi_d", math.nan)
            assert not r.successful and "xi_d" in r.reason
            r = probe.set_parameter("controller", "controller", "pdc")
            # read-only by its descriptor (controller_params.RUNTIME): rclpy names it
            assert not r.successful and "read-only parameter: controller" in r.reason
            assert probe.set_parameter("injector", "faults.enabled", False).successful
            assert not probe.set_parameter("injector", "faults.enabled", 3).successful
            out = finish(loop)
        finally:
            loop.kill()
        n = 4001
        assert probe.wait_until(lambda: min(len(states), len(faults), len(js)) >= n, 20)
        assert (len(states), len(faults), len(js)) == (n, n, n), out
    stamps = [tp.ns_from_stamp(m.header.stamp) for _, m in states]
    assert stamps == list(range(0, n * PERIOD_NS, PERIOD_NS))
    xi_d = [tp.named_values(m)[1]["xi_d"] for _, m in states]
    switch = xi_d.index(0.25)  # one switch, from one sample on
    assert set(xi_d[:switch]) == {math.pi / 4} and set(xi_d[switch:]) == {0.25}
    active = [tp.named_values(m)[1]["active"] for _, m in faults]
    off = active.index(0.0)
    assert set(active[:off]) == {1.0} and set(active[off:]) == {0.0}
    assert "xi_d set to 0.25" in out and "faults switched off" in out


@pytest.mark.parametrize("args,names", [
    (["--param", "controller:gains.k_p:=-1.0"], "k_p"),
    (["--param", "plant:busy_wait:=0.5"], "busy_wait"),
    (["--param", "injector:faults.kind:=sometimes"], "kind"),
])
def test_a_bad_parameter_stops_the_loop_at_start(tmp_path, args, names):
    with allocate_domain() as domain:
        loop = start_loop(domain, tmp_path, "--mode", "lockstep", "--duration", "0.1", *args)
        try:
            loop.proc.wait(timeout=60)
        finally:
            loop.kill()
    assert loop.proc.returncode == 2, loop.output()
    assert names in loop.output()
