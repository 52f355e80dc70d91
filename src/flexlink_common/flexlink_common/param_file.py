"""The shipped ROS parameter files, written from the code's own defaults; no rclpy.

Each node has one table of defaults (built from the libraries' dataclasses where there is a
library), one table of descriptions and one of ranges, dotted as ROS parameters
(``plant.link.EI``), and the names that may change while it runs (the others are read-only).
A parameter's type is its default's: :func:`check_value` refuses anything else (an integer
where a number is meant is taken as a number), non-finite numbers, and values outside the
range. Its
package's ``setup.py`` calls :func:`write_files` at build time, so the YAML installed in
``share/<package>/config/`` *is* the code's defaults: there is no second copy to drift.
Every parameter must have a description (:func:`check_described`), which is also what the node
shows in ``ros2 param describe``.
"""

from __future__ import annotations

import math
import numbers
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


Bound = int | float | None
Range = tuple[Bound, Bound]
"""[low, high], both included; None: unbounded on that side."""
TIME: Range = (1e-9, None)
"""s: a length of time, at least the time base's 1 ns (flexlink_common.timebase)."""


def range_text(rng: Range) -> str:
    lo, hi = rng
    return (f"{'[' + _num(lo) if lo is not None else '(-inf'}, "
            f"{_num(hi) + ']' if hi is not None else 'inf)'}")


def _num(v: float) -> str:
    return repr(v) if isinstance(v, float) and not float(v).is_integer() else f"{v:g}"


def check_ranges(defaults: Mapping[str, Any], ranges: Mapping[str, Range]) -> None:
    """Every range belongs to a numeric parameter (or a list of numbers) and is ordered."""
    flat = flatten(defaults)
    for name, (lo, hi) in ranges.items():
        if name not in flat:
            raise KeyError(f"range for unknown parameter {name}")
        d = flat[name]
        d = d[0] if isinstance(d, (list, tuple)) and d else d
        if isinstance(d, bool) or not isinstance(d, numbers.Real):
            raise TypeError(f"range for non-numeric parameter {name}")
        if lo is not None and hi is not None and lo > hi:
            raise ValueError(f"range of {name} is empty: {lo} > {hi}")


def _kind(v: Any) -> str:
    if isinstance(v, bool):
        return "bool"
    if isinstance(v, numbers.Integral):
        return "int"
    if isinstance(v, numbers.Real):
        return "float"
    if isinstance(v, str):
        return "str"
    return "other"


_KIND_TEXT = {"bool": "true or false", "int": "an integer", "float": "a number",
              "str": "a string"}


def check_value(name: str, value: Any, default: Any, rng: Range | None = None,
                source: str = "") -> Any:
    """The value of parameter ``name`` as its default's type, or ValueError naming it.

    bool, int, float, str or a list of one of them, as the default; an integer is taken
    where a number is meant (as a float); numbers must be finite and inside ``rng``."""
    where = f"parameter {name}" + (f" ({source})" if source else "")
    if default is None:
        return value
    if isinstance(default, (list, tuple)):
        if not isinstance(value, (list, tuple)) or type(value).__name__ == "str":
            raise ValueError(f"{where} must be a list, got {value!r}")
        if len(default) == 0:
            return list(value)
        return [_check_scalar(f"{where}[{i}]", v, default[0], rng) for i, v in enumerate(value)]
    return _check_scalar(where, value, default, rng)


def _check_scalar(where: str, value: Any, default: Any, rng: Range | None) -> Any:
    want, got = _kind(default), _kind(value)
    if want == "float" and got == "int":
        value, got = float(value), "float"
    if want != got:
        raise ValueError(f"{where} must be {_KIND_TEXT.get(want, type(default).__name__)}, "
                         f"got {value!r}")
    if want == "float" and not math.isfinite(value):
        raise ValueError(f"{where} must be finite, got {value!r}")
    if rng is not None and want in ("int", "float"):
        lo, hi = rng
        if (lo is not None and value < lo) or (hi is not None and value > hi):
            raise ValueError(f"{where} must be in {range_text(rng)}, got {value!r}")
    return value


def _scalar(v: Any) -> str:
    if isinstance(v, tuple):
        v = list(v)
    text = yaml.safe_dump(v, default_flow_style=True, width=10_000).strip()
    return text[:-4].strip() if text.endswith("\n...") else text.removesuffix("...").strip()


def render(defaults: Mapping[str, Any], descriptions: Mapping[str, str], title: str,
           usage: str = "", ranges: Mapping[str, Range] | None = None) -> str:
    """The ``/**: ros__parameters:`` file of one node, each key with its description (and
    its range, if it has one)."""
    check_described(defaults, descriptions)
    ranges = ranges or {}
    check_ranges(defaults, ranges)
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
                rng = f" [range {range_text(ranges[dotted])}]" if dotted in ranges else ""
                lines.append(f"{pad}{key}: {_scalar(value)}  # {descriptions[dotted]}{rng}")

    emit(defaults, "", 4)
    return "\n".join(lines) + "\n"


ParamFile = tuple  # (file name, title, defaults, descriptions[, ranges])
"""(file name, title, defaults, descriptions) or (..., ranges)."""


def write_files(directory: str | Path, files: Iterable[ParamFile], usage: str = "") -> list[str]:
    """Render each file into ``directory``; returns their paths (for setup.py's data_files)."""
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, title, defaults, descriptions, *rest in files:
        path = out / name
        text = render(defaults, descriptions, title, usage.format(name=name),
                      rest[0] if rest else None)
        if not path.exists() or path.read_text(encoding="utf-8") != text:
            path.write_text(text, encoding="utf-8")
        paths.append(str(path))
    return paths
