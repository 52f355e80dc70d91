"""Sensor models: what the controller is given of the plant's state.

* ideal: ξ, ξ̇, c_l, ċ_l exactly (the paper's simulation).
* rig: a Quanser-like rig. Hub encoder quantized to ``encoder_counts`` per revolution;
  ξ̇ from a first-order-filtered backward difference of the encoder. A strain gauge at the
  root measures the curvature c''(0); its voltage, with additive Gaussian noise, is
  quantized by an ADC and mapped to tip deflection through a calibration constant
  (c_l per unit root curvature of the first elastic mode, from the plant model); ċ_l from
  a filtered difference of that estimate. Noise comes from a seeded generator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, Protocol

import numpy as np

from flexlink_common.validation import FromMapping, integer, non_negative, positive

from .fd_model import Outputs

# Quanser calibrates the strain gauge as a deflection angle α ≈ 0.0606 rad/V, so the tip
# deflection is ≈ l·α per volt.
QUANSER_ALPHA_PER_VOLT = 0.0606


@dataclass(frozen=True)
class Measurement:
    """What a sensor sample carries: the four signals of joint_states."""

    xi: float
    xi_dot: float
    c_l: float
    c_l_dot: float


class Sensors(Protocol):
    kind: str

    def measure(self, y: Outputs) -> Measurement: ...

    def reset(self) -> None: ...


class IdealSensors:
    """The paper's simulation: the state's outputs, untouched."""

    kind = "ideal"

    def measure(self, y: Outputs) -> Measurement:
        return Measurement(y.xi, y.xi_dot, y.c_l, y.c_l_dot)

    def reset(self) -> None:
        pass


@dataclass(frozen=True)
class RigSensorConfig(FromMapping):
    """Parameters of the rig-like sensors (defaults: SRV02 encoder, Q2-USB 12-bit ADC)."""

    WHERE = "rig sensor parameter"

    encoder_counts: int = 4096  # counts per revolution (quadrature)
    velocity_cutoff_hz: float = 50.0  # first-order filter on the encoder difference
    gauge_m_per_volt: float = 0.419 * QUANSER_ALPHA_PER_VOLT  # tip deflection per volt
    adc_bits: int = 12
    adc_range_v: float = 10.0  # ± volts
    noise_std_v: float = 0.005
    seed: int = 0

    def __post_init__(self) -> None:
        integers = ("encoder_counts", "adc_bits", "seed")
        positive_names = ("encoder_counts", "velocity_cutoff_hz", "gauge_m_per_volt", "adc_bits",
                    "adc_range_v")
        where = "rig sensor parameter"
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in integers:
                value = integer(where, f.name, value, minimum=0 if f.name == "seed" else 1)
            elif f.name in positive_names:
                value = positive(where, f.name, value)
            else:
                value = non_negative(where, f.name, value)
            object.__setattr__(self, f.name, value)


def _math(x: Any) -> Any:
    """numpy for arrays over a batch, math for one sample's floats."""
    return np if isinstance(x, np.ndarray) else math


def encoder_reading(xi: Any, count: Any) -> Any:
    """Hub angle as the encoder reports it: whole counts of ``count`` rad (floats or arrays)."""
    return _math(xi).floor(xi / count + 0.5) * count


def gauge_reading(curvature_root: Any, calibration: Any, m_per_volt: Any, noise_v: Any,
                  adc_range_v: Any, adc_step: Any) -> Any:
    """Strain-gauge voltage for a root curvature, plus noise (V), clipped to the ADC's range
    and quantized to its step (floats or arrays over a batch)."""
    volts = calibration * curvature_root / m_per_volt + noise_v
    if isinstance(volts, np.ndarray):
        volts = np.minimum(np.maximum(volts, -adc_range_v), adc_range_v - adc_step)
    else:
        volts = min(max(volts, -adc_range_v), adc_range_v - adc_step)
    return _math(volts).floor(volts / adc_step + 0.5) * adc_step


class FilteredDifference:
    """ẏ ≈ first-order low-pass of (y_k − y_{k−1})/h (backward Euler of ω_c/(s+ω_c)·s).

    y may be a float or an array over a batch (cutoff_hz then a float or an array)."""

    def __init__(self, h: float, cutoff_hz: Any) -> None:
        wc = 2 * math.pi * cutoff_hz
        self.h = h
        self.alpha = wc * h / (1 + wc * h)
        self.reset()

    def reset(self) -> None:
        self._last: float | None = None
        self._rate = 0.0

    def peek(self, y: Any) -> Any:
        """The rate a next sample y would give, without taking it."""
        if self._last is None:
            return self._rate
        raw = (y - self._last) / self.h
        return self._rate + self.alpha * (raw - self._rate)

    def __call__(self, y: Any) -> Any:
        self._rate = self.peek(y)
        self._last = y
        return self._rate


class RigSensors:
    """Encoder + strain gauge, as on the Quanser rotary flexible link."""

    kind = "rig"

    def __init__(self, h: float, tip_per_root_curvature: float,
                 config: RigSensorConfig | None = None) -> None:
        if not math.isfinite(tip_per_root_curvature) or tip_per_root_curvature == 0:
            raise ValueError("strain-gauge calibration constant must be finite and non-zero")
        self.config = config if config is not None else RigSensorConfig()
        self.h = h
        self.calibration = tip_per_root_curvature  # c_l per unit c''(0), first mode
        c = self.config
        self.count = 2 * math.pi / c.encoder_counts
        self.adc_step = 2 * c.adc_range_v / 2**c.adc_bits
        self._xi_rate = FilteredDifference(h, c.velocity_cutoff_hz)
        self._tip_rate = FilteredDifference(h, c.velocity_cutoff_hz)
        self.reset()

    def reset(self) -> None:
        self.rng = np.random.default_rng(self.config.seed)
        self._xi_rate.reset()
        self._tip_rate.reset()

    def encoder(self, xi: float) -> float:
        """Hub angle as the encoder reports it (whole counts)."""
        return encoder_reading(xi, self.count)

    def gauge_volts(self, curvature_root: float) -> float:
        """Strain-gauge voltage for a root curvature, with noise, clipped and quantized."""
        c = self.config
        return gauge_reading(curvature_root, self.calibration, c.gauge_m_per_volt,
                             c.noise_std_v * self.rng.standard_normal(), c.adc_range_v,
                             self.adc_step)

    def measure(self, y: Outputs) -> Measurement:
        xi = self.encoder(y.xi)
        c_l = self.gauge_volts(y.curvature_root) * self.config.gauge_m_per_volt
        return Measurement(xi, self._xi_rate(xi), c_l, self._tip_rate(c_l))
