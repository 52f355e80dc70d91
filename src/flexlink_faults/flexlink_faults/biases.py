"""Floating fault biases U_f,j(t) of (16); t is absolute time, as in scenario (40)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from flexlink_common.validation import non_negative, real


def _math(a: Any) -> Any:
    """numpy for arrays of times (the batched loop), math for floats (one sample)."""
    return np if isinstance(a, np.ndarray) else math


@runtime_checkable
class Bias(Protocol):
    """U_f(t): a bounded function of absolute time."""

    def __call__(self, t: float) -> float: ...

    def mean(self, a: Any, b: Any) -> Any:
        """The average of U_f over [a, b], a < b (what a zero-order hold applies).

        a and b may also be numpy arrays of interval ends (the batched loop)."""
        ...


@dataclass(frozen=True)
class ConstantBias:
    """U_f(t) = value."""

    value: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "value", real("ConstantBias", "value", self.value))

    def __call__(self, t: float) -> float:
        return self.value

    def mean(self, a: float, b: float) -> float:
        return self.value + 0.0 * a  # the shape of a (a float stays a float)


@dataclass(frozen=True)
class ExpDecayBias:
    """U_f(t) = amplitude exp(-rate t), the bias of scenario (40) with (0.1, 0.2)."""

    amplitude: float
    rate: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "amplitude", real("ExpDecayBias", "amplitude", self.amplitude))
        object.__setattr__(self, "rate", non_negative("ExpDecayBias", "rate", self.rate))

    def __call__(self, t: float) -> float:
        return self.amplitude * math.exp(-self.rate * t)

    def mean(self, a: float, b: float) -> float:
        """amplitude (e^(-rate a) - e^(-rate b)) / (rate (b - a)), through expm1 (no
        cancellation on a 1 ms interval)."""
        if self.rate == 0.0:
            return self.amplitude + 0.0 * a
        m = _math(a)
        w = self.rate * (b - a)
        return -self.amplitude * m.exp(-self.rate * a) * m.expm1(-w) / w


@dataclass(frozen=True)
class SineBias:
    """U_f(t) = amplitude sin(2 pi frequency_hz t + phase)."""

    amplitude: float
    frequency_hz: float
    phase: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "amplitude", real("SineBias", "amplitude", self.amplitude))
        object.__setattr__(
            self, "frequency_hz", non_negative("SineBias", "frequency_hz", self.frequency_hz)
        )
        object.__setattr__(self, "phase", real("SineBias", "phase", self.phase))

    def __call__(self, t: float) -> float:
        return self.amplitude * math.sin(2.0 * math.pi * self.frequency_hz * t + self.phase)

    def mean(self, a: float, b: float) -> float:
        """amplitude sin(w m + phase) sin(w d) / (w d), m the midpoint, d the half-width."""
        m = _math(a)
        w = 2.0 * math.pi * self.frequency_hz
        x = w * 0.5 * (b - a)
        sinc: Any
        if m is np:
            with np.errstate(invalid="ignore", divide="ignore"):
                sinc = np.where(x == 0.0, 1.0, np.sin(x) / x)
        else:
            sinc = 1.0 if x == 0.0 else math.sin(x) / x
        return self.amplitude * m.sin(w * 0.5 * (a + b) + self.phase) * sinc

