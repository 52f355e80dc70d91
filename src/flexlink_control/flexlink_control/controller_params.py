"""The controller node's parameters: its defaults (every controller's gains from
flexlink_control.gains' dataclasses, the paper's) and what each one means. The build writes
share/flexlink_control/config/controller.yaml from these (flexlink_common.param_file)."""

from __future__ import annotations

import math
from typing import Any

from flexlink_common.param_file import TIME, Range
from flexlink_common.plausibility import DEFAULTS as PLAUSIBILITY
from flexlink_common.plausibility import DESCRIPTIONS as PLAUSIBILITY_TEXT
from flexlink_control.base import MAX_GAP_PERIODS, ControllerBase
from flexlink_control.gains import GAINS, to_dict

DEFAULTS: dict[str, Any] = {
    "controller": "diftc",
    "xi_d": math.pi / 4,
    "sample_period": 1e-3,
    "sample_timeout": 0.5,
    "u_max": ControllerBase.U_MAX,
    "max_sample_gap": MAX_GAP_PERIODS * 1e-3,
    "executor": "events",
    "cdr": True,
    "observers": 0,
    "plausibility": dict(PLAUSIBILITY),
    **{name: to_dict(cls()) for name, cls in GAINS.items()},  # diftc.*, pdc.*, bc.*, ftc.*
}
RUNTIME = ("xi_d", "use_sim_time")
"""The parameters that may change while the node runs."""

_GAIN_TEXT = {
    "eta": "eta: weight of xi_dot in U_b = eta xi_dot + delta xi_e",
    "delta": "delta: weight of xi_e in U_b",
    "gamma": "gamma of iota (19)",
    "k_xi": "k_xi: angle-error gain",
    "r": "r of the robust term of iota (19)",
    "k": "k: gain on U_b",
    "k1": "k1: gain of the deflection terms",
    "phi_aleph": "phi_aleph: rate of the aleph_hat law (23), 1/s",
    "phi_omega": "phi_omega: rate of the omega_hat law (22), 1/s",
    "sigma_hat0": "sigma_hat(0) = [d_r, d_r rho_r, d_l, d_l rho_l] estimates at t = 0",
    "aleph_hat0": "aleph_hat(0)",
    "omega_hat0": "omega_hat(0)",
    "Omega_lower": "lower corner of the box Omega that keeps sigma_hat (24)",
    "Omega_upper": "upper corner of the box Omega",
    "rho_h": "[choice] 1/(N m): sharpness of the smooth inverse's indicators (10)",
    "Gamma_sigma": "[choice] sigma_hat adaptation gain Gamma_sigma (diagonal, 4 values) (24)",
    "omega_leak": "[choice] zero: (22) as written | initial: leak toward omega_hat(0) (Lemma 1)",
    "T": "N: the plant's axial tension, as the law uses it",
    "I": "kg m^2: the plant's hub inertia, as the law uses it",
    "omega_hat_max": "[choice] upper bound of omega_hat (projection; lower bound 0)",
    "aleph_hat_max": "[choice] N m: upper bound of aleph_hat (projection; lower bound 0)",
    "k_d": "k_d: rate gain of PDC",
    "k_p": "k_p: angle gain of PDC",
}

DESCRIPTIONS: dict[str, str] = {
    "controller": "diftc | pdc | bc | ftc: the law, with its gains from the section of that name",
    "xi_d": "rad: reference hub angle xi_d (pi/4), within +-plausibility.xi_max; may be set "
            "while running",
    "sample_period": "s: the plant's period (the adaptive laws' nominal Euler step)",
    "sample_timeout": "s without joint_states before saying they stopped",
    "u_max": "N m: the actuator's range; u is limited to it before it leaves the controller",
    "max_sample_gap": "s: the adaptive laws integrate over the real time between samples up "
                      "to this gap, and hold across a longer one (a missing or late sample)",
    **PLAUSIBILITY_TEXT,
    "observers": "nodes beside the loop that take every topic (a recorder, a live "
                 "view of its own): torque_command and controller_state each wait for that many "
                 "subscriptions beyond the injector's before joint_states is taken, so "
                 "they miss nothing (run_graph and the launch set it)",
    "executor": "events (rclpy EventsExecutor) | single (SingleThreadedExecutor)",
    "cdr": "true: the loop topics as pre-serialized CDR bytes and raw subscriptions "
           "(flexlink_common.cdr) | false: JointState objects",
    **{f"{name}.{key}": f"{name}: {_GAIN_TEXT[key]}"
       for name, cls in GAINS.items() for key in to_dict(cls())},
}

RANGES: dict[str, Range] = {
    "xi_d": (-2 * math.pi, 2 * math.pi),
    "sample_period": TIME,
    "sample_timeout": TIME,
    "u_max": (0.0, None),
    "max_sample_gap": TIME,
    "observers": (0, None),
    **{f"{name}.{key}": (0.0, None) for name, cls in GAINS.items()
       for key in (*cls.POSITIVE, *cls.NON_NEGATIVE) if key not in cls.VECTORS},
}
"""The gains' from flexlink_control.gains (its positive and non-negative ones)."""

PARAM_FILES = [("controller.yaml", "Parameters of the controller node (flexlink_control "
                "controller); the gains are the paper's (model.md sections 5-6).", DEFAULTS,
                DESCRIPTIONS, RANGES)]
USAGE = ("ros2 run flexlink_control controller --ros-args --params-file "
         "share/flexlink_control/config/{name} [-p controller:=pdc] [-p pdc.k_p:=10.0]")
