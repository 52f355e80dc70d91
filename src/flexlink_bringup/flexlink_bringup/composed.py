"""composed: the plant, the controller and the injector as three nodes in ONE process.

    composed --mode lockstep --duration 10 [--controller pdc] [--param NODE:NAME:=VALUE]

The same node classes, topics, parameter files and checks as the separate executables
(ROS 2 composition, the rclpy way: one context, one EventsExecutor); messages between
them stay in the process (Fast DDS delivers to a reader of the same participant without a
transport), so a sample goes round the loop without waking another process. For the
simulation only: a user with the rig keeps the driver a process of its own.
run_graph --composed starts it.

It takes run_graph's options (flexlink_bringup.graph: --record PATH only tells it that a
recorder reads joint_states too, the plant's wait). Each node gets, as overrides, what
graph.node_configs() gives the separate executables: its parameter file (the shipped one,
or --params-file NODE:FILE, the sections for that node, typed as rcl types them), then the
run's parameters (time mode, duration, ...), then --param NODE:NAME:=VALUE; each node then
checks them as it checks its command line (flexlink_common.params).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from typing import Any

from rclpy.node import Node
from rclpy.parameter import Parameter

from flexlink_common.node_main import EXIT_CONFIG, ConfigError, run_nodes
from flexlink_common.ros_args import ArgumentError, load_params_file, node_parameters, parse_yaml

from . import graph
from .graph import COMPOSED_OPTIONS, NodeConfig, OptionError, RunOptions


def parse_args(argv: Sequence[str], prog: str = "composed",
               names: Sequence[str] = COMPOSED_OPTIONS,
               more: Callable[[argparse.ArgumentParser], None] | None = None
               ) -> tuple[RunOptions, argparse.Namespace]:
    """The run's options (flexlink_bringup.graph), as run_graph passes them; with
    ``--min-subscribers N`` the plant waits for N joint_states readers instead (a test's
    own probe, say)."""
    p = argparse.ArgumentParser(prog=prog, description=__doc__.split("\n\n")[0])
    graph.add_arguments(p, names)
    p.add_argument("--min-subscribers", type=int, help="joint_states readers the plant waits "
                   "for (default: graph.joint_states_readers, 2 with --record)")
    if more is not None:
        more(p)
    a = p.parse_args(list(argv))
    a.layout = prog
    if a.min_subscribers is not None:
        a.param = [*a.param, f"plant:min_subscribers:={a.min_subscribers}"]
    try:
        return graph.options_from_arguments(a), a
    except OptionError as e:
        p.error(str(e))
        raise


def overrides(config: NodeConfig) -> list[Parameter]:
    """The node's file, then the run's parameters, then the user's (as rcl would order
    ``--params-file FILE -p ...``)."""
    s = config.spec
    try:
        values: dict[str, Any] = node_parameters(load_params_file(config.params_file), s.node,
                                                 graph.NAMESPACE)
        values.update(config.parameters)
        for assignment in config.assignments:
            name, _, text = assignment.partition(":=")
            values[name] = parse_yaml(text, f"param {s.name}:{assignment}")
    except ArgumentError as e:
        raise ConfigError(str(e)) from None
    return [Parameter(k, value=v) for k, v in values.items()]


def node_classes() -> dict[str, Callable[..., Node]]:
    from flexlink_control.controller_node import ControllerNode
    from flexlink_faults.injector_node import InjectorNode
    from flexlink_sim.plant_node import PlantNode

    return {"plant": PlantNode, "controller": ControllerNode, "injector": InjectorNode}


def main(argv: Sequence[str] | None = None) -> int:
    options, _ = parse_args(sys.argv[1:] if argv is None else argv)
    classes = node_classes()
    try:
        configs = graph.node_configs(options)
        params = {c.spec.name: overrides(c) for c in configs}
    except (ConfigError, OptionError, ValueError, TypeError) as e:
        print(f"[composed] configuration error: {e}", file=sys.stderr, flush=True)
        return EXIT_CONFIG
    # the plant first: its executor kind is the process's, its done future ends it
    order = sorted((c.spec for c in configs), key=lambda s: s.name != "plant")
    makers = [lambda s=s: classes[s.name](parameter_overrides=params[s.name],
                                          use_global_arguments=False) for s in order]
    return run_nodes(makers, ["composed"], on_shutdown=lambda n: n.finish_run())


if __name__ == "__main__":
    sys.exit(main())
