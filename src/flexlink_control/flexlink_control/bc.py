"""BC, the paper's boundary controller (model.md section 6): u directly, no inverse."""

from __future__ import annotations

from typing import Any

from flexlink_control.base import ControllerBase, Sample
from flexlink_control.boundary import boundary_signal, tracking_error
from flexlink_control.gains import BcGains


def boundary_feedback(g: Any, U_b: Any, xi_dot: Any, xi_e: Any, c_l: Any) -> Any:
    """v = k U_b + (k1 + T) c_l + I delta xi_dot + k_xi xi_e (section 6).

    BC applies u = -v; FTC applies u = -omega_hat v.
    """
    return g.k * U_b + (g.k1 + g.T) * c_l + g.I * g.delta * xi_dot + g.k_xi * xi_e


def bc_output(g: Any, xi_d: Any, xi: Any, xi_dot: Any, c_l: Any) -> tuple[Any, dict[str, Any]]:
    """BC's (u, signals) for one sample, or for arrays over a batch: u = -v."""
    xi_e = tracking_error(xi, xi_d)
    U_b = boundary_signal(xi_dot, xi_e, g.eta, g.delta)
    u = -boundary_feedback(g, U_b, xi_dot, xi_e, c_l)
    return u, {"U_b": U_b, "u": u}


class BC(ControllerBase):
    """Boundary control u = -k U_b - (k1 + T) c_l - I delta xi_dot - k_xi xi_e; no state."""

    name = "bc"

    def __init__(self, gains: BcGains | None = None, **kw: Any) -> None:
        """kw: ControllerBase's (sample_period, xi_d, u_max, max_gap)."""
        super().__init__(**kw)
        self.gains = gains if gains is not None else BcGains()
        self.reset()

    def static_output(self, s: Sample) -> tuple[float, dict[str, float]]:
        return bc_output(self.gains, self._xi_d, s.xi, s.xi_dot, s.c_l)
