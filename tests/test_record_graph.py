"""The recorder in the graph (run_graph --record): nothing lost, the offline study's numbers.

* lockstep: every topic's count in the bag equals what its node published (each node says
  how many at its end), and the bag, read as a RunData, gives the offline study of the same
  scenario: ξ and c_l to 1e-9 at every sample, the same metrics;
* real time at 1 kHz: the same count equality, with the loop at full speed.
"""

from __future__ import annotations

import ast
import json
import math
import re
import subprocess

import numpy as np
from ros_harness import allocate_domain, executable, ros_env

from flexlink_record.reader import BagReader
from flexlink_record.rundata_bag import run_data
from flexlink_study.closed_loop import Scenario, run
from flexlink_study.metrics import compute_metrics

FAST = ("joint_states", "torque_command", "torque_applied", "controller_state",
        "fault_state")


def run_graph(tmp_path, mode: str, duration: float, *extra: str) -> tuple:
    bag = tmp_path / f"{mode}.mcap"
    logs = tmp_path / "logs"
    with allocate_domain() as domain:
        p = subprocess.run(
            [str(executable("flexlink_bringup", "run_graph")), "--mode", mode, "--duration",
             str(duration), "--record", str(bag), "--domain-id", str(domain), "--quiet",
             "--log-dir", str(logs), *extra],
            capture_output=True, text=True, timeout=240, env=ros_env(domain))
    assert p.returncode == 0, p.stdout + p.stderr
    return bag, {f.stem: f.read_text() for f in logs.iterdir()}


def published(logs: dict[str, str]) -> dict[str, int]:
    """What each node says it published, from its closing line."""
    m = re.search(r"run complete: (\d+) samples; (\{.*\})", logs["plant"])
    assert m, logs["plant"]
    n, plant = int(m.group(1)), json.loads(m.group(2))
    m = re.search(r"controller done: (\d+) samples, (\{.*\})", logs["controller"])
    assert m, logs["controller"]
    nc, ctrl = int(m.group(1)), ast.literal_eval(m.group(2))
    m = re.search(r"injector done: (\d+) commands, (\{.*\})", logs["injector"])
    assert m, logs["injector"]
    ni, inj = int(m.group(1)), eval(m.group(2), {})
    sent = n + plant.get("resent", 0)
    return {"joint_states": sent, "torque_command": nc + ctrl["repeat"],
            "controller_state": nc - ctrl["unusable"] + ctrl["repeat"],
            "torque_applied": ni + inj["repeat"], "fault_state": ni + inj["repeat"],
            "samples": n, "resent": plant.get("resent", 0)}


def counts(b: BagReader) -> dict[str, int]:
    return {t.rsplit("/", 1)[-1] if t != "/clock" else "clock": i.message_count
            for t, i in b.topics.items()}


def test_lockstep_recorded_run_is_the_offline_study(tmp_path):
    bag, logs = run_graph(tmp_path, "lockstep", 2.0)
    pub = published(logs)
    b = BagReader(bag)
    assert b.warnings == [] and b.finalized
    got = counts(b)
    for topic in FAST:
        assert got[topic] == pub[topic], (topic, got, pub)
    plant = b.node_parameters()["/flexlink/plant"]
    every = round(plant["profile_period"] / plant["plant.period"])
    assert got["deflection_profile"] == math.ceil(pub["samples"] / every)
    every = round(plant.get("clock_period", plant["plant.period"]) / plant["plant.period"])
    clocks = math.ceil(pub["samples"] / every)  # a resent sample resends its /clock, if any
    assert clocks <= got["clock"] <= clocks + pub["resent"]
    assert {"/flexlink/controller", "/flexlink/injector", "/flexlink/plant"} <= set(
        b.node_parameters())
    rec = run_data(b)
    assert rec.meta["incomplete_samples"] == 0 and rec.controller == "diftc"
    off = run(Scenario(duration=2.0))
    assert len(rec) == len(off) == pub["samples"]
    assert np.array_equal(rec.t, off.t)
    for f in ("xi", "c_l", "xi_dot", "u", "varpi", "U", "xi_d"):
        assert np.allclose(getattr(rec, f), getattr(off, f), rtol=0, atol=1e-9), f
    assert np.array_equal(rec.fault_active, off.fault_active)
    # rosbags, the independent reader, sees the same samples
    from rosbags.highlevel import AnyReader

    with AnyReader([bag]) as r:
        conns = [c for c in r.connections if c.topic == "/flexlink/joint_states"]
        by_stamp = {}  # a sample the lockstep plant re-sent (no answer yet) is in it twice
        for c, _, raw in r.messages(conns):
            msg = r.deserialize(raw, c.msgtype)
            t_ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            assert by_stamp.setdefault(t_ns, msg.position[0]) == msg.position[0]
    xi = [by_stamp[k] for k in sorted(by_stamp)]
    assert np.array_equal(np.array(xi), rec.xi)
    m_rec, m_off = compute_metrics(rec), compute_metrics(off)
    assert m_rec.keys() == m_off.keys()
    for k, v in m_off.items():
        w = m_rec[k]
        if isinstance(v, float) and math.isfinite(v):
            assert abs(w - v) <= 1e-9 * max(1.0, abs(v)), k
        elif isinstance(v, float):
            assert isinstance(w, float) and math.isnan(w) == math.isnan(v), k
        else:
            assert w == v, k


def test_realtime_1khz_recorded_run_loses_nothing(tmp_path):
    # under load real-time DIFTC can run away (issue 10) and the plant then trips and ends
    # the run (exit 3; tested in test_nodes_attacks): this test is about the recording
    bag, logs = run_graph(tmp_path, "realtime", 3.0, "--param", "plant:trips.enabled:=false")
    pub = published(logs)
    b = BagReader(bag)
    assert b.warnings == []
    got = counts(b)
    for topic in FAST:
        assert got[topic] == pub[topic], (topic, got, pub)
    assert "clock" not in got
    stamps = [m.publish_time for m in b.messages(["/flexlink/joint_states"])]
    assert stamps == [k * 1_000_000 for k in range(pub["samples"])]
