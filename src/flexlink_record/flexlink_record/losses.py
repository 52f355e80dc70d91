"""Lost messages, told from the stamps' sequence (no rclpy).

The loop topics carry one sample per period, stamped k × period from k = 0 (the plant's
sample clock, interfaces.md); deflection_profile and /clock carry every n-th one. So on
such a topic a step between consecutive stamps of m periods means m - 1 messages that
never reached the recorder, and a first stamp of k0 periods means k0 that were never
recorded at the start. The period of a topic is its smallest step (every hole is a
multiple of it); a topic whose steps are not all multiples of it is "irregular" and no
loss is claimed for it. A repeated stamp (the lockstep plant re-sends an unanswered
sample) is a duplicate, a smaller one out of order; neither is a loss (an out-of-order
stamp that fills a hole already counted is not taken off it: one writer per topic
delivers in order). Messages lost after the last one received cannot be seen here (the
report compares the run's end with the plant's duration).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import Any

from flexlink_common import topics as T

RECORD = "flexlink.losses"  # MCAP metadata record written when the bag is closed
HOLES_KEPT = 20  # holes listed per topic (the count covers all)
LOSS_TOPICS = (T.JOINT_STATES, T.TORQUE_COMMAND, T.TORQUE_APPLIED, T.CONTROLLER_STATE,
               T.FAULT_STATE, T.DEFLECTION_PROFILE, T.CLOCK)


def watched(topic: str) -> bool:
    """Is ``topic`` (fully qualified) one whose stamps follow the sample clock?"""
    last = topic.rsplit("/", 1)[-1]
    return any(last == name.rsplit("/", 1)[-1] for name in LOSS_TOPICS)


@dataclass
class StampSequence:
    """The stamps of one topic, in the order received."""

    received: int = 0
    duplicates: int = 0
    out_of_order: int = 0
    first_ns: int | None = None
    last_ns: int | None = None
    steps: Counter = field(default_factory=Counter)  # step (ns) -> how many times
    holes: list[tuple[int, int]] = field(default_factory=list)  # (last before, first after)
    hole_count: int = 0
    _shortest: int = 0  # the smallest step so far (0: none yet)

    def observe(self, stamp_ns: int) -> int | None:
        """Take one stamp; returns the number of stamps skipped if it ends a visible hole
        (a step longer than every step seen so far and at least twice the shortest)."""
        self.received += 1
        if self.last_ns is None:
            self.first_ns = self.last_ns = stamp_ns
            return None
        step = stamp_ns - self.last_ns
        if step == 0:
            self.duplicates += 1
            return None
        if step < 0:
            self.out_of_order += 1
            return None
        shortest = self._shortest or step
        self.steps[step] += 1
        self.last_ns = stamp_ns
        if step < shortest or not self._shortest:
            self._shortest = step
        if step >= 2 * shortest:
            self.hole_count += 1
            if len(self.holes) < HOLES_KEPT:
                self.holes.append((stamp_ns - step, stamp_ns))
            return round(step / shortest) - 1
        return None

    @property
    def period_ns(self) -> int:
        return min(self.steps) if self.steps else 0

    @property
    def regular(self) -> bool:
        p = self.period_ns
        return p > 0 and all(step % p == 0 for step in self.steps)

    @property
    def lost(self) -> int | None:
        """Messages missing between the first and the last stamp; None if irregular."""
        if not self.steps:
            return 0
        if not self.regular:
            return None
        p = self.period_ns
        return sum(n * (step // p - 1) for step, n in self.steps.items())

    @property
    def head_missing(self) -> int | None:
        """Messages before the first one received (stamps start at 0); None if unknown."""
        p = self.period_ns
        if not self.regular or self.first_ns is None or self.first_ns % p:
            return None
        return self.first_ns // p

    def as_dict(self) -> dict[str, Any]:
        return {"received": self.received, "lost": self.lost, "holes": self.hole_count,
                "head_missing": self.head_missing, "duplicates": self.duplicates,
                "out_of_order": self.out_of_order, "period_ns": self.period_ns,
                "first_stamp_ns": self.first_ns, "last_stamp_ns": self.last_ns,
                "first_holes_ns": [list(h) for h in self.holes]}


def summary_line(sequences: dict[str, StampSequence]) -> str:
    """One line: what was lost, per topic (empty if nothing)."""
    parts = []
    for topic, s in sorted(sequences.items()):
        if s.lost:
            parts.append(f"{topic} {s.lost} in {s.hole_count} hole"
                         f"{'s' if s.hole_count != 1 else ''}")
        elif s.lost is None:
            parts.append(f"{topic} irregular stamps (loss unknown)")
    return "; ".join(parts)
