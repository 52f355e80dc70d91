"""Bookkeeping a relay node (controller, fault injector) needs per incoming sample; no rclpy.

* :class:`StampGate` classifies each incoming stamp: a new sample, a repeat of the one just
  answered (the lockstep plant re-sends a sample whose answer it never got: the relay must
  answer it again without stepping its own state twice), a restart (the plant started again:
  its sample clock is back at 0, or a stamp that went back is confirmed by the next one),
  or refused: negative, backwards, or more than ``max_jump_ns`` ahead of the last stamp
  answered (far future). A refused stamp is compared against the timeline answered so far,
  never adopted on its own, so one bad stamp cannot latch the relay: only a second stamp
  that follows it within ``max_jump_ns`` moves the timeline there.
* :class:`SilenceMonitor` says once when the input stops and once when it comes back.

Times are integer nanoseconds.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Generic, TypeVar

NEW = "new"
REPEAT = "repeat"
RESTART = "restart"
NEGATIVE = "negative"
BACKWARDS = "backwards"
FUTURE = "future"
REFUSED = (NEGATIVE, BACKWARDS, FUTURE)
MAX_JUMP_NS = 1_000_000_000
"""Default: a stamp more than 1 s ahead of the last one answered is refused (unless the next
stamp confirms the jump)."""

T = TypeVar("T")


@dataclass
class StampGate(Generic[T]):
    """Remembers the last stamp answered and its answer."""

    last_ns: int | None = None
    answer: T | None = None
    max_jump_ns: int = MAX_JUMP_NS
    counts: dict[str, int] = field(default_factory=lambda: {
        NEW: 0, REPEAT: 0, RESTART: 0, NEGATIVE: 0, BACKWARDS: 0, FUTURE: 0})
    _refused_ns: int | None = None  # the last refused stamp, which the next may confirm

    def classify(self, t_ns: int) -> str:
        """NEW (t > last, or the first), REPEAT (t == last), RESTART (t == 0 < last, or a
        jump confirmed by the stamp refused just before), or NEGATIVE / BACKWARDS / FUTURE."""
        kind = self._kind(t_ns)
        if kind in REFUSED:
            self._refused_ns = t_ns if kind != NEGATIVE else None
        else:
            self._refused_ns = None
        self.counts[kind] += 1
        return kind

    def _kind(self, t_ns: int) -> str:
        if t_ns < 0:
            return NEGATIVE
        last = self.last_ns
        if last is None:
            return NEW
        if last < t_ns <= last + self.max_jump_ns:
            return NEW
        if t_ns == last:
            return REPEAT
        r = self._refused_ns
        confirmed = r is not None and 0 < t_ns - r <= self.max_jump_ns
        if t_ns < last:
            return RESTART if t_ns == 0 or confirmed else BACKWARDS
        return NEW if confirmed else FUTURE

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

