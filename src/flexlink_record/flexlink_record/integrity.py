"""Is a recorded run whole? Holes, truncation, and the metrics they make meaningless (no rclpy).

A metric of flexlink_study.metrics is computed over a window of the run (a point, an
interval, or "from t0 to the end"). The report refuses a metric whose window holds a
hole (samples missing between two that are there, or before the first) or reaches past
a truncation:

* holes: the run's samples are stamped k × period (the plant's sample clock); a step of
  more than 1.5 periods between two consecutive complete samples is a hole. The period
  is the plant's ``plant.period`` (or the driver's ``period``) parameter recorded in the
  bag, else the smallest step.
* truncation: the plant's ``duration`` parameter says where the run ends; a run whose
  last complete sample is more than :data:`END_SLACK` periods before it was cut (a killed
  recorder, a truncated file, a full disk). With no duration recorded (0: until stopped)
  a bag that was not closed is taken as truncated at its last sample.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flexlink_study.metrics import METRIC_WINDOWS

END_SLACK = 2  # periods: the last sample may be in flight when the graph stops


@dataclass
class Integrity:
    period_s: float
    holes: list[tuple[float, float, int]] = field(default_factory=list)  # (after, before, n)
    truncated_at: float | None = None  # s: the last sample of a cut run
    planned_end: float | None = None  # s: the plant's duration, if recorded
    notes: list[str] = field(default_factory=list)

    @property
    def whole(self) -> bool:
        return not self.holes and self.truncated_at is None

    def describe(self) -> list[str]:
        out = []
        if self.holes:
            n = sum(h[2] for h in self.holes)
            a, b, _ = self.holes[0]
            out.append(f"{len(self.holes)} hole{'s' if len(self.holes) != 1 else ''} in the "
                       f"samples ({n} missing; the first between {a:.4f} and {b:.4f} s)")
        if self.truncated_at is not None:
            end = (f"of the plant's {self.planned_end:.4f} s duration" if self.planned_end
                   else "(the bag was not closed)")
            out.append(f"the run stops at {self.truncated_at:.4f} s {end}")
        return out + self.notes

    def refusal(self, metric: str, run_end: float) -> str | None:
        """Why ``metric`` is not to be trusted on this run, or None."""
        t0, t1 = METRIC_WINDOWS.get(metric, (0.0, None))  # (flexlink_study.metrics)
        if self.planned_end is not None and t0 > self.planned_end:
            return None  # past the planned run: not a number of this run in any case
        end = t1 if t1 is not None else (self.planned_end or run_end)
        if self.truncated_at is not None and (t1 is None or end > self.truncated_at):
            return "truncated"
        for a, b, _ in self.holes:
            if a < end and b > t0:  # the missing stamps lie strictly between a and b
                return "hole"
        return None

    def as_dict(self) -> dict[str, Any]:
        return {"period_s": self.period_s, "holes": [list(h) for h in self.holes],
                "truncated_at": self.truncated_at, "planned_end": self.planned_end,
                "notes": self.notes}


def check(t: np.ndarray, plant: dict[str, Any], finalized: bool) -> Integrity:
    """The integrity of a run with sample times ``t`` (s), given the plant's recorded
    parameters (``{}`` if none) and whether the bag was closed."""
    period = _period(plant)
    if period is None:
        d = np.diff(t)
        d = d[d > 0]
        period = float(d.min()) if len(d) else 0.0
    out = Integrity(period)
    if len(t) == 0 or period <= 0:
        out.notes.append("no samples: nothing to check")
        return out
    if t[0] > 0.5 * period:
        out.holes.append((-period, float(t[0]), round(t[0] / period)))
    steps = np.diff(t)
    for i in np.nonzero(steps > 1.5 * period)[0]:
        out.holes.append((float(t[i]), float(t[i + 1]), round(steps[i] / period) - 1))
    duration = plant.get("duration")
    if isinstance(duration, (int, float)) and not isinstance(duration, bool) and duration > 0:
        out.planned_end = float(duration)
        if t[-1] < duration - END_SLACK * period:
            out.truncated_at = float(t[-1])
    elif not finalized:
        out.truncated_at = float(t[-1])
    return out


def _period(plant: dict[str, Any]) -> float | None:
    for key in ("plant.period", "period"):
        v = plant.get(key)
        if isinstance(v, (int, float)) and not isinstance(v, bool) and v > 0:
            return float(v)
    return None
