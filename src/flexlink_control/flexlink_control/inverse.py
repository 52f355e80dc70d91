"""Smooth dead-zone inverse (10) and the regressor zeta_hat (model.md section 3).

sigma_hat = [d_r_hat, (d_r rho_r)_hat, d_l_hat, (d_l rho_l)_hat], the layout fixed by
flexlink_faults.deadzone, whose regressor() also gives zeta_hat. Elementwise: floats
(ops.SCALAR, the default) or numpy arrays of a batch (ops.ARRAY).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from flexlink_control.ops import SCALAR
from flexlink_faults.deadzone import regressor


def Sigma_r(x: Any, rho_h: Any, ops: Any = SCALAR) -> Any:
    """Sigma_r(x) = (1 + tanh(rho_h x)) / 2, the smooth right indicator."""
    return 0.5 * (1.0 + ops.tanh(rho_h * x))


def Sigma_l(x: Any, rho_h: Any, ops: Any = SCALAR) -> Any:
    """Sigma_l(x) = (1 - tanh(rho_h x)) / 2, the smooth left indicator; Sigma_r + Sigma_l = 1."""
    return 0.5 * (1.0 - ops.tanh(rho_h * x))


def inverse(U_d: Any, sigma_hat: Sequence[Any] | np.ndarray, rho_h: Any, ops: Any = SCALAR
            ) -> Any:
    """(10): u = (U_d + (d_r rho_r)^)/d_r^ Sigma_r(U_d) + (U_d + (d_l rho_l)^)/d_l^ Sigma_l(U_d).

    Needs d_r^ > 0 and d_l^ > 0 (the projection keeps them so; checked on floats).
    """
    d_r, dr_rho_r, d_l, dl_rho_l = sigma_hat
    if ops is SCALAR and not (d_r > 0.0 and d_l > 0.0):
        raise ValueError(f"inverse: sigma_hat needs d_r_hat, d_l_hat > 0, got {list(sigma_hat)}")
    return (U_d + dr_rho_r) / d_r * Sigma_r(U_d, rho_h, ops) + (U_d + dl_rho_l) / d_l * Sigma_l(
        U_d, rho_h, ops
    )


def zeta_hat(u: Any, rho_h: Any, ops: Any = SCALAR) -> tuple[Any, Any, Any, Any]:
    """zeta_hat = [Sigma_r(u) u, -Sigma_r(u), Sigma_l(u) u, -Sigma_l(u)] (section 3).

    U_d ~ sigma_hat^T zeta_hat and U - U_d = (sigma - sigma_hat)^T zeta_hat + d(t).
    """
    return regressor(u, Sigma_r(u, rho_h, ops), Sigma_l(u, rho_h, ops))
