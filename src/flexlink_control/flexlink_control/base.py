"""What every controller shares: the sensor sample in, the command and named state out.

Adaptive states are advanced by explicit Euler with the fixed sample_period h: the output at
sample k uses the states at k, then the states are advanced to k+1. Sample.t is carried for
logging; the laws use h, not differences of t.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Protocol, runtime_checkable

from flexlink_common.validation import positive, real


@dataclass(frozen=True)
class Sample:
    """One sensor sample: hub angle xi (rad), its rate xi_dot (rad/s), tip deflection c_l (m)."""

    t: float
    xi: float
    xi_dot: float
    c_l: float


@dataclass(frozen=True)
class ControlOutput:
    """The command u (N m) and the controller's signals, ordered names -> values."""

    u: float
    state: dict[str, float]


@runtime_checkable
class Controller(Protocol):
    """The seam between the controller node and a control law."""

    name: str
    xi_d: float
    sample_period: float

    def update(self, s: Sample) -> ControlOutput: ...

    def reset(self) -> None: ...


class ControllerBase:
    """Common plumbing: sample period, settable reference xi_d, sample checks."""

    name = ""

    def __init__(self, *, sample_period: float, xi_d: float) -> None:
        self.sample_period = positive(self.name, "sample_period", sample_period)
        self.xi_d = xi_d

    @property
    def xi_d(self) -> float:
        """Reference hub angle (rad); may be changed while running."""
        return self._xi_d

    @xi_d.setter
    def xi_d(self, value: float) -> None:
        self._xi_d = real(self.name, "xi_d", value)

    def check_sample(self, s: Sample) -> None:
        """Refuse a sample with a non-finite field (it would poison the adaptive states)."""
        if math.isfinite(s.t) and math.isfinite(s.xi) and math.isfinite(s.xi_dot) \
                and math.isfinite(s.c_l):  # the fast path, once per sample
            return
        for f in fields(s):
            value = getattr(s, f.name)
            if not math.isfinite(value):
                raise ValueError(f"{self.name}: sample {f.name} must be finite, got {value!r}")

    def check_rate(self, key: str, phi: float) -> None:
        """Euler keeps x(1 - h phi) + h phi (.) >= 0 only if h phi <= 1: refuse larger h."""
        if self.sample_period * phi > 1.0:
            raise ValueError(
                f"{self.name}: sample_period={self.sample_period!r} times {key}={phi!r} "
                "exceeds 1; the Euler step of the adaptive law would overshoot"
            )
