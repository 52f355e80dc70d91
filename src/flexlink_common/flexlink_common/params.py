"""ROS parameters <-> the libraries' nested mappings: declared with descriptors, every value
type-checked by the node itself, unknown names refused.

A node is created with ``automatically_declare_parameters_from_overrides=True`` so every
key of its ``--params-file`` becomes a parameter; :func:`read_parameters` then declares the
expected ones (with the library's defaults), refuses any override it does not know, naming
it, and checks every value against its default's type and its range
(flexlink_common.param_file.check_value). rcl keeps a file's value when a later ``-p`` gives
another type, so the node reads the ROS arguments of its process again
(flexlink_common.ros_args) and checks what it was asked for, not what rcl kept. Nested keys
are dotted: ``link.EI`` <-> {"link": {"EI": ...}}.

Each parameter is declared with a ParameterDescriptor: its description, its range
(FloatingPointRange / IntegerRange) and read_only unless it is one that may change while the
node runs, so ``ros2 param describe`` shows all three and rclpy refuses a set of a read-only
parameter or of a value of another type.
"""

from __future__ import annotations

import sys
from collections.abc import Collection, Mapping, Sequence
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.node import Node

from .node_main import ConfigError
from .param_file import Range, check_value, flatten, range_text, unflatten
from .ros_args import ArgumentError, requested_parameters

# parameters rclpy itself owns on every node
_BUILTIN = {"use_sim_time", "start_type_description_service"}
_FLOAT_MAX = sys.float_info.max
_INT_MAX = 2**63 - 1


def read_parameters(node: Node, defaults: Mapping[str, Any],
                    descriptions: Mapping[str, str] | None = None,
                    ranges: Mapping[str, Range] | None = None,
                    runtime: Collection[str] = (),
                    argv: Sequence[str] | None = None) -> dict[str, Any]:
    """Declare ``defaults`` (nested), read and check the overrides, refuse unknown names.

    ``runtime``: the names that may be set while the node runs (the others are read-only).
    ``argv``: the process's arguments (default sys.argv), whose ``--params-file`` and ``-p``
    are checked as given. Returns the nested mapping of every expected parameter's value;
    a bad value raises ConfigError naming the parameter.
    """
    flat = flatten(defaults)
    descriptions = descriptions or {}
    ranges = ranges or {}
    unknown = sorted(
        name for name in node.get_parameters_by_prefix("")
        if name not in flat and name not in _BUILTIN
    )
    if unknown:
        raise ConfigError(
            f"unknown parameter(s) {unknown} for node {node.get_name()}; "
            f"expected some of {sorted(flat)}")
    try:
        requested = requested_parameters(sys.argv if argv is None else argv, node.get_name(),
                                         node.get_namespace())
    except ArgumentError as e:
        raise ConfigError(str(e)) from None
    values: dict[str, Any] = {}
    for name, default in flat.items():
        if isinstance(default, (list, tuple)) and len(default) == 0:
            raise ConfigError(f"parameter {name} needs a non-empty default")
        if name in requested:
            value, source = requested[name]
        elif node.has_parameter(name):
            value, source = node.get_parameter(name).value, "override"
        else:
            value, source = default, ""
        try:
            value = check_value(name, _py_value(value), default, ranges.get(name), source)
        except ValueError as e:
            raise ConfigError(str(e)) from None
        descriptor = descriptor_for(name, value, descriptions.get(name, ""), ranges.get(name),
                                    read_only=name not in runtime)
        if node.has_parameter(name):  # auto-declared from an override: declare it again,
            node.undeclare_parameter(name)  # with its descriptor and the checked value
        try:  # the checked value, not rcl's (ignore_override)
            node.declare_parameter(name, _ros_value(value), descriptor, ignore_override=True)
        except Exception as e:  # rclpy's own refusal: one line naming it, exit 2
            raise ConfigError(f"parameter {name}: {e}") from None
        values[name] = value
    return unflatten(values)


def descriptor_for(name: str, value: Any, description: str, rng: Range | None,
                   read_only: bool) -> ParameterDescriptor:
    """The ParameterDescriptor of one parameter (its range only for a number)."""
    text = description + (f" [range {range_text(rng)}]" if rng is not None else "")
    d = ParameterDescriptor(name=name, description=text, read_only=read_only)
    scalar = value[0] if isinstance(value, list) and value else value
    if rng is not None and not isinstance(value, list) and not isinstance(scalar, bool):
        lo, hi = rng
        if isinstance(scalar, int):
            d.integer_range = [IntegerRange(
                from_value=int(lo) if lo is not None else -_INT_MAX - 1,
                to_value=int(hi) if hi is not None else _INT_MAX, step=0)]
        elif isinstance(scalar, float):
            d.floating_point_range = [FloatingPointRange(
                from_value=float(lo) if lo is not None else -_FLOAT_MAX,
                to_value=float(hi) if hi is not None else _FLOAT_MAX, step=0.0)]
    return d


def _ros_value(v: Any) -> Any:
    if isinstance(v, tuple):
        return list(v)
    return v


def _py_value(v: Any) -> Any:
    if isinstance(v, (list, tuple)) or type(v).__name__ == "array":
        return list(v)
    return v
