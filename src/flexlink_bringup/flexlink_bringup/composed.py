"""composed: the plant, the controller and the injector as three nodes in ONE process.

    composed --mode lockstep --duration 10 [--controller pdc] [--param NODE:NAME:=VALUE]

The same node classes, topics, parameter files and checks as the separate executables
(ROS 2 composition, the rclpy way: one context, one EventsExecutor); messages between
them stay in the process (Fast DDS delivers to a reader of the same participant without a
transport), so a sample goes round the loop without waking another process. For the
simulation only: a user with the rig keeps the driver a process of its own.
run_graph --composed starts it.

Each node gets the parameters of its own file (the shipped one, or --params-file
NODE:FILE) as overrides, then those of the time mode, then --param NODE:NAME:=VALUE.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml
from rclpy.node import Node
from rclpy.parameter import Parameter

from flexlink_common.node_main import EXIT_CONFIG, ConfigError, run_nodes
from flexlink_common.param_file import flatten

from .graph import MODES, NODES, NodeSpec, mode_parameters, share_file
from .run_graph import cli_params, node_params


def parse_args(argv: Sequence[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="composed", description=__doc__.split("\n\n")[0])
    p.add_argument("--mode", choices=MODES, default="lockstep")
    p.add_argument("--duration", type=float, default=10.0)
    p.add_argument("--controller")
    p.add_argument("--samples-file")
    p.add_argument("--min-subscribers", type=int, default=1)
    p.add_argument("--param", action="append", default=[], metavar="NODE:NAME:=VALUE")
    p.add_argument("--params-file", action="append", default=[], metavar="NODE:FILE")
    return p.parse_args(list(argv))


def file_parameters(path: Path, node: str) -> dict[str, Any]:
    """The ros__parameters of a ROS parameter file that apply to node (flattened)."""
    try:
        with open(path, encoding="utf-8") as fh:
            doc = yaml.safe_load(fh) or {}
    except (OSError, yaml.YAMLError) as e:
        raise ConfigError(f"parameter file {path}: {e}") from None
    out: dict[str, Any] = {}
    for key in ("/**", f"/**/{node}", node, f"/flexlink/{node}"):
        section = doc.get(key) if isinstance(doc, Mapping) else None
        if isinstance(section, Mapping):
            out.update(flatten(section.get("ros__parameters") or {}))
    return out


def overrides(spec: NodeSpec, a: argparse.Namespace) -> list[Parameter]:
    files = dict(item.partition(":")[::2] for item in a.params_file)
    path = Path(files[spec.name]) if spec.name in files else share_file(
        spec.package, "config", spec.params_file)
    if path is None:
        raise ConfigError(f"parameter file of {spec.name} not installed: {spec.params_file}")
    values = file_parameters(path, spec.name)
    values.update(mode_parameters(spec, a.mode))
    values.update(node_params(spec, a.duration, a.samples_file, a.controller,
                              a.min_subscribers, getattr(a, "plant", "sim")))
    for assignment in cli_params(spec, a.param):
        name, _, text = assignment.partition(":=")
        values[name] = yaml.safe_load(text)
    return [Parameter(k, value=v) for k, v in values.items()]


def node_classes() -> dict[str, Callable[..., Node]]:
    from flexlink_control.controller_node import ControllerNode
    from flexlink_faults.injector_node import InjectorNode
    from flexlink_sim.plant_node import PlantNode

    return {"plant": PlantNode, "controller": ControllerNode, "injector": InjectorNode}


def main(argv: Sequence[str] | None = None) -> int:
    a = parse_args(sys.argv[1:] if argv is None else argv)
    classes = node_classes()
    try:
        params = {s.name: overrides(s, a) for s in NODES}
    except (ConfigError, ValueError, TypeError) as e:
        print(f"[composed] configuration error: {e}", file=sys.stderr, flush=True)
        return EXIT_CONFIG
    # the plant first: its executor kind is the process's, its done future ends it
    order = sorted(NODES, key=lambda s: s.name != "plant")
    makers = [lambda s=s: classes[s.name](parameter_overrides=params[s.name],
                                          use_global_arguments=False) for s in order]
    return run_nodes(makers, ["composed"], on_shutdown=lambda n: n.finish_run())


if __name__ == "__main__":
    sys.exit(main())
