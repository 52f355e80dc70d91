"""The parameter overrides a process was given, read as rcl reads them; no rclpy.

rcl takes ``--params-file FILE`` and ``-p [NODE:]NAME:=VALUE`` in order, the last one
winning, but it keeps a file's value when a later ``-p`` gives another type (``-p
xi_d:=abc`` after a file that sets ``xi_d: 0.785`` leaves 0.785, without a word). So each
node reads its own ROS arguments again (:func:`requested_parameters`) and checks every value
it was asked for (flexlink_common.params).

Values are typed as rcl_yaml_param_parser types them: a quoted scalar is a string; else
yes/no/true/false/on/off (in rcl's spellings) are booleans, a decimal integer is an integer,
what ``strtod`` reads whole (``1e-3``, ``.inf``, ``nan``) is a double, anything else a
string; ``[a, b]`` is a list.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml

from .param_file import flatten

_TRUE = {"y", "Y", "yes", "Yes", "YES", "true", "True", "TRUE", "on", "On", "ON"}
_FALSE = {"n", "N", "no", "No", "NO", "false", "False", "FALSE", "off", "Off", "OFF"}
_SPECIAL = {".nan": math.nan, ".NaN": math.nan, ".NAN": math.nan, ".inf": math.inf,
            ".Inf": math.inf, ".INF": math.inf, "+.inf": math.inf, "+.Inf": math.inf,
            "+.INF": math.inf, "-.inf": -math.inf, "-.Inf": -math.inf, "-.INF": -math.inf}
_INT = re.compile(r"[-+]?[0-9]+")
_STRTOD = re.compile(r"\s*[-+]?(?:(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?"
                     r"|inf(?:inity)?|nan)", re.IGNORECASE)


class ArgumentError(ValueError):
    """A parameter file or a -p rule that cannot be read."""


def scalar(text: str, quoted: bool = False) -> Any:
    """One scalar as rcl types it."""
    if quoted:
        return text
    if text in _TRUE:
        return True
    if text in _FALSE:
        return False
    if _INT.fullmatch(text):
        return int(text)
    if text in _SPECIAL:
        return _SPECIAL[text]
    if _STRTOD.fullmatch(text):
        return float(text)
    return text


def _value(node: yaml.Node, where: str) -> Any:
    if isinstance(node, yaml.ScalarNode):
        return scalar(node.value, quoted=node.style in ("'", '"'))
    if isinstance(node, yaml.SequenceNode):
        return [_value(n, where) for n in node.value]
    if isinstance(node, yaml.MappingNode):
        out: dict[str, Any] = {}
        for k, v in node.value:
            out[str(k.value)] = _value(v, where)
        return out
    raise ArgumentError(f"{where}: cannot read {node!r}")


def parse_yaml(text: str, where: str) -> Any:
    """A YAML document (a parameter file, a -p value) typed as rcl types it."""
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        at = f" (line {mark.line + 1}, column {mark.column + 1})" if mark is not None else ""
        problem = getattr(e, "problem", None) or str(e).splitlines()[0]
        raise ArgumentError(f"{where}: not valid YAML{at}: {problem}") from None
    return None if node is None else _value(node, where)


def load_params_file(path: str | Path) -> Mapping[str, Any]:
    """A ROS parameter file: ``{node pattern: {ros__parameters: {...}}}``."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise ArgumentError(f"parameter file {path}: cannot read it: {e}") from None
    doc = parse_yaml(text, f"parameter file {path}")
    if doc is None:
        return {}
    if not isinstance(doc, Mapping):
        raise ArgumentError(f"parameter file {path}: expected a mapping of node names")
    for key, section in doc.items():
        if not isinstance(section, Mapping) or "ros__parameters" not in section or \
                not isinstance(section["ros__parameters"] or {}, Mapping):
            raise ArgumentError(f"parameter file {path}: section {key!r} needs a mapping "
                                "ros__parameters")
    return doc


def _pattern(key: str) -> re.Pattern[str]:
    """A node-name key of a parameter file (``/**``, ``/**/plant``, ``plant``, ``/a/*``)."""
    key = key if key.startswith("/") else "/" + key
    parts = []
    for token in key.strip("/").split("/"):
        if token == "**":
            parts.append(r"(?:/[^/]+)*")
        elif token == "*":
            parts.append(r"/[^/]+")
        else:
            parts.append("/" + re.escape(token))
    return re.compile("".join(parts) or "/")


def node_parameters(doc: Mapping[str, Any], node: str, namespace: str = "") -> dict[str, Any]:
    """The (flattened) ros__parameters of a parameter file that apply to node, in order.

    A bare name (``plant``) applies to that node in any namespace, as in rcl."""
    full = f"/{namespace.strip('/')}/{node}" if namespace.strip("/") else f"/{node}"
    out: dict[str, Any] = {}
    for key, section in doc.items():
        key = str(key)
        if _pattern(key).fullmatch(full) or key.strip("/") == node:
            out.update(flatten(section.get("ros__parameters") or {}))
    return out


def ros_arguments(argv: Sequence[str]) -> list[str]:
    """The arguments between ``--ros-args`` and ``--`` (or the end), every such section."""
    out: list[str] = []
    inside = False
    for arg in argv:
        if arg == "--ros-args":
            inside = True
        elif arg == "--" and inside:
            inside = False
        elif inside:
            out.append(arg)
    return out


def requested_parameters(argv: Sequence[str], node: str, namespace: str = ""
                         ) -> dict[str, tuple[Any, str]]:
    """name -> (value, where it came from) for every parameter the process's ROS arguments
    ask node for, the last one winning (rcl's order)."""
    args = ros_arguments(argv)
    out: dict[str, tuple[Any, str]] = {}
    i = 0
    while i < len(args):
        arg = args[i]
        value = args[i + 1] if i + 1 < len(args) else None
        if arg == "--params-file" and value is not None:
            for name, v in node_parameters(load_params_file(value), node, namespace).items():
                out[name] = (v, f"parameter file {value}")
            i += 2
        elif arg in ("-p", "--param") and value is not None:
            rule, sep, text = value.partition(":=")
            target, _, name = rule.rpartition(":")
            if not sep or not name:
                raise ArgumentError(f"-p {value!r}: expected NAME:=VALUE")
            if not target or target.strip("/") in (node, f"{namespace.strip('/')}/{node}"):
                out[name] = (parse_yaml(text, f"-p {value}") if text else "", f"-p {value}")
            i += 2
        elif arg in ("-r", "--remap", "--log-level", "--log-config-file", "-e", "--enclave",
                     "--log-file-name"):
            i += 2
        else:
            i += 1
    return out


def check_arguments(argv: Sequence[str]) -> None:
    """Every ``--params-file`` of the ROS arguments readable and valid, every ``-p`` rule
    well formed: else ArgumentError, one line naming the file (and line) or the rule."""
    args = ros_arguments(argv)
    for flag, value in zip(args, args[1:], strict=False):
        if flag == "--params-file":
            load_params_file(value)
        elif flag in ("-p", "--param"):
            rule, sep, text = value.partition(":=")
            if not sep or not rule.rpartition(":")[2]:
                raise ArgumentError(f"-p {value!r}: expected NAME:=VALUE")
            parse_yaml(text, f"-p {value}")
