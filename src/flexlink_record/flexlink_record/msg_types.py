"""Which message classes the record tools may use: an allowlist, never a name from a file.

A bag's schema name, or a type name the graph advertises, is data. Turning it into a Python
class by importing whatever module it names would let a crafted bag run code
(``this/msg/Foo`` imports ``this``; ``os/path/join`` names a function). So:

* :func:`message_class` gives a class only for a type of one of :data:`INTERFACE_PACKAGES`
  (the interface packages flexlink pins: common_interfaces and rcl_interfaces), only
  ``pkg/msg/Name`` with a plain identifier, and only if what it finds is a generated ROS
  message class of that package. Anything else raises :class:`TypeNotAllowed` (one line).
* :func:`contract_types` is the topic contract (interfaces.md): the type each of the
  graph's topics must have. :func:`check_contract` says, in one line, when a bag or a graph
  carries another type on one of them.
* :func:`same_definition` compares a bag's schema text with the installed definition of
  its type, field by field (rosbags' parser; comments and spacing do not count): bytes
  that claim a type but were written with another definition are refused before they are
  published.
"""

from __future__ import annotations

import importlib
import re
from collections.abc import Mapping

from flexlink_common import topics as T

from .schema import full_type, message_definition

INTERFACE_PACKAGES = frozenset({
    "action_msgs", "actionlib_msgs", "builtin_interfaces", "diagnostic_msgs",
    "geometry_msgs", "lifecycle_msgs", "nav_msgs", "rcl_interfaces", "rosgraph_msgs",
    "sensor_msgs", "service_msgs", "shape_msgs", "std_msgs", "stereo_msgs",
    "trajectory_msgs", "type_description_interfaces", "unique_identifier_msgs",
    "visualization_msgs",
})
_IDENT = re.compile(r"^[A-Z][A-Za-z0-9]*$")

JOINT_STATE = "sensor_msgs/msg/JointState"


class TypeNotAllowed(ValueError):
    """A type name the record tools will not turn into a class (one-line message)."""


def message_class(type_name: str) -> type:
    """The generated class of an allowlisted "pkg/msg/Name" (see the module docstring)."""
    try:
        pkg, iface, name = full_type(type_name).split("/")
    except ValueError:
        raise TypeNotAllowed(f"{type_name!r} is not a ROS message type name") from None
    if pkg not in INTERFACE_PACKAGES or iface != "msg" or not _IDENT.match(name):
        raise TypeNotAllowed(
            f"type {type_name!r} is not allowed: the record tools use only the message "
            "types of flexlink's interface packages (sensor_msgs, std_msgs, ...)")
    module = importlib.import_module(f"{pkg}.msg")  # pkg is one of the fixed set above
    cls = getattr(module, name, None)
    if not (isinstance(cls, type) and cls.__module__.startswith(f"{pkg}.msg._")
            and hasattr(cls, "get_fields_and_field_types")):
        raise TypeNotAllowed(f"{pkg} has no message type {name!r}")
    return cls


def contract_types(namespace: str = T.NAMESPACE) -> dict[str, str]:
    """The contract's topics (fully qualified in ``namespace``) and their types, plus the
    ROS topics every graph has."""

    def q(name: str) -> str:
        return name if name.startswith("/") else f"{namespace.rstrip('/')}/{name}"

    return {
        q(T.JOINT_STATES): JOINT_STATE, q(T.TORQUE_COMMAND): JOINT_STATE,
        q(T.TORQUE_APPLIED): JOINT_STATE, q(T.CONTROLLER_STATE): JOINT_STATE,
        q(T.FAULT_STATE): JOINT_STATE, q(T.DEFLECTION_PROFILE): JOINT_STATE,
        q(T.LINK_SHAPE): "visualization_msgs/msg/Marker", q(T.CLOCK): "rosgraph_msgs/msg/Clock",
        "/parameter_events": "rcl_interfaces/msg/ParameterEvent",
        "/rosout": "rcl_interfaces/msg/Log",
    }


_CONTRACT_NAMES = {name.rsplit("/", 1)[-1]: t for name, t in contract_types().items()}


def expected_type(topic: str) -> str | None:
    """The contract's type of a topic (by its last name element, any namespace), or None."""
    return _CONTRACT_NAMES.get(topic.rsplit("/", 1)[-1])


def check_contract(topics: Mapping[str, str]) -> list[str]:
    """One line per topic whose type is not the contract's ({topic: type name})."""
    out = []
    for topic, type_name in sorted(topics.items()):
        want = expected_type(topic)
        if want is None:
            continue
        try:
            got = full_type(type_name)
        except ValueError:
            got = type_name
        if got != want:
            out.append(f"{topic} carries {type_name!r}, the topic contract says {want}")
    return out


def contract_problems(topics: Mapping[str, tuple[str, str]]) -> list[str]:
    """:func:`check_contract`, and then, for each contract topic of the right type name,
    :func:`same_definition` of its schema text ({topic: (type name, schema text)})."""
    out = check_contract({t: v[0] for t, v in topics.items()})
    if out:
        return out
    for topic, (type_name, text) in sorted(topics.items()):
        if expected_type(topic) is not None:
            why = same_definition(type_name, text)
            if why is not None:
                out.append(f"{topic}: {why}")
    return out


def same_definition(type_name: str, schema_text: str) -> str | None:
    """None if ``schema_text`` defines ``type_name`` as installed, else why not (one line)."""
    from rosbags.typesys import get_types_from_msg
    from rosbags.typesys.base import TypesysError

    name = full_type(type_name)
    try:
        theirs = get_types_from_msg(schema_text, name)
    except (TypesysError, ValueError, KeyError, IndexError) as e:
        return f"schema of {name} does not parse: {str(e).splitlines()[0][:100]}"
    ours = get_types_from_msg(message_definition(name), name)
    for dep, fields in ours.items():
        if dep not in theirs:
            return f"schema of {name} lacks {dep}"
        if _fields(theirs[dep]) != _fields(fields):
            return f"schema of {name} defines {dep} differently from the installed one"
    return None


def _fields(defn: tuple) -> list:
    """Field names and types of a rosbags definition (constants aside)."""
    _consts, fields = defn
    return list(fields)
