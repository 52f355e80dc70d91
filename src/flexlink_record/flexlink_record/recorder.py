"""The recorder's work: which topics, taking their messages, writing them, node parameters.

* :class:`TopicFilter` — all topics by default, or a list and/or a regex, minus an exclude
  regex; hidden topics (a path element starting with "_") only on request.
* :class:`Recording` — owns the subscriptions' messages and the :class:`BagWriter`. A
  thread of its own waits on a wait set holding only the recording subscriptions and, when
  one is ready, takes every message it has (``take_message(raw=True)``: the CDR bytes rclpy
  received, never deserialized) and writes it. The executor never sees these
  subscriptions (their callback group refuses it), so recording costs one wake-up per
  burst, not an executor round per message. log_time is the middleware's receive time,
  publish_time the header stamp (types that start with a std_msgs/Header) or else the
  sender's source timestamp, as rosbag2 does.
* :class:`ParameterCollector` — asks every node of the graph for its parameters
  (list_parameters + get_parameters) once it appears, and records them as a metadata
  record per node.
"""

from __future__ import annotations

import os
import re
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

from rcl_interfaces.srv import GetParameters, ListParameters
from rclpy.callback_groups import CallbackGroup
from rclpy.guard_condition import GuardCondition
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.parameter import parameter_value_to_python
from rclpy.qos import QoSProfile
from rclpy.subscription import Subscription

from . import losses, ros_qos
from .msg_types import contract_types, message_class
from .schema import full_type, header_first, header_stamp_ns, message_definition
from .storage import PARAMETERS_METADATA, RUN_METADATA, BagWriter, parameters_yaml


def is_hidden(topic: str) -> bool:
    return any(part.startswith("_") for part in topic.split("/") if part)


@dataclass
class TopicFilter:
    topics: frozenset[str] = frozenset()  # fully qualified names; empty: all
    regex: str = ""
    exclude: str = ""
    include_hidden: bool = False
    _re: re.Pattern | None = field(default=None, repr=False)
    _ex: re.Pattern | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        for name, pattern in (("regex", self.regex), ("exclude", self.exclude)):
            try:
                compiled = re.compile(pattern) if pattern else None
            except re.error as e:
                raise ValueError(f"{name} {pattern!r} is not a regular expression: {e}") from e
            object.__setattr__(self, "_re" if name == "regex" else "_ex", compiled)

    @property
    def records_all(self) -> bool:
        return not self.topics and self._re is None

    def matches(self, topic: str) -> bool:
        if self._ex is not None and self._ex.fullmatch(topic):
            return False
        if topic in self.topics:
            return True
        if is_hidden(topic) and not self.include_hidden:
            return False
        if self.records_all:
            return True
        return self._re is not None and self._re.fullmatch(topic) is not None


class _NotForTheExecutor(CallbackGroup):
    """A callback group the executor may never run: its subscriptions are taken by the
    recording thread."""

    def can_execute(self, entity: Any) -> bool:
        return False

    def beginning_execution(self, entity: Any) -> bool:
        return False

    def ending_execution(self, entity: Any) -> None:
        pass


@dataclass
class _Topic:
    name: str
    type_name: str
    sub: Subscription
    msg_type: type
    header_first: bool
    definition: str
    channel: int | None = None
    pending: list[tuple[int, int, bytes, int]] = field(default_factory=list)
    first_seen: float = 0.0
    last_try: float = 0.0
    stamps: losses.StampSequence | None = None  # topics on the sample clock


