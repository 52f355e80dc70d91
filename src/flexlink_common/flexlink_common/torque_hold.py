"""What a real-time plant or hardware driver applies at each tick; no rclpy, no physics.

The plant (or driver) publishes sample k at tick k and, at tick k+1, needs the torque to
hold over [t_k, t_{k+1}). :class:`TorqueHold` keeps the latest torque_applied:

* on time: the answer to sample k arrived before tick k+1: it is applied;
* late: it did not; the latest torque received is held instead (a late answer is used at
  the next tick), and the tick is counted late;
* watchdog: nothing fresh (a stamp newer than the last one) for ``watchdog_ns``: zero
  torque, said once (``tripped``); the next fresh torque ends it (``recovered``);
* every received value goes through ``sanitize`` first (non-finite → 0, out of range →
  clipped, counted by status): a bad value is never held;
* stamps are checked against the plant's own sample clock (``clock_ns``, the stamp of its
  current sample): a torque stamped after it (it answers no sample yet sent) or before 0
  is refused ("future", "negative"), so one bad stamp can never make the real torques
  after it look stale and latch the watchdog.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

Sanitizer = Callable[[float], tuple[float, str]]


@dataclass(frozen=True)
class Tick:
    varpi: float  # the torque to hold over the period that ends now
    on_time: bool
    tripped: bool  # the watchdog tripped at this tick (said once)


REFUSED = ("stale", "future", "negative")
"""What :meth:`TorqueHold.receive` returns for a torque it did not take (its stamp)."""


class TorqueHold:
    def __init__(self, sanitize: Sanitizer, watchdog_ns: int) -> None:
        if watchdog_ns <= 0:
            raise ValueError(f"watchdog timeout must be > 0 ns, got {watchdog_ns}")
        self.sanitize = sanitize
        self.watchdog_ns = int(watchdog_ns)
        self.stamp_ns: int | None = None  # stamp of the latest fresh torque
        self.value = 0.0
        self.received_ns: int | None = None
        self.started_ns: int | None = None
        self.tripped = False
        self.counts = {"on_time": 0, "late": 0, "watchdog": 0, "stale": 0, "nonfinite": 0,
                       "clipped": 0, "trips": 0, "future": 0, "negative": 0}

    def start(self, now_ns: int) -> None:
        """The first sample went out: the watchdog runs from now."""
        self.started_ns = now_ns

    def receive(self, stamp_ns: int, value: float, now_ns: int, clock_ns: int
                ) -> tuple[str, bool]:
        """A torque_applied arrived while the plant's current sample is stamped clock_ns.
        Returns (sanitize status, or "stale", "future", "negative" for a refused stamp;
        recovered)."""
        if stamp_ns < 0:
            self.counts["negative"] += 1
            return "negative", False
        if stamp_ns > clock_ns:
            self.counts["future"] += 1
            return "future", False
        if self.stamp_ns is not None and stamp_ns <= self.stamp_ns:
            self.counts["stale"] += 1
            return "stale", False
        value, status = self.sanitize(value)
        if status != "ok":
            self.counts[status] += 1
        self.stamp_ns, self.value, self.received_ns = stamp_ns, value, now_ns
        recovered = self.tripped
        self.tripped = False
        return status, recovered

    def tick(self, expected_stamp_ns: int, now_ns: int) -> Tick:
        """The period of sample ``expected_stamp_ns`` ends now: the torque to hold over it."""
        on_time = self.stamp_ns == expected_stamp_ns
        self.counts["on_time" if on_time else "late"] += 1
        since = self.received_ns if self.received_ns is not None else self.started_ns
        tripped_now = False
        if since is not None and now_ns - since > self.watchdog_ns:
            if not self.tripped:
                self.tripped = tripped_now = True
                self.counts["trips"] += 1
        if self.tripped:
            self.counts["watchdog"] += 1
            return Tick(0.0, on_time, tripped_now)
        return Tick(self.value, on_time, False)
