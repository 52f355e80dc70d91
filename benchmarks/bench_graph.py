"""Benchmark: the three-node graph (plant, controller, injector) as installed processes.

Real time at the plant's rate (1 kHz) for --duration s (default 60): on_time_fraction
(ticks whose command arrived before the next tick), latency from a sample's stamp (its
nominal tick) to the plant's receipt of the torque_applied answering it (p50, p99, max in
µs), tick wake-up lateness, late ticks, CPU per node (% of one core, from /proc/<pid>/stat
over the run). Then lockstep for --lockstep-duration s of sample time: sim_s_per_wall_s.
Ends with one JSON line. Goals (issue 4, this 2-core machine): on_time_fraction >= 0.999,
p99 latency < 500 µs, lockstep >= 2x real time.

    . scripts/env.sh && python benchmarks/bench_graph.py [--duration 60]
        [--lockstep-duration 10] [--priority 0] [--executor events] [--composed]

--priority N runs every node under SCHED_FIFO priority N (chrt; needs root or
CAP_SYS_NICE) and the plant's tick thread too; --executor picks the nodes' executor;
--composed runs the three nodes in one process (flexlink_bringup composed).
--live adds the Foxglove live view (flexlink_record live, started first, counted among the
plant's subscribers) with a Foxglove client on it (tests/foxglove_client, subscribed to
every channel and decoding every message); its CPU and the client's are reported too.
Run it with and without --live back to back to see what the view costs the loop.
"""

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from ros_harness import NodeProcess, allocate_domain  # noqa: E402

from flexlink_bringup import graph  # noqa: E402

CLK_TCK = os.sysconf("SC_CLK_TCK")


