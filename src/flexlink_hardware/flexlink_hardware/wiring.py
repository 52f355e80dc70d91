"""How the rig is wired: channels, amplifier, encoder, strain gauge, and the unit conversions.

Each conversion is written once here and used both ways: the driver turns card readings into
SI (counts → ξ, gauge volts → c_l) and a motor voltage into the DAQ output; the fake HIL card
does the inverse to produce those readings from the simulated link.

    ξ   = s_e · counts · 2π / N                    N counts per revolution (quadrature)
    c_l = s_g · (v_gauge − v_offset) · l · α       α rad/V (Quanser: 0.0606), l link length
    v_daq = s_a · V_motor / G                      G amplifier gain, s_a its sign
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import Any

from flexlink_common.validation import FromMapping, integer, positive

# Quanser calibrates the strain gauge as a deflection angle α per volt (tip ≈ l·α)
from flexlink_sim.sensors import QUANSER_ALPHA_PER_VOLT

MAX_CHANNEL = 63


def _sign(where: str, name: str, value: object) -> int:
    if isinstance(value, bool) or value not in (1, -1):
        raise ValueError(f"{where}: {name} must be 1 or -1, got {name}={value!r}")
    return int(value)


def _channel(where: str, name: str, value: object, allow_none: bool = False) -> int:
    minimum = -1 if allow_none else 0
    v = integer(where, name, value, minimum=minimum)
    if v > MAX_CHANNEL:
        raise ValueError(f"{where}: {name} must be <= {MAX_CHANNEL}, got {name}={value!r}")
    return v


@dataclass(frozen=True)
class Channels(FromMapping):
    """Card channels (zero-based). amplifier_enable: digital output enabling the amplifier,
    -1 if the amplifier has no enable line (VoltPAQ on a Q2-USB)."""

    WHERE = "channels"

    motor_output: int = 0  # analog output → amplifier → SRV02 motor
    gauge_input: int = 0  # analog input ← strain-gauge conditioner
    encoder_input: int = 0  # encoder input ← SRV02 load-shaft encoder
    amplifier_enable: int = -1

    def __post_init__(self) -> None:
        for f in fields(self):
            object.__setattr__(self, f.name, _channel(
                "channels", f.name, getattr(self, f.name), f.name == "amplifier_enable"))


@dataclass(frozen=True)
class Amplifier(FromMapping):
    """Power amplifier between the DAQ's analog output and the motor."""

    WHERE = "amplifier"

    gain: float = 1.0  # V at the motor per V at the DAQ (VoltPAQ-X1: 1 or 3)
    sign: int = 1  # -1 if positive DAQ volts turn the hub negative
    daq_range: float = 10.0  # ± V the DAQ's analog output can produce

    def __post_init__(self) -> None:
        object.__setattr__(self, "gain", positive("amplifier", "gain", self.gain))
        object.__setattr__(self, "sign", _sign("amplifier", "sign", self.sign))
        object.__setattr__(self, "daq_range",
                           positive("amplifier", "daq_range", self.daq_range))

    def daq_volts(self, motor_volts: float) -> float:
        """DAQ output that puts motor_volts on the armature."""
        return self.sign * motor_volts / self.gain

    def motor_volts(self, daq_volts: float) -> float:
        """Armature voltage for a DAQ output (the amplifier's own saturation not modelled)."""
        return self.sign * self.gain * daq_volts


@dataclass(frozen=True)
class Encoder(FromMapping):
    """SRV02 load-shaft encoder: 4096 counts/rev in quadrature (8192: high-resolution)."""

    WHERE = "encoder"

    counts_per_rev: int = 4096
    sign: int = 1

    def __post_init__(self) -> None:
        object.__setattr__(self, "counts_per_rev",
                           integer("encoder", "counts_per_rev", self.counts_per_rev, minimum=1))
        object.__setattr__(self, "sign", _sign("encoder", "sign", self.sign))

    @property
    def rad_per_count(self) -> float:
        return 2.0 * math.pi / self.counts_per_rev

    def angle(self, counts: int) -> float:
        """Hub angle ξ (rad) of an encoder count."""
        return self.sign * counts * self.rad_per_count

    def counts(self, xi: float) -> int:
        """The whole count an encoder reports at hub angle ξ (the inverse of :meth:`angle`)."""
        return self.sign * math.floor(xi / self.rad_per_count + 0.5)


@dataclass(frozen=True)
class Gauge(FromMapping):
    """Strain gauge at the link root, calibrated as a deflection angle α per volt.

    The offset is measured at configure (``offset_samples`` readings with the link at rest);
    an offset beyond ``max_offset`` volts (a link that is not at rest, a gauge not wired or
    not balanced) refuses to configure.
    """

    WHERE = "gauge"

    rad_per_volt: float = QUANSER_ALPHA_PER_VOLT
    link_length: float = 0.419  # m (tip deflection ≈ l·α)
    sign: int = 1
    offset_samples: int = 200
    max_offset: float = 2.0  # V

    def __post_init__(self) -> None:
        for name in ("rad_per_volt", "link_length", "max_offset"):
            object.__setattr__(self, name, positive("gauge", name, getattr(self, name)))
        object.__setattr__(self, "sign", _sign("gauge", "sign", self.sign))
        object.__setattr__(self, "offset_samples",
                           integer("gauge", "offset_samples", self.offset_samples, minimum=1))

    @property
    def m_per_volt(self) -> float:
        """Tip deflection per gauge volt, l·α (m/V)."""
        return self.link_length * self.rad_per_volt

    def deflection(self, volts: float, offset: float) -> float:
        """Tip deflection c_l (m) of a gauge reading, offset removed."""
        return self.sign * (volts - offset) * self.m_per_volt

    def volts(self, c_l: float, offset: float) -> float:
        """The gauge reading for a tip deflection (the inverse of :meth:`deflection`)."""
        return self.sign * c_l / self.m_per_volt + offset


@dataclass(frozen=True)
class Wiring:
    channels: Channels
    amplifier: Amplifier
    encoder: Encoder
    gauge: Gauge

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)
