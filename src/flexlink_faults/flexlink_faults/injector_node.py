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

import inspect
import sys
from collections.abc import Callable
from dataclasses import asdict
from typing import Any

from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from flexlink_common import topics as tp
from flexlink_common.liveness import worth_saying
from flexlink_common.node_main import ConfigError, run, steady_timer, when_ready
from flexlink_common.params import read_parameters
from flexlink_common.qos import CONTROL_QOS, LOOP_INPUT_QOS
from flexlink_common.relay import RelayInput
from flexlink_faults.deadzone import DeadZone
from flexlink_faults.injector import load_injector_config
from flexlink_faults.schedules import PaperFaults40, RandomRecurringFaults
from flexlink_faults.step import STAGES, ActuatorStep, Applied, switchable
from flexlink_sim.timebase import period_to_ns


def _defaults_of(cls: type, **given: Any) -> dict[str, Any]:
    """The library's keyword defaults of cls (tuples as lists, None as 0.0), plus ``given``."""
    out: dict[str, Any] = {}
    for name, prm in inspect.signature(cls).parameters.items():
        v = given.get(name, prm.default)
        if v is inspect.Parameter.empty:
            raise KeyError(name)
        out[name] = list(v) if isinstance(v, tuple) else (0.0 if v is None else v)
    return out


DEFAULTS: dict[str, Any] = {
    "config_file": "",
    "deadzone": {"enabled": True, **asdict(DeadZone())},
    "faults": {
        "enabled": True,
        "kind": "paper40",
        "paper40": _defaults_of(PaperFaults40),
        "intervals": {"t_s": [1.0], "t_e": [2.0], "phi": [0.5], "bias": [0.0]},
        "random": _defaults_of(RandomRecurringFaults, seed=0, horizon=10.0),
        "stuck": {"t_s": [1.0], "t_e": [2.0]},
    },
    "command_timeout": 0.5,  # s without torque_command before saying they stopped
    "executor": "events",
    "cdr": True,  # loop topics as pre-serialized CDR bytes (false: message objects)
}
RUNTIME_SWITCHES = tuple(f"{stage}.enabled" for stage in STAGES)  # settable while running


def library_config(p: dict[str, Any]) -> dict[str, Any]:
    """The node's parameters as make_injector's mapping."""
    f = p["faults"]
    kind = f["kind"]
    sched: dict[str, Any] = {"enabled": f["enabled"], "kind": kind}
    if kind == "paper40":
        sched.update(f["paper40"])
        sched["horizon"] = sched["horizon"] or None
    elif kind == "intervals":
        iv = f["intervals"]
        n = {len(iv[k]) for k in ("t_s", "t_e", "phi", "bias")}
        if len(n) != 1:
            raise ConfigError("parameters faults.intervals.{t_s, t_e, phi, bias} must be lists "
                              f"of one length, got lengths {[len(iv[k]) for k in iv]}")
        sched["intervals"] = [
            {"t_s": s, "t_e": e, "phi": phi, "bias": {"kind": "constant", "value": b}}
            for s, e, phi, b in zip(iv["t_s"], iv["t_e"], iv["phi"], iv["bias"], strict=True)]
    elif kind == "random":
        sched.update(f["random"])
    elif kind == "stuck":
        st = f["stuck"]
        if len(st["t_s"]) != len(st["t_e"]):
            raise ConfigError("parameters faults.stuck.t_s and faults.stuck.t_e must have one "
                              f"length, got {len(st['t_s'])} and {len(st['t_e'])}")
        sched["intervals"] = [[s, e] for s, e in zip(st["t_s"], st["t_e"], strict=True)]
    return {"deadzone": dict(p["deadzone"]), "faults": sched}


class InjectorNode(Node):
    def __init__(self, in_loop: bool = False, **node_options: Any) -> None:
        """node_options go to rclpy's Node (e.g. parameter_overrides, when composed).
        ``in_loop``: the in-process loop (flexlink_bringup.loop) calls ``step`` and these
        publishers itself; no torque_command subscription then."""
        super().__init__("injector", namespace=tp.NAMESPACE,
                         automatically_declare_parameters_from_overrides=True, **node_options)
        p = read_parameters(self, DEFAULTS)
        self.executor_kind = p["executor"]
        self.wire = tp.Wire(p["cdr"])
        try:
            if p["config_file"]:
                config = load_injector_config(p["config_file"])
                source = p["config_file"]
            else:
                config = library_config(p)
                source = "parameters"
            self.step: ActuatorStep = switchable(config)
            self.injector = self.step.injector
            timeout_ns = period_to_ns(float(p["command_timeout"]), "command_timeout")
        except OSError as e:
            raise ConfigError(f"parameter config_file: cannot read {p['config_file']}: {e}"
                              ) from None
        except (TypeError, ValueError) as e:
            raise ConfigError(str(e)) from None
        self.counts = self.step.counts  # nonfinite, layout, and the relay's repeat, restart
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
        if in_loop:
            return
        steady_timer(self, min(0.1, timeout_ns / 2e9), self.input.check_silence)
        self.get_logger().info(f"injector from {source}: {self.injector!r}; waiting for a "
                               "torque_applied subscriber")
        when_ready(self, lambda: self.pub_applied.get_subscription_count() >= 1,
                   self._subscribe)

    def _subscribe(self) -> None:
        self.sub = self.create_subscription(JointState, tp.TORQUE_COMMAND, self._on_command,
                                            LOOP_INPUT_QOS, raw=self.wire.raw)
        self.get_logger().info("torque_applied matched: taking torque_command")

    def _on_command(self, msg: JointState | bytes) -> None:
        try:
            t_ns = tp.stamp_ns_of(msg)
        except tp.MessageLayoutError as e:  # bytes without even a stamp: nothing to answer
            self.counts["layout"] += 1
            self.get_logger().warning(f"torque_command ignored: {e}")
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
            n = self.counts[a.kind]
            if worth_saying(n):
                self.get_logger().warning(f"{a.refused} (#{n})")
        w = self.wire
        fault = None if a.fault is None else w.named_values(a.t_ns, a.fault)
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
