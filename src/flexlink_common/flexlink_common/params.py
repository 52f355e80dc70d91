"""ROS parameters ↔ the libraries' nested mappings, with unknown names refused.

A node is created with ``automatically_declare_parameters_from_overrides=True`` so every
key of its ``--params-file`` becomes a parameter; :func:`read_parameters` then declares the
expected ones (with the library's defaults), and refuses any override it does not know,
naming it. Nested keys are dotted: ``link.EI`` ↔ {"link": {"EI": ...}}.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node

from .node_main import ConfigError
from .param_file import flatten, unflatten

# parameters rclpy itself owns on every node
_BUILTIN = {"use_sim_time", "start_type_description_service"}


def read_parameters(node: Node, defaults: Mapping[str, Any],
                    descriptions: Mapping[str, str] | None = None) -> dict[str, Any]:
    """Declare ``defaults`` (nested), read the overrides, refuse unknown names.

    Each parameter is declared with its description (``ros2 param describe`` shows it).
    Values keep the type of the override; a default of None must be given by the file.
    Returns the nested mapping of every expected parameter's value.
    """
    flat = flatten(defaults)
    descriptions = descriptions or {}
    unknown = sorted(
        name for name in node.get_parameters_by_prefix("")
        if name not in flat and name not in _BUILTIN
    )
    if unknown:
        raise ConfigError(
            f"unknown parameter(s) {unknown} for node {node.get_name()}; "
            f"expected some of {sorted(flat)}")
    values: dict[str, Any] = {}
    for name, default in flat.items():
        descriptor = ParameterDescriptor(description=descriptions.get(name, ""))
        if node.has_parameter(name):  # auto-declared from an override: declare it again,
            value = node.get_parameter(name).value  # with its descriptor
            node.undeclare_parameter(name)
            value = node.declare_parameter(name, value, descriptor).value
        else:
            if isinstance(default, (list, tuple)) and len(default) == 0:
                raise ConfigError(f"parameter {name} needs a non-empty default")
            value = node.declare_parameter(name, _ros_value(default), descriptor).value
        values[name] = _py_value(value)
    return unflatten(values)


def _ros_value(v: Any) -> Any:
    if isinstance(v, tuple):
        return list(v)
    return v


def _py_value(v: Any) -> Any:
    if isinstance(v, (list, tuple)) or type(v).__name__ == "array":
        return list(v)
    return v
