"""One sample's work of the controller, without rclpy: the controller node and the
in-process loop (flexlink_bringup.loop) both call this, so the law is called one way only.

    c = ControlStep(law, period_ns, plausibility)
    cmd = c.command(t_ns, xi, xi_dot, c_l)   # u_k = law.update(m_k); zero if refused
    cmd.u, cmd.state                         # torque_command; controller_state (or None)

Refused samples are answered with u = 0 and no controller_state, each counted by kind
(``cmd.kind``): "unusable" (a non-finite value, which the law checks before touching its
adaptive states, or a message with the wrong layout, :meth:`ControlStep.refuse`);
"implausible" (outside the plausibility bounds, flexlink_common.plausibility: it never
reaches the law); "law_fault" (the law's arithmetic went non-finite: its states hold).
u is limited to the actuator's range by the law itself (u_max).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from flexlink_common.plausibility import Plausibility, PlausibilityBounds
from flexlink_common.timebase import seconds
from flexlink_control.base import Controller, Sample


@dataclass(frozen=True)
class Command:
    """The answer to the sample stamped t_ns."""

    t_ns: int
    u: float  # torque_command
    state: Mapping[str, float] | None  # controller_state values (with xi_d); None: refused
    refused: str = ""  # why the sample was refused ("" when it was used)
    kind: str = ""  # the count it went to: unusable, implausible or law_fault


def check_xi_d(value: object, xi_max: float = PlausibilityBounds.xi_max) -> float:
    """A reference angle: a finite number (not a bool) within +-xi_max (the plausible
    range), else ValueError naming xi_d (xi_d = 1e6 gave u = 1.55e38; 1e300 crashed it)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value):
        raise ValueError(f"xi_d must be a finite number, got {value!r}")
    if abs(value) > xi_max:
        raise ValueError(f"xi_d = {value!r} rad is outside +-plausibility.xi_max = {xi_max} rad")
    return float(value)


class ControlStep:
    """The controller's per-sample rule around a control law (flexlink_control.factory)."""

    def __init__(self, law: Controller, period_ns: int,
                 plausibility: PlausibilityBounds | None = None) -> None:
        self.law = law
        self.period_ns = int(period_ns)
        self.plausibility = Plausibility(plausibility or PlausibilityBounds(), self.period_ns)
        check_xi_d(law.xi_d, self.plausibility.bounds.xi_max)
        self.counts: dict[str, int] = {"unusable": 0, "implausible": 0, "law_fault": 0}
        self._said_period = False

    def period_note(self, t_ns: int, last_ns: int | None) -> str:
        """Once per run: samples spaced unlike sample_period (the laws' Euler step)."""
        if last_ns is None or t_ns <= last_ns or self._said_period \
                or t_ns - last_ns == self.period_ns:
            return ""
        self._said_period = True
        return (f"samples {t_ns - last_ns} ns apart, sample_period is {self.period_ns} ns: "
                "the adaptive laws integrate over the real gap, and hold across gaps over "
                f"{self.law.max_gap} s (said once)")

    def command(self, t_ns: int, xi: float, xi_dot: float, c_l: float,
                want_state: bool = True) -> Command:
        """u_k = law.update(sample k); the controller_state values if ``want_state``."""
        sample = Sample(seconds(t_ns), xi, xi_dot, c_l, t_ns)
        try:
            self.law.check_sample(sample)
        except ValueError as e:  # a non-finite value
            return self.refuse(t_ns, str(e))
        why = self.plausibility.check(t_ns, xi, xi_dot, c_l)
        if why:
            return self.refuse(t_ns, f"implausible ({why}): the laws do not see it",
                               "implausible")
        out = self.law.update(sample)
        if out.fault:
            return self.refuse(t_ns, "arithmetic fault in the law: its states hold",
                               "law_fault")
        state = {**out.state, "xi_d": self.law.xi_d} if want_state else None
        return Command(t_ns, out.u, state)

    def refuse(self, t_ns: int, why: str, kind: str = "unusable") -> Command:
        """A refused sample: zero torque, no state, counted by kind."""
        self.counts[kind] += 1
        return Command(t_ns, 0.0, None, why, kind)

    def set_xi_d(self, value: object) -> float:
        self.law.xi_d = check_xi_d(value, self.plausibility.bounds.xi_max)
        return self.law.xi_d

    def reset(self) -> None:
        """The plant restarted: the law starts again from its initial state."""
        self.law.reset()
        self.plausibility.reset()
