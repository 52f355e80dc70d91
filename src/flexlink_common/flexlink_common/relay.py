"""What a relay node (controller, fault injector) does with each incoming stamp.

Both relays follow one protocol, written here once:

* an input that comes back after a silence is said once ("<topic> resumed after ...");
* a repeated stamp (the lockstep plant re-sent a sample whose answer it never got) is
  answered again with the cached answer, without stepping the relay's state twice;
* a restart (the plant's clock back at 0, or a jump back confirmed by the next stamp) is
  said, and the relay resets;
* a negative, backwards or far-future stamp is refused (not answered), counted and said at
  a throttled rate: one bad stamp never moves the relay's timeline;
* silence longer than the timeout is said once (:meth:`RelayInput.check_silence`);
* one writer per loop topic (:meth:`RelayInput.check_writers`): a second publisher on the
  input that also writes (repeats, restarts or refused stamps keep coming after it
  appeared; a killed node's endpoint that lingers in discovery does not) is said once, and
  the relay ends with exit ``WRITERS_EXIT_CODE`` (the plant's watchdog then zeroes the
  torque).

The bookkeeping itself is :mod:`liveness` (no rclpy); this module adds the logging.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any, Generic, TypeVar

from rclpy.node import Node

from .counted_log import CountedLog
from .liveness import NEW, REFUSED, REPEAT, RESTART, SilenceMonitor, StampGate

T = TypeVar("T")

WRITERS_EXIT_CODE = 4
WRITER_EVIDENCE = 3  # repeats, restarts or refused stamps that show a second writer writes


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
        self._writers_since: int | None = None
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

    def stamp(self, msg: object, count: str) -> int | None:
        """The stamp of an incoming message (object or CDR bytes); None, counted in
        ``counts[count]`` and logged, when it has none to answer (bytes too short)."""
        from . import topics

        try:
            return topics.stamp_ns_of(msg)  # type: ignore[arg-type]
        except topics.MessageLayoutError as e:
            self.counts[count] = self.counts.get(count, 0) + 1
            self.node.get_logger().warning(f"{self.topic} ignored: {e}")
            return None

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

    def _disorder(self) -> int:
        return self.counts[REPEAT] + self.counts[RESTART] + sum(
            self.counts[f"stamp_{kind}"] for kind in REFUSED)

    def check_writers(self, publishers: int) -> str:
        """'' while the input has one writer; the message (once) when a second one writes."""
        if publishers <= 1:
            self._writers_since = None
            return ""
        if self._writers_since is None:
            self._writers_since = self._disorder()
        if self._writers_since < 0 or self._disorder() - self._writers_since < WRITER_EVIDENCE:
            return ""
        self._writers_since = -1  # said
        return (f"{publishers} publishers on {self.topic}, and their stamps interleave: one "
                f"writer per loop topic; this node stops (exit {WRITERS_EXIT_CODE})")

    def watch_writers(self, node: Any, sub: Any) -> None:
        """From a timer: a second writer on ``sub``'s topic is said and sets
        ``node.abort_code`` (node_main then ends the process with it)."""
        if sub is None or getattr(node, "abort_code", 0):
            return
        said = self.check_writers(sub.get_publisher_count())
        if said:
            self.node.get_logger().error(said)
            node.abort_code = WRITERS_EXIT_CODE

    def check_silence(self) -> None:
        """Say once when nothing came for the timeout (call from a timer)."""
        if self.silence.check(time.monotonic_ns()):
            self.node.get_logger().warning(
                f"no {self.topic} for {self.silence.timeout_ns / 1e9} s "
                f"(last stamp t={self.gate.last_ns} ns); waiting")


class OutputWait:
    """A relay's start rule: it takes its input only once its loop output has the next
    node's subscription plus ``observers`` more (a recorder, a live view) and its display
    output the observers', so none of them misses the first answer."""

    def __init__(self, loop_pub: Any, display_pub: Any, observers: int) -> None:
        self.loop_pub, self.display_pub, self.observers = loop_pub, display_pub, observers

    def matched(self) -> bool:
        return (self.loop_pub.get_subscription_count() >= 1 + self.observers
                and self.display_pub.get_subscription_count() >= self.observers)

    def says(self) -> str:
        """What the relay is waiting for, for its start line."""
        loop, display = self.loop_pub.topic_name, self.display_pub.topic_name
        loop, display = loop.rsplit("/", 1)[-1], display.rsplit("/", 1)[-1]
        if not self.observers:
            return f"waiting for a {loop} subscriber"
        return (f"waiting for {1 + self.observers} {loop} subscribers and "
                f"{self.observers} {display}")
