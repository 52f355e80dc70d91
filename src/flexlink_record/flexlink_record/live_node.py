"""The live node: the running graph in Foxglove, over the Foxglove WebSocket protocol.

    live [--host 127.0.0.1] [--port 8765] [--display-rate 100] [--wait-for-client]
         [--allow-set-parameters] [--ros-args -p port:=8765 ...]

It serves the graph's topics (flexlink_common.topics) with their ROS 2 schemas, plus the
hub frame (foxglove.FrameTransform) and the link (foxglove.SceneUpdate) for the 3D panel,
on ws://HOST:PORT (the address is printed at start; port 0 picks a free one). It listens on
loopback only unless --host names another interface. The loop topics are thinned to
--display-rate (by sample stamp; 0: every message); the bag keeps the full rate.

It takes the messages as the recorder does (raw CDR on a thread of its own at nice 10,
never in the executor), so the control loop pays one more subscriber and nothing else.
With --wait-for-client it subscribes joint_states only once a client has subscribed
(see live.SubscriptionGate) and its other subscriptions have matched the publishers the
graph shows: a lockstep plant that counts it among its subscribers (run_graph --live) then
starts with the client watching, and its first messages on every topic reach the client.

Parameters: with --allow-set-parameters a client may read and set the controller's xi_d
(the reference hub angle) through the protocol's parameters; the bridge forwards the set to
the controller's own set_parameters service, which validates it (a refused value stays
refused and the client is told). Without it, xi_d is read-only. Nothing else is settable:
the fault injector's schedule and dead-zone are fixed at its start.

SIGINT/SIGTERM: the server is stopped and the node says what it forwarded; exit 0. A bad
option stops it at start with exit 2 and a message naming it.
"""

from __future__ import annotations

import argparse
import sys
import threading
import time
from collections.abc import Sequence
from typing import Any

import foxglove
from foxglove import ParameterType as FoxgloveType
from foxglove.websocket import Capability, Parameter, StatusLevel
from rcl_interfaces.msg import Parameter as RosParameter
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from rclpy.utilities import remove_ros_args

from flexlink_common import topics as T
from flexlink_common.node_main import ConfigError, run, steady_timer
from flexlink_common.params import read_parameters

from .live import (
    LiveOptions,
    LiveSink,
    SubscriptionGate,
    address,
)
from .live_params import DEFAULTS, DESCRIPTIONS
from .msg_types import message_class
from .recorder import Recording, presubscribe_topics
from .schema import full_type, message_definition

CONTROLLER = "/flexlink/controller"
XI_D = "xi_d"
FOXGLOVE_XI_D = f"{CONTROLLER}.{XI_D}"  # the parameter's name in Foxglove
MATCH_WAIT = 5.0  # s the gate waits for the other subscriptions to match their publishers


def _xi_d_parameter(value: float) -> Parameter:
    return Parameter(FOXGLOVE_XI_D, value=float(value), type=FoxgloveType.Float64)


