"""The one description of a flexlink run: its options, its processes, its wait and exit rules.

Everything that starts the graph is a thin shell over this module, so they cannot drift:

* ``run_graph`` (the runner: the processes as children of one Python process);
* ``launch/flexlink.launch.py`` (``ros2 launch``: the same processes as launch_ros Nodes, the
  same exit rule as event handlers);
* ``composed`` (the layout with the three nodes in one process: the same node parameters).

No rclpy, no launch import: the runner's tests exercise all of it for real.

* :data:`OPTIONS`: every option of a run, by name (a launch argument ``mode:=lockstep`` is
  the runner's ``--mode lockstep``), with its default and meaning;
* :class:`RunOptions` and :func:`check`: the options of one run, checked;
* :func:`joint_states_readers`: the wait-for-match rule (the plant's ``min_subscribers``:
  the controller, plus the recorder when the run is recorded);
* :func:`node_configs`: each node's parameter file and the parameters the run adds
  (time mode, duration, controller, the wait rule, then the user's ``--param``);
* :func:`processes`: the processes of a run in start order (the recorder first) and how
  each is started (``arguments`` before ``--ros-args``, ``ros_arguments`` after);
* :func:`exit_verdict`: what a process's exit means for the run (its end, a failure, or
  nothing).
"""

from __future__ import annotations

import argparse
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

MODES = ("realtime", "lockstep")
PLANTS = ("sim", "driver")
LAYOUTS = ("processes", "composed", "loop")
"""processes: one process per node; composed: the three nodes in one process (sim only);
loop: the in-process control loop (flexlink_bringup loop: one process, one real-time thread;
sim or driver)."""
DEFAULT_DOMAIN_ID = 42  # scripts/env.sh's default too
NAMESPACE = "flexlink"
RECORDER = ("flexlink_record", "recorder")
READERS_BELOW = 3
"""With a priority: the recorder's and the live view's SCHED_FIFO this far below it (a
recorder starved by FIFO loop processes was measured losing half the samples)."""
COMPOSED = ("flexlink_bringup", "composed")
LOOP = ("flexlink_bringup", "loop")
LIVE = ("flexlink_record", "live")  # the Foxglove live view


class OptionError(ValueError):
    """An option (or a combination of options) no run can be started with."""


@dataclass(frozen=True)
class NodeSpec:
    name: str  # the node's name (in namespace /flexlink)
    package: str
    executable: str
    params_file: str  # in share/<package>/config/
    node_name: str = ""  # the ROS node's own name, if not ``name``

    @property
    def node(self) -> str:
        return self.node_name or self.name


NODES = (
    NodeSpec("injector", "flexlink_faults", "injector", "injector_node.yaml"),
    NodeSpec("controller", "flexlink_control", "controller", "controller.yaml"),
    NodeSpec("plant", "flexlink_sim", "plant", "plant.yaml"),
)
"""In start order: downstream first (each relay subscribes once its output is matched)."""

DRIVER = NodeSpec("plant", "flexlink_hardware", "driver", "driver.yaml", "driver")
"""The real rig in the plant's seat: same topics, real time only, dead-zone physical."""


@dataclass(frozen=True)
class Option:
    """One option of a run: launch argument NAME:=VALUE, runner flag --NAME VALUE."""

    name: str
    default: str  # as text: launch arguments are text
    help: str
    choices: tuple[str, ...] = ()

    @property
    def flag(self) -> str:
        return "--" + self.name.replace("_", "-")


