"""FTC, the paper's adaptive fault-tolerant comparison controller (model.md section 6).

u = -omega_hat v with BC's v, and d omega_hat/dt = phi_omega U_b v - phi_omega omega_hat
(the form of (22) with theta = v). No inverse: u goes straight to the actuator, limited to
its range.

Written once for one float (ops.SCALAR) and numpy arrays of B members (ops.ARRAY):

    c = ftc_coeffs(gains, u_max)
    u, omega_hat_next, signals = ftc_step(c, xi_d, omega_hat, xi, xi_dot, c_l, h, ops)
    # = ftc_output(c, xi_d, omega_hat, xi, xi_dot, c_l, ops) -> (u, rate, signals)
    #   then ftc_advance(c, omega_hat, rate, h, ops) -> omega_hat_next

A non-finite u or rate gives u = 0, rate 0 and signals["fault"] = 1.0 (0.0 otherwise).
"""

from __future__ import annotations

from typing import Any, NamedTuple

from flexlink_control.adaptive import bounded_step, omega_hat_rate
from flexlink_control.base import ControllerBase, Sample
from flexlink_control.bc import boundary_feedback
from flexlink_control.boundary import boundary_signal, tracking_error
from flexlink_control.gains import FtcGains
from flexlink_control.ops import SCALAR


class FtcCoeffs(NamedTuple):
    """What ftc_step reads; every field a float or an array that broadcasts."""

    k: Any
    k1: Any
    delta: Any
    k_xi: Any
    eta: Any
    T: Any
    I: Any
    phi_omega: Any
    omega_hat_max: Any
    u_max: Any


def ftc_coeffs(g: FtcGains, u_max: float) -> FtcCoeffs:
    """The coefficients of one member from validated gains."""
    return FtcCoeffs(k=g.k, k1=g.k1, delta=g.delta, k_xi=g.k_xi, eta=g.eta, T=g.T, I=g.I,
                     phi_omega=g.phi_omega, omega_hat_max=g.omega_hat_max, u_max=float(u_max))


def ftc_output(c: FtcCoeffs, xi_d: Any, omega_hat: Any, xi: Any, xi_dot: Any, c_l: Any,
               ops: Any = SCALAR) -> tuple[Any, Any, dict[str, Any]]:
    """u = -omega_hat v and the rate of omega_hat at one sample: (u, rate, signals)."""
    xi_e = tracking_error(xi, xi_d)
    U_b = boundary_signal(xi_dot, xi_e, c.eta, c.delta)
    v = boundary_feedback(c, U_b, xi_dot, xi_e, c_l)
    u = -omega_hat * v
    rate = omega_hat_rate(omega_hat, v, U_b, c.phi_omega)
    ok = ops.isfinite(u + rate)
    u_out, rate = ops.zero_unless(ok, (ops.clip(u, -c.u_max, c.u_max), rate))
    signals = {"U_b": U_b, "v": v, "u": u_out, "omega_hat": omega_hat,
               "fault": ops.where(ok, 0.0, 1.0)}
    return u_out, rate, signals


def ftc_advance(c: FtcCoeffs, omega_hat: Any, rate: Any, h: Any, ops: Any = SCALAR) -> Any:
    """Euler step of omega_hat over h seconds, projected onto [0, omega_hat_max]."""
    return bounded_step(omega_hat, rate, h, 0.0, c.omega_hat_max, ops)


def ftc_step(c: FtcCoeffs, xi_d: Any, omega_hat: Any, xi: Any, xi_dot: Any, c_l: Any, h: Any,
             ops: Any = SCALAR) -> tuple[Any, Any, dict[str, Any]]:
    """One sample: (u, omega_hat advanced by h, signals)."""
    u, rate, signals = ftc_output(c, xi_d, omega_hat, xi, xi_dot, c_l, ops)
    return u, ftc_advance(c, omega_hat, rate, h, ops), signals


class FTC(ControllerBase):
    """BC's feedback scaled by an adaptive omega_hat."""

    name = "ftc"

    def __init__(self, gains: FtcGains | None = None, *, sample_period: float, xi_d: float,
                 u_max: float = ControllerBase.U_MAX, max_gap: float | None = None) -> None:
        super().__init__(sample_period=sample_period, xi_d=xi_d, u_max=u_max, max_gap=max_gap)
        self.gains = gains if gains is not None else FtcGains()
        self.check_rate("phi_omega", self.gains.phi_omega)
        self.coeffs = ftc_coeffs(self.gains, self.u_max)
        self.reset()

    def initial_state(self) -> float:
        return self.gains.omega_hat0

    def output(self, x: float, s: Sample) -> tuple[float, float, dict[str, float]]:
        return ftc_output(self.coeffs, self._xi_d, x, s.xi, s.xi_dot, s.c_l)

    def advance(self, x: float, rates: float, h: float) -> float:
        return ftc_advance(self.coeffs, x, rates, h)

    @property
    def omega_hat(self) -> float:
        return self.states