def cpu_seconds(pid):
    """utime + stime of a process (and its threads), s."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / CLK_TCK


def start(name, domain, log_dir, mode, priority, **params):
    s = graph.spec(name)
    proc = NodeProcess(s.package, s.executable, graph.ros_args(s, mode, params=params), domain,
                       log_dir)
    if priority > 0 and shutil.which("chrt"):
        os.system(f"chrt -a -f -p {priority} {proc.proc.pid} >/dev/null 2>&1")
    return proc


def start_composed(domain, log_dir, mode, priority, duration, samples, executor,
                   subscribers=1):
    args = ["--mode", mode, "--duration", str(duration), "--samples-file", str(samples),
            "--param", f"plant:realtime_priority:={priority}", "--min-subscribers",
            str(subscribers)]
    for name in ("plant", "controller", "injector"):
        args += ["--param", f"{name}:executor:={executor}"]
    proc = NodeProcess("flexlink_bringup", "composed", args, domain, log_dir, tag="plant")
    if priority > 0 and shutil.which("chrt"):
        os.system(f"chrt -a -f -p {priority} {proc.proc.pid} >/dev/null 2>&1")
    return proc


def start_live(domain, log_dir):
    """The live node, waiting for a client, and the client (tests/foxglove_client)."""
    live = NodeProcess("flexlink_record", "live", ["--port", "0", "--wait-for-client"],
                       domain, log_dir)
    if not live.wait_for_output("Foxglove: open connection", 60):
        raise RuntimeError("live node did not start:\n" + live.output())
    line = live.output().split("Foxglove: open connection", 1)[1].splitlines()[0]
    url = line.rsplit("→", 1)[-1]
    client = subprocess.Popen(["node", str(ROOT / "tests" / "foxglove_client" / "client.mjs"),
                               url.strip(), "--summary"], stdout=subprocess.PIPE, text=True)
    return live, client


def run_graph(mode, duration, log_dir, priority, executor, composed=False, live=False):
    samples = Path(log_dir) / f"{mode}.npz"
    common = {"executor": executor}
    subs = 2 if live else 1
    with allocate_domain() as domain:
        viewer = start_live(domain, log_dir) if live else None
        if composed:
            procs = {"plant": start_composed(domain, log_dir, mode, priority, duration,
                                             samples, executor, subs)}
        else:
            procs = {
                "injector": start("injector", domain, log_dir, mode, priority, **common),
                "controller": start("controller", domain, log_dir, mode, priority, **common),
            }
            procs["plant"] = start("plant", domain, log_dir, mode, priority,
                                   duration=duration, samples_file=str(samples),
                                   realtime_priority=priority, min_subscribers=subs, **common)
        try:
            plant = procs["plant"]
            if not plant.wait_for_output("graph matched", 120):
                raise RuntimeError("graph did not start:\n" + plant.output())
            t0 = time.monotonic()
            pids = {k: p.proc.pid for k, p in procs.items()}
            if viewer is not None:
                pids.update(live=viewer[0].proc.pid, client=viewer[1].pid)
            cpu0 = {k: cpu_seconds(pid) for k, pid in pids.items()}
            while plant.proc.poll() is None and "run complete" not in plant.output():
                time.sleep(0.05)
            wall = time.monotonic() - t0
            cpu = {k: cpu_seconds(pid) - cpu0[k] for k, pid in pids.items()
                   if Path(f"/proc/{pid}").exists()}
            plant.proc.wait(60)
            for k in procs:
                if k != "plant":
                    procs[k].stop()
            if viewer is not None:
                viewer[0].stop()
                got = viewer[1].communicate(timeout=30)[0].strip().splitlines()
                print(f"live view ({mode}): client got {got[-1] if got else 'nothing'}",
                      flush=True)
        finally:
            for p in procs.values():
                p.kill()
            if viewer is not None:
                viewer[0].kill()
                viewer[1].kill()
    d = np.load(samples)
    cpu_pct = {k: round(100 * v / wall, 1) for k, v in cpu.items()}
    return d, json.loads(str(d["stats"])), cpu_pct


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=60.0, help="real-time run, s")
    ap.add_argument("--lockstep-duration", type=float, default=10.0, help="s of sample time")
    ap.add_argument("--priority", type=int, default=0, help="SCHED_FIFO priority (0: off)")
    ap.add_argument("--executor", choices=("events", "single"), default="events")
    ap.add_argument("--composed", action="store_true",
                    help="the three nodes in one process (CPU is then that process's)")
    ap.add_argument("--live", action="store_true",
                    help="with the Foxglove live view and a client watching every channel")
    a = ap.parse_args()
    out = {"duration_s": a.duration, "priority": a.priority, "executor": a.executor,
           "composed": a.composed, "live": a.live,
           "load_avg_1min": os.getloadavg()[0]}
    with tempfile.TemporaryDirectory(prefix="bench_graph_") as tmp:
        if a.duration > 0:
            d, stats, cpu = run_graph("realtime", a.duration, tmp, a.priority, a.executor,
                                      a.composed, a.live)
            lat = d["latency_ns"] / 1e3
            late = d["tick_late_ns"] / 1e3
            out.update({
                "ticks": int(len(d["on_time"])),
                "on_time_fraction": round(float(np.mean(d["on_time"])), 5),
                "latency_us_p50": round(float(np.percentile(lat, 50)), 1),
                "latency_us_p99": round(float(np.percentile(lat, 99)), 1),
                "latency_us_max": round(float(np.max(lat)), 1),
                "tick_wakeup_late_us_p50": round(float(np.percentile(late, 50)), 1),
                "tick_wakeup_late_us_p99": round(float(np.percentile(late, 99)), 1),
                "watchdog_trips": stats.get("trips", 0),
                "cpu_pct": cpu,
            })
            print(f"real time: {out['ticks']} ticks, on time {out['on_time_fraction']}, "
                  f"latency p50/p99/max {out['latency_us_p50']}/{out['latency_us_p99']}/"
                  f"{out['latency_us_max']} µs, CPU % {cpu}", flush=True)
        if a.lockstep_duration > 0:
            d, stats, cpu = run_graph("lockstep", a.lockstep_duration, tmp, a.priority,
                                      a.executor, a.composed, a.live)
            sim = (len(d["t_ns"]) - 1) * 1e-3
            out["lockstep_sim_s_per_wall_s"] = round(sim / stats["wall_s"], 3)
            out["lockstep_us_per_sample"] = round(stats["wall_s"] / len(d["t_ns"]) * 1e6, 1)
            out["lockstep_cpu_pct"] = cpu
            print(f"lockstep: {sim:.3f} s in {stats['wall_s']:.3f} s wall: "
                  f"{out['lockstep_sim_s_per_wall_s']}x real time, CPU % {cpu}", flush=True)
    out["load_avg_1min_end"] = os.getloadavg()[0]
    print(json.dumps(out))


if __name__ == "__main__":
    main()