OPTIONS = (
    Option("mode", "lockstep", "realtime (wall-clock ticks) | lockstep (the plant is the "
           "clock: deterministic)", MODES),
    Option("duration", "10.0", "s of sample time, then the plant ends and the run with it "
           "(real time: wall time); 0: until stopped (the paper's run: 10)"),
    Option("controller", "", "diftc | pdc | bc | ftc; '': controller.yaml's (diftc)"),
    Option("record", "", "record the run to this MCAP path (flexlink_record recorder, "
           "started first, stopped last; the plant waits for it); '': no recording"),
    Option("live", "", "[HOST:]PORT: serve the run to Foxglove with flexlink_record's live "
           "node on ws://HOST:PORT (HOST default 127.0.0.1; PORT 0: any free port); started "
           "before the graph, stopped last, the plant waits for it; '': none"),
    Option("live_wait", "false", "with live: the plant starts once a Foxglove client has "
           "subscribed (lockstep: watch from sample 0); the runner then has no run timeout "
           "unless --timeout is given", ("true", "false")),
    Option("samples_file", "", "the plant writes every sample and its timing to this .npz"),
    Option("plant", "sim", "sim: the simulated link (flexlink_sim plant); driver: the real "
           "rig (flexlink_hardware driver, real time only, the injector's dead-zone off, "
           "its parameter file e.g. share/flexlink_hardware/config/driver_fake.yaml via "
           "params_file plant:FILE)", PLANTS),
    Option("layout", "processes", "processes: one process per node; composed: plant, "
           "controller and injector in one process (sim only); loop: the in-process control "
           "loop, one process and one real-time thread doing read -> controller -> injector "
           "-> write (sim or driver: the layout recommended for the rig, docs/hardware.md)",
           LAYOUTS),
    Option("priority", "0", "SCHED_FIFO priority 1..99 (needs CAP_SYS_NICE): every process "
           "of the run (layout loop: its tick thread, and its other threads below it); 0: "
           "normal scheduling"),
    Option("busy_wait_us", "0", "us at the end of each period the plant's tick spins instead "
           "of sleeping (the plant's busy_wait; simulated plant only), e.g. 200"),
    Option("params_file", "", "NODE:FILE, a node's parameter file instead of the shipped "
           "one (runner: repeat the flag; launch: space-separated)"),
    Option("param", "", "NODE:NAME:=VALUE, one more parameter for a node, e.g. "
           "injector:faults.kind:=none (runner: repeat the flag; launch: ';'-separated)"),
    Option("observers", "0", "nodes outside the run that take every topic (a recorder or "
           "a live view started on their own): every node waits for them, as for record "
           "and live, before the first sample"),
    Option("stop_timeout", "10.0", "s each process gets to end after SIGINT before it is "
           "killed"),
)
OPTION_NAMES = tuple(o.name for o in OPTIONS)


@dataclass(frozen=True)
class RunOptions:
    """The options of one run (see :data:`OPTIONS`)."""

    mode: str = "lockstep"
    duration: float = 10.0
    controller: str = ""
    record: str = ""
    live: str = ""  # [HOST:]PORT
    live_wait: bool = False
    samples_file: str = ""
    plant: str = "sim"
    layout: str = "processes"
    params_file: tuple[str, ...] = ()  # NODE:FILE
    param: tuple[str, ...] = ()  # NODE:NAME:=VALUE
    stop_timeout: float = 10.0
    priority: int = 0
    busy_wait_us: float = 0.0
    observers: int = 0


def options_from_text(values: Mapping[str, str]) -> RunOptions:
    """RunOptions from launch arguments (text), checked; a missing name takes its default."""
    unknown = sorted(set(values) - set(OPTION_NAMES))
    if unknown:
        raise OptionError(f"unknown option(s) {unknown}; options: {list(OPTION_NAMES)}")
    text = {o.name: values.get(o.name, o.default) for o in OPTIONS}
    return check(RunOptions(
        mode=text["mode"], duration=_number("duration", text["duration"]),
        controller=text["controller"], record=text["record"], live=text["live"],
        live_wait=_boolean("live_wait", text["live_wait"]),
        samples_file=text["samples_file"], plant=text["plant"], layout=text["layout"],
        params_file=tuple(text["params_file"].split()),
        param=tuple(s.strip() for s in text["param"].split(";") if s.strip()),
        stop_timeout=_number("stop_timeout", text["stop_timeout"]),
        priority=_integer("priority", text["priority"]),
        busy_wait_us=_number("busy_wait_us", text["busy_wait_us"]),
        observers=_integer("observers", text["observers"])))


def add_arguments(parser: argparse.ArgumentParser, names: Sequence[str] = OPTION_NAMES) -> None:
    """The options as runner-style flags (--mode, --params-file NODE:FILE repeated, ...)."""
    for o in OPTIONS:
        if o.name not in names:
            continue
        kw: dict = {"help": o.help, "dest": o.name}
        if o.name in ("params_file", "param"):
            kw.update(action="append", default=[],
                      metavar="NODE:FILE" if o.name == "params_file" else "NODE:NAME:=VALUE")
        elif o.name in ("duration", "stop_timeout", "busy_wait_us"):
            kw.update(type=float, default=float(o.default))
        elif o.name in ("priority", "observers"):
            kw.update(type=int, default=int(o.default))
        elif o.name == "live_wait":
            kw.update(action="store_true")
        else:
            kw.update(default=o.default)
            if o.choices:
                kw.update(choices=o.choices)
        parser.add_argument(o.flag, **kw)


