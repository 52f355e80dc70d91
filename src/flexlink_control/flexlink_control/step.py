"""One sample's work of the controller, without rclpy: the controller node and the
in-process loop (flexlink_bringup.loop) both call this, so the law is called one way only.

    c = ControlStep(law, period_ns)
    cmd = c.command(t_ns, xi, xi_dot, c_l)   # u_k = law.update(m_k); zero if refused
    cmd.u, cmd.state                         # torque_command; controller_state (or None)

A sample the law refuses (a non-finite value: the law checks before touching its adaptive
states) or one whose message had the wrong layout (:meth:`ControlStep.refuse`) is answered
with u = 0 and no controller_state, and counted in ``counts["unusable"]``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from flexlink_common.timebase import seconds
from flexlink_control.base import Controller, Sample


@dataclass(frozen=True)
class Command:
    """The answer to the sample stamped t_ns."""

    t_ns: int
    u: float  # torque_command
    state: Mapping[str, float] | None  # controller_state values (with xi_d); None: refused
    refused: str = ""  # why the sample was unusable ("" when it was used)


def check_xi_d(value: object) -> float:
    """A reference angle set while running: a finite number (not a bool), else ValueError."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value):
        raise ValueError(f"xi_d must be a finite number, got {value!r}")
    return float(value)


class ControlStep:
    """The controller's per-sample rule around a control law (flexlink_control.factory)."""

    def __init__(self, law: Controller, period_ns: int) -> None:
        self.law = law
        self.period_ns = int(period_ns)
        self.counts: dict[str, int] = {"unusable": 0}
        self._said_period = False

    def period_note(self, t_ns: int, last_ns: int | None) -> str:
        """Once per run: samples spaced unlike sample_period (the laws' Euler step)."""
        if last_ns is None or t_ns <= last_ns or self._said_period \
                or t_ns - last_ns == self.period_ns:
            return ""
        self._said_period = True
        return (f"samples {t_ns - last_ns} ns apart, sample_period is {self.period_ns} ns: "
                "the adaptive laws step by sample_period (said once)")

    def command(self, t_ns: int, xi: float, xi_dot: float, c_l: float,
                want_state: bool = True) -> Command:
        """u_k = law.update(sample k); the controller_state values if ``want_state``."""
        try:
            out = self.law.update(Sample(seconds(t_ns), xi, xi_dot, c_l))
        except ValueError as e:  # the law refusing a non-finite value
            return self.refuse(t_ns, str(e))
        state = {**out.state, "xi_d": self.law.xi_d} if want_state else None
        return Command(t_ns, out.u, state)

    def refuse(self, t_ns: int, why: str) -> Command:
        """An unusable sample: zero torque, no state, counted."""
        self.counts["unusable"] += 1
        return Command(t_ns, 0.0, None, why)

    def set_xi_d(self, value: object) -> float:
        self.law.xi_d = check_xi_d(value)
        return self.law.xi_d

    def reset(self) -> None:
        """The plant restarted: the law starts again from its initial state."""
        self.law.reset()
