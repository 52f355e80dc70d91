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
The per-sample work is flexlink_control.step's (no rclpy), which the in-process loop
(flexlink_bringup.loop) calls too.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any

from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from flexlink_common import topics as tp
from flexlink_common.counted_log import CountedLog
from flexlink_common.node_main import ConfigError, run, steady_timer, when_ready
from flexlink_common.params import read_parameters
from flexlink_common.plausibility import PlausibilityBounds
from flexlink_common.qos import CONTROL_QOS, LOOP_INPUT_QOS
from flexlink_common.relay import OutputWait, RelayInput
from flexlink_common.timebase import period_to_ns
from flexlink_common.validation import integer, positive
from flexlink_control.controller_params import DEFAULTS, DESCRIPTIONS, RANGES, RUNTIME
from flexlink_control.factory import make_controller
from flexlink_control.gains import GAINS, validate_gains
from flexlink_control.step import Command, ControlStep, check_xi_d


class ControllerNode(Node):
    no_gc = True  # node_main spins it without collector pauses (it answers each sample)

    def __init__(self, in_loop: bool = False, **node_options: Any) -> None:
        """node_options go to rclpy's Node (e.g. parameter_overrides, when composed).
        ``in_loop``: the in-process loop (flexlink_bringup.loop) calls ``step`` and these
        publishers itself; no joint_states subscription then."""
        super().__init__("controller", namespace=tp.NAMESPACE,
                         automatically_declare_parameters_from_overrides=True, **node_options)
        p = read_parameters(self, DEFAULTS, DESCRIPTIONS, RANGES, RUNTIME)
        self.executor_kind = p["executor"]
        self.wire = tp.Wire(p["cdr"])
        name = p["controller"]
        try:
            gains = validate_gains(name, p[name] if name in GAINS else {})
            period = float(p["sample_period"])
            self.period_ns = period_to_ns(period, "sample_period")
            bounds = PlausibilityBounds.from_mapping(p["plausibility"])
            self.law = make_controller(
                name, gains, sample_period=period, xi_d=check_xi_d(p["xi_d"], bounds.xi_max),
                u_max=positive("parameter", "u_max", p["u_max"]),
                max_gap=positive("parameter", "max_sample_gap", p["max_sample_gap"]))
            self.step = ControlStep(self.law, self.period_ns, bounds)
            timeout_ns = period_to_ns(float(p["sample_timeout"]), "sample_timeout")
            self.observers = integer("parameter", "observers", p["observers"])
        except (TypeError, ValueError) as e:
            raise ConfigError(str(e)) from None
        self.counts = self.step.counts  # unusable, and the relay's repeat and restart
        self.said = CountedLog(self.get_logger())  # logs them (the step counts them)
        self.input: RelayInput[tuple[Any, Any]] = RelayInput(
            self, tp.JOINT_STATES, timeout_ns, self.counts, self.step.reset,
            "the controller starts again from its initial state",
            lambda answer: self._publish(*answer))
        # how a parameter change is applied: at once here (the executor thread is the one
        # that runs the law); the in-process loop applies it between two ticks instead
        self.apply_change: Callable[[Callable[[], None]], None] = lambda change: change()

        self.pub_cmd = self.create_publisher(JointState, tp.TORQUE_COMMAND, CONTROL_QOS)
        self.pub_state = self.create_publisher(JointState, tp.CONTROLLER_STATE, CONTROL_QOS)
        self.sub: Any = None
        self.abort_code = 0  # node_main ends the process with it (a second writer)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        if in_loop:
            return
        steady_timer(self, min(0.1, timeout_ns / 2e9), self.input.check_silence)
        steady_timer(self, 0.1, lambda: self.input.watch_writers(self, self.sub))
        wait = OutputWait(self.pub_cmd, self.pub_state, self.observers)  # the injector's
        self.get_logger().info(
            f"{name} controller, xi_d = {self.law.xi_d} rad, sample period {period} s; "
            f"{wait.says()}")
        when_ready(self, wait.matched, self._subscribe)

    def _subscribe(self) -> None:
        self.sub = self.create_subscription(JointState, tp.JOINT_STATES, self._on_sample,
                                            LOOP_INPUT_QOS, raw=self.wire.raw)
        self.get_logger().info("torque_command matched: taking joint_states")

    # -- one sample --------------------------------------------------------------------
    def _on_sample(self, msg: JointState | bytes) -> None:
        t_ns = self.input.stamp(msg, "unusable")
        if t_ns is None:  # bytes without even a stamp: nothing to answer
            return
        last_ns = self.input.last_ns
        if not self.input.admit(t_ns):
            return
        note = self.step.period_note(t_ns, last_ns)
        if note:
            self.get_logger().warning(note)
        try:
            s = self.wire.sensor_sample(msg)
        except tp.MessageLayoutError as e:
            cmd = self.step.refuse(t_ns, str(e))
        else:
            cmd = self.step.command(t_ns, s.xi, s.xi_dot, s.c_l, self.wants_state())
        answer = self.answer_msgs(cmd)
        self.input.answered(t_ns, answer)
        self._publish(*answer)

    def wants_state(self) -> bool:
        """controller_state only if anyone reads it (saves ~40 µs a sample in a bare loop)."""
        return self.pub_state.get_subscription_count() > 0

    def answer_msgs(self, cmd: Command) -> tuple[Any, Any]:
        """torque_command and controller_state of one answer; a refusal is logged."""
        if cmd.refused:
            self.said.warn(cmd.kind, f"{cmd.kind} sample at t={cmd.t_ns} ns answered with "
                           f"zero torque: {cmd.refused}")
        w = self.wire
        state = None if cmd.state is None else w.named_values(cmd.t_ns, cmd.state)
        return w.torque(cmd.t_ns, cmd.u), state

    def _publish(self, cmd: Any, state: Any) -> None:
        self.pub_cmd.publish(cmd)
        if state is not None:
            self.pub_state.publish(state)

    # -- parameters while running ------------------------------------------------------
    def _on_set_parameters(self, params: list[Parameter]) -> SetParametersResult:
        changes: list[Callable[[], None]] = []
        for prm in params:
            if prm.name not in RUNTIME:
                return SetParametersResult(
                    successful=False, reason=f"{prm.name} can only be set at start")
            if prm.name == "xi_d":
                try:
                    value = check_xi_d(prm.value, self.step.plausibility.bounds.xi_max)
                except ValueError as e:
                    return SetParametersResult(successful=False, reason=str(e))
                changes.append(lambda v=value: self._set_xi_d(v))
        for change in changes:
            self.apply_change(change)
        return SetParametersResult(successful=True)

    def _set_xi_d(self, value: float) -> None:
        self.get_logger().info(f"xi_d set to {self.step.set_xi_d(value)} rad")

    def finish_run(self) -> None:
        """At the end of the process, before the node is destroyed."""
        self.get_logger().info(f"controller done: {self.input.new_count} samples, {self.counts}")


def main(args: list[str] | None = None) -> int:
    return run(ControllerNode, args, on_shutdown=lambda n: n.finish_run())


if __name__ == "__main__":
    sys.exit(main())
