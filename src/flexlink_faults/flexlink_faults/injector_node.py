"""The fault-injector node: torque_command u → dead-zone → fault schedule → torque_applied ϖ.

    injector --ros-args --params-file share/flexlink_faults/config/injector_node.yaml \
        [-p faults.kind:=random] [-p deadzone.enabled:=false]

The actuator is flexlink_faults.injector's (make_injector). Its configuration comes from
parameters, each part switchable:

* ``deadzone.enabled``, ``deadzone.{d_r, d_l, rho_r, rho_l}``: (5);
* ``faults.enabled``, ``faults.kind``: none | paper40 | intervals | random | stuck, and
  that kind's section: ``faults.paper40.{phi, amplitude, rate, horizon}`` (the paper's
  (40); horizon 0: for ever), ``faults.intervals.{t_s, t_e, phi, bias}`` (equal-length
  lists; constant biases), ``faults.random.{seed, horizon, gap, length, phi, bias}``
  (seeded recurring faults; ranges as [low, high]), ``faults.stuck.{t_s, t_e}``;
* or ``config_file``: a YAML in the library's own format (like its injector.yaml, whose
  biases may also be exp_decay or sine); when set it is used instead of the above.

Every command gets one torque_applied and one fault_state (when anything subscribes to it)
with the command's stamp.
A non-finite command is never passed on: it is replaced by zero (counted, logged). A
repeated stamp is answered again without stepping the schedule; a stamp that goes back
(the plant restarted) resets it. Silence on torque_command is said once, and its end.
``deadzone.enabled`` and ``faults.enabled`` may be set while running (``ros2 param set
/flexlink/injector faults.enabled false``): the stage is switched off (passes through) or
on again; every other parameter is fixed at start. The per-command work is
flexlink_faults.step's (no rclpy), which the in-process loop calls too.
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
from flexlink_common.qos import CONTROL_QOS, LOOP_INPUT_QOS
from flexlink_common.relay import OutputWait, RelayInput
from flexlink_common.timebase import period_to_ns
from flexlink_common.validation import integer, positive
from flexlink_faults.injector import DEFAULTS as INJECTOR_DEFAULTS
from flexlink_faults.injector_params import DEFAULTS, DESCRIPTIONS, RANGES, RUNTIME
from flexlink_faults.step import ActuatorStep, Applied, switchable

RUNTIME_SWITCHES = RUNTIME  # settable while running (injector_params.RUNTIME)


def fault_values(a: Applied) -> dict[str, float]:
    """fault_state's (name, value) pairs of one answer (its fault must be set)."""
    assert a.fault is not None
    return tp.fault_state_values(a.fault.fraction, a.fault.phi, a.fault.U_f, a.U)


