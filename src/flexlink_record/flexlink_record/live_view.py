"""The Foxglove live view, hosted by a node: the server, its channels, the client gate, ξ_d.

:class:`LiveView` is what the live node (live_node.py) and the recorder (recorder_node.py,
``--live-port``) have in common. The host takes the messages (recorder.Recording) and
writes them to the view's sink: the live node writes to the sink alone, the recorder through
:class:`live.TeeWriter`, the bag first. A recorder hosting the view adds no subscriber to
the loop's topics: the view costs the loop what the recording already costs.

See live_node.py for what is served, the gate and the parameters.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

import foxglove
from foxglove import ParameterType as FoxgloveType
from foxglove.websocket import Capability, Parameter, StatusLevel
from rcl_interfaces.msg import Parameter as RosParameter
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.node import Node
from rclpy.serialization import deserialize_message

from flexlink_common import topics as T
from flexlink_common.node_main import ConfigError, steady_timer

from .live import LiveOptions, LiveSink, SubscriptionGate, TeeWriter, address
from .msg_types import message_class
from .recorder import Recording, presubscribe_topics
from .schema import full_type, message_definition

CONTROLLER = "/flexlink/controller"
XI_D = "xi_d"
FOXGLOVE_XI_D = f"{CONTROLLER}.{XI_D}"  # the parameter's name in Foxglove
MATCH_WAIT = 5.0  # s the gate waits for the other subscriptions to match their publishers
STOP_GRACE = 0.5  # s the server keeps sending after the host's last message


def _xi_d_parameter(value: float) -> Parameter:
    return Parameter(FOXGLOVE_XI_D, value=float(value), type=FoxgloveType.Float64)


def served_topics(namespace: str) -> dict[str, str]:
    """The graph's topics the view serves (the contract's), fully qualified → type."""
    return {name: full_type(t) for name, t in presubscribe_topics(namespace).items()
            if not name.startswith("/rosout") and name != "/parameter_events"}


class _Listener:
    """The server's callbacks (they run on the SDK's threads)."""

    def __init__(self, view: LiveView) -> None:
        self.view = view

    def on_subscribe(self, client: Any, channel: Any) -> None:
        self.view.gate.subscribed(client.id, channel.id, time.monotonic())

    def on_unsubscribe(self, client: Any, channel: Any) -> None:
        self.view.gate.unsubscribed(client.id, channel.id)

    def on_parameters_subscribe(self, param_names: list[str]) -> None:
        if FOXGLOVE_XI_D in param_names:
            self.view.xi_d_subscribed = True

    def on_parameters_unsubscribe(self, param_names: list[str]) -> None:
        if FOXGLOVE_XI_D in param_names:
            self.view.xi_d_subscribed = False

    def on_get_parameters(self, client: Any, param_names: list[str],
                          request_id: str | None = None) -> list[Parameter]:
        if param_names and FOXGLOVE_XI_D not in param_names:
            return []
        value = self.view.controller_parameter(XI_D)
        return [] if value is None else [_xi_d_parameter(value)]

    def on_set_parameters(self, client: Any, parameters: list[Parameter],
                          request_id: str | None = None) -> list[Parameter]:
        for prm in parameters:
            if prm.name != FOXGLOVE_XI_D:
                self.view.status(f"{prm.name} cannot be set from Foxglove (only "
                                 f"{FOXGLOVE_XI_D})", StatusLevel.Warning)
            elif not self.view.opts.allow_set_parameters:
                self.view.status(f"{FOXGLOVE_XI_D} is read-only here: start the live node "
                                 "with --allow-set-parameters to set it", StatusLevel.Warning)
            else:
                self.view.set_controller_parameter(XI_D, prm.get_value())
        value = self.view.controller_parameter(XI_D)
        return [] if value is None else [_xi_d_parameter(value)]


class LiveView:
    """The server and its channels on ``node``; ``recording`` gives the host's Recording
    (the gate subscribes joint_states through it)."""

    def __init__(self, node: Node, opts: LiveOptions, recording: Callable[[], Recording],
                 may_take: Callable[[str], bool] = lambda topic: True) -> None:
        self.node = node
        self.opts = opts
        self._recording = recording
        self._may_take = may_take  # the host's topic filter (a recorder's selection)
        ns = node.get_namespace()
        self.topics = served_topics(ns)
        self.js_topic = f"{ns.rstrip('/')}/{T.JOINT_STATES}"
        shape = f"{ns.rstrip('/')}/{T.LINK_SHAPE}"
        self.fox_context = foxglove.Context()
        self.sink = LiveSink(self.fox_context, opts.display_period_ns, self._decode,
                             self.js_topic, shape, on_time=self._time,
                             on_restart=self._restart)
        self.sink.advertise((name, t, message_definition(t)) for name, t in self.topics.items())
        self.gate = SubscriptionGate(len(self.sink.channels()))
        self._classes = {t: message_class(t) for t in set(self.topics.values())}
        self._param_lock = threading.Lock()
        self._xi_d: float | None = None
        self.xi_d_subscribed = False
        self._get = node.create_client(GetParameters, f"{CONTROLLER}/get_parameters")
        self._set = node.create_client(SetParameters, f"{CONTROLLER}/set_parameters")
        caps = [Capability.Time, Capability.Parameters]
        try:
            self.server = foxglove.start_server(
                name="flexlink", host=opts.host, port=opts.port,
                capabilities=caps, server_listener=_Listener(self), context=self.fox_context,
                message_backlog_size=opts.client_backlog)
        except Exception as e:  # the port is taken, the address is not ours
            raise ConfigError(f"cannot serve on {address(opts.host, opts.port)}: "
                              f"{e}") from e
        self._gate_timer = None
        self._client_at: float | None = None
        self._holding = opts.wait_for_client and may_take(self.js_topic)
        if self._holding:
            self._gate_timer = steady_timer(node, 0.02, self._open_gate)
        self._param_timer = steady_timer(node, 0.5, self._poll_xi_d)
        self.url = address(opts.host, self.server.port)

    def announce(self, how: str) -> None:
        """Say where to connect (the log and one plain line on stdout)."""
        where = "loopback only" if self.opts.loopback else (
            f"NOT loopback: any machine that reaches {self.opts.host} can connect")
        self.node.get_logger().info(
            f"live view ({how}): serving {len(self.sink.channels())} channels on {self.url} "
            f"({where}); loop topics at {self.opts.display_rate or 'full'} Hz; xi_d "
            f"{'settable' if self.opts.allow_set_parameters else 'read-only'}"
            + ("; waiting for a client before taking joint_states"
               if self.opts.wait_for_client else ""))
        print(f"Foxglove: open connection → Foxglove WebSocket → {self.url}", flush=True)

    def held(self) -> set[str]:
        """Topics the host must not subscribe yet (joint_states until a client watches)."""
        return {self.js_topic} if self._holding else set()

    def tee(self, writer: Any) -> TeeWriter:
        """The host's bag writer, also feeding the view."""
        self._tee = TeeWriter(writer, self.sink)
        return self._tee

    @property
    def recording(self) -> Recording:
        return self._recording()

    # -- the taking thread's helpers ------------------------------------------------------
    def _decode(self, type_name: str, data: bytes) -> Any:
        cls = self._classes.get(type_name) or message_class(type_name)
        return deserialize_message(data, cls)

    def _time(self, t_ns: int) -> None:
        self.server.broadcast_time(t_ns)

    def _restart(self) -> None:
        self.node.get_logger().info("sample time went back: a new run; clients start over")
        self.server.clear_session()

    def _open_gate(self) -> None:
        if self._gate_timer is None or not self.gate.open(time.monotonic()):
            return
        if not self._others_matched():
            return
        self._gate_timer.cancel()
        self._gate_timer = None
        self._holding = False
        with self.recording.graph_lock:
            self.recording.subscribe(self.js_topic, self.topics[self.js_topic], [])
        self.node.get_logger().info("a client is watching: taking joint_states")

    def _others_matched(self) -> bool:
        """Every subscription matched with every publisher the graph shows for its topic
        (at most MATCH_WAIT s after the client came): joint_states, taken last, is what a
        plant waits for, so the others do not miss its first messages."""
        if self._client_at is None:
            self._client_at = time.monotonic()
        if time.monotonic() - self._client_at > MATCH_WAIT:
            return True
        with self.recording.graph_lock:
            return all(n >= self.node.count_publishers(topic)
                       for topic, n in self.recording.matched().items())

    def status(self, text: str, level: Any) -> None:
        self.node.get_logger().warning(text)
        self.server.publish_status(text, level)

    # -- xi_d -----------------------------------------------------------------------------
    def controller_parameter(self, name: str) -> float | None:
        with self._param_lock:
            return self._xi_d

    def _poll_xi_d(self) -> None:
        """Keep the controller's xi_d (read every 0.5 s while a client is connected;
        clients subscribed to it get its changes)."""
        if not (self.xi_d_subscribed or self.gate.watched()) or not \
                self._get.service_is_ready():
            return
        fut = self._get.call_async(GetParameters.Request(names=[XI_D]))
        fut.add_done_callback(self._got_xi_d)

    def _got_xi_d(self, fut: Any) -> None:
        try:
            values = fut.result().values
        except Exception:
            return
        if not values or values[0].type != ParameterType.PARAMETER_DOUBLE:
            return
        value = float(values[0].double_value)
        with self._param_lock:
            changed, self._xi_d = value != self._xi_d, value
        if changed:
            self.server.publish_parameter_values([_xi_d_parameter(value)])

    def set_controller_parameter(self, name: str, value: Any) -> None:
        """Forward a set to the controller's set_parameters (it validates; the answer is
        told to the clients as a status, the new value as a parameter update)."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.status(f"{FOXGLOVE_XI_D} must be a number, got {value!r}", StatusLevel.Error)
            return
        if not self._set.service_is_ready():
            self.status(f"{CONTROLLER} is not there: {FOXGLOVE_XI_D} not set",
                        StatusLevel.Error)
            return
        prm = RosParameter(name=name, value=ParameterValue(
            type=ParameterType.PARAMETER_DOUBLE, double_value=float(value)))
        fut = self._set.call_async(SetParameters.Request(parameters=[prm]))

        def done(f: Any) -> None:
            try:
                result = f.result().results[0]
            except Exception as e:
                self.status(f"{FOXGLOVE_XI_D}: no answer from {CONTROLLER}: {e}",
                            StatusLevel.Error)
                return
            if result.successful:
                self.node.get_logger().info(f"{FOXGLOVE_XI_D} set to {float(value)} by a client")
                self._poll_xi_d()
            else:
                self.status(f"{CONTROLLER} refused {name} = {value!r}: {result.reason}",
                            StatusLevel.Error)

        fut.add_done_callback(done)

    # -- end ------------------------------------------------------------------------------
    def stop(self) -> None:
        """Stop serving (after the host has taken its last messages) and say what was sent.
        The last messages (a recording thread writes what waited for its topic's QoS at its
        stop) get STOP_GRACE s to reach the clients first."""
        time.sleep(STOP_GRACE)
        self.server.stop()
        errors = f"; not drawn: {self.sink.errors}" if self.sink.errors else ""
        tee = getattr(self, "_tee", None)
        if tee is not None and tee.view_failures:
            errors += (f"; {tee.view_failures} messages the view could not take (the bag has "
                       f"them), the first: {tee.first_view_failure}")
        self.node.get_logger().info(f"live done: taken {self.sink.taken()}, sent "
                                    f"{self.sink.counts()}{errors}")
