"""The fault-injector node: torque_command u → dead-zone → fault schedule → torque_applied ϖ.

    injector --ros-args --params-file share/flexlink_faults/config/injector_node.yaml \
        [-p faults.kind:=random] [-p deadzone.enabled:=false]

The actuator is flexlink_faults.injector's (make_injector); its parameters are the library's
one schema (flexlink_faults.injector's docstring), each part switchable:
``deadzone.{enabled, d_r, d_l, rho_r, rho_l}`` (5), ``faults.enabled``, ``faults.kind``
(none | paper40 | intervals | random | stuck) and that kind's section, e.g.
``faults.paper40.{phi, amplitude, rate, horizon}`` (40). ``sample_period`` is the hold
interval of each command: the fault law is applied to the whole of [t_k, t_k + period).

Every command gets one torque_applied and one fault_state (when anything subscribes to it)
with the command's stamp.
A non-finite command is never passed on: it is replaced by zero (counted, logged). A
repeated stamp is answered again without stepping the schedule; a stamp that goes back
(the plant restarted) resets it. Silence on torque_command is said once, and its end.
"""

from __future__ import annotations

import math
import sys
from typing import Any

from rclpy.node import Node
from sensor_msgs.msg import JointState

from flexlink_common import topics as tp
from flexlink_common.counted_log import CountedLog
from flexlink_common.node_main import ConfigError, run, steady_timer, when_ready
from flexlink_common.params import read_parameters
from flexlink_common.qos import CONTROL_QOS, LOOP_INPUT_QOS
from flexlink_common.relay import RelayInput
from flexlink_common.timebase import period_to_ns
from flexlink_common.validation import positive
from flexlink_faults.injector import DEFAULTS as INJECTOR_DEFAULTS
from flexlink_faults.injector import make_injector
from flexlink_faults.injector_params import DEFAULTS, DESCRIPTIONS


class InjectorNode(Node):
    def __init__(self, **node_options: Any) -> None:
        """node_options go to rclpy's Node (e.g. parameter_overrides, when composed)."""
        super().__init__("injector", namespace=tp.NAMESPACE,
                         automatically_declare_parameters_from_overrides=True, **node_options)
        p = read_parameters(self, DEFAULTS, DESCRIPTIONS)
        self.executor_kind = p["executor"]
        try:
            self.injector = make_injector({k: p[k] for k in INJECTOR_DEFAULTS},
                                          positive("parameter", "sample_period",
                                                   p["sample_period"]),
                                          positive("parameter", "torque_limit",
                                                   p["torque_limit"]))
            timeout_ns = period_to_ns(positive("parameter", "command_timeout",
                                               p["command_timeout"]), "command_timeout")
        except (TypeError, ValueError) as e:
            raise ConfigError(str(e)) from None
        self.counts = {"nonfinite": 0, "layout": 0, "repeat": 0, "restart": 0}
        self.said = CountedLog(self.get_logger(), self.counts)
        self.input: RelayInput[tuple[JointState, JointState | None]] = RelayInput(
            self, tp.TORQUE_COMMAND, timeout_ns, self.counts, self.injector.reset,
            "the schedule starts again", lambda answer: self._publish(*answer))

        self.pub_applied = self.create_publisher(JointState, tp.TORQUE_APPLIED, CONTROL_QOS)
        self.pub_fault = self.create_publisher(JointState, tp.FAULT_STATE, CONTROL_QOS)
        self.sub: Any = None
        steady_timer(self, min(0.1, timeout_ns / 2e9), self.input.check_silence)
        self.get_logger().info(f"injector {self.injector!r}; waiting for a "
                               "torque_applied subscriber")
        when_ready(self, lambda: self.pub_applied.get_subscription_count() >= 1,
                   self._subscribe)

    def _subscribe(self) -> None:
        self.sub = self.create_subscription(JointState, tp.TORQUE_COMMAND, self._on_command,
                                            LOOP_INPUT_QOS)
        self.get_logger().info("torque_applied matched: taking torque_command")

    def _on_command(self, msg: JointState) -> None:
        t_ns = tp.ns_from_stamp(msg.header.stamp)
        if not self.input.admit(t_ns):
            return
        try:
            _, u = tp.torque_value(msg)
        except tp.MessageLayoutError as e:
            self._count("layout", f"torque_command refused ({e}): zero command instead")
            u = 0.0
        if not math.isfinite(u):
            self._count("nonfinite", f"non-finite torque_command {u!r} at t={t_ns} ns: "
                        "zero command instead")
            u = 0.0
        a = self.injector.apply(t_ns, u)
        fault = None  # fault_state, if anyone reads it
        if self.pub_fault.get_subscription_count() > 0:
            fault = tp.named_values_msg(
                t_ns, tp.fault_state_values(a.fault.fraction, a.fault.phi, a.fault.U_f, a.U))
        answer = (tp.torque_msg(t_ns, a.varpi), fault)
        self.input.answered(t_ns, answer)
        self._publish(*answer)

    def _publish(self, applied: JointState, fault: JointState | None) -> None:
        self.pub_applied.publish(applied)
        if fault is not None:
            self.pub_fault.publish(fault)

    def _count(self, what: str, text: str) -> None:
        self.said.warn(what, text)

    def finish_run(self) -> None:
        """At the end of the process, before the node is destroyed."""
        self.get_logger().info(f"injector done: {self.input.new_count} commands, "
                               f"{self.counts}")


def main(args: list[str] | None = None) -> int:
    return run(InjectorNode, args, on_shutdown=lambda n: n.finish_run())


if __name__ == "__main__":
    sys.exit(main())
