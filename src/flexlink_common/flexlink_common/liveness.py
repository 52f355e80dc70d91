"""Bookkeeping a relay node (controller, fault injector) needs per incoming sample; no rclpy.

* :class:`StampGate` classifies each incoming stamp: a new sample, a repeat of the one just
  answered (the lockstep plant re-sends a sample whose answer it never got: the relay must
  answer it again without stepping its own state twice), or a stamp that went back (the
  plant restarted: the relay resets).
* :class:`SilenceMonitor` says once when the input stops and once when it comes back.

Times are integer nanoseconds.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Generic, TypeVar

NEW = "new"
REPEAT = "repeat"
RESTART = "restart"

T = TypeVar("T")


@dataclass
class StampGate(Generic[T]):
    """Remembers the last stamp answered and its answer."""

    last_ns: int | None = None
    answer: T | None = None
    counts: dict[str, int] = field(default_factory=lambda: {NEW: 0, REPEAT: 0, RESTART: 0})

    def classify(self, t_ns: int) -> str:
        """NEW (t > last, or the first), REPEAT (t == last), RESTART (t < last)."""
        if self.last_ns is None or t_ns > self.last_ns:
            kind = NEW
        elif t_ns == self.last_ns:
            kind = REPEAT
        else:
            kind = RESTART
        self.counts[kind] += 1
        return kind

    def answered(self, t_ns: int, answer: T) -> None:
        self.last_ns = t_ns
        self.answer = answer


class SilenceMonitor:
    """'stopped' once when nothing arrived for ``timeout_ns``; 'resumed' at the next arrival.

    Silence is only reported after a first arrival (a node waiting for its graph to start is
    not "stopped").
    """

    def __init__(self, timeout_ns: int) -> None:
        if timeout_ns <= 0:
            raise ValueError(f"silence timeout must be > 0 ns, got {timeout_ns}")
        self.timeout_ns = int(timeout_ns)
        self.last_ns: int | None = None
        self.silent = False
        self.silent_since_ns = 0
        self.stops = 0

    def arrived(self, now_ns: int) -> int | None:
        """Note an arrival; returns the length of the silence it ends (ns), if one was said."""
        gap = None
        if self.silent:
            gap = now_ns - self.last_ns if self.last_ns is not None else 0
            self.silent = False
        self.last_ns = now_ns
        return gap

    def check(self, now_ns: int) -> bool:
        """True exactly once per silence: when it first exceeds the timeout."""
        if self.silent or self.last_ns is None:
            return False
        if now_ns - self.last_ns > self.timeout_ns:
            self.silent = True
            self.silent_since_ns = self.last_ns
            self.stops += 1
            return True
        return False

