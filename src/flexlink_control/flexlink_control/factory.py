"""Build a controller by name: diftc | pdc | bc | ftc."""

from __future__ import annotations

import math
from collections.abc import Mapping

from flexlink_control.base import Controller, ControllerBase
from flexlink_control.bc import BC
from flexlink_control.diftc import DIFTC
from flexlink_control.ftc import FTC
from flexlink_control.gains import GAINS, gains_class, validate_gains
from flexlink_control.pdc import PDC

CONTROLLERS = tuple(GAINS)  # ("diftc", "pdc", "bc", "ftc")

_CLASSES = {"diftc": DIFTC, "pdc": PDC, "bc": BC, "ftc": FTC}


def make_controller(
    name: str,
    gains: Mapping | None = None,
    *,
    sample_period: float = 1e-3,
    xi_d: float = math.pi / 4,
    u_max: float = ControllerBase.U_MAX,
    max_gap: float | None = None,
) -> Controller:
    """The named controller; gains=None: the paper's; a partial mapping overrides those.

    A validated gains dataclass of the right type is accepted as it is. u_max: the
    actuator's range (N m); max_gap: the longest gap between samples the adaptive laws
    integrate over (s; None: flexlink_control.base.MAX_GAP_PERIODS periods).
    """
    cls = gains_class(name)  # refuses an unknown name, naming the allowed ones
    if gains is None:
        values = cls()
    elif isinstance(gains, cls):
        values = gains
    else:
        values = validate_gains(name, gains)
    return _CLASSES[name](values, sample_period=sample_period, xi_d=xi_d, u_max=u_max,
                          max_gap=max_gap)
