"""Controller gains: one dataclass per controller, whose defaults are the paper's values.

The defaults live only in the dataclasses below (the controller node's parameter file is
written from them at build time). validate_gains() is the single gate for user values.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from typing import ClassVar

import numpy as np

from flexlink_common.validation import check_keys, non_negative, positive, real, real_vector
from flexlink_control.projection import Box

OMEGA_LEAKS = ("zero", "initial")


@dataclass(frozen=True)
class _Gains:
    """Field checks driven by class-level lists; subclasses add their own in _check()."""

    NAME: ClassVar[str] = ""
    POSITIVE: ClassVar[tuple[str, ...]] = ()
    NON_NEGATIVE: ClassVar[tuple[str, ...]] = ()
    VECTORS: ClassVar[tuple[str, ...]] = ()
    OTHER: ClassVar[tuple[str, ...]] = ()  # checked by _check() alone

    def __post_init__(self) -> None:
        where = f"gains {self.NAME}"
        for f in fields(self):
            key, value = f.name, getattr(self, f.name)
            if key in self.OTHER:
                continue
            if key in self.VECTORS:
                value = real_vector(where, key, value, 4)
            elif key in self.POSITIVE:
                value = positive(where, key, value)
            elif key in self.NON_NEGATIVE:
                value = non_negative(where, key, value)
            else:
                value = real(where, key, value)
            object.__setattr__(self, key, value)
        self._check(where)

    def _check(self, where: str) -> None:
        """Cross-field checks."""


def _check_bound(where: str, key: str, initial: float, upper: float) -> None:
    """An adaptive state's initial value must lie in its bounds [0, upper]."""
    if initial > upper:
        raise ValueError(f"{where}: {key}0={initial!r} exceeds {key}_max={upper!r}")


@dataclass(frozen=True)
class DiftcGains(_Gains):
    """DIFTC (19)-(24), section 5; rho_h, Gamma_sigma, omega_leak are [choice] parameters."""

    NAME: ClassVar[str] = "diftc"
    POSITIVE: ClassVar[tuple[str, ...]] = (
        "eta", "delta", "gamma", "k_xi", "r", "k", "k1", "phi_aleph", "phi_omega",
        "omega_hat0", "rho_h", "I", "omega_hat_max", "aleph_hat_max",
    )  # fmt: skip
    NON_NEGATIVE: ClassVar[tuple[str, ...]] = ("aleph_hat0", "T")
    VECTORS: ClassVar[tuple[str, ...]] = ("sigma_hat0", "Omega_lower", "Omega_upper")
    OTHER: ClassVar[tuple[str, ...]] = ("Gamma_sigma", "omega_leak")

    eta: float = 1.0
    delta: float = 0.05
    gamma: float = 0.8
    k_xi: float = 4.5
    r: float = 0.17
    k: float = 1.0
    k1: float = 0.2
    phi_aleph: float = 0.1
    phi_omega: float = 0.1
    sigma_hat0: tuple[float, ...] = (1.1, 0.22, 1.2, -0.23)
    aleph_hat0: float = 0.3
    omega_hat0: float = 1.0
    Omega_lower: tuple[float, ...] = (0.8, 0.17, 0.8, -0.25)
    Omega_upper: tuple[float, ...] = (1.2, 0.23, 1.2, -0.18)
    rho_h: float = 50.0
    Gamma_sigma: float | tuple[float, ...] = 0.1
    omega_leak: str = "zero"
    T: float = 0.01
    I: float = 0.0038
    omega_hat_max: float = 5.0
    aleph_hat_max: float = 5.0

    def _check(self, where: str) -> None:
        _check_bound(where, "omega_hat", self.omega_hat0, self.omega_hat_max)
        _check_bound(where, "aleph_hat", self.aleph_hat0, self.aleph_hat_max)
        g = self.Gamma_sigma
        if isinstance(g, (list, tuple, np.ndarray)):
            g = real_vector(where, "Gamma_sigma", g, 4)
            for i, gi in enumerate(g):
                positive(where, f"Gamma_sigma[{i}]", gi)
        else:
            g = positive(where, "Gamma_sigma", g)
        object.__setattr__(self, "Gamma_sigma", g)
        if self.omega_leak not in OMEGA_LEAKS:
            raise ValueError(
                f"{where}: omega_leak must be one of {', '.join(OMEGA_LEAKS)}, "
                f"got omega_leak={self.omega_leak!r}"
            )
        try:
            box = self.Omega
        except ValueError as err:
            raise ValueError(f"{where}: Omega_lower/Omega_upper: {err}") from None
        if not box.contains(self.sigma_hat0):
            raise ValueError(
                f"{where}: sigma_hat0={list(self.sigma_hat0)} is outside Omega "
                f"[{list(box.lower)}, {list(box.upper)}]"
            )

    @property
    def Omega(self) -> Box:
        """The box Omega of (24)."""
        return Box(self.Omega_lower, self.Omega_upper)

    @property
    def Gamma_diag(self) -> np.ndarray:
        """Diagonal of Gamma_sigma as a 4-vector."""
        return np.broadcast_to(np.asarray(self.Gamma_sigma, dtype=float), (4,)).copy()


@dataclass(frozen=True)
class PdcGains(_Gains):
    """PDC, section 6."""

    NAME: ClassVar[str] = "pdc"
    POSITIVE: ClassVar[tuple[str, ...]] = ("k_d", "k_p")

    k_d: float = 2.0
    k_p: float = 8.0


@dataclass(frozen=True)
class BcGains(_Gains):
    """BC, section 6."""

    NAME: ClassVar[str] = "bc"
    POSITIVE: ClassVar[tuple[str, ...]] = ("k", "k1", "delta", "k_xi", "eta", "I")
    NON_NEGATIVE: ClassVar[tuple[str, ...]] = ("T",)

    k: float = 0.09
    k1: float = 0.1
    delta: float = 0.05
    k_xi: float = 5.0
    eta: float = 1.0
    T: float = 0.01
    I: float = 0.0038


@dataclass(frozen=True)
class FtcGains(BcGains):
    """FTC, section 6: BC's gains plus the omega_hat law."""

    NAME: ClassVar[str] = "ftc"
    POSITIVE: ClassVar[tuple[str, ...]] = (*BcGains.POSITIVE, "phi_omega", "omega_hat0",
                                           "omega_hat_max")

    phi_omega: float = 0.1
    omega_hat0: float = 1.0
    omega_hat_max: float = 5.0

    def _check(self, where: str) -> None:
        _check_bound(where, "omega_hat", self.omega_hat0, self.omega_hat_max)


GAINS: dict[str, type[_Gains]] = {
    "diftc": DiftcGains,
    "pdc": PdcGains,
    "bc": BcGains,
    "ftc": FtcGains,
}


def gains_class(name: str) -> type[_Gains]:
    """The gains dataclass of a controller; an unknown name is refused, naming the allowed."""
    if name not in GAINS:
        raise ValueError(f"unknown controller {name!r} (allowed: {', '.join(GAINS)})")
    return GAINS[name]


def validate_gains(name: str, values: Mapping) -> _Gains:
    """Check values (any subset of the controller's keys; the rest default) and build them.

    Refuses unknown keys, non-numbers, non-finite values, non-positive gains that must be
    positive, an empty or inverted Omega, sigma_hat0 outside Omega: each message names the key.
    """
    cls = gains_class(name)
    check_keys(f"gains {name}", values, (f.name for f in fields(cls)))
    return cls(**values)


def to_dict(gains: _Gains) -> dict:
    """Plain-Python form (lists for vectors), as in the parameter file."""
    return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(gains).items()}
