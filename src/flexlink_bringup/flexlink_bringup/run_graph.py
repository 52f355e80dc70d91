"""run_graph: the flexlink graph as separate processes, without `ros2 launch`.

    run_graph --mode lockstep --duration 10 --controller diftc
    run_graph --mode realtime --duration 60 [--record run.mcap] [--live 8765]

A thin shell over flexlink_bringup.graph, the one description the launch file uses too:
the same options (--mode, --duration, --controller, --record, --live [HOST:]PORT,
--live-wait, --samples-file, --plant,
--layout, --params-file NODE:FILE, --param NODE:NAME:=VALUE, --stop-timeout; launch
arguments of the same names), the same processes and command lines. The recorder (with
--record) and the Foxglove live view (with --live) start first and the plant waits for
them; with --duration S the plant ends by
itself after S s of sample time (wall time in real time) and the runner then stops the
others, the recorder last; with --duration 0 it runs until Ctrl-C. Stopping is SIGINT, then
a bounded wait (SIGKILL after --stop-timeout). Each node's exit is reported; the runner
exits 1 if any node failed (non-zero exit, killed, or ended early), 2 for a bad option.

Discovery and every DDS socket stay on this machine (the loopback-only Fast DDS profile of
flexlink_common.network) unless FLEXLINK_NETWORK=1, a profile of one's own or
--discovery-range says otherwise; ROS_DOMAIN_ID is --domain-id, else the environment's,
else 42.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import IO

from flexlink_common.network import RANGE_VAR, describe, network_env, opted_in

from . import graph
from .graph import DEFAULT_DOMAIN_ID, OptionError, Process, RunOptions, find_executable

EXIT_FAILED = 1
EXIT_USAGE = 2
RANGES = ("LOCALHOST", "SUBNET", "SYSTEM_DEFAULT", "OFF")


def parse_args(argv: Sequence[str]) -> argparse.Namespace:
    """The runner's flags: the run's options (flexlink_bringup.graph.OPTIONS) and its own."""
    p = argparse.ArgumentParser(prog="run_graph", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog=__doc__.split("\n\n", 1)[1])
    graph.add_arguments(p)
    p.add_argument("--composed", action="store_true", help="the same as --layout composed")
    p.add_argument("--loop", action="store_true", help="the same as --layout loop")
    p.add_argument("--domain-id", type=int, help="ROS_DOMAIN_ID (default: $ROS_DOMAIN_ID "
                   f"or {DEFAULT_DOMAIN_ID})")
    p.add_argument("--discovery-range", choices=RANGES, default=None,
                   help="ROS_AUTOMATIC_DISCOVERY_RANGE (default: this machine, docs/network.md)")
    p.add_argument("--log-dir", type=Path, help="also write each node's output to DIR/NODE.log")
    p.add_argument("--timeout", type=float, help="s of wall time before the run is called "
                   "failed (default: 60 + 20 x duration)")
    p.add_argument("--quiet", action="store_true", help="do not echo the nodes' output")
    a = p.parse_args(list(argv))
    if a.composed and a.loop:
        p.error("--composed and --loop are two different layouts: choose one")
    if a.composed:
        a.layout = "composed"
    if a.loop:
        a.layout = "loop"
    try:
        a.run = graph.options_from_arguments(a)
    except OptionError as e:
        p.error(str(e))
    return a


class Child:
    """One node process; its output echoed with a [name] prefix and kept in a log file."""

    def __init__(self, process: Process, argv: list[str], env: dict[str, str],
                 log_dir: Path | None, echo: bool, priority: int = 0) -> None:
        self.process = process
        self.name = name = process.name
        self.argv = argv
        self.stopped = False
        self.killed = False
        self.log: IO[str] | None = None
        if log_dir is not None:
            log_dir.mkdir(parents=True, exist_ok=True)
            self.log = open(log_dir / f"{name}.log", "w", encoding="utf-8")
        self.proc = subprocess.Popen(argv, env=env, stdout=subprocess.PIPE,
                                     stderr=subprocess.STDOUT, text=True, bufsize=1,
                                     errors="replace", start_new_session=True,
                                     preexec_fn=_fifo(priority) if priority else None)
        self.lines: list[str] = []
        self._reader = threading.Thread(target=self._read, args=(echo,), daemon=True)
        self._reader.start()

    def _read(self, echo: bool) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.lines.append(line)
            if echo:
                sys.stdout.write(f"[{self.name}] {line}")
                sys.stdout.flush()
            if self.log is not None:
                self.log.write(line)
                self.log.flush()

    def running(self) -> bool:
        return self.proc.poll() is None

    def stop(self, timeout: float) -> int:
        """SIGINT, a bounded wait, then SIGKILL. Returns the exit code."""
        if self.running():
            self.stopped = True
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.killed = True
                self.proc.kill()
                self.proc.wait(5)
        self._reader.join(2)
        if self.log is not None:
            self.log.close()
        return self.proc.returncode

    def verdict(self, run: RunOptions) -> graph.Verdict:
        """How it ended, once it has ended (flexlink_bringup.graph.exit_verdict)."""
        return graph.exit_verdict(self.process, self.proc.returncode, self.stopped, run,
                                  self.killed)


def _fifo(priority: int) -> Callable[[], None]:
    """In the child before exec: SCHED_FIFO, inherited by every thread it will start."""
    def set_policy() -> None:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    return set_policy


def graph_env(a: argparse.Namespace) -> dict[str, str]:
    env = dict(os.environ)
    if a.discovery_range:
        env[RANGE_VAR] = a.discovery_range
    elif not opted_in(env):
        env[RANGE_VAR] = "LOCALHOST"
    network_env(env)  # loopback-only transport unless FLEXLINK_NETWORK or a profile of one's own
    if a.domain_id is not None:
        env["ROS_DOMAIN_ID"] = str(a.domain_id)
    env.setdefault("ROS_DOMAIN_ID", str(DEFAULT_DOMAIN_ID))
    env["PYTHONUNBUFFERED"] = "1"
    return env


def plan(a: argparse.Namespace) -> list[tuple[Process, list[str]]]:
    """(process, argv) of every process, in start order; refuses what cannot be started."""
    run: RunOptions = a.run
    try:
        procs = graph.processes(run)
    except OptionError as e:
        raise SystemExit(_usage(str(e))) from None
    out = []
    for proc in procs:
        exe = find_executable(proc.package, proc.executable)
        if exe is None:
            if proc.name in ("recorder", "live"):
                flag = "--record" if proc.name == "recorder" else "--live"
                raise SystemExit(_usage(
                    f"{flag} needs the {proc.executable} executable of package "
                    "flexlink_record, which is not installed (build it with scripts/setup.sh)"))
            raise SystemExit(_usage(f"{proc.package} {proc.executable} is not installed "
                                    "(run scripts/setup.sh and source the install)"))
        out.append((proc, proc.argv(exe)))
    return out


class _Abort(Exception):
    """A process could not be started: stop the others, report."""


def _usage(text: str) -> int:
    print(f"run_graph: {text}", file=sys.stderr, flush=True)
    return EXIT_USAGE


def main(argv: Sequence[str] | None = None) -> int:
    a = parse_args(sys.argv[1:] if argv is None else argv)
    try:
        procs = plan(a)
    except SystemExit as e:
        return int(e.code) if isinstance(e.code, int) else EXIT_USAGE
    env = graph_env(a)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    run: RunOptions = a.run
    timeout = a.timeout if a.timeout is not None else 60.0 + 20.0 * run.duration
    print(f"[run_graph] {run.mode} graph ({run.layout}), duration "
          f"{run.duration or 'until Ctrl-C'} s, "
          f"ROS_DOMAIN_ID={env['ROS_DOMAIN_ID']}, "
          f"ROS_AUTOMATIC_DISCOVERY_RANGE={env['ROS_AUTOMATIC_DISCOVERY_RANGE']}, "
          f"DDS {describe(env)}", flush=True)
    children: list[Child] = []
    plant: Child | None = None  # the process whose end is the end of the run
    reason, failed = "", False
    try:
        for proc, cmd in procs:
            try:
                children.append(Child(proc, cmd, env, a.log_dir, not a.quiet, proc.priority))
            except (OSError, subprocess.SubprocessError) as e:
                reason, failed = (f"cannot start {proc.name} (--priority {a.priority}?): {e}",
                                  True)
                break
        if failed:
            raise _Abort
        plant = next(c for c in children if c.process.ends_run)
        # live_wait without --timeout: the run waits for its viewer as long as it takes
        waits = run.live_wait and a.timeout is None
        end = time.monotonic() + timeout if run.duration > 0 and not waits else None
        while not stop.is_set():
            ended = [c for c in children if not c.running()]
            verdicts = {c.name: c.verdict(run) for c in ended}
            if plant in ended and verdicts[plant.name].ok:
                reason = "the plant ended"
                break
            if ended:
                reason, failed = (", ".join(f"{c.name} ended early ({verdicts[c.name].text})"
                                            for c in ended), True)
                break
            if end is not None and time.monotonic() > end:
                reason, failed = f"timeout: the plant did not finish within {timeout} s", True
                break
            time.sleep(0.05)
        else:
            reason = "stopped by the user"
    except _Abort:
        pass
    finally:
        # the graph first, from the plant back; the recorder last
        for c in sorted(children, key=lambda c: (c.process.stops_last, c is not plant)):
            c.stop(a.stop_timeout)
    ok = not failed
    print(f"[run_graph] {reason}; exits:", flush=True)
    for c in children:
        v = c.verdict(run)
        ok = ok and v.ok
        print(f"[run_graph]   {c.name}: {v.text}", flush=True)
    return 0 if ok else EXIT_FAILED


if __name__ == "__main__":
    sys.exit(main())
