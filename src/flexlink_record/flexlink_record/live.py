"""The live view's work, without rclpy: graph messages → Foxglove WebSocket channels.

The live node (live_node.py) takes the graph's messages as the recorder does (raw CDR bytes,
on a thread of its own, see recorder.Recording) and hands them to a :class:`LiveSink`, which
has the BagWriter interface the recording thread writes to. The sink

* forwards every contract topic unchanged: the CDR bytes as received, on a channel with the
  topic's ROS 2 name, message encoding ``cdr`` and a ``ros2msg`` schema (the definition the
  recorder writes into bags), so Foxglove decodes and plots each field with no set-up, and a
  layout made for a bag works live and the other way round;
* thins the 1 kHz loop topics to the display rate (:class:`Decimator`: by sample stamp, so
  which samples are shown depends on the stamps only, never on timing);
* adds what Foxglove's 3D panel draws natively, in the SDK's own schemas: the hub frame as a
  ``foxglove.FrameTransform`` (world → hub, a rotation by ξ about z) from joint_states, and
  the link as a ``foxglove.SceneUpdate`` entity (the deflected centre line, the tip, the hub)
  from link_shape;
* stamps every message with its sample time (log time = header stamp) and tells clients the
  graph's time (the protocol's ``time`` message), so live and bag share one time base.
"""

from __future__ import annotations

import ipaddress
import math
import threading
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import foxglove
from foxglove.channels import FrameTransformChannel, SceneUpdateChannel
from foxglove.messages import (
    Color,
    CylinderPrimitive,
    FrameTransform,
    LinePrimitive,
    LinePrimitiveLineType,
    Point3,
    Pose,
    Quaternion,
    SceneEntity,
    SceneUpdate,
    SpherePrimitive,
    Timestamp,
    Vector3,
)

from flexlink_common.timebase import split_ns

from .live_params import DEFAULTS

WORLD_FRAME = "world"
HUB_FRAME = "hub"  # flexlink_common.topics.HUB_FRAME: the frame of link_shape's points
LIVE_PREFIX = "/flexlink/live"
HUB_TF_TOPIC = f"{LIVE_PREFIX}/hub_frame"
LINK_SCENE_TOPIC = f"{LIVE_PREFIX}/link"
LINK_ENTITY = "link"
SCHEMA_ENCODING = "ros2msg"
MESSAGE_ENCODING = "cdr"


# -- options --------------------------------------------------------------------------
def is_loopback(host: str) -> bool:
    """True for localhost and the loopback addresses (127.0.0.0/8, ::1)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


@dataclass(frozen=True)
class LiveOptions:
    """The live node's options, checked (a bad one raises ValueError naming it)."""

    host: str = DEFAULTS["host"]
    port: int = DEFAULTS["port"]
    display_rate: float = DEFAULTS["display_rate"]  # Hz for the loop topics; 0: all
    wait_for_client: bool = DEFAULTS["wait_for_client"]
    client_backlog: int = DEFAULTS["client_backlog"]
    allow_set_parameters: bool = DEFAULTS["allow_set_parameters"]

    def __post_init__(self) -> None:
        if not isinstance(self.host, str) or not self.host.strip():
            raise ValueError(f"host must be an address or host name, got {self.host!r}")
        if isinstance(self.port, bool) or not isinstance(self.port, int) or not (
                0 <= self.port <= 65535):
            raise ValueError(f"port must be an integer in [0, 65535] (0: any free port), got "
                             f"{self.port!r}")
        rate = self.display_rate
        if isinstance(rate, bool) or not isinstance(rate, (int, float)) or not (
                math.isfinite(rate) and rate >= 0):
            raise ValueError(f"display_rate must be a finite number of Hz >= 0 (0: full rate), "
                             f"got {rate!r}")
        if isinstance(self.client_backlog, bool) or not isinstance(self.client_backlog, int) \
                or self.client_backlog < 1:
            raise ValueError(f"client_backlog must be a positive integer, got "
                             f"{self.client_backlog!r}")
        for name in ("wait_for_client", "allow_set_parameters"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name} must be true or false, got {getattr(self, name)!r}")

    @property
    def display_period_ns(self) -> int:
        return 0 if self.display_rate == 0 else round(1e9 / self.display_rate)

    @property
    def loopback(self) -> bool:
        return is_loopback(self.host)


def address(host: str, port: int) -> str:
    """The ws:// address a client connects to."""
    h = f"[{host}]" if ":" in host else host
    return f"ws://{h}:{port}"


