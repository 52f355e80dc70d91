"""Benchmark: what recording costs (issue 5), ending with one JSON line.

1. throughput — a publisher process floods the contract's five 1 kHz JointState topics at
   ``--flood-hz`` per topic for ``--flood-s`` s; the installed recorder writes them.
   Reported: messages and MB (CDR payload) per wall second it kept up with, per CPU second
   it spent, and whether it lost any (bag count vs published).
2. the 1 kHz load — the graph's topics at their rates (five 1 kHz topics, deflection_profile
   at 100 Hz, link_shape at 50 Hz) for ``--load-s`` s: the recorder's CPU share (CPU s per
   wall s, of one core), bag bytes per simulated second, loss.
3. the graph — its real-time run (run_graph, issue 4) without and with the recorder,
   alternated, in this one process: on_time_fraction from the plant's own tick counts, the
   recorder's CPU share (its CPU time from /proc), bag bytes per simulated second.
   If benchmarks/bench_graph.py offers realtime_run(seconds, record=...), that is used.

    .venv/bin/python benchmarks/bench_recorder.py [--flood-hz 4000] [--load-s 10] \
        [--graph-s 20] [--graph-repeats 2]
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
for pkg in ("flexlink_common", "flexlink_record", "flexlink_sim", "flexlink_study"):
    sys.path.insert(0, str(ROOT / "src" / pkg))
sys.path.insert(0, str(ROOT / "tests"))

from ros_harness import NodeProcess, allocate_domain, ros_env  # noqa: E402

TICK = os.sysconf("SC_CLK_TCK")
PRIORITY = 0  # --priority: SCHED_FIFO for the graph's loop processes (0: normal)
FAST = ("joint_states", "torque_command", "torque_applied", "controller_state", "fault_state")


def cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICK  # utime + stime


def publish(hz: float, seconds: float, display: bool, depth: int = 0) -> None:
    """The publisher process: the contract's messages at ``hz`` per fast topic, with the
    contract's QoS (or its KEEP_LAST depth raised to ``depth``)."""
    import rclpy
    from sensor_msgs.msg import JointState
    from visualization_msgs.msg import Marker

    from flexlink_common import topics as T
    from flexlink_common.qos import CONTROL_QOS, DISPLAY_QOS

    rclpy.init()
    node = rclpy.create_node("bench_source", namespace=T.NAMESPACE)
    qos = CONTROL_QOS
    if depth:
        from copy import copy

        qos = copy(CONTROL_QOS)
        qos.depth = depth
    pubs = {t: node.create_publisher(JointState, t, qos) for t in FAST}
    prof = node.create_publisher(JointState, T.DEFLECTION_PROFILE, DISPLAY_QOS)
    shape = node.create_publisher(Marker, T.LINK_SHAPE, DISPLAY_QOS)
    end = time.monotonic() + 20
    while time.monotonic() < end and min(p.get_subscription_count() for p in pubs.values()) < 1:
        time.sleep(0.02)
    time.sleep(0.5)
    nu = [i * 0.419 / 20 for i in range(21)]
    state = {k: 0.1 for k in ("U_b", "iota", "U_d", "u", "omega_hat", "aleph_hat",
                              "sigma_hat_0", "sigma_hat_1", "sigma_hat_2", "sigma_hat_3",
                              "xi_d")}
    n = round(hz * seconds)
    count = dict.fromkeys([*FAST, "profile", "shape"], 0)
    t0 = time.perf_counter()
    last = t0
    stall = 0.0
    for k in range(n):
        now = time.perf_counter()
        stall, last = max(stall, now - last), now
        t = k * 1_000_000
        pubs["joint_states"].publish(T.joint_states_msg(T.SensorSample(t, 0.1, 0.2, 0.3, 0.4,
                                                                       0.5)))
        pubs["torque_command"].publish(T.torque_msg(t, 0.1))
        pubs["controller_state"].publish(T.named_values_msg(t, state))
        pubs["fault_state"].publish(T.named_values_msg(t, T.fault_state_values(
            True, 0.5, 0.1, 0.2)))
        pubs["torque_applied"].publish(T.torque_msg(t, 0.05))
        for name in FAST:
            count[name] += 1
        if display and k % 10 == 0:
            prof.publish(T.profile_msg(t, nu, [1e-3] * len(nu)))
            count["profile"] += 1
        if display and k % 20 == 0:
            shape.publish(T.link_shape_msg(t, nu, [1e-3] * len(nu)))
            count["shape"] += 1
        delay = t0 + (k + 1) / hz - time.perf_counter()
        if delay > 0:
            time.sleep(delay)
    wall = time.perf_counter() - t0
    time.sleep(0.5)
    print(json.dumps({"published": count, "wall_s": wall, "max_stall_s": stall}), flush=True)
    node.destroy_node()
    rclpy.shutdown()


