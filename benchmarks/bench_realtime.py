"""Benchmark: the 1 kHz loop on time, layouts side by side in one run (issue 9).

Each layout runs the simulated link in real time at 1 kHz for --duration s (default 60)
with the recorder attached (every node waits for it: observers 1), one after the other
in this one run:

* baseline: three processes as they were (rclpy executor, JointState objects, normal
  scheduling, sleeping ticks: ``cdr:=false``, no priority, no busy-wait);
* three_process: the same three executables as the graph now runs them (pre-serialized
  CDR on the loop topics, raw subscriptions, SCHED_FIFO --priority where permitted, as
  ``run_graph --priority``; no busy-wait: on two cores the plant's spin took the CPU the
  relays needed, see cdr_fifo_busy);
* in_process: flexlink_bringup's ``loop`` (one process, one tick thread), same options;
* timer: a bare thread of this process ticking at 1 kHz with the same priority and
  busy-wait, doing nothing: the machine's own limit, measured in the same run.

Per layout: on_time_fraction (ticks whose torque was there before the next tick);
latency from the sample's nominal tick to the torque taken by the plant (p50, p99,
p99.9, max µs; timer: its wake-up lateness under the same keys); tick wake-up lateness;
CPU per process (% of one core, /proc/<pid>/stat over the run); recorded_fraction:
messages in the bag on the five 1 kHz topics over 5 x samples (1.0: every sample's
joint_states, torque_command, torque_applied, controller_state and fault_state is in the
bag). Then lockstep, no recorder, for --lockstep-duration s of sample time:
lockstep_sim_s_per_wall_s for three_process and in_process. The last line is one JSON
object; load_avg_1min is the machine's load when the run started (and _end when it
ended).

    . scripts/env.sh && python benchmarks/bench_realtime.py [--duration 60]
        [--lockstep-duration 10] [--priority 30] [--busy-wait-us 200]
        [--layouts baseline three_process in_process timer] [cdr_only cdr_fifo]

Goals (issue 9, this 2-core machine): in_process on_time >= 0.9999, p99 < 200 µs,
lockstep >= 20x; three_process on_time >= 0.99, p99 < 1 ms, lockstep >= 2x.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_graph import follow  # noqa: E402
from ros_harness import NodeProcess, allocate_domain  # noqa: E402

from flexlink_bringup import graph  # noqa: E402

LAYOUTS = ("baseline", "three_process", "in_process", "timer")
STEPS = ("cdr_only", "cdr_fifo_busy")
"""Three processes with one choice at a time (--layouts ... cdr_only cdr_fifo_busy):
pre-serialized CDR and raw subscriptions alone; three_process adds SCHED_FIFO; the last adds
the plant's busy-wait too (measured, and not kept: README)."""
THREE = {"baseline": (False, False, False), "cdr_only": (True, False, False),
         "three_process": (True, True, False), "cdr_fifo_busy": (True, True, True)}
"""(cdr, SCHED_FIFO, busy-wait) of each three-process layout."""
FAST = ("joint_states", "torque_command", "torque_applied", "controller_state", "fault_state")
PERIOD_NS = 1_000_000
RECORDER_BELOW = graph.READERS_BELOW  # the recorder's SCHED_FIFO below the loop's (run_graph's too)


def percentiles(x_us: np.ndarray) -> dict[str, float]:
    return {"latency_us_p50": round(float(np.percentile(x_us, 50)), 1),
            "latency_us_p99": round(float(np.percentile(x_us, 99)), 1),
            "latency_us_p999": round(float(np.percentile(x_us, 99.9)), 1),
            "latency_us_max": round(float(np.max(x_us)), 1)}


