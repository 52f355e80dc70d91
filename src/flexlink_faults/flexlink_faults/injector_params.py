"""The fault-injector node's parameters: the library's one schema (flexlink_faults.injector)
with the paper's values, plus the node's own, and what each one means. The build writes
share/flexlink_faults/config/injector_node.yaml from these (flexlink_common.param_file)."""

from __future__ import annotations

from typing import Any

from flexlink_common.param_file import TIME, Range
from flexlink_faults.injector import DEFAULTS as INJECTOR_DEFAULTS
from flexlink_faults.injector import TORQUE_LIMIT
from flexlink_faults.step import STAGES

DEFAULTS: dict[str, Any] = {
    **INJECTOR_DEFAULTS,  # deadzone.*, faults.*
    "sample_period": 1e-3,
    "torque_limit": TORQUE_LIMIT,
    "command_timeout": 0.5,
    "executor": "events",
    "cdr": True,
    "observers": 0,
}

DESCRIPTIONS: dict[str, str] = {
    "torque_limit": "N m: the actuator's range; the command and torque_applied stay inside it",
    "deadzone.enabled": "apply the dead-zone (5); false with real hardware (it is physical); "
                        "may be switched while running",
    "deadzone.d_r": "dead-zone right slope d_r",
    "deadzone.d_l": "dead-zone left slope d_l",
    "deadzone.rho_r": "N m: dead-zone right breakpoint rho_r > 0",
    "deadzone.rho_l": "N m: dead-zone left breakpoint rho_l < 0",
    "faults.enabled": "apply the fault schedule (16); may be switched while running",
    "faults.kind": "none | paper40 | intervals | random | stuck: the section below that is used",
    "faults.paper40.phi": "(40): remaining effectiveness phi on (o-1, o), o odd",
    "faults.paper40.amplitude": "(40): N m, bias amplitude of amplitude exp(-rate t)",
    "faults.paper40.rate": "(40): 1/s, bias decay rate",
    "faults.paper40.horizon": "(40): s, no fault from then on; 0: the faults recur for ever",
    "faults.intervals.t_s": "s: onset of each fault j (on [t_s, t_e)); a 1-list applies to all",
    "faults.intervals.t_e": "s: end of each fault j",
    "faults.intervals.phi": "effectiveness phi_j of each fault, in (0, 1]",
    "faults.intervals.bias": "N m: bias value (constant) or amplitude (exp_decay, sine)",
    "faults.intervals.bias_kind": "constant | exp_decay | sine, per fault",
    "faults.intervals.bias_rate": "1/s: decay rate of an exp_decay bias",
    "faults.intervals.bias_frequency_hz": "Hz: frequency of a sine bias",
    "faults.random.seed": "seed of the random recurring faults (drawn once)",
    "faults.random.horizon": "s: no onset from then on",
    "faults.random.gap": "s: [low, high] of the healthy gap before each fault",
    "faults.random.length": "s: [low, high] of each fault's duration",
    "faults.random.phi": "[low, high] of each fault's effectiveness",
    "faults.random.bias": "N m: [low, high] of each fault's constant bias",
    "faults.stuck.t_s": "s: onset of each stuck-actuator window (varpi frozen on [t_s, t_e))",
    "faults.stuck.t_e": "s: end of each stuck-actuator window",
    "sample_period": "s: the plant's period: each command is held, and faulted, over it",
    "command_timeout": "s without torque_command before saying they stopped",
    "observers": "nodes beside the loop that take every topic (a recorder, a live "
                 "view of its own): torque_applied and fault_state each wait for that many "
                 "subscriptions beyond the plant's before torque_command is taken, so "
                 "they miss nothing (run_graph and the launch set it)",
    "executor": "events (rclpy EventsExecutor) | single (SingleThreadedExecutor)",
    "cdr": "true: the loop topics as pre-serialized CDR bytes and raw subscriptions "
           "(flexlink_common.cdr) | false: JointState objects",
}

RANGES: dict[str, Range] = {
    "deadzone.d_r": (0.0, None),
    "deadzone.d_l": (0.0, None),
    "deadzone.rho_r": (0.0, None),
    "deadzone.rho_l": (None, 0.0),
    "faults.paper40.phi": (0.0, 1.0),
    "faults.paper40.rate": (0.0, None),
    "faults.paper40.horizon": (0.0, None),
    "faults.intervals.phi": (0.0, 1.0),
    "faults.intervals.bias_rate": (0.0, None),
    "faults.intervals.bias_frequency_hz": (0.0, None),
    "faults.random.seed": (0, None),
    "faults.random.horizon": (0.0, None),
    "sample_period": TIME,
    "command_timeout": TIME,
    "observers": (0, None),
}
RUNTIME: tuple[str, ...] = tuple(f"{stage}.enabled" for stage in STAGES)
"""The parameters that may change while the node runs (the others are read-only): each
stage switched on or off (flexlink_faults.step)."""

PARAM_FILES = [("injector_node.yaml", "Parameters of the fault-injector node (flexlink_faults "
                "injector): the paper's dead-zone (5) and faults (40).", DEFAULTS,
                DESCRIPTIONS, RANGES)]
USAGE = ("ros2 run flexlink_faults injector --ros-args --params-file "
         "share/flexlink_faults/config/{name} [-p faults.kind:=none]")