def record(hz: float, seconds: float, display: bool, extra: tuple = ()) -> dict:
    """One publisher process against one recorder process; their measured numbers."""
    from flexlink_record.reader import BagReader

    with allocate_domain() as domain, tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / "bench.mcap"
        rec = NodeProcess("flexlink_record", "recorder", ["--output", str(bag), *extra], domain,
                          Path(tmp))
        if not rec.wait_for_output("ready", 30):
            raise RuntimeError(rec.output())
        cpu0 = cpu_seconds(rec.proc.pid)
        pub = subprocess.run([sys.executable, __file__, "--publisher", str(hz), str(seconds),
                              "1" if display else "0"], env=ros_env(domain),
                             capture_output=True, text=True, timeout=seconds + 120)
        cpu1 = cpu_seconds(rec.proc.pid)
        rec.stop(timeout=30)
        if pub.returncode != 0:
            raise RuntimeError(pub.stderr)
        sent = json.loads(pub.stdout.strip().splitlines()[-1])
        b = BagReader(bag)
        names = {f"/flexlink/{t}": t for t in FAST}
        names.update({"/flexlink/deflection_profile": "profile", "/flexlink/link_shape": "shape"})
        got = {names[t]: i.message_count for t, i in b.topics.items() if t in names}
        payload = sum(len(m.data) for m in b.messages(names, sort=False))
        n = sum(got.values())
        logs = [m.log_time for m in b.messages(names, sort=False)]
        span = max((max(logs) - min(logs)) / 1e9, 1e-9) if logs else 1e-9
        return {"published": sum(sent["published"].values()), "recorded": n,
                "lost": sum(sent["published"].values()) - n,
                "lost_per_topic": {k: v - got.get(k, 0) for k, v in sent["published"].items()
                                   if v - got.get(k, 0)},
                "wall_s": span, "cpu_s": cpu1 - cpu0, "payload_MB": payload / 1e6,
                "bag_bytes": bag.stat().st_size, "publisher_wall_s": sent["wall_s"],
                "publisher_max_stall_s": sent["max_stall_s"]}


def run_graph_realtime(seconds: float, record: bool, recorder_args: tuple = ()) -> dict:
    """One real-time run through run_graph (issue 4's runner) and the plant's own tick
    counts. With ``record`` the recorder is started here (same as run_graph --record: first,
    the plant waiting for it as a second joint_states subscriber, stopped last), so its CPU
    time can be read from /proc and its parameters chosen."""
    import re

    from ros_harness import executable

    with allocate_domain() as domain, tempfile.TemporaryDirectory() as tmp:
        rec = None
        bag = Path(tmp) / "run.mcap"
        argv = [str(executable("flexlink_bringup", "run_graph")), "--mode", "realtime",
                "--duration", str(seconds), "--domain-id", str(domain), "--quiet",
                "--log-dir", tmp, "--priority", str(PRIORITY)]
        if record:
            rec = NodeProcess("flexlink_record", "recorder",
                              ["--output", str(bag), *recorder_args], domain, Path(tmp))
            if not rec.wait_for_output("ready", 30):
                raise RuntimeError(rec.output())
            argv += ["--observers", "1"]  # every node waits for it
        cpu = 0.0
        proc = subprocess.Popen(argv, env=ros_env(domain), stdout=subprocess.PIPE,
                                stderr=subprocess.STDOUT, text=True)
        if rec is not None:
            cpu = -cpu_seconds(rec.proc.pid)
        out = proc.communicate()[0]
        if rec is not None:
            cpu += cpu_seconds(rec.proc.pid)
            rec.stop(timeout=30)
        plant = (Path(tmp) / "plant.log").read_text()
        m = re.search(r"run complete: (\d+) samples; (\{.*\})", plant)
        if proc.returncode != 0 or m is None:
            raise RuntimeError(out + plant)
        counts = json.loads(m.group(2))
        res = {"on_time_fraction": counts["on_time"] / max(1, counts["on_time"]
                                                           + counts["late"]),
               "plant_counts": counts}
        if record:
            from flexlink_record.reader import BagReader

            b = BagReader(bag)
            res.update({"recorder_cpu_s": cpu, "recorder_cpu_share": cpu / seconds,
                        "bag_bytes_per_sim_s": bag.stat().st_size / seconds,
                        "bag_messages": b.message_count, "bag_warnings": b.warnings})
        return res