class Recording:
    """Subscriptions → BagWriter, on a thread of its own."""

    # a topic whose publishers the graph does not show yet waits this long for their QoS
    QOS_WAIT = 2.0

    def __init__(self, node: Node, writer: BagWriter, depth: int,
                 log: Callable[[str], None], batch_period: float = 0.02,
                 nice: int = 10) -> None:
        self.node = node
        self.batch_period = batch_period
        self.nice = nice
        self.writer = writer
        self.depth = depth
        self.log = log
        self.lock = threading.Lock()  # the writer: this thread and metadata from the node
        self.graph_lock = threading.Lock()  # graph queries on the node from both threads
        self._group = _NotForTheExecutor()
        self._topics: dict[str, _Topic] = {}
        self._changed = True
        self._wake = GuardCondition(None, None, context=node.context)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="recording", daemon=True)
        self.error: BaseException | None = None
        self.taken = 0
        self.holes_logged = 5  # per topic; later holes are counted, summed up at close

    # -- set-up (node thread) -------------------------------------------------------------
    def subscribe(self, topic: str, type_name: str, offers: list[QoSProfile]) -> None:
        if topic in self._topics:
            return
        type_name = full_type(type_name)
        definition = message_definition(type_name)
        msg_type = message_class(type_name)
        qos = ros_qos.request_for_offers(offers, self.depth)
        sub = self.node.create_subscription(msg_type, topic, _never, qos, raw=True,
                                            callback_group=self._group)
        first = header_first(definition)
        self._topics[topic] = _Topic(topic, type_name, sub, msg_type, first, definition,
                                     stamps=losses.StampSequence()
                                     if first and losses.watched(topic) else None)
        self._changed = True
        self._wake.trigger()

    def subscribed(self) -> set[str]:
        return set(self._topics)

    def sequences(self) -> dict[str, losses.StampSequence]:
        """The stamp sequence of every topic on the sample clock that got a message."""
        return {name: t.stamps for name, t in list(self._topics.items())
                if t.stamps is not None and t.stamps.received}

    def matched(self) -> dict[str, int]:
        """Publishers each recording subscription is matched with (in the middleware)."""
        return {name: t.sub.get_publisher_count() for name, t in list(self._topics.items())}

    def start(self) -> None:
        self._thread.start()

    def stop(self, grace: float = 0.3, limit: float = 3.0) -> None:
        """Take everything still queued and what arrives until nothing came for ``grace``
        s (new arrivals are waited for ``limit`` s at most), then end the thread."""
        self._grace, self._limit = grace, limit
        self._stop.set()
        self._wake.trigger()
        self._thread.join()
        self._wake.destroy()

    # -- the thread -----------------------------------------------------------------------
    def _run(self) -> None:
        if self.nice:
            # this thread only (Linux: per-thread nice): the middleware's receive threads
            # keep their priority, so messages still land in the deep queues at once; the
            # taking and writing yield the CPU to the control loop's processes
            try:
                os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), self.nice)
            except (OSError, AttributeError) as e:
                self.log(f"nice {self.nice} refused ({e}); recording at normal priority")
        try:
            self._loop()
        except BaseException as e:  # reported by the node; the bag is still closed
            self.error = e

    def _loop(self) -> None:
        topics: list[_Topic] = []
        ws = None
        timeout_ns = int(min(self.writer.options.flush_period, 0.1) * 1e9)
        quiet_since = None
        stop_at = None
        while True:
            if self._changed:
                self._changed = False
                topics = list(self._topics.values())
                ws = _rclpy.WaitSet(len(topics), 1, 0, 0, 0, 0, self.node.context.handle)
            ws.clear_entities()
            for t in topics:
                ws.add_subscription(t.sub.handle)
            ws.add_guard_condition(self._wake.handle)
            ws.wait(timeout_ns if not self._stop.is_set() else int(0.05e9))
            ready = set(ws.get_ready_entities("subscription"))
            n = 0
            for t in topics:
                if t.sub.handle.pointer in ready or t.pending:
                    n += self._drain(t)
            with self.lock:
                self.writer.tick()
            if n and not self._stop.is_set():
                # let messages gather: one wake-up per batch, not one per message
                self._stop.wait(self.batch_period)
            if self._stop.is_set():
                # what is queued is always taken; new arrivals are waited for until none
                # came for `grace` s, and no longer than `limit` s
                now = time.monotonic()
                if stop_at is None:
                    stop_at = now + self._limit
                if n:
                    quiet_since = None
                elif quiet_since is None:
                    quiet_since = now
                if n == 0 and (now - quiet_since >= self._grace or now >= stop_at):
                    for t in topics:
                        if t.pending:
                            self._register(t, force=True)
                            self._write_pending(t)
                    return

    def _drain(self, t: _Topic) -> int:
        n = 0
        handle = t.sub.handle
        with handle:
            while True:
                got = handle.take_message(t.msg_type, True)
                if got is None:
                    break
                data, info = got
                n += 1
                log_time = info.get("received_timestamp") or time.time_ns()
                pub = header_stamp_ns(data) if t.header_first else None
                if pub is None:
                    pub = info.get("source_timestamp") or log_time
                elif t.stamps is not None:
                    skipped = t.stamps.observe(pub)
                    if skipped and t.stamps.hole_count <= self.holes_logged:
                        self._hole(t, skipped, pub)
                seq = info.get("publication_sequence_number") or 0
                if t.channel is None:
                    t.pending.append((log_time, pub, data, seq))
                    continue
                with self.lock:
                    self.writer.write(t.channel, log_time, pub, data, seq)
        self.taken += n
        if t.channel is None and t.pending:
            self._register(t)
            if t.channel is not None:
                self._write_pending(t)
        return n

    def _hole(self, t: _Topic, skipped: int, stamp_ns: int) -> None:
        more = (f"; further holes on {t.name} are counted and summed up at close"
                if t.stamps.hole_count == self.holes_logged else "")
        self.log(f"{t.name}: {skipped} message{'s' if skipped != 1 else ''} lost before the "
                 f"one stamped {stamp_ns / 1e9:.6f} s (stamps skip {skipped + 1} periods)"
                 f"{more}")

    def _register(self, t: _Topic, force: bool = False) -> None:
        """Create the topic's channel with its publishers' offered QoS; until the graph shows
        a publisher (at most QOS_WAIT s) its messages wait in order."""
        now = time.monotonic()
        if not t.first_seen:
            t.first_seen = now
        if not force and now - t.last_try < 0.02:
            return
        t.last_try = now
        with self.graph_lock:
            infos = self.node.get_publishers_info_by_topic(t.name)
        if not infos and not force and now - t.first_seen < self.QOS_WAIT:
            return
        if not infos:
            self.log(f"{t.name}: no publisher visible in the graph; offered QoS not recorded")
        offers = [ros_qos.profile_dict(i.qos_profile) for i in infos]
        type_hash = str(infos[0].topic_type_hash) if infos else ""
        with self.lock:
            t.channel = self.writer.add_topic(t.name, t.type_name, offers, type_hash,
                                              definition=t.definition)

    def _write_pending(self, t: _Topic) -> None:
        with self.lock:
            for log_time, pub, data, seq in t.pending:
                self.writer.write(t.channel, log_time, pub, data, seq)
        t.pending.clear()


