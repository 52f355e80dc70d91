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
from collections.abc import Sequence

from rclpy.node import Node
from rclpy.utilities import remove_ros_args

from flexlink_common.node_main import ConfigError, run
from flexlink_common.params import read_parameters

from .live import LiveOptions
from .live_params import DEFAULTS, DESCRIPTIONS
from .live_view import LiveView
from .recorder import Recording


def parse_cli(argv: Sequence[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="live", description=__doc__.split("\n\n")[0])
    p.add_argument("--host", help="address to listen on (default 127.0.0.1, loopback)")
    p.add_argument("--port", type=int, help="port (default 8765; 0: any free port)")
    p.add_argument("--display-rate", type=float, help="Hz of the loop topics (0: all)")
    p.add_argument("--wait-for-client", action="store_true", default=None)
    p.add_argument("--allow-set-parameters", action="store_true", default=None)
    return p.parse_args(list(argv))


class LiveNode(Node):
    """Subscriptions → LiveSink → the Foxglove WebSocket server (live_view.LiveView)."""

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

        self.view = LiveView(self, self.opts, lambda: self.recording)
        self.recording = Recording(self, self.view.sink, p["queue_depth"], self._warn,
                                   float(p["batch_period"]), p["nice"])
        for name, t in self.view.topics.items():
            if name not in self.view.held():
                self.recording.subscribe(name, t, [])
        self.recording.start()
        self.view.announce("its own subscriptions")

    def _warn(self, text: str) -> None:
        self.get_logger().warning(text)

    def finish(self) -> None:
        self.recording.stop()  # as the recorder: what is in flight arrives too
        self.view.stop()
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
