"""The shipped ROS parameter files, written from the code's own defaults; no rclpy.

Each node has one table of defaults (built from the libraries' dataclasses where there is a
library) and one table of descriptions, dotted as ROS parameters (``plant.link.EI``). Its
package's ``setup.py`` calls :func:`write_files` at build time, so the YAML installed in
``share/<package>/config/`` *is* the code's defaults: there is no second copy to drift.
Every parameter must have a description (:func:`check_described`), which is also what the node
shows in ``ros2 param describe``.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import yaml

HEADER = "Written by the build from the code's defaults (flexlink_common.param_file): edit a copy."


def flatten(values: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """{"link": {"EI": 1}} → {"link.EI": 1}."""
    out: dict[str, Any] = {}
    for k, v in values.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(flatten(v, key + "."))
        else:
            out[key] = v
    return out


def unflatten(values: Mapping[str, Any]) -> dict[str, Any]:
    """{"link.EI": 1} → {"link": {"EI": 1}}."""
    out: dict[str, Any] = {}
    for key, v in values.items():
        parts = key.split(".")
        d = out
        for p in parts[:-1]:
            d = d.setdefault(p, {})
        d[parts[-1]] = v
    return out


def check_described(defaults: Mapping[str, Any], descriptions: Mapping[str, str]) -> None:
    """Every parameter has a description and every description a parameter."""
    keys = set(flatten(defaults))
    missing = sorted(keys - set(descriptions))
    extra = sorted(set(descriptions) - keys)
    if missing or extra:
        raise KeyError(f"parameter descriptions out of step with the defaults: "
                       f"undescribed {missing}, described but unknown {extra}")


def _scalar(v: Any) -> str:
    if isinstance(v, tuple):
        v = list(v)
    text = yaml.safe_dump(v, default_flow_style=True, width=10_000).strip()
    return text[:-4].strip() if text.endswith("\n...") else text.removesuffix("...").strip()


def render(defaults: Mapping[str, Any], descriptions: Mapping[str, str], title: str,
           usage: str = "") -> str:
    """The ``/**: ros__parameters:`` file of one node, each key with its description."""
    check_described(defaults, descriptions)
    lines = [f"# {title}", f"# {HEADER}"]
    if usage:
        lines.append(f"#   {usage}")
    lines += ["/**:", "  ros__parameters:"]

    def emit(values: Mapping[str, Any], prefix: str, indent: int) -> None:
        pad = " " * indent
        for key, value in values.items():
            dotted = f"{prefix}{key}"
            if isinstance(value, Mapping):
                if not value:
                    continue
                lines.append(f"{pad}{key}:")
                emit(value, dotted + ".", indent + 2)
            else:
                lines.append(f"{pad}{key}: {_scalar(value)}  # {descriptions[dotted]}")

    emit(defaults, "", 4)
    return "\n".join(lines) + "\n"


ParamFile = tuple[str, str, Mapping[str, Any], Mapping[str, str]]
"""(file name, title, defaults, descriptions)."""


def write_files(directory: str | Path, files: Iterable[ParamFile], usage: str = "") -> list[str]:
    """Render each file into ``directory``; returns their paths (for setup.py's data_files)."""
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, title, defaults, descriptions in files:
        path = out / name
        text = render(defaults, descriptions, title, usage.format(name=name))
        if not path.exists() or path.read_text(encoding="utf-8") != text:
            path.write_text(text, encoding="utf-8")
        paths.append(str(path))
    return paths
