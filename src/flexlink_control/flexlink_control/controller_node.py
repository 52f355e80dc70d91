"""The controller node: one command per joint_states sample, from the library's control law.

    controller --ros-args --params-file share/flexlink_control/config/controller.yaml \
        [-p controller:=pdc] [-p pdc.k_p:=10.0]

Parameters (controller_params): ``controller`` (diftc | pdc | bc | ftc), ``xi_d`` (rad; may
be changed while running, e.g. ``ros2 param set /flexlink/controller xi_d 0.5``),
``sample_period`` (s, the plant's) and one section of gains per controller,
``diftc.<key>``, ``pdc.<key>``, ``bc.<key>``, ``ftc.<key>`` (the paper's values); the chosen
controller's section is used. Every value goes through flexlink_control.gains.validate_gains;
a bad one stops the node at start (exit 2) with a message naming it.

Event driven (no timer of its own): each sample gets exactly one torque_command and one
controller_state (when anything subscribes to it) with the sample's stamp. A sample it
cannot use (malformed, or a non-finite value, which the law refuses before touching its
adaptive states) is counted and logged and answered with a zero command and no
controller_state. A repeated stamp
(the lockstep plant re-sent a sample) gets the same answer again without a second update;
a stamp that goes back (the plant restarted) resets the law. When samples stop arriving
for ``sample_timeout`` s it says so once, and again once when they resume.
"""

from __future__ import annotations

import math
import sys
from typing import Any

from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from flexlink_common import topics as tp
from flexlink_common.counted_log import CountedLog
from flexlink_common.node_main import ConfigError, run, steady_timer, when_ready
from flexlink_common.params import read_parameters
from flexlink_common.qos import CONTROL_QOS, LOOP_INPUT_QOS
from flexlink_common.relay import RelayInput
from flexlink_common.timebase import period_to_ns, seconds
from flexlink_control.base import Sample
from flexlink_control.controller_params import DEFAULTS, DESCRIPTIONS, RUNTIME
from flexlink_control.factory import make_controller
from flexlink_control.gains import GAINS, validate_gains


class ControllerNode(Node):
    def __init__(self, **node_options: Any) -> None:
        """node_options go to rclpy's Node (e.g. parameter_overrides, when composed)."""
        super().__init__("controller", namespace=tp.NAMESPACE,
                         automatically_declare_parameters_from_overrides=True, **node_options)
        p = read_parameters(self, DEFAULTS, DESCRIPTIONS)
        self.executor_kind = p["executor"]
        name = p["controller"]
        try:
            gains = validate_gains(name, p[name] if name in GAINS else {})
            period = float(p["sample_period"])
            self.period_ns = period_to_ns(period, "sample_period")
            self.law = make_controller(name, gains, sample_period=period, xi_d=p["xi_d"])
            timeout_ns = period_to_ns(float(p["sample_timeout"]), "sample_timeout")
        except (TypeError, ValueError) as e:
            raise ConfigError(str(e)) from None
        self.counts = {"unusable": 0, "law_fault": 0, "repeat": 0, "restart": 0}
        self.said = CountedLog(self.get_logger(), self.counts)
        self.input: RelayInput[tuple[JointState, JointState | None]] = RelayInput(
            self, tp.JOINT_STATES, timeout_ns, self.counts, self.law.reset,
            "the controller starts again from its initial state",
            lambda answer: self._publish(*answer))
        self._said_period = False

        self.pub_cmd = self.create_publisher(JointState, tp.TORQUE_COMMAND, CONTROL_QOS)
        self.pub_state = self.create_publisher(JointState, tp.CONTROLLER_STATE, CONTROL_QOS)
        self.sub: Any = None
        steady_timer(self, min(0.1, timeout_ns / 2e9), self.input.check_silence)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.get_logger().info(
            f"{name} controller, xi_d = {self.law.xi_d} rad, sample period {period} s; "
            "waiting for a torque_command subscriber")
        when_ready(self, lambda: self.pub_cmd.get_subscription_count() >= 1, self._subscribe)

    def _subscribe(self) -> None:
        self.sub = self.create_subscription(JointState, tp.JOINT_STATES, self._on_sample,
                                            LOOP_INPUT_QOS)
        self.get_logger().info("torque_command matched: taking joint_states")

    # -- one sample --------------------------------------------------------------------
    def _on_sample(self, msg: JointState) -> None:
        t_ns = tp.ns_from_stamp(msg.header.stamp)
        last_ns = self.input.last_ns
        if not self.input.admit(t_ns):
            return
        if last_ns is not None and t_ns > last_ns and not self._said_period \
                and t_ns - last_ns != self.period_ns:
            self._said_period = True
            self.get_logger().warning(
                f"samples {t_ns - last_ns} ns apart, sample_period is "
                f"{self.period_ns} ns: the adaptive laws integrate over the real gap, and hold "
                f"across gaps over {self.law.max_gap} s (said once)")
        answer = self._answer(t_ns, msg)
        self.input.answered(t_ns, answer)
        self._publish(*answer)

    def _answer(self, t_ns: int, msg: JointState) -> tuple[JointState, JointState | None]:
        try:
            s = tp.sensor_sample(msg)
            out = self.law.update(Sample(seconds(t_ns), s.xi, s.xi_dot, s.c_l, t_ns))
        except ValueError as e:  # MessageLayoutError, or the law refusing a non-finite value
            self.said.warn("unusable",
                           f"unusable sample at t={t_ns} ns answered with zero torque: {e}")
            return tp.torque_msg(t_ns, 0.0), None
        if out.fault:
            self.said.warn("law_fault", f"arithmetic fault in the law at t={t_ns} ns: answered "
                           "with zero torque, adaptive states held")
            return tp.torque_msg(t_ns, 0.0), None
        return tp.torque_msg(t_ns, out.u), self._state_msg(t_ns, out.state)

    def _publish(self, cmd: JointState, state: JointState | None) -> None:
        self.pub_cmd.publish(cmd)
        if state is not None:
            self.pub_state.publish(state)

    def _state_msg(self, t_ns: int, state: dict[str, float]) -> JointState | None:
        """controller_state, if anyone reads it (saves ~40 µs a sample in a bare loop)."""
        if self.pub_state.get_subscription_count() == 0:
            return None
        return tp.named_values_msg(t_ns, {**state, "xi_d": self.law.xi_d})

    # -- parameters while running ------------------------------------------------------
    def _on_set_parameters(self, params: list[Parameter]) -> SetParametersResult:
        for prm in params:
            if prm.name not in RUNTIME:
                return SetParametersResult(
                    successful=False, reason=f"{prm.name} can only be set at start")
            if prm.name == "xi_d":
                v = prm.value
                if isinstance(v, bool) or not isinstance(v, (int, float)) \
                        or not math.isfinite(v):
                    return SetParametersResult(
                        successful=False, reason=f"xi_d must be a finite number, got {v!r}")
        for prm in params:
            if prm.name == "xi_d":
                self.law.xi_d = float(prm.value)
                self.get_logger().info(f"xi_d set to {self.law.xi_d} rad")
        return SetParametersResult(successful=True)

    def finish_run(self) -> None:
        """At the end of the process, before the node is destroyed."""
        self.get_logger().info(f"controller done: {self.input.new_count} samples, {self.counts}")


def main(args: list[str] | None = None) -> int:
    return run(ControllerNode, args, on_shutdown=lambda n: n.finish_run())


if __name__ == "__main__":
    sys.exit(main())