def graph_side_by_side(seconds: float, repeats: int, recorder_args: tuple = ()) -> dict:
    """The real-time graph without and with the recorder, alternated in this one process.
    Uses benchmarks/bench_graph.py's realtime_run(seconds, record=...) if it offers one,
    else the runner directly (the plant's on_time/late counts)."""
    path = ROOT / "benchmarks" / "bench_graph.py"
    runner = None
    source = "run_graph (the plant's on_time/late counts)"
    if path.exists():
        spec = importlib.util.spec_from_file_location("bench_graph", path)
        bg = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(bg)
        runner = getattr(bg, "realtime_run", None)
        if runner is not None:
            source = "bench_graph.realtime_run"
    if runner is None:
        def runner(s: float, record: bool) -> dict:
            return run_graph_realtime(s, record, recorder_args)
    def attempt(record: bool) -> dict:
        try:
            return runner(seconds, record=record)
        except RuntimeError as e:  # a node failing to start on a busy machine: once more
            print(f"bench_recorder: run failed, repeating it: {str(e)[:200]}", file=sys.stderr)
            return runner(seconds, record=record)

    runs: dict[str, list] = {"without_recorder": [], "with_recorder": []}
    for _ in range(repeats):
        runs["without_recorder"].append(attempt(False))
        runs["with_recorder"].append(attempt(True))
    out = {k: {"on_time_fraction": [r["on_time_fraction"] for r in v]} for k, v in runs.items()}
    w = runs["with_recorder"]
    out["with_recorder"].update({
        "recorder_cpu_share": [r.get("recorder_cpu_share") for r in w],
        "bag_bytes_per_sim_s": [r.get("bag_bytes_per_sim_s") for r in w],
        "bag_warnings": sum(len(r.get("bag_warnings", [])) for r in w)})
    out["seconds"] = seconds
    out["source"] = source
    return out


def main() -> None:
    if len(sys.argv) in (5, 6) and sys.argv[1] == "--publisher":
        publish(float(sys.argv[2]), float(sys.argv[3]), sys.argv[4] == "1",
                int(sys.argv[5]) if len(sys.argv) == 6 else 0)
        return
    ap = argparse.ArgumentParser()
    ap.add_argument("--flood-hz", type=float, default=4000.0)
    ap.add_argument("--flood-s", type=float, default=5.0)
    ap.add_argument("--load-s", type=float, default=10.0)
    ap.add_argument("--graph-s", type=float, default=20.0)
    ap.add_argument("--graph-repeats", type=int, default=2)
    ap.add_argument("--priority", type=int, default=0,
                    help="run the graph's loop processes under SCHED_FIFO (run_graph "
                    "--priority); the recorder stays at normal scheduling")
    a = ap.parse_args()
    global PRIORITY
    PRIORITY = a.priority
    flood = record(a.flood_hz, a.flood_s, display=False)
    load = record(1000.0, a.load_s, display=True)
    result = {
        "flood_msgs_per_s": flood["recorded"] / flood["wall_s"],
        "flood_MB_per_s": flood["payload_MB"] / flood["wall_s"],
        "flood_msgs_per_cpu_s": flood["recorded"] / max(flood["cpu_s"], 1e-9),
        "flood_MB_per_cpu_s": flood["payload_MB"] / max(flood["cpu_s"], 1e-9),
        "flood_lost": flood["lost"],
        # CPU s of the recorder per wall s of the publisher's run (idle waits included)
        "load_1khz_cpu_share": load["cpu_s"] / load["publisher_wall_s"],
        "load_1khz_msgs_per_s": load["recorded"] / load["wall_s"],
        "load_1khz_lost": load["lost"],
        "bag_bytes_per_sim_s": load["bag_bytes"] / a.load_s,
        "flood": flood, "load": load,
    }
    if a.graph_s > 0:
        g = graph_side_by_side(a.graph_s, a.graph_repeats)
        result["graph"] = g
        result["on_time_fraction_without_recorder"] = g["without_recorder"]["on_time_fraction"]
        result["on_time_fraction_with_recorder"] = g["with_recorder"]["on_time_fraction"]
        result["graph_recorder_cpu_share"] = g["with_recorder"]["recorder_cpu_share"]
    print(json.dumps(result))


if __name__ == "__main__":
    main()
