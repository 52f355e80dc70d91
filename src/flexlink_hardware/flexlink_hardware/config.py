"""The driver's parameters: one validated tree, read from the node's ``--params-file``.

Every value is checked when the node starts; a bad one stops it (exit code 2) with a message
that names it. :data:`DEFAULTS` (nested, dotted as ROS parameters: ``safety.voltage_limit``)
is derived from the dataclasses' defaults, so there is one source for each default.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

from flexlink_common.plausibility import PlausibilityBounds
from flexlink_common.timebase import period_to_ns
from flexlink_common.validation import (
    FromMapping,
    boolean,
    integer,
    non_negative,
    positive,
)

from .fake_hil import FakeCardConfig
from .motor import MotorParams
from .safety import SafetyConfig
from .wiring import Amplifier, Channels, Encoder, Gauge, Wiring

FAKE = "fake"
STAMPS = ("run", "ros")
EXECUTORS = ("single", "events")  # as flexlink_common.node_main.EXECUTORS
MODES = ("realtime",)  # the simulated plant's mode parameter: hardware has only real time


@dataclass(frozen=True)
class DriverConfig(FromMapping):
    WHERE = "driver"
    SECTIONS = {
        "channels": Channels, "amplifier": Amplifier, "encoder": Encoder, "gauge": Gauge,
        "motor": MotorParams, "safety": SafetyConfig, "plausibility": PlausibilityBounds,
        "fake": FakeCardConfig}

    card_type: str = "q2_usb"  # HIL board type (q2_usb, q8_usb, qpid_e, ...) or "fake"
    card_id: str = "0"  # board identifier among boards of that type
    autostart: bool = True  # configure and activate at start (plain `ros2 run`)
    mode: str = "realtime"  # as the plant's parameter; "lockstep" is refused: no sim time
    duration: float = 0.0  # s of samples, then stop (0 V) and end; 0: until stopped
    min_subscribers: int = 1  # joint_states subscriptions (and a torque_applied publisher)
    #                           to wait for before the task starts; 0: start at once
    period: float = 1e-3  # s: the hardware-clocked task rate (1 kHz)
    command_wait: float = 8e-4  # s after a sample's publish to wait for its torque_applied
    samples_in_buffer: int = 500  # task buffer: how far (samples) the loop may fall behind
    stamps: str = "run"  # run: k·period from activation; ros: ROS time at activation + k·period
    velocity_cutoff_hz: float = 50.0  # filter of the ξ̇ and ċ_l differences
    status_period: float = 0.1  # s between driver_status messages (and on every event)
    samples_file: str = ""  # .npz of every sample and its timing, written at the run's end
    realtime_priority: int = 0  # SCHED_FIFO priority of the read-loop thread; 0: normal
    executor: str = "single"  # the process's (services, timers): single | events
    loop_executor: str = "events"  # the read loop's, for torque_applied: events | single
    channels: Channels = field(default_factory=Channels)
    amplifier: Amplifier = field(default_factory=Amplifier)
    encoder: Encoder = field(default_factory=Encoder)
    gauge: Gauge = field(default_factory=Gauge)
    motor: MotorParams = field(default_factory=MotorParams)
    safety: SafetyConfig = field(default_factory=SafetyConfig)
    plausibility: PlausibilityBounds = field(default_factory=PlausibilityBounds)
    fake: FakeCardConfig = field(default_factory=FakeCardConfig)

    def __post_init__(self) -> None:
        if not isinstance(self.card_type, str) or not self.card_type.strip():
            raise ValueError(f"card_type must be a board type such as q2_usb, q8_usb or "
                             f"{FAKE!r}, got card_type={self.card_type!r}")
        card_id = self.card_id
        if isinstance(card_id, int) and not isinstance(card_id, bool) and card_id >= 0:
            object.__setattr__(self, "card_id", str(card_id))
        elif not isinstance(card_id, str) or not card_id:
            raise ValueError(f"card_id must be a board identifier such as \"0\", got "
                             f"card_id={card_id!r}")
        object.__setattr__(self, "autostart", boolean("driver", "autostart", self.autostart))
        if self.mode not in MODES:
            raise ValueError(f"mode must be 'realtime' (hardware cannot run in lockstep: it "
                             f"does not wait for the graph), got mode={self.mode!r}")
        object.__setattr__(self, "duration", non_negative("driver", "duration", self.duration))
        object.__setattr__(self, "min_subscribers",
                           integer("driver", "min_subscribers", self.min_subscribers))
        period = positive("driver", "period", self.period)
        try:
            period_to_ns(period, "period")
        except ValueError as e:
            raise ValueError(f"driver: {e}") from e
        object.__setattr__(self, "period", period)
        wait = non_negative("driver", "command_wait", self.command_wait)
        if wait >= period:
            raise ValueError(f"driver: command_wait must be shorter than the period {period} "
                             f"s, got command_wait={wait!r}")
        object.__setattr__(self, "command_wait", wait)
        object.__setattr__(self, "samples_in_buffer",
                           integer("driver", "samples_in_buffer", self.samples_in_buffer,
                                   minimum=2))
        if not isinstance(self.samples_file, str):
            raise ValueError(f"samples_file must be a path (or empty), got "
                             f"samples_file={self.samples_file!r}")
        prio = integer("driver", "realtime_priority", self.realtime_priority)
        if prio > 99:
            raise ValueError(f"realtime_priority must be 0..99, got realtime_priority={prio}")
        object.__setattr__(self, "realtime_priority", prio)
        for name in ("executor", "loop_executor"):
            if getattr(self, name) not in EXECUTORS:
                raise ValueError(f"{name} must be one of {EXECUTORS}, got "
                                 f"{name}={getattr(self, name)!r}")
        if self.stamps not in STAMPS:
            raise ValueError(f"stamps must be one of {STAMPS}, got stamps={self.stamps!r}")
        for name in ("velocity_cutoff_hz", "status_period"):
            object.__setattr__(self, name, positive("driver", name, getattr(self, name)))
        if self.velocity_cutoff_hz >= 0.5 / period:
            raise ValueError(f"velocity_cutoff_hz must be below the Nyquist rate "
                             f"{0.5 / period} Hz, got {self.velocity_cutoff_hz!r}")
        amp, safety = self.amplifier, self.safety
        if safety.voltage_limit / amp.gain > amp.daq_range * (1 + 1e-12):
            raise ValueError(
                f"safety.voltage_limit = {safety.voltage_limit} V needs "
                f"{safety.voltage_limit / amp.gain:.3g} V at the DAQ with amplifier.gain = "
                f"{amp.gain}, beyond amplifier.daq_range = {amp.daq_range} V")
        stall = self.motor.torque_per_volt * safety.voltage_limit
        if safety.torque_limit > stall * (1 + 1e-9):
            raise ValueError(
                f"safety.torque_limit = {safety.torque_limit} N·m exceeds the motor's stall "
                f"torque {stall:.4g} N·m at safety.voltage_limit = {safety.voltage_limit} V")

    @property
    def is_fake(self) -> bool:
        return self.card_type == FAKE

    @property
    def period_ns(self) -> int:
        return period_to_ns(self.period)

    @property
    def n_samples(self) -> int:
        """Samples a run with ``duration`` takes (as the plant: round(duration/period)+1);
        0: unbounded."""
        return round(self.duration / self.period) + 1 if self.duration > 0 else 0

    @property
    def frequency(self) -> float:
        return 1.0 / self.period

    @property
    def wiring(self) -> Wiring:
        return Wiring(self.channels, self.amplifier, self.encoder, self.gauge)


def defaults() -> dict[str, Any]:
    """The nested defaults of every parameter (what read_parameters declares)."""
    d = asdict(DriverConfig())
    d["fake"]["link"] = dict(d["fake"]["link"])
    return d


def config_with(**changes: Any) -> DriverConfig:
    """The defaults with dotted-key changes (``safety.torque_limit=0.1``), validated."""
    d = defaults()
    for key, value in changes.items():
        node = d
        *parents, leaf = key.split(".")
        for p in parents:
            node = node[p]
        node[leaf] = value
    return DriverConfig.from_mapping(d)
