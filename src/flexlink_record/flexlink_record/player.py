"""Playing a bag back onto the graph (the ROS side of `replay`).

The player knows nothing about how the file is laid out: it gets topics (name, type,
recorded offered QoS) and raw CDR messages in log-time order from :class:`BagReader`, and
publishes the bytes as they were recorded (rclpy publishes serialized messages as is).

Timing: message i is published at wall time w0 + (log_time_i - b0) / rate, b0 = the bag's
first log time + start_offset; only messages with log_time in [b0, b0 + duration) are
played; loop repeats. With ``clock_hz`` > 0 the player publishes /clock at that rate with
the bag time it is at (b0 + rate × wall time elapsed), as `ros2 bag play --clock` does, so
nodes on sim time follow the bag; a /clock recorded in the bag is then not replayed.

Pacing (``pace=(topic, answer)``): after each message on ``topic`` the player waits until
as many messages have arrived on ``answer`` as it has published on ``topic`` — one
controller answer per sample, every sample delivered in order, as fast as the node under
test answers. Recorded timing and rate are then not used.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, TextIO

from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from flexlink_common.node_main import unacknowledged

from . import ros_qos
from .msg_types import (
    JOINT_STATE,
    TypeNotAllowed,
    check_contract,
    message_class,
    same_definition,
)
from .reader import BagReader, RawMessage
from .recorder import TopicFilter


class PlayError(RuntimeError):
    """The replay could not go on (e.g. no answer to a paced message)."""


@dataclass
class PlayOptions:
    rate: float = 1.0
    start_offset: float = 0.0        # s after the bag's first message
    duration: float | None = None    # s of bag time; None: to the end
    loop: bool = False
    topics: frozenset[str] = frozenset()  # fully qualified; empty: all (or regex)
    regex: str = ""
    exclude: str = ""
    remap: dict[str, str] = field(default_factory=dict)  # bag topic → published topic
    clock_hz: float = 0.0
    pace: tuple[str, str] | None = None  # (paced topic in the bag, answer topic)
    answer_timeout: float = 5.0
    wait_subscribers: float = 0.0    # s to wait for a subscriber on every topic; 0: no
    min_depth: int = 100

    def __post_init__(self) -> None:
        if not self.rate > 0:
            raise ValueError(f"rate must be > 0, got {self.rate!r}")
        if not self.start_offset >= 0:
            raise ValueError(f"start offset must be >= 0 s, got {self.start_offset!r}")
        if self.duration is not None and not self.duration > 0:
            raise ValueError(f"duration must be > 0 s, got {self.duration!r}")
        if not self.clock_hz >= 0:
            raise ValueError(f"clock rate must be >= 0 Hz, got {self.clock_hz!r}")
        if not self.answer_timeout > 0:
            raise ValueError(f"answer timeout must be > 0 s, got {self.answer_timeout!r}")


@dataclass
class PlayStats:
    published: dict[str, int] = field(default_factory=dict)
    clock: int = 0
    loops: int = 0
    wall_s: float = 0.0
    answers: int = 0
    unacked: list[str] = field(default_factory=list)  # topics not acknowledged at the end


class Player:
    """Publishers for the selected topics (created at once), then :meth:`play`."""

    def __init__(self, node: Node, reader: BagReader, options: PlayOptions,
                 progress: TextIO | None = sys.stderr) -> None:
        self.node = node
        self.reader = reader
        self.o = options
        self.progress = progress
        self.stop = threading.Event()
        flt = TopicFilter(options.topics, options.regex, options.exclude, include_hidden=True)
        unknown = sorted(t for t in options.topics if t not in reader.topics)
        if unknown:
            raise ValueError(f"topics {unknown} are not in the bag; it has "
                             f"{sorted(reader.topics)}")
        for src in options.remap:
            if src not in reader.topics:
                raise ValueError(f"remap of {src}: not a topic of the bag")
        self.selected = [t for t, i in sorted(reader.topics.items())
                         if flt.matches(t) and i.message_count and i.schema is not None]
        self.classes = self._classes(options.topics)
        if options.clock_hz and "/clock" in self.selected:
            self.selected.remove("/clock")
            self._say("the bag's /clock is not replayed: --clock publishes the bag time")
        if options.pace and options.pace[0] not in self.selected:
            raise ValueError(f"paced topic {options.pace[0]} is not among the played topics "
                             f"{self.selected}")
        if not self.selected:
            raise ValueError("no topic of the bag is selected")
        self.pubs = {}
        for t in self.selected:
            info = reader.topics[t]
            qos = ros_qos.offer_from_recorded(info.offered_qos_profiles, options.min_depth)
            self.pubs[t] = node.create_publisher(self.classes[t], options.remap.get(t, t), qos)
        self.clock_pub = (node.create_publisher(Clock, "/clock", 10) if options.clock_hz
                          else None)
        self._answers = 0
        self._cv = threading.Condition()
        if options.pace:
            answer = options.pace[1]
            offers = [i.qos_profile for i in node.get_publishers_info_by_topic(answer)]
            self.answer_sub = node.create_subscription(
                message_class(JOINT_STATE), answer, self._on_answer,
                ros_qos.request_for_offers(offers, 1000), raw=True)

    def _classes(self, named: frozenset[str]) -> dict[str, type]:
        """The class of each selected topic, from the allowlist (msg_types) only, and only
        where the bag's schema text defines that type as installed. A contract topic of
        another type, or a topic named with --topics that fails, stops the replay
        (PlayError, one line); any other failing topic is left out with a warning."""
        wrong = check_contract({t: self.reader.topics[t].type for t in self.selected})
        if wrong:
            raise PlayError(f"{self.reader.path.name}: {wrong[0]}")
        out: dict[str, type] = {}
        for t in list(self.selected):
            info = self.reader.topics[t]
            try:
                cls = message_class(info.type)
                why = same_definition(info.type, info.schema.data.decode(errors="replace"))
                if why is not None:
                    raise TypeNotAllowed(why)
            except TypeNotAllowed as e:
                if t in named:
                    raise PlayError(f"{t}: {e}") from None
                self.selected.remove(t)
                print(f"[replay] WARNING {t} is not replayed: {e}", file=sys.stderr,
                      flush=True)
                continue
            out[t] = cls
        return out

    def _on_answer(self, _data: Any) -> None:
        with self._cv:
            self._answers += 1
            self._cv.notify_all()

    def _say(self, text: str) -> None:
        if self.progress is not None:
            print(f"[replay] {text}", file=self.progress, flush=True)

    # -- before playing ---------------------------------------------------------------
    def wait_for_graph(self) -> None:
        """Wait (o.wait_subscribers s at most) for a subscriber on every played topic and,
        when pacing, a publisher of the answer topic."""
        if not self.o.wait_subscribers and not self.o.pace:
            return
        limit = self.o.wait_subscribers or 30.0
        end = time.monotonic() + limit
        while not self.stop.is_set():
            missing = [self.o.remap.get(t, t) for t, p in self.pubs.items()
                       if p.get_subscription_count() < 1]
            if self.o.pace and not self.node.count_publishers(self.o.pace[1]):
                missing.append(f"a publisher of {self.o.pace[1]}")
            if not missing:
                self.stop.wait(0.5)  # let the reverse discovery settle before publishing
                return
            if time.monotonic() > end:
                raise PlayError(f"nobody listening after {limit:.0f} s: {missing}")
            self.stop.wait(0.05)

    # -- playing ----------------------------------------------------------------------
    def _messages(self) -> list[RawMessage]:
        first, _ = self.reader.log_time_range()
        b0 = first + round(self.o.start_offset * 1e9)
        b1 = None if self.o.duration is None else b0 + round(self.o.duration * 1e9)
        msgs = list(self.reader.messages(self.selected, b0, b1, sort=True))
        if not msgs:
            raise ValueError("no message in the selected time range")
        return msgs

    def play(self) -> PlayStats:
        msgs = self._messages()
        stats = PlayStats(published=dict.fromkeys(self.selected, 0))
        t_start = time.monotonic()
        self.wait_for_graph()
        while not self.stop.is_set():
            self._play_once(msgs, stats)
            stats.loops += 1
            if not self.o.loop:
                break
        # before the process ends, so the last messages are not lost with it
        # (``ros2 bag play --wait-for-all-acked``)
        stats.unacked = unacknowledged(self.pubs, 5.0)
        stats.wall_s = time.monotonic() - t_start
        stats.answers = self._answers
        return stats

    def _play_once(self, msgs: list[RawMessage], stats: PlayStats) -> None:
        b0 = msgs[0].log_time if self.o.start_offset == 0 else \
            self.reader.log_time_range()[0] + round(self.o.start_offset * 1e9)
        span = max(1, msgs[-1].log_time - b0)
        rate = self.o.rate
        paced_topic = self.o.pace[0] if self.o.pace else None
        paced = 0
        answers_at_start = self._answers
        clock_period = 1.0 / self.o.clock_hz if self.o.clock_hz else None
        w0 = time.monotonic()
        next_clock = w0
        next_report = w0
        report = self._reporter(len(msgs), span)
        for i, m in enumerate(msgs):
            if self.stop.is_set():
                return
            if paced_topic is None:
                due = w0 + (m.log_time - b0) / 1e9 / rate
                while True:
                    now = time.monotonic()
                    if clock_period is not None and next_clock <= now:
                        self._clock(b0 + round((next_clock - w0) * rate * 1e9), stats)
                        next_clock = max(next_clock + clock_period, now - clock_period)
                        continue
                    if now >= due:
                        break
                    target = due if clock_period is None else min(due, next_clock)
                    if self.stop.wait(target - now):
                        return
            elif clock_period is not None:
                self._clock(m.log_time, stats)
            self.pubs[m.topic].publish(m.data)
            stats.published[m.topic] += 1
            if m.topic == paced_topic:
                paced += 1
                self._await_answer(answers_at_start + paced, m)
            now = time.monotonic()
            if now >= next_report:
                report(i + 1, m.log_time - b0, final=False)
                next_report = now + 0.5
        report(len(msgs), span, final=True)

    def _await_answer(self, want: int, m: RawMessage) -> None:
        with self._cv:
            ok = self._cv.wait_for(lambda: self._answers >= want or self.stop.is_set(),
                                   timeout=self.o.answer_timeout)
        if not ok:
            raise PlayError(
                f"no answer on {self.o.pace[1]} within {self.o.answer_timeout} s to the "
                f"message of {m.topic} stamped {m.publish_time / 1e9:.9f} s "
                f"({want - 1} answered so far)")

    def _clock(self, bag_ns: int, stats: PlayStats) -> None:
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = divmod(int(bag_ns), 1_000_000_000)
        self.clock_pub.publish(msg)
        stats.clock += 1

    def _reporter(self, total: int, span_ns: int) -> Callable[..., None]:
        tty = bool(self.progress is not None and getattr(self.progress, "isatty", bool)())
        last = [0.0]

        def report(done: int, at_ns: int, final: bool) -> None:
            if self.progress is None:
                return
            text = (f"[replay] bag time {at_ns / 1e9:9.3f} / {span_ns / 1e9:.3f} s  "
                    f"messages {done}/{total} ({done / total:.0%})")
            now = time.monotonic()
            if tty:
                print("\r" + text, end="\n" if final else "", file=self.progress, flush=True)
            elif final or now - last[0] >= 2.0:
                print(text, file=self.progress, flush=True)
                last[0] = now

        return report