def parse_cli(argv: Sequence[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="live", description=__doc__.split("\n\n")[0])
    p.add_argument("--host", help="address to listen on (default 127.0.0.1, loopback)")
    p.add_argument("--port", type=int, help="port (default 8765; 0: any free port)")
    p.add_argument("--display-rate", type=float, help="Hz of the loop topics (0: all)")
    p.add_argument("--wait-for-client", action="store_true", default=None)
    p.add_argument("--allow-set-parameters", action="store_true", default=None)
    return p.parse_args(list(argv))


class _Listener:
    """The server's callbacks (they run on the SDK's threads)."""

    def __init__(self, node: LiveNode) -> None:
        self.node = node

    def on_subscribe(self, client: Any, channel: Any) -> None:
        self.node.gate.subscribed(client.id, channel.id, time.monotonic())

    def on_unsubscribe(self, client: Any, channel: Any) -> None:
        self.node.gate.unsubscribed(client.id, channel.id)

    def on_parameters_subscribe(self, param_names: list[str]) -> None:
        if FOXGLOVE_XI_D in param_names:
            self.node.xi_d_subscribed = True

    def on_parameters_unsubscribe(self, param_names: list[str]) -> None:
        if FOXGLOVE_XI_D in param_names:
            self.node.xi_d_subscribed = False

    def on_get_parameters(self, client: Any, param_names: list[str],
                          request_id: str | None = None) -> list[Parameter]:
        if param_names and FOXGLOVE_XI_D not in param_names:
            return []
        value = self.node.controller_parameter(XI_D)
        return [] if value is None else [_xi_d_parameter(value)]

    def on_set_parameters(self, client: Any, parameters: list[Parameter],
                          request_id: str | None = None) -> list[Parameter]:
        for prm in parameters:
            if prm.name != FOXGLOVE_XI_D:
                self.node.status(f"{prm.name} cannot be set from Foxglove (only "
                                 f"{FOXGLOVE_XI_D})", StatusLevel.Warning)
            elif not self.node.opts.allow_set_parameters:
                self.node.status(f"{FOXGLOVE_XI_D} is read-only here: start the live node "
                                 "with --allow-set-parameters to set it", StatusLevel.Warning)
            else:
                self.node.set_controller_parameter(XI_D, prm.get_value())
        value = self.node.controller_parameter(XI_D)
        return [] if value is None else [_xi_d_parameter(value)]


class LiveNode(Node):
    """Subscriptions → LiveSink → the Foxglove WebSocket server."""

    executor_kind = "single"  # the taking thread's callback group needs rclpy's executor

    def __init__(self, cli: argparse.Namespace) -> None:
        super().__init__("live", namespace="/flexlink",
                         automatically_declare_parameters_from_overrides=True)
        p = read_parameters(self, DEFAULTS, DESCRIPTIONS)
        for key, value in (("host", cli.host), ("port", cli.port),
                           ("display_rate", cli.display_rate),
                           ("wait_for_client", cli.wait_for_client),
                           ("allow_set_parameters", cli.allow_set_parameters)):
            if value is not None:
                p[key] = value
        try:
            self.opts = LiveOptions(str(p["host"]), p["port"], p["display_rate"],
                                    p["wait_for_client"], p["client_backlog"],
                                    p["allow_set_parameters"])
        except ValueError as e:
            raise ConfigError(str(e)) from e
        for key in ("queue_depth",):
            if isinstance(p[key], bool) or not isinstance(p[key], int) or p[key] < 1:
                raise ConfigError(f"{key} must be a positive integer, got {p[key]!r}")
        if isinstance(p["nice"], bool) or not isinstance(p["nice"], int) or not (
                0 <= p["nice"] <= 19):
            raise ConfigError(f"nice must be an integer in [0, 19], got {p['nice']!r}")
        if not 0 <= float(p["batch_period"]) <= 0.1:
            raise ConfigError(f"batch_period must be in [0, 0.1] s, got {p['batch_period']!r}")

        ns = self.get_namespace()
        self.topics = {name: full_type(t) for name, t in presubscribe_topics(ns).items()
                       if not name.startswith("/rosout") and name != "/parameter_events"}
        self.js_topic = f"{ns.rstrip('/')}/{T.JOINT_STATES}"
        shape = f"{ns.rstrip('/')}/{T.LINK_SHAPE}"
        self.fox_context = foxglove.Context()
        self.sink = LiveSink(self.fox_context, self.opts.display_period_ns, self._decode,
                             self.js_topic, shape, on_time=self._time,
                             on_restart=self._restart)
        self.sink.advertise((name, t, message_definition(t)) for name, t in self.topics.items())
        self.gate = SubscriptionGate(len(self.sink.channels()))
        self._classes = {t: message_class(t) for t in set(self.topics.values())}
        self._param_lock = threading.Lock()
        self._xi_d: float | None = None
        self.xi_d_subscribed = False
        self._get = self.create_client(GetParameters, f"{CONTROLLER}/get_parameters")
        self._set = self.create_client(SetParameters, f"{CONTROLLER}/set_parameters")
        caps = [Capability.Time, Capability.Parameters]
        try:
            self.server = foxglove.start_server(
                name="flexlink", host=self.opts.host, port=self.opts.port,
                capabilities=caps, server_listener=_Listener(self), context=self.fox_context,
                message_backlog_size=self.opts.client_backlog)
        except Exception as e:  # the port is taken, the address is not ours
            raise ConfigError(f"cannot serve on {address(self.opts.host, self.opts.port)}: "
                              f"{e}") from e
        self.recording = Recording(self, self.sink, p["queue_depth"], self._warn,
                                   float(p["batch_period"]), p["nice"])
        for name, t in self.topics.items():
            if name != self.js_topic or not self.opts.wait_for_client:
                self.recording.subscribe(name, t, [])
        self.recording.start()
        self._gate_timer = None
        self._client_at: float | None = None
        if self.opts.wait_for_client:
            self._gate_timer = steady_timer(self, 0.02, self._open_gate)
        self._param_timer = steady_timer(self, 0.5, self._poll_xi_d)
        url = address(self.opts.host, self.server.port)
        where = "loopback only" if self.opts.loopback else (
            f"NOT loopback: any machine that reaches {self.opts.host} can connect")
        self.get_logger().info(
            f"serving {len(self.sink.channels())} channels on {url} ({where}); "
            f"loop topics at {self.opts.display_rate or 'full'} Hz; xi_d "
            f"{'settable' if self.opts.allow_set_parameters else 'read-only'}"
            + ("; waiting for a client before taking joint_states"
               if self.opts.wait_for_client else ""))
        print(f"Foxglove: open connection → Foxglove WebSocket → {url}", flush=True)

    # -- the taking thread's helpers ------------------------------------------------------
    def _decode(self, type_name: str, data: bytes) -> Any:
        cls = self._classes.get(type_name) or message_class(type_name)
        return deserialize_message(data, cls)

    def _time(self, t_ns: int) -> None:
        self.server.broadcast_time(t_ns)

    def _restart(self) -> None:
        self.get_logger().info("sample time went back: a new run; clients start over")
        self.server.clear_session()

    def _warn(self, text: str) -> None:
        self.get_logger().warning(text)

    def _open_gate(self) -> None:
        if self._gate_timer is None or not self.gate.open(time.monotonic()):
            return
        if not self._others_matched():
            return
        self._gate_timer.cancel()
        self._gate_timer = None
        with self.recording.graph_lock:
            self.recording.subscribe(self.js_topic, self.topics[self.js_topic], [])
        self.get_logger().info("a client is watching: taking joint_states")

    def _others_matched(self) -> bool:
        """Every subscription matched with every publisher the graph shows for its topic
        (at most MATCH_WAIT s after the client came): joint_states, taken last, is what a
        plant waits for, so the others do not miss its first messages."""
        if self._client_at is None:
            self._client_at = time.monotonic()
        if time.monotonic() - self._client_at > MATCH_WAIT:
            return True
        with self.recording.graph_lock:
            return all(n >= self.count_publishers(topic)
                       for topic, n in self.recording.matched().items())

    def status(self, text: str, level: Any) -> None:
        self.get_logger().warning(text)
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
                self.get_logger().info(f"{FOXGLOVE_XI_D} set to {float(value)} by a client")
                self._poll_xi_d()
            else:
                self.status(f"{CONTROLLER} refused {name} = {value!r}: {result.reason}",
                            StatusLevel.Error)

        fut.add_done_callback(done)

    # -- end ------------------------------------------------------------------------------
    def finish(self) -> None:
        self.recording.stop(grace=0.1, limit=1.0)
        self.server.stop()
        errors = f"; not drawn: {self.sink.errors}" if self.sink.errors else ""
        self.get_logger().info(f"live done: taken {self.sink.taken()}, sent "
                               f"{self.sink.counts()}{errors}")
        if self.recording.error is not None:
            self.get_logger().error(f"taking thread failed: {self.recording.error!r}")


def main(args: Sequence[str] | None = None) -> int:
    argv = list(sys.argv if args is None else args)
    try:
        cli = parse_cli(remove_ros_args(argv)[1:])
    except SystemExit as e:
        return int(e.code) if isinstance(e.code, int) else 2
    return run(lambda: LiveNode(cli), argv, on_shutdown=lambda n: n.finish())


if __name__ == "__main__":
    sys.exit(main())
