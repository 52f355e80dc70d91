"""One command's work of the fault injector, without rclpy: the injector node and the
in-process loop (flexlink_bringup.loop) both call this, so the actuator is applied one way.

    a = ActuatorStep(injector)
    out = a.apply(t_ns, u)          # ϖ_k = injector.apply(t_k, u_k); u non-finite → 0 first
    out.varpi, out.fault            # torque_applied; the FaultState (or None)

(``injector.apply`` holds the command over [t_k, t_k + period): the fault law is decided
over that hold interval, flexlink_faults.injector's.)

A non-finite command is never passed on: it is replaced by zero and counted
(``counts["nonfinite"]``); a command whose message had the wrong layout is too
(:meth:`ActuatorStep.refuse_layout`, ``counts["layout"]``). Each stage (dead-zone, fault
schedule) can be switched off and on again while running (:meth:`set_enabled`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from .injector import TORQUE_LIMIT, Injector, make_injector
from .schedules import FaultState

STAGES = ("deadzone", "faults")


@dataclass(frozen=True)
class Applied:
    """The actuator's answer to the command stamped t_ns."""

    t_ns: int
    varpi: float  # torque_applied
    U: float  # the dead-zone's output
    fault: FaultState | None  # for fault_state; None when not asked for
    refused: str = ""  # why the command was replaced by zero ("" when it was used)
    kind: str = ""  # the count it went to: "nonfinite" or "layout"


def switchable(config: Mapping, period: float = 1e-3, limit: float = TORQUE_LIMIT
               ) -> ActuatorStep:
    """make_injector(config, period, limit) with both stages built (so either can be
    switched on while running), then each switched as the config's ``enabled`` says."""
    full = {k: dict(v) if isinstance(v, Mapping) else v for k, v in config.items()}
    wanted = {}
    for stage in STAGES:
        section = full.setdefault(stage, {})
        if not isinstance(section, dict):
            break  # make_injector refuses it, naming it
        wanted[stage] = section.get("enabled", True)
        section["enabled"] = True
    step = ActuatorStep(make_injector(full, period, limit))
    for stage, on in wanted.items():
        if not isinstance(on, bool):
            make_injector(config, period, limit)  # refuses it, with the library's message
        step.set_enabled(stage, on)
    return step


class ActuatorStep:
    """The injector's per-command rule around an Injector (flexlink_faults.injector)."""

    def __init__(self, injector: Injector) -> None:
        self.injector = injector
        self.counts: dict[str, int] = {"nonfinite": 0, "layout": 0}
        # the configured stages, kept while switched off
        self._deadzone, self._schedule = injector.deadzone, injector.schedule

    def apply(self, t_ns: int, u: float, want_fault: bool = True, refused: str = "",
              kind: str = "") -> Applied:
        """ϖ of command u at t_ns (a non-finite u counts and becomes 0)."""
        if not math.isfinite(u):
            self.counts["nonfinite"] += 1
            refused = f"non-finite torque_command {u!r} at t={t_ns} ns: zero command instead"
            u, kind = 0.0, "nonfinite"
        a = self.injector.apply(t_ns, u)
        return Applied(t_ns, a.varpi, a.U, a.fault if want_fault else None, refused, kind)

    def refuse_layout(self, t_ns: int, why: str, want_fault: bool = True) -> Applied:
        """A command message with the wrong layout: applied as a zero command, counted."""
        self.counts["layout"] += 1
        return self.apply(t_ns, 0.0, want_fault,
                          f"torque_command refused ({why}): zero command instead", "layout")

    def set_enabled(self, stage: str, on: object) -> None:
        """Switch the dead-zone or the fault schedule off (passes through) or on again."""
        if stage not in STAGES:
            raise ValueError(f"stage must be one of {STAGES}, got {stage!r}")
        if not isinstance(on, bool):
            raise ValueError(f"{stage}.enabled must be true or false, got {on!r}")
        if stage == "deadzone":
            self.injector.deadzone = self._deadzone if on else None
        else:
            self.injector.schedule = self._schedule if on else None

    def enabled(self, stage: str) -> bool:
        part = self.injector.deadzone if stage == "deadzone" else self.injector.schedule
        return part is not None

    def reset(self) -> None:
        """The plant restarted: the schedule starts again."""
        self.injector.reset()
