"""PDC, the paper's PD comparison controller (model.md section 6): u directly, no inverse."""

from __future__ import annotations

from typing import Any

from flexlink_control.base import ControllerBase, Sample
from flexlink_control.boundary import tracking_error
from flexlink_control.gains import PdcGains


def pd_law(xi_dot: float, xi_e: float, k_d: float, k_p: float) -> float:
    """PDC (section 6): u = -k_d xi_dot - k_p xi_e."""
    return -k_d * xi_dot - k_p * xi_e


def pdc_output(g: Any, xi_d: Any, xi: Any, xi_dot: Any) -> tuple[Any, dict[str, Any]]:
    """PDC's (u, signals) for one sample, or for arrays over a batch (floats or arrays)."""
    u = pd_law(xi_dot, tracking_error(xi, xi_d), g.k_d, g.k_p)
    return u, {"u": u}


class PDC(ControllerBase):
    """Proportional-derivative hub control; no state."""

    name = "pdc"

    def __init__(self, gains: PdcGains | None = None, **kw: Any) -> None:
        """kw: ControllerBase's (sample_period, xi_d, u_max, max_gap)."""
        super().__init__(**kw)
        self.gains = gains if gains is not None else PdcGains()
        self.reset()

    def static_output(self, s: Sample) -> tuple[float, dict[str, float]]:
        return pdc_output(self.gains, self._xi_d, s.xi, s.xi_dot)
