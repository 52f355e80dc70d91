"""The driver node's parameters: their defaults (flexlink_hardware.config, one source) and what
each one means. The build writes share/flexlink_hardware/config/driver.yaml (the real rig:
check every channel, gain and sign against your wiring before the first run, see
docs/hardware.md) and driver_fake.yaml (the same with card_type: fake, the simulated link
behind a fake HIL card) from these (flexlink_common.param_file)."""

from __future__ import annotations

import copy
from typing import Any

from flexlink_common.plausibility import DESCRIPTIONS as PLAUSIBILITY_TEXT
from flexlink_hardware.config import FAKE, defaults

DEFAULTS: dict[str, Any] = defaults()
FAKE_DEFAULTS: dict[str, Any] = {**copy.deepcopy(DEFAULTS), "card_type": FAKE}

DESCRIPTIONS: dict[str, str] = {
    "card_type": "HIL board type: q2_usb, q8_usb, qpid_e, ... ; fake: no rig, the simulated link",
    "card_id": "which board of that type",
    "autostart": "configure + activate at start; false: drive it by lifecycle transitions",
    "mode": "realtime (hardware has no lockstep)",
    "duration": "s of samples, then 0 V and (autostart) exit 0; 0: until stopped",
    "min_subscribers": "joint_states subscriptions (and a torque_applied publisher) before the "
                       "task starts; 2 with a recorder; 0: at once",
    "period": "s: the hardware-clocked task's period (1 kHz)",
    "command_wait": "s after a sample to wait for its torque_applied (< period)",
    "samples_in_buffer": "task buffer: how many samples the loop may fall behind",
    "stamps": "run: t = k period since activation (the simulated plant's time base) | ros",
    "velocity_cutoff_hz": "Hz: low-pass on the differenced encoder and gauge (the rates)",
    "status_period": "s between driver_status messages (plus one per event)",
    "samples_file": ".npz of every sample and its timing, written at the end; '': none",
    "realtime_priority": "SCHED_FIFO priority of the read-loop thread (CAP_SYS_NICE); 0: normal",
    "executor": "the process's executor (services, timer): single | events",
    "loop_executor": "the read loop's own executor, taking torque_applied: events | single",
    "channels.motor_output": "analog output -> amplifier -> motor",
    "channels.gauge_input": "analog input <- strain-gauge signal conditioner",
    "channels.encoder_input": "encoder input <- SRV02 load-shaft encoder",
    "channels.amplifier_enable": "digital output enabling the amplifier; -1: none",
    "amplifier.gain": "motor volts per DAQ volt (VoltPAQ-X1: 1 or 3)",
    "amplifier.sign": "-1 if +DAQ volts turn the hub negative",
    "amplifier.daq_range": "+-V of the DAQ's analog output",
    "encoder.counts_per_rev": "SRV02 load shaft in quadrature (8192: high resolution)",
    "encoder.sign": "-1 if the encoder counts against the hub angle",
    "gauge.rad_per_volt": "Quanser's strain-gauge calibration (deflection angle per V)",
    "gauge.link_length": "m: tip deflection c_l = l alpha",
    "gauge.sign": "-1 if the gauge reads against c_l",
    "gauge.offset_samples": "readings averaged at configure, link at rest",
    "gauge.max_offset": "V: a larger offset refuses to configure",
    "motor.R_m": "Ohm: SRV02 armature resistance",
    "motor.k_t": "N m/A: motor torque constant",
    "motor.k_m": "V s/rad: back-EMF constant",
    "motor.K_g": "gear ratio (high gear: 70)",
    "motor.eta_g": "gearbox efficiency",
    "motor.eta_m": "motor efficiency",
    "safety.voltage_limit": "V at the motor",
    "safety.torque_limit": "N m commanded (the stall torque at 10 V is 1.28 N m)",
    "safety.watchdog_timeout": "s without a fresh torque_applied -> 0 V",
    "safety.deflection_limit": "m of |c_l| -> trip (latched until reset_trip)",
    "safety.angle_limit": "rad of |xi| from the zero at configure -> trip",
    "safety.reset_hold": "s inside the limits before reset_trip is accepted",
    "safety.implausible_trip": "implausible samples in a row (each refused, 0 V) -> trip",
    "safety.read_timeout": "s a HIL read may block before the supervisor writes 0 V and ends "
                           "the run (exit 1)",
    "safety.card_watchdog": "s: the HIL card's own watchdog, armed at activate and reloaded at "
                            "every write; on expiry the card itself sets 0 V",
    **PLAUSIBILITY_TEXT,
    "fake.initial_state": "fake card: the simulated link starts at rest | paper",
    "fake.xi0": "fake card: rad, initial hub angle",
    "fake.n_elements": "fake card: finite-difference intervals of the simulated link",
    "fake.integrator": "fake card: zoh | fd",
    "fake.gauge_offset": "fake card: V the gauge reads with the link straight",
    "fake.noise_std": "fake card: V of gauge noise",
    "fake.adc_bits": "fake card: ADC resolution (Q2-USB 12, Q8-USB 16)",
    "fake.adc_range": "fake card: +-V of the analog input",
    "fake.seed": "fake card: seed of the gauge noise",
    "fake.log_path": "fake card: JSON-lines log of every card call; '': none",
    "fake.fail_read_after": "fake card: s of task time, then inject an HIL error on read; < 0: "
                            "never",
    "fake.fail_open": "fake card: make open fail",
    "fake.hang_read_after": "fake card: s of task time, then task_read blocks until the task "
                            "stops or the card closes (a hung read); < 0: never",
    "fake.fail_write_after": "fake card: s of task time, then every write_analog fails; < 0: "
                             "never",
    "fake.glitch_at": "fake card: s of task time of one sample whose encoder reads "
                      "glitch_counts too many; < 0: never",
    "fake.glitch_counts": "fake card: size of that encoder glitch (counts)",
    "fake.watchdog": "fake card: it has the HIL watchdog (false: a card without one)",
    **{f"fake.link.{k}": f"fake card: the simulated link's {k} (flexlink_sim LinkParams)"
       for k in DEFAULTS["fake"]["link"]},
}

PARAM_FILES = [
    ("driver.yaml", "flexlink_hardware driver: the real rig (SRV02 + rotary flexible link, "
     "Q2-USB DAQ). Check every channel, gain and sign against your wiring first.",
     DEFAULTS, DESCRIPTIONS),
    ("driver_fake.yaml", "flexlink_hardware driver with the fake HIL card: the simulated link "
     "behind a card with the Quanser HIL API (no rig).", FAKE_DEFAULTS, DESCRIPTIONS),
]
USAGE = ("ros2 run flexlink_hardware driver --ros-args --params-file "
         "share/flexlink_hardware/config/{name}")
