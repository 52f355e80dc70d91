"""Checks for plain-dict configuration: every refusal names the parameter and its value."""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Iterable, Mapping
from typing import Any, ClassVar, Self


class ConfigError(ValueError):
    """A parameter or file that stops a node at start (exit code 2, one line naming it)."""


def check_keys(
    where: str, config: object, allowed: Iterable[str], required: Iterable[str] = ()
) -> Mapping:
    """Refuse a non-mapping, unknown keys and missing required keys; return the mapping."""
    if not isinstance(config, Mapping):
        raise ValueError(f"{where}: expected a mapping, got {config!r}")
    allowed = tuple(allowed)
    unknown = [key for key in config if key not in allowed]
    if unknown:
        raise ValueError(
            f"{where}: unknown key(s) {', '.join(map(repr, unknown))} "
            f"(allowed: {', '.join(allowed)})"
        )
    missing = [key for key in required if key not in config]
    if missing:
        raise ValueError(f"{where}: missing key(s) {', '.join(map(repr, missing))}")
    return config


class FromMapping:
    """A frozen dataclass's ``from_mapping``: built from a plain mapping (a YAML section, a
    node's parameters), unknown keys refused by name (``WHERE`` says whose), and each field
    named in ``SECTIONS`` that comes as a mapping built by its own class's from_mapping."""

    WHERE: ClassVar[str] = "parameter"
    SECTIONS: ClassVar[Mapping[str, type]] = {}

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any]) -> Self:
        """cls(**values), after :func:`check_keys` against its fields."""
        names = tuple(f.name for f in dataclasses.fields(cls))  # type: ignore[arg-type]
        check_keys(cls.WHERE, values, names)
        kw = dict(values)
        for name, kind in cls.SECTIONS.items():
            if name in kw and not isinstance(kw[name], kind):
                kw[name] = kind.from_mapping(kw[name])  # type: ignore[attr-defined]
        return cls(**kw)


def real(where: str, name: str, value: object, *, allow_inf: bool = False) -> float:
    """A finite real number (bools and strings refused); +-inf only if allow_inf."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{where}: {name} must be a number, got {name}={value!r}")
    value = float(value)
    if math.isnan(value) or (math.isinf(value) and not allow_inf):
        raise ValueError(f"{where}: {name} must be finite, got {name}={value!r}")
    return value


def positive(where: str, name: str, value: object) -> float:
    """A finite real number > 0."""
    value = real(where, name, value)
    if value <= 0.0:
        raise ValueError(f"{where}: {name} must be > 0, got {name}={value!r}")
    return value


def non_negative(where: str, name: str, value: object) -> float:
    """A finite real number >= 0."""
    value = real(where, name, value)
    if value < 0.0:
        raise ValueError(f"{where}: {name} must be >= 0, got {name}={value!r}")
    return value


def boolean(where: str, name: str, value: object) -> bool:
    """A genuine bool (YAML true/false), not 0/1 or a string."""
    if not isinstance(value, bool):
        raise ValueError(f"{where}: {name} must be true or false, got {name}={value!r}")
    return value


def integer(where: str, name: str, value: object, *, minimum: int = 0) -> int:
    """An int >= minimum (bools refused)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < minimum:
        raise ValueError(f"{where}: {name} must be an integer >= {minimum}, got {name}={value!r}")
    return int(value)


def real_vector(where: str, name: str, value: object, length: int | None = None) -> tuple:
    """A sequence of finite reals (of the given length, if any) as a tuple of floats."""
    if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, Iterable):
        raise ValueError(f"{where}: {name} must be a list of numbers, got {name}={value!r}")
    value = list(value)
    if length is not None and len(value) != length:
        raise ValueError(
            f"{where}: {name} must have {length} entries, got {len(value)}: {name}={value!r}"
        )
    return tuple(real(where, f"{name}[{i}]", v) for i, v in enumerate(value))


def real_range(where: str, name: str, value: object) -> tuple[float, float]:
    """A pair (a, b) of finite reals with a <= b."""
    a, b = real_vector(where, name, value, 2)
    if a > b:
        raise ValueError(f"{where}: {name} must satisfy a <= b, got {name}={value!r}")
    return a, b