def fifo(procs: dict[str, NodeProcess], priority: int) -> None:
    """SCHED_FIFO for every thread of the graph's node processes (as run_graph --priority
    does at exec), where permitted; the recorder RECORDER_BELOW lower (run_graph's too): a
    recorder starved by FIFO loop processes lost half the samples (0.54 recorded, load 7)."""
    if priority <= 0:
        return
    for name, p in procs.items():
        prio = max(1, priority - RECORDER_BELOW) if name == "recorder" else priority
        if name == "loop":
            continue  # it sets its own threads' priorities
        for tid in os.listdir(f"/proc/{p.proc.pid}/task"):
            try:
                os.sched_setscheduler(int(tid), os.SCHED_FIFO, os.sched_param(prio))
            except OSError as e:
                print(f"[bench_realtime] SCHED_FIFO refused for {name}: {e}", flush=True)
                return


# -- the layouts --------------------------------------------------------------------------
def start_layout(layout: str, mode: str, duration: float, domain: int, tmp: Path,
                 samples: Path, priority: int, busy_us: float, observers: int
                 ) -> dict[str, NodeProcess]:
    """The layout's processes; every node waits for the ``observers`` (the recorder)."""
    if layout == "in_process":
        args = ["--mode", mode, "--duration", str(duration), "--samples-file", str(samples),
                "--observers", str(observers), "--priority", str(priority),
                "--busy-wait-us", str(busy_us)]
        return {"loop": NodeProcess("flexlink_bringup", "loop", args, domain, tmp,
                                    tag=f"{layout}-{mode}")}
    cdr, fifo_on, busy_on = THREE[layout]
    procs = {}
    for name in ("injector", "controller", "plant"):
        s = graph.spec(name)
        params: dict[str, object] = {"cdr": cdr, "observers": observers}
        if name == "plant":
            params.update(duration=duration, samples_file=str(samples),
                          min_subscribers=1 + observers)
            if busy_on:
                params["busy_wait"] = busy_us * 1e-6
            if fifo_on:
                params["realtime_priority"] = priority
        procs[name] = NodeProcess(s.package, s.executable, graph.ros_args(s, mode,
                                  params=params), domain, tmp, tag=f"{layout}-{mode}-{name}")
    return procs


def run_layout(layout: str, mode: str, duration: float, tmp: Path, priority: int,
               busy_us: float, record: bool) -> dict:
    samples = tmp / f"{layout}-{mode}.npz"
    bag = tmp / f"{layout}-{mode}.mcap"
    out: dict = {}
    with allocate_domain() as domain:
        procs: dict[str, NodeProcess] = {}
        if record:
            procs["recorder"] = NodeProcess("flexlink_record", "recorder",
                                            ["--output", str(bag)], domain, tmp,
                                            tag=f"{layout}-recorder")
            if not procs["recorder"].wait_for_output("ready", 60):
                raise RuntimeError("recorder did not start:\n" + procs["recorder"].output())
        try:
            procs.update(start_layout(layout, mode, duration, domain, tmp, samples, priority,
                                      busy_us, 1 if record else 0))
            main = procs.get("plant") or procs["loop"]
            three_fifo = THREE.get(layout, (0, 1, 0))[1]  # in_process: the recorder
            if three_fifo:
                fifo(procs, priority)
            if not main.wait_for_output("sample 0 goes out", 120):
                raise RuntimeError(f"{layout} did not start:\n" + main.output())
            if three_fifo:
                fifo(procs, priority)  # the threads started since
            wall, cpu = follow(main, {k: p.proc.pid for k, p in procs.items()})
            main.proc.wait(60)
            if main.proc.returncode != 0:
                raise RuntimeError(f"{layout} failed:\n" + main.output())
            for k, p in procs.items():
                if p is not main and k != "recorder":
                    p.stop()
            if record:
                procs["recorder"].stop(30)
        finally:
            for p in procs.values():
                p.kill()
    d = np.load(samples)
    stats = json.loads(str(d["stats"]))
    out["cpu_pct"] = {k: round(100 * v / wall, 1) for k, v in cpu.items()}
    out["samples"] = int(stats["samples"])
    out["wall_s"] = stats.get("wall_s")
    if mode == "realtime":
        lat = d["latency_ns"] / 1e3
        late = d["tick_late_ns"] / 1e3
        out["on_time_fraction"] = round(float(np.mean(d["on_time"])), 6)
        out["ticks"] = int(len(d["on_time"]))
        out.update(percentiles(lat))
        out["answered_fraction"] = round(len(lat) / max(1, out["ticks"]), 6)
        out["tick_wakeup_late_us_p50"] = round(float(np.percentile(late, 50)), 1)
        out["tick_wakeup_late_us_p99"] = round(float(np.percentile(late, 99)), 1)
        out["tick_wakeup_late_us_max"] = round(float(np.max(late)), 1)
    if record:
        from flexlink_record.reader import BagReader

        b = BagReader(bag)
        got = {t.rsplit("/", 1)[1]: i.message_count for t, i in b.topics.items()
               if t.rsplit("/", 1)[1] in FAST}
        out["bag_counts"] = got
        out["recorded_fraction"] = round(sum(got.values()) / (len(FAST) * out["samples"]), 6)
        if b.warnings:
            out["bag_warnings"] = b.warnings
    return out


