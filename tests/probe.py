"""A node in an rclpy context of its own, spun in a background thread: a probe on the graph.

Tests and benchmarks use it to watch topics and to stand in for a node (e.g. publish
torque_applied as an injector would) without touching the process's default context::

    with Probe(domain_id) as probe:
        seen = probe.record(JOINT_STATES)
        probe.wait_until(lambda: len(seen) > 10, timeout=10)
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from flexlink_common.qos import CONTROL_QOS
from flexlink_common.topics import NAMESPACE

# a watcher in Python may fall behind a 1 kHz loop for a while: a deep reader history
PROBE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100_000,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)


class Probe:
    def __init__(self, domain_id: int, name: str = "probe", namespace: str = NAMESPACE) -> None:
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = Node(name, namespace=namespace, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._clients: dict[str, Any] = {}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, name=f"{name}-spin", daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        while not self._stop.is_set() and self.context.ok():
            try:
                self.executor.spin_once(timeout_sec=0.05)
            except Exception:  # the context went down under us at close()
                if self._stop.is_set():
                    return
                raise

    def on(self, topic: str, callback: Callable[[Any], None], msg_type: type = JointState,
           qos: QoSProfile = PROBE_QOS) -> Any:
        """Call ``callback(msg)`` (from the probe's thread) for every message on topic."""
        return self.node.create_subscription(msg_type, topic, callback, qos)

    def record(self, topic: str, msg_type: type = JointState,
               qos: QoSProfile = PROBE_QOS) -> list[tuple[int, Any]]:
        """A list that fills with (monotonic receipt ns, message) for every message."""
        seen: list[tuple[int, Any]] = []
        self.on(topic, lambda m: seen.append((time.monotonic_ns(), m)), msg_type, qos)
        return seen

    def publisher(self, topic: str, msg_type: type = JointState,
                  qos: QoSProfile = CONTROL_QOS) -> Any:
        return self.node.create_publisher(msg_type, topic, qos)

    def set_parameter(self, node: str, name: str, value: Any, timeout: float = 20.0) -> Any:
        """Set one parameter of /flexlink/<node> through its set_parameters service (the
        client made once per node); the SetParametersResult."""
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter

        cli = self._clients.get(node)
        if cli is None:
            cli = self._clients[node] = self.node.create_client(
                SetParameters, f"{NAMESPACE}/{node}/set_parameters")
        assert cli.wait_for_service(timeout_sec=timeout), f"no {node}/set_parameters"
        req = SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
        fut = cli.call_async(req)
        assert self.wait_until(fut.done, timeout), f"{node}/set_parameters did not answer"
        return fut.result().results[0]

    @staticmethod
    def wait_until(predicate: Callable[[], bool], timeout: float, poll: float = 0.02) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate():
                return True
            time.sleep(poll)
        return predicate()

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)

    def __enter__(self) -> Probe:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