# -- display rate ---------------------------------------------------------------------
class Decimator:
    """At most one message per display period, chosen by stamp: a message is shown when its
    stamp reaches the next period boundary after the last one shown. A repeated or earlier
    stamp is not shown again; a stamp far behind the last one (a new run) starts over."""

    def __init__(self, period_ns: int) -> None:
        self.period_ns = int(period_ns)
        self.next_due: int | None = None

    def due(self, t_ns: int) -> bool:
        if self.period_ns <= 0:
            return True
        if self.next_due is not None and t_ns < self.next_due:
            if t_ns >= self.next_due - 2 * self.period_ns:
                return False
            # more than a period behind the last one shown: time went back, start over
        self.next_due = (t_ns // self.period_ns + 1) * self.period_ns
        return True

    def reset(self) -> None:
        self.next_due = None


# -- SDK messages ---------------------------------------------------------------------
def timestamp(t_ns: int) -> Timestamp:
    return Timestamp(*split_ns(int(t_ns)))


def hub_rotation(xi: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of the rotation by the hub angle ξ about z (REP-103: counter-clockwise
    seen from above, as the encoder counts)."""
    return 0.0, 0.0, math.sin(0.5 * xi), math.cos(0.5 * xi)


def hub_transform(t_ns: int, xi: float) -> FrameTransform:
    """The hub frame in the world frame at t_ns: the link's root turned by ξ."""
    x, y, z, w = hub_rotation(xi)
    return FrameTransform(timestamp=timestamp(t_ns), parent_frame_id=WORLD_FRAME,
                          child_frame_id=HUB_FRAME, translation=Vector3(x=0.0, y=0.0, z=0.0),
                          rotation=Quaternion(x=x, y=y, z=z, w=w))


_LINK_COLOR = Color(r=0.1, g=0.4, b=0.9, a=1.0)
_TIP_COLOR = Color(r=0.9, g=0.3, b=0.1, a=1.0)
_HUB_COLOR = Color(r=0.4, g=0.4, b=0.4, a=1.0)
_IDENTITY = Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)


def _pose(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> Pose:
    return Pose(position=Vector3(x=x, y=y, z=z), orientation=_IDENTITY)


def link_scene(t_ns: int, points: Sequence[tuple[float, float, float]],
               thickness: float = 0.005) -> SceneUpdate:
    """The deflected link as a scene entity in the hub frame: its centre line through the
    grid nodes (ν_i, c(ν_i), 0), a ball at the tip and the hub's cylinder."""
    pts = [Point3(x=float(x), y=float(y), z=float(z)) for x, y, z in points]
    spheres = []
    if points:
        tx, ty, tz = points[-1]
        spheres.append(SpherePrimitive(pose=_pose(tx, ty, tz),
                                       size=Vector3(x=0.02, y=0.02, z=0.02), color=_TIP_COLOR))
    entity = SceneEntity(
        timestamp=timestamp(t_ns), frame_id=HUB_FRAME, id=LINK_ENTITY, frame_locked=True,
        lines=[LinePrimitive(type=LinePrimitiveLineType.LineStrip, pose=_pose(),
                             thickness=thickness, scale_invariant=False, points=pts,
                             color=_LINK_COLOR)],
        spheres=spheres,
        cylinders=[CylinderPrimitive(pose=_pose(), size=Vector3(x=0.04, y=0.04, z=0.03),
                                     bottom_scale=1.0, top_scale=1.0, color=_HUB_COLOR)])
    return SceneUpdate(entities=[entity])


def ros_schema(type_name: str, definition: str) -> foxglove.Schema:
    """The ros2msg schema of a ROS 2 type, as MCAP bags and foxglove_bridge carry it."""
    return foxglove.Schema(name=type_name, encoding=SCHEMA_ENCODING,
                           data=definition.encode())


# -- the sink -------------------------------------------------------------------------
Decode = Callable[[str, bytes], Any]
"""(type name, CDR bytes) → the message object (rclpy.serialization in the node)."""


@dataclass
class _Forward:
    topic: str
    type_name: str
    channel: foxglove.Channel
    decimator: Decimator
    forwarded: int = 0
    taken: int = 0


class _Options:
    flush_period = 0.1  # s: how often the recording thread wakes when nothing arrives


class LiveSink:
    """The recording thread's writer (add_topic, write, tick, options) for a live view.

    ``advertise`` makes every channel up front, so a client sees the whole graph (and the
    derived 3D channels) as soon as it connects; ``add_topic`` then only finds the channel.
    ``joint_states`` and ``link_shape`` (topic names given) also feed the derived channels.
    """

    options = _Options()

    def __init__(self, context: foxglove.Context, period_ns: int, decode: Decode,
                 joint_states: str, link_shape: str,
                 on_time: Callable[[int], None] | None = None,
                 on_restart: Callable[[], None] | None = None) -> None:
        self.context = context
        self.period_ns = int(period_ns)
        self.decode = decode
        self.joint_states = joint_states
        self.link_shape = link_shape
        self.on_time = on_time
        self.on_restart = on_restart
        self._by_topic: dict[str, int] = {}
        self._forwards: list[_Forward] = []
        self.hub_tf = FrameTransformChannel(HUB_TF_TOPIC, context=context)
        self.scene = SceneUpdateChannel(LINK_SCENE_TOPIC, context=context)
        self.derived = {HUB_TF_TOPIC: 0, LINK_SCENE_TOPIC: 0}
        self.errors: dict[str, str] = {}
        self._last_js: int | None = None

    def advertise(self, topics: Iterable[tuple[str, str, str]],
                  period: Callable[[str], int] | None = None) -> None:
        """(name, type, definition) of every forwarded topic; ``period(name)`` its display
        period in ns (default: the sink's)."""
        for name, type_name, definition in topics:
            if name in self._by_topic:
                continue
            ch = foxglove.Channel(name, schema=ros_schema(type_name, definition),
                                  message_encoding=MESSAGE_ENCODING, context=self.context)
            p = self.period_ns if period is None else period(name)
            self._by_topic[name] = len(self._forwards)
            self._forwards.append(_Forward(name, type_name, ch, Decimator(p)))

    def channels(self) -> list[str]:
        return [f.topic for f in self._forwards] + list(self.derived)

    # -- BagWriter's interface (the recording thread) -----------------------------------
    def add_topic(self, name: str, type_name: str, offered_qos_profiles: Any = None,
                  type_hash: str = "", definition: str | None = None) -> int:
        if name not in self._by_topic:
            if definition is None:
                raise ValueError(f"{name}: not advertised and no definition given")
            self.advertise([(name, type_name, definition)])
        return self._by_topic[name]

    def write(self, channel_id: int, log_time: int, publish_time: int, data: bytes,
              sequence: int = 0) -> None:
        f = self._forwards[channel_id]
        f.taken += 1
        t = int(publish_time)
        if f.topic == self.joint_states:
            self._restart_if_time_went_back(t)
        if not f.decimator.due(t):
            return
        f.channel.log(bytes(data), log_time=t)
        f.forwarded += 1
        try:
            if f.topic == self.joint_states:
                self._hub(t, data)
            elif f.topic == self.link_shape:
                self._link(t, data)
        except Exception as e:  # a malformed message: shown raw, not drawn; said once
            if f.topic not in self.errors:
                self.errors[f.topic] = f"{type(e).__name__}: {e}"

    def tick(self) -> None:
        pass

    # -- derived channels ---------------------------------------------------------------
    def _hub(self, t: int, data: bytes) -> None:
        msg = self.decode("sensor_msgs/msg/JointState", data)
        xi = float(msg.position[0])
        if math.isfinite(xi):
            self.hub_tf.log(hub_transform(t, xi), log_time=t)
            self.derived[HUB_TF_TOPIC] += 1
        if self.on_time is not None:
            self.on_time(t)

    def _link(self, t: int, data: bytes) -> None:
        msg = self.decode("visualization_msgs/msg/Marker", data)
        pts = [(p.x, p.y, p.z) for p in msg.points]
        if all(math.isfinite(v) for p in pts for v in p):
            self.scene.log(link_scene(t, pts, float(msg.scale.x) or 0.005), log_time=t)
            self.derived[LINK_SCENE_TOPIC] += 1

    def _restart_if_time_went_back(self, t: int) -> None:
        last, self._last_js = self._last_js, t
        if last is None or t >= last - max(self.period_ns, 1_000_000_000):
            return
        for f in self._forwards:  # a new run (stamps from 0 again): start the view over
            f.decimator.reset()
        if self.on_restart is not None:
            self.on_restart()

    # -- state --------------------------------------------------------------------------
    def counts(self) -> dict[str, int]:
        """Messages sent to the clients, per channel."""
        out = {f.topic: f.forwarded for f in self._forwards}
        out.update(self.derived)
        return out

    def taken(self) -> dict[str, int]:
        return {f.topic: f.taken for f in self._forwards}


class SubscriptionGate:
    """Opens once a client is subscribed to every channel, or to some and then no new
    subscription came for ``settle`` s (a connecting app subscribes what its panels show,
    in one burst). The node holds joint_states back until then, so a lockstep plant, which
    waits for its subscribers, starts with the client watching."""

    def __init__(self, channels: int, settle: float = 1.0) -> None:
        self.channels = channels
        self.settle = settle
        self._subs: dict[int, set[int]] = {}
        self._last: float | None = None
        self._lock = threading.Lock()

    def subscribed(self, client: int, channel: int, now: float) -> None:
        with self._lock:
            self._subs.setdefault(client, set()).add(channel)
            self._last = now

    def unsubscribed(self, client: int, channel: int) -> None:
        with self._lock:
            self._subs.get(client, set()).discard(channel)

    def watched(self) -> bool:
        """Some client is subscribed to some channel."""
        with self._lock:
            return any(self._subs.values())

    def open(self, now: float) -> bool:
        with self._lock:
            if any(len(s) >= self.channels for s in self._subs.values()):
                return True
            return self._last is not None and any(self._subs.values()) and (
                now - self._last >= self.settle)
