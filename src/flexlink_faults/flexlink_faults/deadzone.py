"""Actuator dead-zone (5) and its linear parameterization sigma (model.md section 2).

This module is the one place that fixes the layout of sigma = [d_r, d_r rho_r, d_l, d_l rho_l]
and of the matching regressor; the controller's smooth inverse imports both from here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from flexlink_common.validation import positive, real

SIGMA_NAMES = ("d_r", "d_r*rho_r", "d_l", "d_l*rho_l")


def sigma_vector(d_r: float, rho_r: float, d_l: float, rho_l: float) -> np.ndarray:
    """sigma = [d_r, d_r rho_r, d_l, d_l rho_l]^T (section 2)."""
    return np.array([d_r, d_r * rho_r, d_l, d_l * rho_l], dtype=float)


def regressor(u: float, s_r: float, s_l: float) -> tuple[float, float, float, float]:
    """[s_r u, -s_r, s_l u, -s_l]^T, so that U = sigma^T regressor (section 2).

    With the step indicators sigma_r, sigma_l this is the exact dead-zone; with the smooth
    indicators Sigma_r(u), Sigma_l(u) it is the controller's zeta_hat (section 3).
    A tuple of floats: it is evaluated once per control sample, where numpy's per-call
    overhead on a 4-vector would cost more than the arithmetic.
    """
    return (s_r * u, -s_r, s_l * u, -s_l)


def dead_zone(u: Any, d_r: Any, d_l: Any, rho_r: Any, rho_l: Any) -> Any:
    """(5): d_r (u - rho_r) if u >= rho_r, 0 inside (rho_l, rho_r), d_l (u - rho_l) below.

    On floats, or on numpy arrays over a batch (each member its own slopes and breakpoints;
    d = 1, rho = 0 is the identity, a member without a dead-zone). A NaN command passes
    through as NaN (it is never silently turned into 0).
    """
    if isinstance(u, np.ndarray):
        inside = np.where(np.isnan(u), math.nan, 0.0)
        return np.where(u >= rho_r, d_r * (u - rho_r),
                        np.where(u <= rho_l, d_l * (u - rho_l), inside))
    if u >= rho_r:
        return d_r * (u - rho_r)
    if u <= rho_l:
        return d_l * (u - rho_l)
    return math.nan if math.isnan(u) else 0.0


@dataclass(frozen=True)
class DeadZone:
    """Non-symmetric dead-zone U = D(u) with slopes d_r, d_l and breakpoints rho_l < 0 < rho_r."""

    d_r: float = 1.0
    d_l: float = 1.1
    rho_r: float = 0.2
    rho_l: float = -0.2

    def __post_init__(self) -> None:
        for f in fields(self):
            object.__setattr__(self, f.name, real("DeadZone", f.name, getattr(self, f.name)))
        positive("DeadZone", "d_r", self.d_r)
        positive("DeadZone", "d_l", self.d_l)
        if not self.rho_r > 0.0:
            raise ValueError(f"DeadZone: rho_r must be > 0, got rho_r={self.rho_r!r}")
        if not self.rho_l < 0.0:
            raise ValueError(f"DeadZone: rho_l must be < 0, got rho_l={self.rho_l!r}")

    def __call__(self, u: float) -> float:
        """(5), see :func:`dead_zone`."""
        return dead_zone(u, self.d_r, self.d_l, self.rho_r, self.rho_l)

    @property
    def sigma(self) -> np.ndarray:
        """The parameter vector sigma of section 2."""
        return sigma_vector(self.d_r, self.rho_r, self.d_l, self.rho_l)

    def regressor(self, u: float) -> tuple[float, float, float, float]:
        """The exact regressor with step indicators: D(u) = sigma^T regressor(u)."""
        return regressor(u, float(u >= self.rho_r), float(u <= self.rho_l))
