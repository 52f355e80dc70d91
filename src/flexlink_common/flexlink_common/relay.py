"""What a relay node (controller, fault injector) does with each incoming stamp.

Both relays follow one protocol, written here once:

* an input that comes back after a silence is said once ("<topic> resumed after ...");
* a repeated stamp (the lockstep plant re-sent a sample whose answer it never got) is
  answered again with the cached answer, without stepping the relay's state twice;
* a restart (the plant's clock back at 0, or a jump back confirmed by the next stamp) is
  said, and the relay resets;
* a negative, backwards or far-future stamp is refused (not answered), counted and said at
  a throttled rate: one bad stamp never moves the relay's timeline;
* silence longer than the timeout is said once (:meth:`RelayInput.check_silence`).

The bookkeeping itself is :mod:`liveness` (no rclpy); this module adds the logging.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Generic, TypeVar

from rclpy.node import Node

from .counted_log import CountedLog
from .liveness import NEW, REFUSED, REPEAT, RESTART, SilenceMonitor, StampGate

T = TypeVar("T")


class RelayInput(Generic[T]):
    """Gate + silence monitor of one relay's input topic, with the relay's counters."""

    def __init__(self, node: Node, topic: str, timeout_ns: int, counts: dict[str, int],
                 on_restart: Callable[[], None], restart_text: str,
                 republish: Callable[[T], None]) -> None:
        self.node = node
        self.topic = topic
        self.gate: StampGate[T] = StampGate()
        self.silence = SilenceMonitor(timeout_ns)
        self.counts = counts
        counts.setdefault(REPEAT, 0)
        counts.setdefault(RESTART, 0)
        for kind in REFUSED:
            counts.setdefault(f"stamp_{kind}", 0)
        self._said = CountedLog(node.get_logger(), counts)
        self._on_restart = on_restart
        self._restart_text = restart_text
        self._republish = republish

    @property
    def last_ns(self) -> int | None:
        """The stamp answered last (None before the first)."""
        return self.gate.last_ns

    @property
    def new_count(self) -> int:
        return self.gate.counts[NEW]

    def admit(self, t_ns: int) -> bool:
        """Note an arrival stamped t_ns; False when it was a repeat, already answered, or a
        refused stamp (not to be answered)."""
        gap = self.silence.arrived(time.monotonic_ns())
        if gap is not None:
            self.node.get_logger().info(f"{self.topic} resumed after {gap / 1e9:.3f} s")
        kind = self.gate.classify(t_ns)
        if kind in REFUSED:
            self._said.warn(f"stamp_{kind}", f"{self.topic} stamped t={t_ns} ns refused: "
                            f"{kind} (last answered t={self.gate.last_ns} ns)")
            return False
        if kind == REPEAT and self.gate.answer is not None:
            self.counts[REPEAT] += 1
            self._republish(self.gate.answer)
            return False
        if kind == RESTART:
            self.counts[RESTART] += 1
            self.node.get_logger().warning(
                f"{self.topic} time went back ({self.gate.last_ns} → {t_ns} ns): the plant "
                f"restarted; {self._restart_text}")
            self._on_restart()
        return True

    def answered(self, t_ns: int, answer: T) -> None:
        self.gate.answered(t_ns, answer)

    def check_silence(self) -> None:
        """Say once when nothing came for the timeout (call from a timer)."""
        if self.silence.check(time.monotonic_ns()):
            self.node.get_logger().warning(
                f"no {self.topic} for {self.silence.timeout_ns / 1e9} s "
                f"(last stamp t={self.gate.last_ns} ns); waiting")
