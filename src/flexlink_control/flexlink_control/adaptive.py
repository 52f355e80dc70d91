"""The adaptive laws (22)-(24) as right-hand sides, the projection that bounds every adaptive
state, and their Euler step (model.md section 5).

Each function is elementwise: it takes floats (ops.SCALAR) or numpy arrays (ops.ARRAY).
A state x with bounds [lo, hi] advances by x(k+1) = clip(x(k) + h proj(x(k), rate), lo, hi):
the component of the rate that points out of the bounds from a face is dropped (Proj of
(24)), and the clip keeps the Euler step from overshooting a face.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from flexlink_control.ops import SCALAR


def omega_hat_rate(
    omega_hat: Any, theta: Any, U_b: Any, phi_omega: Any, omega_rest: Any = 0.0
) -> Any:
    """(22): d omega_hat/dt = phi_omega theta U_b - phi_omega (omega_hat - omega_rest).

    DIFTC: theta = iota U_b, omega_rest = 0 as written or omega_hat(0) (Lemma 1 form).
    FTC (section 6): theta = v, omega_rest = 0.
    """
    return phi_omega * theta * U_b - phi_omega * (omega_hat - omega_rest)


def aleph_hat_rate(aleph_hat: Any, U_b: Any, phi_aleph: Any, ops: Any = SCALAR) -> Any:
    """(23): d aleph_hat/dt = phi_aleph |U_b| - phi_aleph aleph_hat."""
    return phi_aleph * ops.abs(U_b) - phi_aleph * aleph_hat


def sigma_hat_update(U_b: Any, zeta_hat: Sequence[Any], Gamma_sigma: Sequence[Any]
                     ) -> tuple[Any, ...]:
    """(24) before the projection: Gamma_sigma U_b zeta_hat (Gamma_sigma diagonal)."""
    return tuple([g * U_b * z for g, z in zip(Gamma_sigma, zeta_hat, strict=True)])


def proj(x: Any, rate: Any, lo: Any, hi: Any, ops: Any = SCALAR) -> Any:
    """Proj of (24), one component: 0 when x >= hi and rate > 0, or x <= lo and rate < 0;
    the rate unchanged otherwise."""
    return ops.where(((x >= hi) & (rate > 0.0)) | ((x <= lo) & (rate < 0.0)), 0.0, rate)


def bounded_step(x: Any, rate: Any, h: Any, lo: Any, hi: Any, ops: Any = SCALAR) -> Any:
    """Euler step of a projected law, clipped to [lo, hi] so the state never leaves it."""
    return ops.clip(x + h * proj(x, rate, lo, hi, ops), lo, hi)
