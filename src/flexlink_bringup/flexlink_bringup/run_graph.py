"""run_graph: the flexlink graph as separate processes, without `ros2 launch`.

    run_graph --mode lockstep --duration 10 --controller diftc
    run_graph --mode realtime --duration 60 [--record run.mcap] [--live 8765]

Starts the installed executables (injector, controller, plant; the recorder first with
--record, then the Foxglove live view with --live) with the shipped parameter files from
share/<package>/config/, in either time mode. With --duration S the plant ends by itself
after S s of sample time (wall time in real time) and the runner then stops the others;
with --duration 0 it runs until Ctrl-C.
Stopping is SIGINT, then a bounded wait (SIGKILL after --stop-timeout). Each node's exit is
reported; the runner exits 1 if any node failed (non-zero exit, killed, or ended early),
2 for a bad option.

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

from .graph import (
    DEFAULT_DOMAIN_ID,
    LIVE,
    MODES,
    NODES,
    PLANTS,
    RECORDER,
    NodeSpec,
    find_executable,
    nodes,
    ros_args,
    share_file,
)

EXIT_FAILED = 1
EXIT_USAGE = 2
RANGES = ("LOCALHOST", "SUBNET", "SYSTEM_DEFAULT", "OFF")


def parse_args(argv: Sequence[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="run_graph", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog=__doc__.split("\n\n", 1)[1])
    p.add_argument("--mode", choices=MODES, default="lockstep")
    p.add_argument("--duration", type=float, default=10.0,
                   help="s of sample time; 0: until Ctrl-C (default 10, the paper's run)")
    p.add_argument("--controller", help="diftc | pdc | bc | ftc (default: controller.yaml's)")
    p.add_argument("--domain-id", type=int, help="ROS_DOMAIN_ID (default: $ROS_DOMAIN_ID "
                   f"or {DEFAULT_DOMAIN_ID})")
    p.add_argument("--discovery-range", choices=RANGES, default=None,
                   help="ROS_AUTOMATIC_DISCOVERY_RANGE (default: this machine, docs/network.md)")
    p.add_argument("--param", action="append", default=[], metavar="NODE:NAME:=VALUE",
                   help="one more parameter for a node, e.g. injector:faults.kind:=none")
    p.add_argument("--params-file", action="append", default=[], metavar="NODE:FILE",
                   help="a node's parameter file instead of the shipped one")
    p.add_argument("--samples-file", help="the plant writes every sample to this .npz")
    p.add_argument("--plant", choices=PLANTS, default="sim",
                   help="sim: the simulated link (flexlink_sim plant); driver: the real rig "
                   "(flexlink_hardware driver, real time only; the injector's dead-zone is "
                   "switched off, the rig's is physical). Its parameters: --param plant:..., "
                   "--params-file plant:FILE (e.g. share/flexlink_hardware/config/"
                   "driver_fake.yaml for the fake card)")
    p.add_argument("--composed", action="store_true",
                   help="the three nodes in one process (flexlink_bringup composed)")
    p.add_argument("--loop", action="store_true",
                   help="the in-process control loop (flexlink_bringup loop): one process, "
                   "one real-time thread doing read -> controller -> injector -> write, the "
                   "same nodes, parameters and topics; with --plant driver, the layout "
                   "recommended for the rig (docs/hardware.md)")
    p.add_argument("--busy-wait-us", type=float, default=0.0,
                   help="µs at the end of each period the tick spins instead of sleeping "
                   "(the plant's busy_wait, or the loop's; e.g. 200)")
    p.add_argument("--record", metavar="PATH", help="record the run with flexlink_record's "
                   "recorder (--output PATH); started first, stopped last")
    p.add_argument("--live", metavar="[HOST:]PORT", help="serve the run to Foxglove with "
                   "flexlink_record's live node on ws://HOST:PORT (HOST default 127.0.0.1; "
                   "PORT 0: any free port); started before the graph, stopped last")
    p.add_argument("--live-wait", action="store_true", help="with --live: the plant starts "
                   "once a Foxglove client has subscribed (lockstep: watch from sample 0); "
                   "no run timeout then unless --timeout is given")
    p.add_argument("--log-dir", type=Path, help="also write each node's output to DIR/NODE.log")
    p.add_argument("--timeout", type=float, help="s of wall time before the run is called "
                   "failed (default: 60 + 20 x duration)")
    p.add_argument("--stop-timeout", type=float, default=10.0,
                   help="s each node gets to end after SIGINT before SIGKILL (default 10)")
    p.add_argument("--priority", type=int, default=0,
                   help="run every process under SCHED_FIFO with this priority (1-99; needs "
                   "root or CAP_SYS_NICE; default 0: normal scheduling)")
    p.add_argument("--quiet", action="store_true", help="do not echo the nodes' output")
    a = p.parse_args(list(argv))
    if a.duration < 0:
        p.error(f"--duration must be >= 0, got {a.duration}")
    if not 0 <= a.priority <= 99:
        p.error(f"--priority must be in 0..99, got {a.priority}")
    if a.plant == "driver" and a.mode == "lockstep":
        p.error("--plant driver runs in real time only: add --mode realtime (hardware does "
                "not wait for the graph)")
    if a.live_wait and not a.live:
        p.error("--live-wait needs --live [HOST:]PORT")
    if a.live:
        try:
            live_address(a.live)
        except ValueError as e:
            p.error(str(e))
    if a.plant == "driver" and a.composed:
        p.error("--plant driver cannot be --composed: the driver keeps a process of its own")
    if a.composed and a.loop:
        p.error("--composed and --loop are two different layouts: choose one")
    if not 0 <= a.busy_wait_us < 1000:
        p.error(f"--busy-wait-us must be in [0, 1000), got {a.busy_wait_us}")
    return a


def live_address(text: str) -> tuple[str, int]:
    """(host, port) of --live [HOST:]PORT."""
    host, sep, port = text.rpartition(":")
    host = host.strip("[]") if sep else "127.0.0.1"
    try:
        n = int(port)
    except ValueError:
        n = -1
    if not host or not 0 <= n <= 65535:
        raise ValueError(f"--live takes [HOST:]PORT with PORT in 0..65535, got {text!r}")
    return host, n


def subscribers(a: argparse.Namespace) -> int:
    """joint_states subscriptions the plant waits for: the controller, the recorder and
    the live node when they run."""
    return 1 + bool(a.record) + bool(getattr(a, "live", None))


class Child:
    """One node process; its output echoed with a [name] prefix and kept in a log file."""

    def __init__(self, name: str, argv: list[str], env: dict[str, str], log_dir: Path | None,
                 echo: bool, priority: int = 0) -> None:
        self.name = name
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

    def verdict(self, may_end: bool) -> tuple[bool, str]:
        """(ok, how it ended) once it has ended."""
        code = self.proc.returncode
        if self.killed:
            return False, f"killed after no exit within the stop timeout (code {code})"
        if code is None:
            return False, "still running"
        if code < 0:
            return False, f"ended by signal {signal.Signals(-code).name}"
        if code != 0:
            return False, f"exit {code}"
        if not self.stopped and not may_end:
            return False, "exit 0 before it was asked to stop"
        return True, "exit 0" + (" after SIGINT" if self.stopped else "")


def _fifo(priority: int) -> Callable[[], None]:
    """In the child before exec: SCHED_FIFO, inherited by every thread it will start."""
    def set_policy() -> None:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    return set_policy


def node_params(spec: NodeSpec, duration: float, samples_file: str | None = None,
                controller: str | None = None, min_subscribers: int = 1,
                plant: str = "sim") -> dict[str, object]:
    """The parameters a run sets on a node beyond its file and its time mode."""
    params: dict[str, object] = {}
    if spec.name == "plant":
        params["duration"] = float(duration)
        if samples_file:
            params["samples_file"] = str(Path(samples_file).resolve())
        if min_subscribers != 1:
            params["min_subscribers"] = min_subscribers
    if spec.name == "controller" and controller:
        params["controller"] = controller
    if spec.name == "injector" and plant == "driver":
        params["deadzone.enabled"] = False  # the rig's dead-zone is physical
    return params


def cli_params(spec: NodeSpec, items: Sequence[str]) -> list[str]:
    """The NAME:=VALUE of every --param NODE:NAME:=VALUE for this node."""
    return [item.partition(":")[2] for item in items if item.partition(":")[0] == spec.name]


def node_argv(spec: NodeSpec, exe: Path, params_file: Path, a: argparse.Namespace
              ) -> list[str]:
    params = node_params(spec, a.duration, a.samples_file, a.controller,
                         subscribers(a),  # with --record, --live: those too
                         a.plant)
    argv = [str(exe), *ros_args(spec, a.mode, params_file, params)]
    if spec.name == "plant" and a.plant == "sim" and a.busy_wait_us:
        argv += ["-p", f"busy_wait:={a.busy_wait_us * 1e-6!r}"]
    for assignment in cli_params(spec, a.param):
        argv += ["-p", assignment]
    return argv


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


def plan(a: argparse.Namespace) -> list[tuple[str, list[str]]]:
    """(name, argv) of every process, in start order; refuses what cannot be started."""
    names = {s.name for s in NODES}
    overrides: dict[str, Path] = {}
    for item in a.params_file:
        node, _, path = item.partition(":")
        if node not in names or not path:
            raise SystemExit(_usage(f"--params-file {item!r}: expected NODE:FILE with NODE "
                                    f"one of {sorted(names)}"))
        overrides[node] = Path(path)
    for item in a.param:
        node, sep, assignment = item.partition(":")
        if node not in names or not sep or ":=" not in assignment:
            raise SystemExit(_usage(f"--param {item!r}: expected NODE:NAME:=VALUE with NODE "
                                    f"one of {sorted(names)}"))
    out: list[tuple[str, list[str]]] = []
    if a.record:
        exe = find_executable(*RECORDER)
        if exe is None:
            raise SystemExit(_usage(
                "--record needs the recorder executable of package flexlink_record, which "
                "is not installed (build it with scripts/setup.sh)"))
        out.append(("recorder", [str(exe), "--output", str(a.record)]))
    if a.live:
        exe = find_executable(*LIVE)
        if exe is None:
            raise SystemExit(_usage("--live needs the live executable of package "
                                    "flexlink_record, which is not installed"))
        host, port = live_address(a.live)
        out.append(("live", [str(exe), "--host", host, "--port", str(port)]
                    + (["--wait-for-client"] if a.live_wait else [])))
    if a.composed:
        return out + [("graph", composed_argv(a))]
    if a.loop:
        return out + [("graph", loop_argv(a))]
    for spec in nodes(a.plant):
        exe = find_executable(spec.package, spec.executable)
        if exe is None:
            raise SystemExit(_usage(f"{spec.package} {spec.executable} is not installed "
                                    "(run scripts/setup.sh and source the install)"))
        params = overrides.get(spec.name) or share_file(spec.package, "config",
                                                        spec.params_file)
        if params is None or not Path(params).is_file():
            raise SystemExit(_usage(f"parameter file of {spec.name} not found: "
                                    f"{params or spec.params_file}"))
        out.append((spec.name, node_argv(spec, exe, Path(params), a)))
    return out


def composed_argv(a: argparse.Namespace, executable: str = "composed") -> list[str]:
    exe = find_executable("flexlink_bringup", executable)
    if exe is None:
        raise SystemExit(_usage(f"flexlink_bringup {executable} is not installed"))
    argv = [str(exe), "--mode", a.mode, "--duration", str(a.duration),
            "--min-subscribers", str(subscribers(a))]
    if a.controller:
        argv += ["--controller", a.controller]
    if a.samples_file:
        argv += ["--samples-file", str(Path(a.samples_file).resolve())]
    if executable == "composed" and a.busy_wait_us:
        argv += ["--param", f"plant:busy_wait:={a.busy_wait_us * 1e-6!r}"]
    for item in a.param:
        argv += ["--param", item]
    for item in a.params_file:
        argv += ["--params-file", item]
    return argv


def loop_argv(a: argparse.Namespace) -> list[str]:
    """The in-process loop: composed's options, and the loop's own (its tick thread and the
    threads around it get SCHED_FIFO from the loop itself, in its order)."""
    argv = composed_argv(a, "loop") + ["--plant", a.plant]
    if a.priority:
        argv += ["--priority", str(a.priority)]
    if a.busy_wait_us:
        argv += ["--busy-wait-us", str(a.busy_wait_us)]
    return argv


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
    timeout = a.timeout if a.timeout is not None else 60.0 + 20.0 * a.duration
    print(f"[run_graph] {a.mode} graph, duration {a.duration or 'until Ctrl-C'} s, "
          f"ROS_DOMAIN_ID={env['ROS_DOMAIN_ID']}, "
          f"ROS_AUTOMATIC_DISCOVERY_RANGE={env['ROS_AUTOMATIC_DISCOVERY_RANGE']}, "
          f"DDS {describe(env)}", flush=True)
    children: list[Child] = []
    plant: Child | None = None  # the process whose end is the end of the run
    reason, failed = "", False
    try:
        for name, cmd in procs:
            try:
                # the loop sets its own threads' priorities (tick above publisher above
                # executor); every other process runs wholly under SCHED_FIFO
                prio = 0 if a.loop and name == "graph" else a.priority
                children.append(Child(name, cmd, env, a.log_dir, not a.quiet, prio))
            except (OSError, subprocess.SubprocessError) as e:
                reason, failed = f"cannot start {name} (--priority {a.priority}?): {e}", True
                break
        if failed:
            raise _Abort
        plant = next(c for c in children if c.name in ("plant", "graph"))
        # --live-wait without --timeout: the run waits for its viewer as long as it takes
        waits = a.live_wait and a.timeout is None
        end = time.monotonic() + timeout if a.duration > 0 and not waits else None
        while not stop.is_set():
            if not plant.running():
                reason = "the plant ended"
                break
            early = [c.name for c in children if c is not plant and not c.running()]
            if early:
                reason, failed = f"{', '.join(early)} ended early", True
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
        # the graph first, from the plant back; the recorder and the live view last
        for c in sorted(children, key=lambda c: (c.name in ("recorder", "live"),
                                                 c is not plant)):
            c.stop(a.stop_timeout)
    ok = not failed
    print(f"[run_graph] {reason}; exits:", flush=True)
    for c in children:
        good, how = c.verdict(may_end=c.name in ("plant", "graph") and a.duration > 0)
        ok = ok and good
        print(f"[run_graph]   {c.name}: {how}", flush=True)
    return 0 if ok else EXIT_FAILED


if __name__ == "__main__":
    sys.exit(main())
