"""One tick of the driver, without I/O: card readings in, DAQ voltage and a sample out.

    sample k:  counts_k, v_k     the card's hardware-clocked task read (returns at t_k)
               m_k = measure(counts_k, v_k)       ξ, ξ̇, c_l, ċ_l (SI, offset removed)
               [the node publishes joint_states(t_k, m_k, ϖ being applied)]
               [it waits, at most command_wait, for the torque_applied stamped t_k]
               a_k = actuate(now, m_k)            safety, then torque → voltage
               [the node writes a_k.daq_volts: held until the next write]

torque_applied goes through :class:`flexlink_common.torque_hold.TorqueHold`, the simulated
plant's own rule for what a real-time tick applies: the answer to sample k if it came in
time (on time), else the latest one (late); nothing fresh for the watchdog time → 0; every
value sanitized (:func:`flexlink_sim.plant.sanitize_torque`: non-finite → 0, beyond the
torque limit → clipped) before it is held. On the rig the safe "zero" is 0 V: before the
first command, while the watchdog is tripped, and while a trip is latched, the driver
writes 0 V (the torque it reports is then the back-EMF brake of the motor model).

The rates ξ̇ and ċ_l come from the same filtered difference the simulated rig sensors use
(:class:`flexlink_sim.sensors.FilteredDifference`). The torque reported as applied is the
motor model's torque of the voltage actually written (a clipped voltage shows).
"""

from __future__ import annotations

from dataclasses import dataclass

from flexlink_common.plausibility import Plausibility, PlausibilityBounds
from flexlink_common.torque_hold import TorqueHold
from flexlink_sim.plant import sanitize_torque
from flexlink_sim.sensors import FilteredDifference, Measurement

from . import motor
from .motor import MotorParams
from .safety import SafetyConfig, TripLatch, limit_violation
from .wiring import Wiring

MODES = ("drive", "waiting", "watchdog", "tripped", "implausible")


@dataclass(frozen=True)
class Actuation:
    daq_volts: float  # what to write to the card's analog output
    motor_volts: float  # the armature voltage that gives
    torque: float  # load-shaft torque of motor_volts at the measured rate (model)
    mode: str  # one of MODES
    on_time: bool  # the torque answering this sample had arrived


@dataclass(frozen=True)
class Event:
    """Something the node must log and publish: kind is one of trip, watchdog,
    voltage_clipped, implausible."""

    kind: str
    detail: str


