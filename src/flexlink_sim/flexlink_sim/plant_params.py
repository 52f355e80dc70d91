"""The plant node's parameters: its defaults (the library's, for the plant itself) and what
each one means. The build writes share/flexlink_sim/config/plant.yaml from these
(flexlink_common.param_file); the node declares them with these descriptions."""

from __future__ import annotations

from dataclasses import asdict
from typing import Any

from flexlink_common.param_file import TIME, Range
from flexlink_common.plausibility import DEFAULTS as PLAUSIBILITY
from flexlink_common.plausibility import DESCRIPTIONS as PLAUSIBILITY_TEXT
from flexlink_sim.guard import DEFAULTS as TRIPS
from flexlink_sim.guard import DESCRIPTIONS as TRIPS_TEXT
from flexlink_sim.plant import PlantConfig

MODES = ("realtime", "lockstep")

DEFAULTS: dict[str, Any] = {
    "mode": "realtime",
    "duration": 0.0,
    "watchdog_timeout": 0.1,
    "lockstep_resend": 1.0,
    "clock_period": 0.01,
    "profile_period": 0.01,
    "shape_period": 0.02,
    "min_subscribers": 1,
    "observers": 0,
    "realtime_priority": 0,
    "samples_file": "",
    "executor": "events",
    "busy_wait": 0.0,
    "cdr": True,
    "stall_periods": 100,
    "one_writer": True,
    "trips": dict(TRIPS),
    "plausibility": dict(PLAUSIBILITY),
    "plant": asdict(PlantConfig()),  # the library's defaults: the paper's link and grid
}

DESCRIPTIONS: dict[str, str] = {
    "mode": "realtime (wall-clock ticks) | lockstep (publishes /clock, waits for each torque)",
    "duration": "s of sample time, then the node ends; 0: until stopped",
    "watchdog_timeout": "s without a fresh torque_applied -> zero torque (realtime)",
    "lockstep_resend": "s before an unanswered sample is published again (lockstep)",
    "clock_period": "s of sample time between /clock messages (lockstep)",
    "profile_period": "s between deflection_profile messages",
    "shape_period": "s between link_shape markers",
    "min_subscribers": "joint_states subscriptions to wait for before sample 0: the "
                       "controller and the observers",
    "observers": "nodes beside the loop that take every topic (a recorder, a live view of "
                 "its own): deflection_profile and link_shape (in the in-process loop, "
                 "every topic) each wait for that many subscriptions before sample 0 "
                 "(run_graph and the launch set it)",
    "realtime_priority": "SCHED_FIFO priority of the tick thread, 1..99; 0: normal scheduling",
    "samples_file": ".npz of every sample and the tick timing, written at the end; '': none",
    "executor": "events (rclpy EventsExecutor) | single (SingleThreadedExecutor)",
    "busy_wait": "s at the end of each period spun instead of slept (realtime; e.g. 2e-4: "
                 "the tick then wakes within µs of its deadline, at that much CPU)",
    "cdr": "true: the loop topics as pre-serialized CDR bytes and raw subscriptions "
           "(flexlink_common.cdr) | false: JointState objects",
    "stall_periods": "realtime: deadlines missed in a row (a stall, e.g. SIGSTOP) before the "
                     "tick re-anchors its deadlines and applies zero torque until a fresh "
                     "torque_applied comes (the missed ticks are not replayed)",
    "one_writer": "a second torque_applied publisher stops the torque and ends the run "
                  "(exit 4)",
    **TRIPS_TEXT,
    **PLAUSIBILITY_TEXT,
    "plant.link.EI": "N m^2: bending stiffness EI of (1)",
    "plant.link.T": "N: axial tension T",
    "plant.link.l": "m: link length l",
    "plant.link.m": "kg/m: linear density m",
    "plant.link.C": "N s/m^2: viscous damping per length C",
    "plant.link.I": "kg m^2: hub inertia I of (4)",
    "plant.n_elements": "finite-difference intervals N of the grid (dnu = l/N; the paper: 19)",
    "plant.integrator": "zoh (exact zero-order-hold step) | fd (the paper's explicit scheme)",
    "plant.period": "s: the hardware (control) period, 1 kHz",
    "plant.fd_dt": "s: largest step of the fd integrator (the paper: 3.75e-5)",
    "plant.sensors": "ideal | rig (encoder + strain gauge, plant.rig.*)",
    "plant.rig.encoder_counts": "rig sensors: encoder counts per revolution",
    "plant.rig.velocity_cutoff_hz": "rig sensors: Hz, first-order filter on the differences",
    "plant.rig.gauge_m_per_volt": "rig sensors: m of tip deflection per gauge volt",
    "plant.rig.adc_bits": "rig sensors: ADC resolution (bits)",
    "plant.rig.adc_range_v": "rig sensors: +-V of the ADC",
    "plant.rig.noise_std_v": "rig sensors: V, standard deviation of the gauge noise",
    "plant.rig.seed": "rig sensors: seed of the gauge noise",
    "plant.initial_state": "paper: c(nu, 0) = 0.5 nu^2 | rest",
    "plant.xi0": "rad: initial hub angle",
    "plant.torque_limit": "N m: actuator saturation; larger torques are clipped to it",
}

RANGES: dict[str, Range] = {
    "duration": (0.0, None),
    "watchdog_timeout": TIME,
    "lockstep_resend": TIME,
    "clock_period": TIME,
    "profile_period": TIME,
    "shape_period": TIME,
    "min_subscribers": (1, None),
    "observers": (0, None),
    "realtime_priority": (0, 99),
    "busy_wait": (0.0, None),
    "stall_periods": (2, None),
    "plant.link.EI": (0.0, None),
    "plant.link.T": (0.0, None),
    "plant.link.l": (0.0, None),
    "plant.link.m": (0.0, None),
    "plant.link.C": (0.0, None),
    "plant.link.I": (0.0, None),
    "plant.n_elements": (1, None),
    "plant.period": TIME,
    "plant.fd_dt": TIME,
    "plant.rig.encoder_counts": (1, None),
    "plant.rig.velocity_cutoff_hz": (0.0, None),
    "plant.rig.gauge_m_per_volt": (0.0, None),
    "plant.rig.adc_bits": (1, 32),
    "plant.rig.adc_range_v": (0.0, None),
    "plant.rig.noise_std_v": (0.0, None),
    "plant.rig.seed": (0, None),
    "plant.torque_limit": (0.0, None),
}
RUNTIME: tuple[str, ...] = ()
"""The parameters that may change while the node runs (the others are read-only)."""

PARAM_FILES = [("plant.yaml", "Parameters of the plant node (flexlink_sim plant).", DEFAULTS,
                DESCRIPTIONS, RANGES)]
USAGE = "ros2 run flexlink_sim plant --ros-args --params-file share/flexlink_sim/config/{name}"
