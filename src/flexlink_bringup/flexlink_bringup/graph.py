"""What the flexlink graph is: its nodes, their installed executables and parameter files.

The runner (run_graph) starts exactly these; launch/flexlink.launch.py names the same (a
test holds the two together). Per time mode, the parameters every start adds:
lockstep makes the plant the clock and every other node run on sim time.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

MODES = ("realtime", "lockstep")
DEFAULT_DOMAIN_ID = 42  # scripts/env.sh's default too
RECORDER = ("flexlink_record", "recorder")
LIVE = ("flexlink_record", "live")  # the Foxglove live view


@dataclass(frozen=True)
class NodeSpec:
    name: str  # the node's name (in namespace /flexlink)
    package: str
    executable: str
    params_file: str  # in share/<package>/config/


NODES = (
    NodeSpec("injector", "flexlink_faults", "injector", "injector_node.yaml"),
    NodeSpec("controller", "flexlink_control", "controller", "controller.yaml"),
    NodeSpec("plant", "flexlink_sim", "plant", "plant.yaml"),
)
"""In start order: downstream first (each relay subscribes once its output is matched)."""

DRIVER = NodeSpec("plant", "flexlink_hardware", "driver", "driver.yaml")
"""The real rig in the plant's seat: same topics, real time only, dead-zone physical."""

PLANTS = ("sim", "driver")


def nodes(plant: str = "sim") -> tuple[NodeSpec, ...]:
    """The graph with the simulated plant ("sim") or the rig's driver ("driver")."""
    if plant not in PLANTS:
        raise ValueError(f"plant must be one of {PLANTS}, got {plant!r}")
    return NODES if plant == "sim" else (*NODES[:-1], DRIVER)


def mode_parameters(spec: NodeSpec, mode: str) -> dict[str, object]:
    """The parameters a time mode sets on a node."""
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    if spec.name == "plant":
        return {"mode": mode}
    return {"use_sim_time": mode == "lockstep"}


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


def ros_args(spec: NodeSpec, mode: str, params_file: Path | None = None,
             params: dict[str, object] | None = None) -> list[str]:
    """``--ros-args --params-file <shipped file> -p k:=v ...`` for one node in a time mode."""
    path = params_file or share_file(spec.package, "config", spec.params_file)
    if path is None:
        raise FileNotFoundError(f"parameter file of {spec.name} not installed: "
                                f"share/{spec.package}/config/{spec.params_file}")
    out = ["--ros-args", "--params-file", str(path)]
    for key, value in {**mode_parameters(spec, mode), **(params or {})}.items():
        out += ["-p", f"{key}:={ros_value(value)}"]
    return out


def spec(name: str) -> NodeSpec:
    """The NodeSpec called name."""
    for s in NODES:
        if s.name == name:
            return s
    raise KeyError(f"no node {name!r} in the graph (nodes: {[s.name for s in NODES]})")
