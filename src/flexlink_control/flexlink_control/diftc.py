"""DIFTC, the dead-zone inverse fault-tolerant boundary controller (19)-(24), model.md section 5.

Per sample k: xi_e, U_b, iota and U_d (19) from the states at k, u from the smooth inverse
(10) with sigma_hat(k), limited to the actuator's range; the rates of omega_hat (22),
aleph_hat (23), sigma_hat (24) at k. The states advance to the next sample by an Euler step
over the time to it, each projected onto its bounds.

The law is written once, in step functions that serve one float (ops.SCALAR) and numpy arrays
of B members (ops.ARRAY) alike; the DIFTC class calls them for one member:

    c = diftc_coeffs(gains, u_max)               # DiftcCoeffs (fields floats or arrays)
    x = diftc_initial(gains)                     # DiftcState
    u, x_next, signals = diftc_step(c, xi_d, x, xi, xi_dot, c_l, h, ops)
    # = diftc_output(c, xi_d, x, xi, xi_dot, c_l, ops) -> (u, rates, signals)
    #   then diftc_advance(c, x, rates, h, ops) -> x_next

A sample whose arithmetic goes non-finite inside the law gives u = 0 and zero rates (the
states hold), with signals["fault"] = 1.0 (0.0 otherwise).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from flexlink_control.adaptive import (
    aleph_hat_rate,
    bounded_step,
    omega_hat_rate,
    sigma_hat_update,
)
from flexlink_control.base import ControllerBase, Sample
from flexlink_control.boundary import boundary_signal, tracking_error
from flexlink_control.gains import DiftcGains
from flexlink_control.inverse import inverse, zeta_hat
from flexlink_control.ops import SCALAR


def iota(g: Any, U_b: Any, xi_e: Any, xi_dot: Any, c_l: Any, aleph_hat: Any,
         ops: Any = SCALAR) -> Any:
    """Gain of (19): iota = k + [T c_l^2 + (k1 + I delta) xi_dot^2 + k_xi xi_e^2] / (4 gamma)
    + aleph_hat^2 / sqrt(U_b^2 aleph_hat^2 + r^2).

    Squares are products (inf on overflow, never an OverflowError)."""
    quadratic = g.T * (c_l * c_l) + (g.k1 + g.I * g.delta) * (xi_dot * xi_dot) \
        + g.k_xi * (xi_e * xi_e)
    a2 = aleph_hat * aleph_hat
    robust = a2 / ops.sqrt((U_b * U_b) * a2 + g.r * g.r)
    return g.k + quadratic / (4.0 * g.gamma) + robust


def desired_torque(omega_hat: Any, iota: Any, U_b: Any) -> Any:
    """(19): U_d = -omega_hat theta with theta = iota U_b."""
    return -omega_hat * iota * U_b


class DiftcCoeffs(NamedTuple):
    """What diftc_step reads: the gains, the states' bounds and the actuator's range.

    Every field may be a float or an array that broadcasts against the batch."""

    eta: Any
    delta: Any
    gamma: Any
    k_xi: Any
    r: Any
    k: Any
    k1: Any
    phi_aleph: Any
    phi_omega: Any
    rho_h: Any
    T: Any
    I: Any
    Gamma: tuple  # diagonal of Gamma_sigma, 4 entries
    lower: tuple  # Omega, 4 entries
    upper: tuple
    omega_rest: Any  # 0 as (22) is written, omega_hat(0) in the Lemma 1 form
    omega_hat_max: Any
    aleph_hat_max: Any
    u_max: Any  # N m: u is limited to [-u_max, u_max]


class DiftcState(NamedTuple):
    """omega_hat, aleph_hat and sigma_hat (4 entries): floats or arrays of B."""

    omega_hat: Any
    aleph_hat: Any
    sigma_hat: tuple


def diftc_coeffs(g: DiftcGains, u_max: float) -> DiftcCoeffs:
    """The coefficients of one member from validated gains."""
    return DiftcCoeffs(
        eta=g.eta, delta=g.delta, gamma=g.gamma, k_xi=g.k_xi, r=g.r, k=g.k, k1=g.k1,
        phi_aleph=g.phi_aleph, phi_omega=g.phi_omega, rho_h=g.rho_h, T=g.T, I=g.I,
        Gamma=tuple(float(v) for v in g.Gamma_diag), lower=tuple(g.Omega.lower),
        upper=tuple(g.Omega.upper),
        omega_rest=g.omega_hat0 if g.omega_leak == "initial" else 0.0,
        omega_hat_max=g.omega_hat_max, aleph_hat_max=g.aleph_hat_max, u_max=float(u_max))


def diftc_initial(g: DiftcGains) -> DiftcState:
    """omega_hat0, aleph_hat0, sigma_hat0."""
    return DiftcState(g.omega_hat0, g.aleph_hat0, tuple(float(v) for v in g.sigma_hat0))


def diftc_output(c: DiftcCoeffs, xi_d: Any, x: DiftcState, xi: Any, xi_dot: Any, c_l: Any,
                 ops: Any = SCALAR) -> tuple[Any, DiftcState, dict[str, Any]]:
    """(19), (10) and the right-hand sides of (22)-(24) at one sample: (u, rates, signals).

    rates is a DiftcState of d/dt (sigma_hat's before the projection, which diftc_advance
    applies). u is limited to [-u_max, u_max]; a non-finite u or rate gives u = 0, zero rates
    and signals["fault"] = 1.0."""
    omega_hat, aleph_hat, sigma_hat = x
    xi_e = tracking_error(xi, xi_d)
    U_b = boundary_signal(xi_dot, xi_e, c.eta, c.delta)
    iota_k = iota(c, U_b, xi_e, xi_dot, c_l, aleph_hat, ops)
    U_d = desired_torque(omega_hat, iota_k, U_b)
    u = inverse(U_d, sigma_hat, c.rho_h, ops)
    r_omega = omega_hat_rate(omega_hat, iota_k * U_b, U_b, c.phi_omega, c.omega_rest)
    r_aleph = aleph_hat_rate(aleph_hat, U_b, c.phi_aleph, ops)
    r_sigma = sigma_hat_update(U_b, zeta_hat(u, c.rho_h, ops), c.Gamma)
    ok = ops.isfinite(u + r_omega + r_aleph + r_sigma[0] + r_sigma[1] + r_sigma[2]
                      + r_sigma[3])
    u_out, r_omega, r_aleph, *r_sigma = ops.zero_unless(
        ok, (ops.clip(u, -c.u_max, c.u_max), r_omega, r_aleph, *r_sigma))
    rates = DiftcState(r_omega, r_aleph, tuple(r_sigma))
    signals = {
        "U_b": U_b, "iota": iota_k, "U_d": U_d, "u": u_out,
        "omega_hat": omega_hat, "aleph_hat": aleph_hat,
        "sigma_hat_0": sigma_hat[0], "sigma_hat_1": sigma_hat[1],
        "sigma_hat_2": sigma_hat[2], "sigma_hat_3": sigma_hat[3],
        "fault": ops.where(ok, 0.0, 1.0),
    }
    return u_out, rates, signals


def diftc_advance(c: DiftcCoeffs, x: DiftcState, rates: DiftcState, h: Any,
                  ops: Any = SCALAR) -> DiftcState:
    """Euler step of (22)-(24) over h seconds, each state projected onto its bounds:
    omega_hat in [0, omega_hat_max], aleph_hat in [0, aleph_hat_max], sigma_hat in Omega."""
    return DiftcState(
        bounded_step(x.omega_hat, rates.omega_hat, h, 0.0, c.omega_hat_max, ops),
        bounded_step(x.aleph_hat, rates.aleph_hat, h, 0.0, c.aleph_hat_max, ops),
        tuple([bounded_step(s, r, h, lo, hi, ops) for s, r, lo, hi
               in zip(x.sigma_hat, rates.sigma_hat, c.lower, c.upper, strict=True)]))


def diftc_step(c: DiftcCoeffs, xi_d: Any, x: DiftcState, xi: Any, xi_dot: Any, c_l: Any,
               h: Any, ops: Any = SCALAR) -> tuple[Any, DiftcState, dict[str, Any]]:
    """One sample: (u, the states advanced by h, signals) (diftc_output then diftc_advance)."""
    u, rates, signals = diftc_output(c, xi_d, x, xi, xi_dot, c_l, ops)
    return u, diftc_advance(c, x, rates, h, ops), signals


class DIFTC(ControllerBase):
    """The paper's controller; states omega_hat, aleph_hat, sigma_hat."""

    name = "diftc"

    def __init__(
        self, gains: DiftcGains | None = None, *, sample_period: float, xi_d: float,
        u_max: float = ControllerBase.U_MAX, max_gap: float | None = None,
    ) -> None:
        super().__init__(sample_period=sample_period, xi_d=xi_d, u_max=u_max, max_gap=max_gap)
        self.gains = g = gains if gains is not None else DiftcGains()
        self.check_rate("phi_omega", g.phi_omega)
        self.check_rate("phi_aleph", g.phi_aleph)
        self.coeffs = diftc_coeffs(g, self.u_max)
        self.reset()

    def initial_state(self) -> DiftcState:
        return diftc_initial(self.gains)

    def output(self, x: DiftcState, s: Sample) -> tuple[float, DiftcState, dict[str, float]]:
        return diftc_output(self.coeffs, self._xi_d, x, s.xi, s.xi_dot, s.c_l)

    def advance(self, x: DiftcState, rates: DiftcState, h: float) -> DiftcState:
        return diftc_advance(self.coeffs, x, rates, h)

    @property
    def omega_hat(self) -> float:
        return self.states.omega_hat

    @property
    def aleph_hat(self) -> float:
        return self.states.aleph_hat

    @property
    def sigma_hat(self) -> np.ndarray:
        """The estimate of sigma = [d_r, d_r rho_r, d_l, d_l rho_l] (a copy)."""
        return np.array(self.states.sigma_hat)