class InjectorNode(Node):
    no_gc = True  # node_main spins it without collector pauses (it answers each sample)

    def __init__(self, in_loop: bool = False, **node_options: Any) -> None:
        """node_options go to rclpy's Node (e.g. parameter_overrides, when composed).
        ``in_loop``: the in-process loop (flexlink_bringup.loop) calls ``step`` and these
        publishers itself; no torque_command subscription then."""
        super().__init__("injector", namespace=tp.NAMESPACE,
                         automatically_declare_parameters_from_overrides=True, **node_options)
        p = read_parameters(self, DEFAULTS, DESCRIPTIONS, RANGES, RUNTIME)
        self.executor_kind = p["executor"]
        self.wire = tp.Wire(p["cdr"])
        try:
            self.step: ActuatorStep = switchable(
                {k: p[k] for k in INJECTOR_DEFAULTS},
                positive("parameter", "sample_period", p["sample_period"]),
                positive("parameter", "torque_limit", p["torque_limit"]))
            self.injector = self.step.injector
            timeout_ns = period_to_ns(positive("parameter", "command_timeout",
                                               p["command_timeout"]), "command_timeout")
            self.observers = integer("parameter", "observers", p["observers"])
        except (TypeError, ValueError) as e:
            raise ConfigError(str(e)) from None
        self.counts = self.step.counts  # nonfinite, layout, and the relay's repeat, restart
        self.said = CountedLog(self.get_logger())  # logs them (the step counts them)
        self.input: RelayInput[tuple[Any, Any]] = RelayInput(
            self, tp.TORQUE_COMMAND, timeout_ns, self.counts, self.step.reset,
            "the schedule starts again", lambda answer: self._publish(*answer))
        # how a parameter change is applied: at once here (the executor thread is the one
        # that applies commands); the in-process loop applies it between two ticks instead
        self.apply_change: Callable[[Callable[[], None]], None] = lambda change: change()
        self.add_on_set_parameters_callback(self._on_set_parameters)

        self.pub_applied = self.create_publisher(JointState, tp.TORQUE_APPLIED, CONTROL_QOS)
        self.pub_fault = self.create_publisher(JointState, tp.FAULT_STATE, CONTROL_QOS)
        self.sub: Any = None
        self.abort_code = 0  # node_main ends the process with it (a second writer)
        if in_loop:
            return
        steady_timer(self, min(0.1, timeout_ns / 2e9), self.input.check_silence)
        steady_timer(self, 0.1, lambda: self.input.watch_writers(self, self.sub))
        wait = OutputWait(self.pub_applied, self.pub_fault, self.observers)  # the plant's
        self.get_logger().info(f"injector {self.injector!r}; {wait.says()}")
        when_ready(self, wait.matched, self._subscribe)

    def _subscribe(self) -> None:
        self.sub = self.create_subscription(JointState, tp.TORQUE_COMMAND, self._on_command,
                                            LOOP_INPUT_QOS, raw=self.wire.raw)
        self.get_logger().info("torque_applied matched: taking torque_command")

    def _on_command(self, msg: JointState | bytes) -> None:
        t_ns = self.input.stamp(msg, "layout")
        if t_ns is None:  # bytes without even a stamp: nothing to answer
            return
        if not self.input.admit(t_ns):
            return
        want = self.wants_fault()
        try:
            _, u = self.wire.torque_value(msg)
        except tp.MessageLayoutError as e:
            applied = self.step.refuse_layout(t_ns, str(e), want)
        else:
            applied = self.step.apply(t_ns, u, want)
        answer = self.answer_msgs(applied)
        self.input.answered(t_ns, answer)
        self._publish(*answer)

    def wants_fault(self) -> bool:
        """fault_state only if anyone reads it."""
        return self.pub_fault.get_subscription_count() > 0

    def answer_msgs(self, a: Applied) -> tuple[Any, Any]:
        """torque_applied and fault_state of one answer; a refusal is logged."""
        if a.refused:
            self.said.warn(a.kind, a.refused)
        w = self.wire
        fault = None if a.fault is None else w.named_values(a.t_ns, fault_values(a))
        return w.torque(a.t_ns, a.varpi), fault

    def _publish(self, applied: Any, fault: Any) -> None:
        self.pub_applied.publish(applied)
        if fault is not None:
            self.pub_fault.publish(fault)

    # -- parameters while running ------------------------------------------------------
    def _on_set_parameters(self, params: list[Parameter]) -> SetParametersResult:
        """deadzone.enabled and faults.enabled switch a stage off or on while running;
        every other parameter is fixed at start."""
        changes: list[Callable[[], None]] = []
        for prm in params:
            stage = prm.name.removesuffix(".enabled")
            if prm.name in RUNTIME_SWITCHES:
                if not isinstance(prm.value, bool):
                    return SetParametersResult(
                        successful=False,
                        reason=f"{prm.name} must be true or false, got {prm.value!r}")
                changes.append(lambda s=stage, v=prm.value: self._switch(s, v))
            elif prm.name != "use_sim_time":
                return SetParametersResult(
                    successful=False, reason=f"{prm.name} can only be set at start")
        for change in changes:
            self.apply_change(change)
        return SetParametersResult(successful=True)

    def _switch(self, stage: str, on: bool) -> None:
        self.step.set_enabled(stage, on)
        self.get_logger().info(f"{stage} switched {'on' if on else 'off'}")

    def finish_run(self) -> None:
        """At the end of the process, before the node is destroyed."""
        self.get_logger().info(f"injector done: {self.input.new_count} commands, "
                               f"{self.counts}")


def main(args: list[str] | None = None) -> int:
    return run(InjectorNode, args, on_shutdown=lambda n: n.finish_run())


if __name__ == "__main__":
    sys.exit(main())