# -- the machine's own limit --------------------------------------------------------------
def bare_timer(duration: float, priority: int, busy_us: float) -> dict:
    """A thread ticking on absolute 1 kHz deadlines (same sleep + spin as the loops)."""
    from flexlink_common.rt import tune_thread
    from flexlink_sim.plant_node import wait_until

    late: list[int] = []
    warn: list[str] = []

    def tick() -> None:
        refused = tune_thread(priority)  # the loops' own tuning: timer slack, SCHED_FIFO
        if refused:
            warn.append(refused)
        busy = round(busy_us * 1e3)
        t0 = time.monotonic_ns()
        for k in range(1, round(duration * 1000) + 1):
            deadline = t0 + k * PERIOD_NS
            late.append(wait_until(deadline, busy) - deadline)

    cpu0 = time.process_time()
    t = threading.Thread(target=tick)
    t.start()
    t.join()
    x = np.array(late) / 1e3
    out = {"on_time_fraction": round(float(np.mean(x < PERIOD_NS / 1e3)), 6), **percentiles(x),
           "cpu_pct": {"timer": round(100 * (time.process_time() - cpu0) / duration, 1)}}
    if warn:
        out["warning"] = warn[0]
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=60.0, help="real-time run per layout, s")
    ap.add_argument("--lockstep-duration", type=float, default=10.0, help="s of sample time")
    ap.add_argument("--priority", type=int, default=30,
                    help="SCHED_FIFO priority for three_process, in_process, timer (0: off)")
    ap.add_argument("--busy-wait-us", type=float, default=200.0)
    ap.add_argument("--layouts", nargs="+", choices=LAYOUTS + STEPS, default=list(LAYOUTS))
    a = ap.parse_args()
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    result: dict = {"duration_s": a.duration, "priority": a.priority,
                    "busy_wait_us": a.busy_wait_us, "load_avg_1min": os.getloadavg()[0]}
    with tempfile.TemporaryDirectory(prefix="bench_realtime_") as tmp:
        for layout in a.layouts:
            print(f"[bench_realtime] {layout}: {a.duration} s real time "
                  f"(load {os.getloadavg()[0]:.2f})", flush=True)
            if layout == "timer":
                r = bare_timer(a.duration, a.priority, a.busy_wait_us)
            else:
                r = run_layout(layout, "realtime", a.duration, Path(tmp), a.priority,
                               a.busy_wait_us, True)
                if layout in ("three_process", "in_process") and a.lockstep_duration > 0:
                    ls = run_layout(layout, "lockstep", a.lockstep_duration, Path(tmp),
                                    0, 0.0, False)
                    r["lockstep_sim_s_per_wall_s"] = round(
                        (ls["samples"] - 1) * PERIOD_NS / 1e9 / ls["wall_s"], 2)
                    r["lockstep_cpu_pct"] = ls["cpu_pct"]
            r["load_avg_1min"] = os.getloadavg()[0]
            result[layout] = r
            print(f"[bench_realtime] {layout}: {json.dumps(r)}", flush=True)
    result["load_avg_1min_end"] = os.getloadavg()[0]
    print(json.dumps(result))


if __name__ == "__main__":
    main()
