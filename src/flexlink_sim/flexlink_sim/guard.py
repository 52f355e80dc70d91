"""The simulated plant's own safety, as the hardware driver's (interfaces.md, Safety): trips
and plausibility, latched, with a reset; no rclpy.

* angle and deflection trips (flexlink_common.trips.limit_violation: |xi| beyond
  ``angle_limit``, |c_l| beyond ``deflection_limit``, or non-finite);
* a torque trip: the requested torque at or beyond the actuator's limit for ``torque_time``
  s in a row (a run that has gone to saturation; on the rig this breaks the link);
* an implausible sample (flexlink_common.plausibility): the simulation itself has diverged.

Once tripped, the torque applied is 0 until :meth:`PlantGuard.reset` (the node's
``reset_trip`` service), which is refused while the last sample is outside the limits.
With ``end_run`` (the default) the plant node ends the run at the trip with a clear message
and a non-zero exit (3) instead; either way the trip goes on ``plant_status``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Any

from flexlink_common.plausibility import Plausibility, PlausibilityBounds
from flexlink_common.trips import TRIP_REASONS, TripLatch, limit_violation
from flexlink_common.validation import FromMapping, boolean, positive

TRIP_EXIT_CODE = 3


@dataclass(frozen=True)
class TripConfig(FromMapping):

    WHERE = "trips"
    enabled: bool = True
    angle_limit: float = 3.0  # rad of |xi| (the paper's runs stay below 1.3)
    deflection_limit: float = 0.4  # m of |c_l| (the paper's runs stay below 0.31)
    torque_time: float = 0.5  # s with the requested torque at the limit -> trip
    end_run: bool = True  # a trip ends the run (exit 3); false: zero torque until reset

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            v = boolean("trips", f.name, v) if f.type in (bool, "bool") else positive(
                "trips", f.name, v)
            object.__setattr__(self, f.name, v)


DEFAULTS: dict[str, Any] = asdict(TripConfig())
DESCRIPTIONS: dict[str, str] = {
    "trips.enabled": "the plant's trips (angle, deflection, torque, implausible sample)",
    "trips.angle_limit": "rad of |xi| -> trip (latched)",
    "trips.deflection_limit": "m of |c_l| -> trip (latched)",
    "trips.torque_time": "s with the requested torque at or beyond plant.torque_limit -> trip",
    "trips.end_run": "true: a trip ends the run with exit 3 | false: zero torque until the "
                     "reset_trip service",
}


class PlantGuard:
    """The trips of one plant run."""

    def __init__(self, trips: TripConfig, torque_limit: float, plausibility: PlausibilityBounds,
                 period_ns: int) -> None:
        self.config = trips
        self.torque_limit = float(torque_limit)
        self.plausibility = Plausibility(plausibility, period_ns)
        self.latch = TripLatch()
        self._saturated_ns = round(trips.torque_time * 1e9)
        self._period_ns = int(period_ns)
        self._at_limit = 0  # samples in a row with the requested torque at the limit
        self._last_inside = True

    def sample(self, t_ns: int, xi: float, xi_dot: float, c_l: float) -> str:
        """Check the sample just taken; the trip's detail if this one trips the plant."""
        if not self.config.enabled:
            return ""
        violation = limit_violation(self.config, xi, c_l)
        self._last_inside = violation is None
        if violation is None:
            why = self.plausibility.check(t_ns, xi, xi_dot, c_l)
            if why:
                violation = ("implausible", f"implausible sample at t={t_ns} ns: {why}")
        return self._trip(violation)

    def torque(self, requested: float) -> tuple[float, str]:
        """The torque to apply for a requested one (0 while tripped), and the trip's detail
        if holding it at the limit this long trips the plant."""
        if not self.config.enabled:
            return requested, ""
        if abs(requested) >= self.torque_limit:  # NaN is not: it is zeroed downstream
            self._at_limit += 1
        else:
            self._at_limit = 0
        detail = ""
        if self._at_limit * self._period_ns >= self._saturated_ns:
            detail = self._trip(("torque", f"requested torque at the limit "
                                 f"{self.torque_limit} N m for {self.config.torque_time} s"))
        return (0.0 if self.latch.tripped else requested), detail

    def _trip(self, violation: tuple[str, str] | None) -> str:
        if violation is not None and self.latch.trip(*violation):
            return f"TRIPPED ({violation[0]}): {violation[1]}"
        return ""

    @property
    def tripped(self) -> bool:
        return self.latch.tripped

    def reset(self) -> tuple[bool, str]:
        """Clear a latched trip if the last sample was inside the limits."""
        if not self.latch.tripped:
            return True, "not tripped"
        if not self._last_inside:
            return False, "refused: the last sample is outside the limits"
        reason = self.latch.reason
        self.latch.reset()
        self._at_limit = 0
        self.plausibility.reset()
        return True, f"trip ({reason}) reset"

    def status_values(self) -> dict[str, float]:
        latch = self.latch
        values = {"tripped": float(latch.tripped), "trips": float(latch.count),
                  "implausible": float(self.plausibility.refused)}
        for reason in TRIP_REASONS:
            values[f"trip_{reason}"] = float(latch.tripped and latch.reason == reason)
        return values
