"""SRV02 motor model: armature voltage ↔ load-shaft torque (Quanser SRV02 user manual).

With the geared DC motor's armature inductance neglected, the torque at the load shaft is

    τ = η_g K_g η_m k_t (V − K_g k_m ξ̇) / R_m                                  (1)

V armature voltage (V), ξ̇ load-shaft (hub) rate (rad/s), R_m armature resistance (Ω),
k_t current-torque constant (N·m/A), k_m back-EMF constant (V·s/rad), K_g gear ratio,
η_g gearbox and η_m motor efficiencies. Its inverse, the voltage that gives τ at ξ̇, is

    V = R_m τ / (η_g K_g η_m k_t) + K_g k_m ξ̇                                   (2)

The driver turns the torque it is sent into a voltage with (2) (back-EMF from the measured
rate) and clips it at the voltage limit; the torque it reports as applied is (1) of the
clipped voltage. The fake HIL card turns the voltage written to it into the plant's torque
with (1). Defaults: the SRV02 figures of issue 6 (R_m 2.6 Ω, k_t = k_m = 7.68e-3, K_g 70,
η_g 0.90, η_m 0.69): 0.128 N·m per volt at stall, 0.069 N·m·s/rad of back-EMF damping.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

from flexlink_common.validation import FromMapping, positive


@dataclass(frozen=True)
class MotorParams(FromMapping):
    """SRV02 parameters; every one a positive finite number, efficiencies in (0, 1]."""

    WHERE = "motor"

    R_m: float = 2.6  # Ω
    k_t: float = 7.68e-3  # N·m/A
    k_m: float = 7.68e-3  # V·s/rad
    K_g: float = 70.0  # gear ratio (high-gear configuration)
    eta_g: float = 0.90
    eta_m: float = 0.69

    def __post_init__(self) -> None:
        for f in fields(self):
            object.__setattr__(self, f.name, positive("motor", f.name, getattr(self, f.name)))
        for name in ("eta_g", "eta_m"):
            if getattr(self, name) > 1.0:
                raise ValueError(
                    f"motor: {name} is an efficiency and must be <= 1, got "
                    f"{name}={getattr(self, name)!r}")

    def as_dict(self) -> dict[str, float]:
        return asdict(self)

    @property
    def torque_per_volt(self) -> float:
        """η_g K_g η_m k_t / R_m (N·m/V): the stall torque per armature volt."""
        return self.eta_g * self.K_g * self.eta_m * self.k_t / self.R_m

    @property
    def back_emf_per_rate(self) -> float:
        """K_g k_m (V·s/rad): the armature voltage the back-EMF takes per rad/s of ξ̇."""
        return self.K_g * self.k_m


def torque(p: MotorParams, V: float, xi_dot: float) -> float:
    """(1): load-shaft torque (N·m) of armature voltage V at hub rate ξ̇."""
    return p.torque_per_volt * (V - p.back_emf_per_rate * xi_dot)


def voltage(p: MotorParams, tau: float, xi_dot: float) -> float:
    """(2): armature voltage (V) that gives torque τ at hub rate ξ̇ (inverse of (1))."""
    return tau / p.torque_per_volt + p.back_emf_per_rate * xi_dot


def voltage_clipped(p: MotorParams, tau: float, xi_dot: float, limit: float
                    ) -> tuple[float, bool]:
    """(2) clipped to ±limit; returns (V, whether it was clipped). Non-finite → (0, True)."""
    V = voltage(p, tau, xi_dot)
    if not math.isfinite(V):
        return 0.0, True
    if V > limit:
        return limit, True
    if V < -limit:
        return -limit, True
    return V, False