def options_from_arguments(a: argparse.Namespace) -> RunOptions:
    """RunOptions from the flags of :func:`add_arguments`, checked."""
    given = {name: getattr(a, name) for name in OPTION_NAMES if hasattr(a, name)}
    for name in ("params_file", "param"):
        if name in given:
            given[name] = tuple(given[name])
    return check(RunOptions(**given))


def _boolean(name: str, text: str) -> bool:
    if text.lower() in ("true", "1"):
        return True
    if text.lower() in ("false", "0"):
        return False
    raise OptionError(f"{name} must be true or false, got {text!r}")


def _integer(name: str, text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise OptionError(f"{name} must be an integer, got {text!r}") from None


def _number(name: str, text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise OptionError(f"{name} must be a number, got {text!r}") from None


def check(o: RunOptions) -> RunOptions:
    """The options, or OptionError naming what no run can be started with."""
    for name, choices in (("mode", MODES), ("plant", PLANTS), ("layout", LAYOUTS)):
        if getattr(o, name) not in choices:
            raise OptionError(f"{name} must be one of {choices}, got {getattr(o, name)!r}")
    for name in ("duration", "stop_timeout"):
        v = getattr(o, name)
        if not math.isfinite(v) or v < 0:
            raise OptionError(f"{name} must be a finite number >= 0, got {v!r}")
    if o.observers < 0:
        raise OptionError(f"observers must be >= 0, got {o.observers}")
    if not 0 <= o.priority <= 99:
        raise OptionError(f"priority must be in 0..99, got {o.priority}")
    if not (math.isfinite(o.busy_wait_us) and 0 <= o.busy_wait_us < 1000):
        raise OptionError(f"busy_wait_us must be in [0, 1000), got {o.busy_wait_us!r}")
    if o.plant == "driver" and o.mode == "lockstep":
        raise OptionError("the driver runs in real time only: mode realtime (hardware does "
                          "not wait for the graph)")
    if o.plant == "driver" and o.layout == "composed":
        raise OptionError("the driver cannot run in layout composed: it keeps a process of "
                          "its own (or runs the in-process loop: layout loop)")
    if o.live_wait and not o.live:
        raise OptionError("live_wait needs live [HOST:]PORT")
    if o.live:
        live_address(o.live)
    names = [s.name for s in nodes(o.plant)]
    for item in o.params_file:
        node, _, path = item.partition(":")
        if node not in names or not path:
            raise OptionError(f"params_file {item!r}: expected NODE:FILE with NODE one of "
                              f"{sorted(names)}")
    for item in o.param:
        node, sep, assignment = item.partition(":")
        if node not in names or not sep or ":=" not in assignment:
            raise OptionError(f"param {item!r}: expected NODE:NAME:=VALUE with NODE one of "
                              f"{sorted(names)}")
    return o


def live_address(text: str) -> tuple[str, int]:
    """(host, port) of live [HOST:]PORT."""
    host, sep, port = text.rpartition(":")
    host = host.strip("[]") if sep else "127.0.0.1"
    try:
        n = int(port)
    except ValueError:
        n = -1
    if not host or not 0 <= n <= 65535:
        raise OptionError(f"live takes [HOST:]PORT with PORT in 0..65535, got {text!r}")
    return host, n


def nodes(plant: str = "sim") -> tuple[NodeSpec, ...]:
    """The graph with the simulated plant ("sim") or the rig's driver ("driver")."""
    if plant not in PLANTS:
        raise OptionError(f"plant must be one of {PLANTS}, got {plant!r}")
    return NODES if plant == "sim" else (*NODES[:-1], DRIVER)


def spec(name: str) -> NodeSpec:
    """The NodeSpec called name."""
    for s in NODES:
        if s.name == name:
            return s
    raise KeyError(f"no node {name!r} in the graph (nodes: {[s.name for s in NODES]})")


# -- the wait rule -----------------------------------------------------------------------
def observers(o: RunOptions) -> int:
    """The nodes beside the loop that take every topic, which every node waits for before
    its first message (else the bag misses the first samples, or all of them): the
    recorder when the run is recorded, the live view when it has a node of its own (with a
    recording, the recorder serves the live view from its own subscriptions), and the
    ``observers`` started outside the run."""
    return bool(o.record) + bool(o.live and not o.record) + o.observers


def joint_states_readers(o: RunOptions) -> int:
    """joint_states subscriptions the plant waits for before sample 0 (its min_subscribers):
    the controller and the observers."""
    return 1 + observers(o)


# -- the nodes' parameters ---------------------------------------------------------------
def mode_parameters(s: NodeSpec, mode: str) -> dict[str, object]:
    """The parameters a time mode sets on a node."""
    if mode not in MODES:
        raise OptionError(f"mode must be one of {MODES}, got {mode!r}")
    if s.name == "plant":
        return {"mode": mode}
    return {"use_sim_time": mode == "lockstep"}


def run_parameters(s: NodeSpec, o: RunOptions) -> dict[str, object]:
    """The parameters a run sets on a node beyond its file: the time mode's, then the run's."""
    params = mode_parameters(s, o.mode)
    if s.name == "plant":
        params["duration"] = float(o.duration)
        if o.busy_wait_us and o.plant == "sim":
            params["busy_wait"] = o.busy_wait_us / 1e6
        if o.layout == "loop" and o.priority:
            params["realtime_priority"] = o.priority  # the loop's tick thread
        if o.samples_file:
            params["samples_file"] = str(Path(o.samples_file).resolve())
        params["min_subscribers"] = joint_states_readers(o)
        if o.plant == "sim":
            params["observers"] = observers(o)
    if s.name in ("controller", "injector"):
        params["observers"] = observers(o)
    if s.name == "controller" and o.controller:
        params["controller"] = o.controller
    if s.name == "injector" and o.plant == "driver":
        params["deadzone.enabled"] = False  # the rig's dead-zone is physical
    return params


def user_parameters(s: NodeSpec, items: Sequence[str]) -> list[str]:
    """The NAME:=VALUE of every NODE:NAME:=VALUE for this node."""
    return [item.partition(":")[2] for item in items if item.partition(":")[0] == s.name]


@dataclass(frozen=True)
class NodeConfig:
    """One node of a run: its parameter file, then the run's parameters, then the user's."""

    spec: NodeSpec
    params_file: Path
    parameters: dict[str, object]
    assignments: tuple[str, ...]  # NAME:=VALUE, as given

    def ros_arguments(self) -> list[str]:
        """``--params-file FILE -p k:=v ...`` (after ``--ros-args``)."""
        out = ["--params-file", str(self.params_file)]
        for key, value in self.parameters.items():
            out += ["-p", f"{key}:={ros_value(value)}"]
        for assignment in self.assignments:
            out += ["-p", assignment]
        return out


def params_file(s: NodeSpec, o: RunOptions) -> Path:
    """The node's parameter file: --params-file NODE:FILE, else the shipped one."""
    given = [item.partition(":")[2] for item in o.params_file if item.partition(":")[0] == s.name]
    path = Path(given[-1]) if given else share_file(s.package, "config", s.params_file)
    if path is None:
        raise OptionError(f"parameter file of {s.name} not installed: share/{s.package}/"
                          f"config/{s.params_file} (build with colcon and source the install)")
    if not path.is_file():
        raise OptionError(f"parameter file of {s.name} not found: {path}")
    return path.resolve()


def ros_args(s: NodeSpec, mode: str, file: Path | None = None,
             params: Mapping[str, object] | None = None) -> list[str]:
    """``--ros-args --params-file FILE -p k:=v ...`` for one node started on its own (tests,
    benchmarks): its shipped file (or ``file``), the time mode's parameters, then params."""
    path = file or share_file(s.package, "config", s.params_file)
    if path is None:
        raise FileNotFoundError(f"parameter file of {s.name} not installed: "
                                f"share/{s.package}/config/{s.params_file}")
    c = NodeConfig(s, Path(path), {**mode_parameters(s, mode), **(params or {})}, ())
    return ["--ros-args", *c.ros_arguments()]


def node_configs(o: RunOptions) -> list[NodeConfig]:
    """Every node of the run, in start order."""
    check(o)
    return [NodeConfig(s, params_file(s, o), run_parameters(s, o),
                       tuple(user_parameters(s, o.param))) for s in nodes(o.plant)]


# -- the processes -----------------------------------------------------------------------
@dataclass(frozen=True)
class Process:
    """One process of a run and how it is started."""

    name: str  # recorder | injector | controller | plant | graph (the composed layout)
    package: str
    executable: str
    arguments: tuple[str, ...] = ()  # before --ros-args
    ros_arguments: tuple[str, ...] = ()  # after --ros-args
    ends_run: bool = False  # the plant (or the process holding it): its end ends the run
    priority: int = 0  # SCHED_FIFO for the whole process, set by whoever starts it
    stops_last: bool = False  # the recorder: stopped once every other process has ended
    node: str | None = None  # the ROS node it is, if it is one node

    def argv(self, exe: str | Path) -> list[str]:
        ros = ["--ros-args", *self.ros_arguments] if self.ros_arguments else []
        return [str(exe), *self.arguments, *ros]


def option_arguments(o: RunOptions, names: Sequence[str]) -> list[str]:
    """The runner-style flags (--mode lockstep ...) of these options, where not default."""
    out: list[str] = []
    defaults = RunOptions()
    for name in names:
        value = getattr(o, name)
        if value == getattr(defaults, name) and name not in ("mode", "duration"):
            continue
        flag = "--" + name.replace("_", "-")
        if isinstance(value, tuple):
            for item in value:
                out += [flag, item]
        else:
            out += [flag, str(value)]
    return out


COMPOSED_OPTIONS = ("mode", "duration", "controller", "record", "live", "samples_file",
                    "params_file", "param", "busy_wait_us", "observers")
"""What the composed process is told (it neither records nor serves: --record and --live
tell it the wait rule)."""
LOOP_OPTIONS = (*COMPOSED_OPTIONS, "plant", "priority")
"""What the loop process is told (it sets its threads' priorities itself)."""


def processes(o: RunOptions) -> list[Process]:
    """The processes of the run, in start order: the recorder first, the plant last."""
    check(o)
    out: list[Process] = []
    below = max(1, o.priority - READERS_BELOW) if o.priority else 0
    if o.record:
        live: tuple[str, ...] = ()
        if o.live:  # the view on the recorder's subscriptions: no extra one on the loop
            host, port = live_address(o.live)
            live = ("--live-host", host, "--live-port", str(port),
                    *(("--live-wait",) if o.live_wait else ()))
        out.append(Process("recorder", *RECORDER, arguments=("--output", str(o.record), *live),
                           node="recorder", stops_last=True, priority=below))
    elif o.live:
        host, port = live_address(o.live)
        out.append(Process("live", *LIVE, node="live", stops_last=True, priority=below,
                           arguments=("--host", host, "--port", str(port),
                                      *(("--wait-for-client",) if o.live_wait else ()))))
    configs = node_configs(o)  # refuses a missing parameter file, in every layout
    if o.layout == "composed":
        out.append(Process("graph", *COMPOSED, ends_run=True, priority=o.priority,
                           arguments=tuple(option_arguments(o, COMPOSED_OPTIONS))))
        return out
    if o.layout == "loop":
        out.append(Process("graph", *LOOP, ends_run=True,
                           arguments=tuple(option_arguments(o, LOOP_OPTIONS))))
        return out
    for c in configs:
        out.append(Process(c.spec.name, c.spec.package, c.spec.executable,
                           ros_arguments=tuple(c.ros_arguments()), priority=o.priority,
                           ends_run=c.spec.name == "plant", node=c.spec.node))
    return out


# -- the exit rule -----------------------------------------------------------------------
@dataclass(frozen=True)
class Verdict:
    ok: bool  # False: the run failed
    ends_run: bool  # True: stop every other process now
    text: str  # how it ended


def exit_verdict(p: Process, code: int | None, asked_to_stop: bool, o: RunOptions,
                 killed: bool = False) -> Verdict:
    """What the exit (code) of process p means for the run.

    A non-zero exit or a signal fails the run (a node that refused its parameters exits 2
    at start). The plant ending by itself (exit 0, with a duration) is the end of the run.
    Any other process ending by itself before it was asked to stop fails it too.
    """
    if killed:
        return Verdict(False, True, f"killed after no exit within the stop timeout "
                       f"(code {code})")
    if code is None:
        return Verdict(False, True, "still running")
    if code < 0:
        import signal

        return Verdict(False, True, f"ended by signal {signal.Signals(-code).name}")
    if code != 0:
        return Verdict(False, True, f"exit {code}")
    if asked_to_stop:
        return Verdict(True, False, "exit 0 after SIGINT")
    if p.ends_run and o.duration > 0:
        return Verdict(True, True, "exit 0")
    return Verdict(False, True, "exit 0 before it was asked to stop")


# -- installed files ---------------------------------------------------------------------
def _prefixes() -> list[Path]:
    return [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]


def find_executable(package: str, executable: str) -> Path | None:
    """<prefix>/lib/<package>/<executable> (where `ros2 run` looks), or None."""
    for prefix in _prefixes():
        path = prefix / "lib" / package / executable
        if path.is_file() and os.access(path, os.X_OK):
            return path
    return None


def share_file(package: str, *parts: str) -> Path | None:
    """<prefix>/share/<package>/<parts>, or None."""
    for prefix in _prefixes():
        path = prefix / "share" / package / Path(*parts)
        if path.is_file():
            return path
    return None


def ros_value(v: object) -> str:
    """A value as `-p name:=value` wants it (YAML)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(ros_value(x) for x in v) + "]"
    return str(v)

