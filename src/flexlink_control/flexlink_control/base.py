"""What every controller shares: the sensor sample in, the command and named state out.

Adaptive states advance by explicit Euler over the real time between samples, taken from the
samples' integer-ns stamps: the output at sample k uses the states at k and gives the rates
at k; when sample k+1 arrives, the states first advance by h = t_{k+1} - t_k with those
rates. A gap longer than max_gap (a missing or late sample), a stamp that does not move
forward, or a sample marked late holds the states instead (counted in ``held``). With samples
one period apart this is the fixed-step Euler of the paper, bit for bit.

u is limited to [-u_max, u_max] (the actuator's range) inside each law; a law whose
arithmetic goes non-finite answers u = 0 with its states held (counted in ``faults``;
ControlOutput.fault is True).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, Protocol, runtime_checkable

from flexlink_common.validation import positive, real
from flexlink_control.ops import SCALAR

MAX_GAP_PERIODS = 5
"""Default bound of the gap between samples the adaptive laws integrate over, in periods."""


@dataclass(frozen=True)
class Sample:
    """One sensor sample: hub angle xi (rad), its rate xi_dot (rad/s), tip deflection c_l (m).

    t_ns is the sample's stamp in integer ns (None: round(t * 1e9))."""

    t: float
    xi: float
    xi_dot: float
    c_l: float
    t_ns: int | None = None


@dataclass(frozen=True)
class ControlOutput:
    """The command u (N m) and the controller's signals, ordered names -> values.

    fault: the law's arithmetic failed on this sample; u is 0 and state is not meaningful."""

    u: float
    state: dict[str, float]
    fault: bool = False


@runtime_checkable
class Controller(Protocol):
    """The seam between the controller node and a control law."""

    name: str
    xi_d: float
    sample_period: float
    u_max: float
    held: int
    faults: int

    max_gap: float

    def update(self, s: Sample, late: bool = False) -> ControlOutput: ...

    def check_sample(self, s: Sample) -> None: ...

    def reset(self) -> None: ...


class ControllerBase:
    """Common plumbing: sample period, settable reference xi_d, the actuator's range, sample
    checks, and the stepping of the adaptive states over the time between samples.

    A law with states implements initial_state(), output(x, s) -> (u, rates, signals) and
    advance(x, rates, h) -> x; a static law implements static_output(s) -> (u, signals).
    """

    name = ""
    U_MAX = 10.0
    """Default actuator range (N m), the simulated plant's torque_limit."""

    def __init__(self, *, sample_period: float, xi_d: float, u_max: float = U_MAX,
                 max_gap: float | None = None) -> None:
        self.sample_period = positive(self.name, "sample_period", sample_period)
        self.u_max = positive(self.name, "u_max", u_max)
        gap = MAX_GAP_PERIODS * self.sample_period if max_gap is None else max_gap
        self.max_gap = positive(self.name, "max_gap", gap)
        if self.max_gap < self.sample_period:
            raise ValueError(f"{self.name}: max_gap={self.max_gap!r} is shorter than "
                             f"sample_period={self.sample_period!r}")
        self.max_gap_ns = round(self.max_gap * 1e9)
        self.xi_d = xi_d
        self.held = 0
        self.faults = 0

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
            if value is not None and not math.isfinite(value):
                raise ValueError(f"{self.name}: sample {f.name} must be finite, got {value!r}")

    def check_rate(self, key: str, phi: float) -> None:
        """Euler keeps x(1 - h phi) + h phi (.) >= 0 only if h phi <= 1: refuse a larger
        step (the largest one taken is max_gap)."""
        if self.max_gap * phi > 1.0:
            raise ValueError(
                f"{self.name}: max_gap={self.max_gap!r} s (the longest Euler step; "
                f"sample_period={self.sample_period!r}) times {key}={phi!r} "
                "exceeds 1; the Euler step of the adaptive law would overshoot"
            )

    # -- stateful laws -----------------------------------------------------------------
    def reset(self) -> None:
        """States back to their initial values."""
        self.states = self.initial_state()
        self._pending: tuple[int, Any] | None = None  # (t_ns, rates) of the last sample

    def initial_state(self) -> Any:
        return None

    def output(self, x: Any, s: Sample) -> tuple[float, Any, dict[str, float]]:
        """A static law's u, limited to the actuator's range (0 and a fault if non-finite)."""
        u, signals = self.static_output(s)
        if not math.isfinite(u):
            return 0.0, None, {"fault": 1.0}
        signals["u"] = u = SCALAR.clip(u, -self.u_max, self.u_max)
        return u, None, signals

    def advance(self, x: Any, rates: Any, h: float) -> Any:
        return x

    def static_output(self, s: Sample) -> tuple[float, dict[str, float]]:
        raise NotImplementedError

    def update(self, s: Sample, late: bool = False) -> ControlOutput:
        """The command for sample s; late: s came later than max_gap after its stamp, so the
        states neither integrate up to it nor from it."""
        self.check_sample(s)
        t_ns = s.t_ns if s.t_ns is not None else round(s.t * 1e9)
        pending, self._pending = self._pending, None
        if pending is not None:
            dt_ns = t_ns - pending[0]
            if 0 < dt_ns <= self.max_gap_ns and not late:
                self.states = self.advance(self.states, pending[1], dt_ns / 1e9)
            else:
                self.held += 1
        try:
            u, rates, signals = self.output(self.states, s)
            fault = signals.pop("fault", 0.0) != 0.0
        except ArithmeticError:
            fault = True
        if fault:
            self.faults += 1
            return ControlOutput(u=0.0, state={}, fault=True)
        if not late:
            self._pending = (t_ns, rates)
        return ControlOutput(u=u, state=signals)
