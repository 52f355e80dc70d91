"""Trips: a measurement outside the safe set, latched until reset (no rclpy).

The hardware driver (flexlink_hardware.safety) and the simulated plant (flexlink_sim.guard)
trip by the same rule: |c_l| beyond ``deflection_limit``, |xi| beyond ``angle_limit`` or a
non-finite measurement; each adds its own reasons (implausible samples, a torque held at
the limit).
"""

from __future__ import annotations

import math
from typing import Any

TRIP_REASONS = ("deflection", "angle", "nonfinite", "implausible", "torque")


def limit_violation(cfg: Any, xi: float, c_l: float) -> tuple[str, str] | None:
    """(reason, detail) if a measurement is outside the safe set (cfg.angle_limit,
    cfg.deflection_limit), else None."""
    if not (math.isfinite(xi) and math.isfinite(c_l)):
        return "nonfinite", f"non-finite measurement xi={xi!r}, c_l={c_l!r}"
    if abs(c_l) > cfg.deflection_limit:
        return "deflection", (f"tip deflection |c_l| = {abs(c_l):.4f} m exceeds "
                              f"deflection_limit = {cfg.deflection_limit} m")
    if abs(xi) > cfg.angle_limit:
        return "angle", (f"hub angle |xi| = {abs(xi):.4f} rad exceeds "
                         f"angle_limit = {cfg.angle_limit} rad")
    return None


class TripLatch:
    """A latched trip: once tripped, stays so until reset."""

    def __init__(self) -> None:
        self.tripped = False
        self.reason: str | None = None
        self.detail = ""
        self.count = 0

    def trip(self, reason: str, detail: str) -> bool:
        """Trip; returns True if this call tripped it (False if already tripped)."""
        if reason not in TRIP_REASONS:
            raise ValueError(f"unknown trip reason {reason!r}; known: {TRIP_REASONS}")
        if self.tripped:
            return False
        self.tripped, self.reason, self.detail = True, reason, detail
        self.count += 1
        return True

    def reset(self) -> None:
        self.tripped, self.reason, self.detail = False, None, ""