class DriverCore:
    """Measurement, safety and the torque → voltage conversion for one card session.

    Not thread-safe: the node calls :meth:`receive` (executor thread) and :meth:`actuate`
    (read-loop thread) under one lock.
    """

    def __init__(self, wiring: Wiring, motor_params: MotorParams, safety: SafetyConfig,
                 period_ns: int, velocity_cutoff_hz: float,
                 plausibility: PlausibilityBounds | None = None) -> None:
        self.wiring = wiring
        self.plausibility = Plausibility(plausibility or PlausibilityBounds(), period_ns)
        self.motor = motor_params
        self.safety = safety
        self.period_ns = int(period_ns)
        h = self.period_ns / 1e9
        self._xi_rate = FilteredDifference(h, velocity_cutoff_hz)
        self._tip_rate = FilteredDifference(h, velocity_cutoff_hz)
        self._watchdog_ns = round(safety.watchdog_timeout * 1e9)
        self._hold_samples = max(1, round(safety.reset_hold * 1e9 / self.period_ns))
        self.latch = TripLatch()
        self.start(0.0, 0)

    def start(self, gauge_offset: float, now_ns: int) -> None:
        """A new run (activate, the task's sample 0 at ``now_ns``): filters, the torque
        hold and counters reset; a latched trip stays latched."""
        self.gauge_offset = float(gauge_offset)
        self._xi_rate.reset()
        self._tip_rate.reset()
        self.hold = TorqueHold(lambda v: sanitize_torque(v, self.safety.torque_limit),
                               self._watchdog_ns)
        self.hold.start(now_ns)
        self.k = 0
        self.applied = 0.0  # torque being applied (what the next sample reports)
        self.volts = 0.0
        self.voltage_clipped = 0
        self.refused_why = ""  # why the current sample is implausible ("" if it is not)
        self.plausibility.reset()
        self.last: Measurement | None = None
        # a trip carried over from the last run must hold again from this run's start
        self._outside_k: int | None = -1 if self.latch.tripped else None

    # -- measurement ----------------------------------------------------------------------
    def measure(self, counts: int, gauge_volts: float) -> Measurement:
        """The sample's measurement, checked for plausibility: an implausible one (an encoder
        glitch) sets ``refused_why`` and leaves the rate filters as they were."""
        w = self.wiring
        xi = w.encoder.angle(int(counts))
        c_l = w.gauge.deflection(float(gauge_volts), self.gauge_offset)
        m = Measurement(xi, self._xi_rate.peek(xi), c_l, self._tip_rate.peek(c_l))
        self.refused_why = self.plausibility.check(self.t_ns(), m.xi, m.xi_dot, m.c_l)
        if not self.refused_why:
            self._xi_rate(xi)
            self._tip_rate(c_l)
        return m

    def t_ns(self, k: int | None = None) -> int:
        """Run time of sample k (default: the current one), k·period."""
        return (self.k if k is None else k) * self.period_ns

    # -- commands -------------------------------------------------------------------------
    def receive(self, t_ns: int, value: float, now_ns: int) -> tuple[str, bool]:
        """A torque_applied (stamp in run time); returns (status, watchdog recovered).
        A stamp after the current sample's, or negative, is refused (TorqueHold)."""
        return self.hold.receive(t_ns, value, now_ns, self.t_ns())

    def answered(self) -> bool:
        """Has the torque answering the current sample arrived?"""
        return self.hold.stamp_ns is not None and self.hold.stamp_ns >= self.t_ns()

    # -- actuation ------------------------------------------------------------------------
    def actuate(self, now_ns: int, m: Measurement) -> tuple[Actuation, list[Event]]:
        """The voltage to hold from now until the next sample's write, and what to report."""
        events: list[Event] = []
        self.last = m
        violation = limit_violation(self.safety, m.xi, m.c_l)
        p = self.plausibility
        if self.refused_why:
            if p.consecutive >= self.safety.implausible_trip:
                violation = ("implausible", f"{p.consecutive} implausible samples in a row "
                             f"(last: {self.refused_why})")
            elif p.refused == 1 or p.refused % 1000 == 0:
                events.append(Event("implausible", f"implausible sample refused "
                                    f"({self.refused_why}): 0 V for its period, not published "
                                    f"({p.refused} so far)"))
        if violation is not None:
            self._outside_k = self.k
            if self.latch.trip(*violation):
                events.append(Event("trip", f"TRIPPED ({violation[0]}): {violation[1]}; "
                                    "0 V until reset_trip"))
        tick = self.hold.tick(self.t_ns(), now_ns)
        if tick.tripped:
            events.append(Event("watchdog", f"watchdog: no torque_applied for more than "
                                f"{self.safety.watchdog_timeout} s; writing 0 V until "
                                "commands return"))
        if self.latch.tripped:
            a = self._zero("tripped", m, tick.on_time)
        elif self.refused_why:
            a = self._zero("implausible", m, tick.on_time)
        elif self.hold.tripped:
            a = self._zero("watchdog", m, tick.on_time)
        elif self.hold.stamp_ns is None:
            a = self._zero("waiting", m, tick.on_time)
        else:
            V, clipped = motor.voltage_clipped(self.motor, tick.varpi, m.xi_dot,
                                               self.safety.voltage_limit)
            if clipped:
                self.voltage_clipped += 1
                if self.voltage_clipped == 1 or self.voltage_clipped % 1000 == 0:
                    events.append(Event("voltage_clipped",
                                        f"motor voltage for {tick.varpi:.4g} N·m at "
                                        f"{m.xi_dot:.3g} rad/s clipped to ±"
                                        f"{self.safety.voltage_limit} V "
                                        f"({self.voltage_clipped} so far)"))
            a = Actuation(self.wiring.amplifier.daq_volts(V), V,
                          motor.torque(self.motor, V, m.xi_dot), "drive", tick.on_time)
        self.k += 1
        self.applied, self.volts = a.torque, a.motor_volts
        return a, events

    def _zero(self, mode: str, m: Measurement, on_time: bool) -> Actuation:
        return Actuation(0.0, 0.0, motor.torque(self.motor, 0.0, m.xi_dot), mode, on_time)

    # -- trip reset -----------------------------------------------------------------------
    def reset_trip(self) -> tuple[bool, str]:
        """Clear a latched trip if every measurement of the last reset_hold s was inside the
        limits (and there has been one since the trip)."""
        if not self.latch.tripped:
            return True, "not tripped"
        hold = self.safety.reset_hold
        if self.last is None or self._outside_k is None:
            return False, "refused: no measurement since the trip"
        since = self.k - 1 - self._outside_k
        if since < self._hold_samples:
            violation = limit_violation(self.safety, self.last.xi, self.last.c_l)
            now = f"now: {violation[1]}" if violation else (
                f"last outside {since * self.period_ns / 1e9:.3f} s ago")
            return False, (f"refused: the measurement must stay inside the limits for "
                           f"reset_hold = {hold} s ({now})")
        reason = self.latch.reason
        self.latch.reset()
        return True, f"trip ({reason}) reset"

    # -- status ---------------------------------------------------------------------------
    def status_values(self) -> dict[str, float]:
        """driver_status: flags and counters as (name, value) pairs."""
        latch, c = self.latch, self.hold.counts
        values = {
            "tripped": float(latch.tripped),
            "watchdog": float(self.hold.tripped or self.hold.stamp_ns is None),
            "motor_volts": self.volts,
            "torque_applied": self.applied,
            "gauge_offset": self.gauge_offset,
            "samples": float(self.k),
            "on_time": float(c["on_time"]),
            "late": float(c["late"]),
            "stale": float(c["stale"]),
            "torque_clipped": float(c["clipped"]),
            "torque_nonfinite": float(c["nonfinite"]),
            "voltage_clipped": float(self.voltage_clipped),
            "watchdog_trips": float(c["trips"]),
            "trips": float(latch.count),
            "implausible": float(self.plausibility.refused),
        }
        for reason in ("deflection", "angle", "nonfinite", "implausible"):
            values[f"trip_{reason}"] = float(latch.tripped and latch.reason == reason)
        return values


class SamplePhase:
    """When sample k was due on time.monotonic_ns, from the reads themselves.

    A hardware-clocked read never returns before its sample is taken, so the smallest
    read_ns − k·period seen is the task clock's phase (plus the least read latency); it
    relaxes by ``relax_ns`` per sample so a card clock slower than the host's is followed.
    """

    def __init__(self, period_ns: int, relax_ns: int = 1000) -> None:
        self.period_ns = period_ns
        self.relax_ns = relax_ns
        self.offset: int | None = None

    def due(self, k: int, read_ns: int) -> int:
        offset = read_ns - k * self.period_ns
        if self.offset is None or offset < self.offset + self.relax_ns:
            self.offset = offset
        else:
            self.offset += self.relax_ns
        return self.offset + k * self.period_ns