def _never(_msg: Any) -> None:  # pragma: no cover - the executor never runs it
    raise AssertionError("recording subscriptions are taken by the recording thread")


class ParameterCollector:
    """Once per node of the graph: its parameters, as a ``flexlink.parameters`` record."""

    def __init__(self, node: Node, record: Callable[[str, dict[str, str]], None],
                 log: Callable[[str], None], give_up_after: float = 30.0) -> None:
        self.node = node
        self.record = record
        self.log = log
        self.give_up_after = give_up_after
        self.done: dict[str, dict[str, Any]] = {}
        self._pending: dict[str, dict[str, Any]] = {}
        self.controller: str | None = None

    def poll(self) -> None:
        own = self.node.get_fully_qualified_name()
        for name, ns in self.node.get_node_names_and_namespaces():
            fqn = (ns.rstrip("/") + "/" + name) if ns != "/" else "/" + name
            if fqn == own or fqn in self.done or fqn in self._pending:
                continue
            self._pending[fqn] = {
                "since": time.monotonic(), "future": None,
                "list": self.node.create_client(ListParameters, f"{fqn}/list_parameters"),
                "get": self.node.create_client(GetParameters, f"{fqn}/get_parameters"),
            }
        for fqn, p in list(self._pending.items()):
            self._advance(fqn, p)

    def _advance(self, fqn: str, p: dict[str, Any]) -> None:
        if time.monotonic() - p["since"] > self.give_up_after:
            self.log(f"{fqn}: no answer from its parameter services; parameters not recorded")
            self._finish(fqn, p, None)
            return
        fut = p["future"]
        if fut is None:
            if p["list"].service_is_ready() and p["get"].service_is_ready():
                p["future"] = p["list"].call_async(ListParameters.Request())
                p["stage"] = "list"
            return
        if not fut.done():
            return
        if p["stage"] == "list":
            names = list(fut.result().result.names)
            p["names"] = names
            p["future"] = p["get"].call_async(GetParameters.Request(names=names))
            p["stage"] = "get"
            return
        values = {n: parameter_value_to_python(v)
                  for n, v in zip(p["names"], fut.result().values, strict=False)}
        self._finish(fqn, p, values)

    def _finish(self, fqn: str, p: dict[str, Any], values: dict[str, Any] | None) -> None:
        self.node.destroy_client(p["list"])
        self.node.destroy_client(p["get"])
        del self._pending[fqn]
        self.done[fqn] = values or {}
        if values is None:
            return
        self.record(PARAMETERS_METADATA, {"node": fqn, "parameters": parameters_yaml(values)})
        ctrl = values.get("controller")
        if isinstance(ctrl, str) and self.controller is None:
            self.controller = ctrl
            self.record(RUN_METADATA, {"controller": ctrl, "controller_node": fqn})


def presubscribe_topics(namespace: str) -> dict[str, str]:
    """The contract's topics and types (msg_types.contract_types), fully qualified, plus
    the ROS topics every graph has: subscribed at start, before any node publishes."""
    return contract_types(namespace)


def discover(node: Node, flt: TopicFilter, have: Iterable[str]) -> list[tuple[str, str, list]]:
    """New topics of the graph that the filter selects: (name, type, offered profiles)."""
    have = set(have)
    out = []
    for name, types in node.get_topic_names_and_types():
        if name in have or not flt.matches(name):
            continue
        if len(types) != 1:
            continue  # ambiguous: several types on one name; recorded once it settles
        offers = [i.qos_profile for i in node.get_publishers_info_by_topic(name)]
        if not offers:
            continue  # only subscribers so far
        out.append((name, types[0], offers))
    return out
