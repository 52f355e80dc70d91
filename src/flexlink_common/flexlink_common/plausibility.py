"""Plausibility before the law: is a sensor sample physically possible? (no rclpy)

One rule for the plant, the hardware driver and the controller (interfaces.md, Safety):
a sample is refused when

* |xi|, |xi_dot| or |c_l| is beyond the rig's physical range (``xi_max``, ``xi_dot_max``,
  ``c_l_max``), or a value is not finite; or
* xi, xi_dot or c_l changed from the last accepted sample by more than its bound per sample
  (``d_xi_max``, ``d_xi_dot_max``, ``d_c_l_max``) times the samples elapsed since then.

The defaults are the SRV02 rotary flexible link's: one turn of hub angle either way, 50 rad/s
at the load shaft (the motor's no-load speed at 10 V is below that), half a metre of tip
deflection (the link is 0.42 m long); per sample at 1 kHz a hub change of 0.1 rad (twice
xi_dot_max times the period; the encoder resolves 1.5e-3 rad, so a 400-count glitch, 0.61
rad, is refused), 5 rad/s of rate (5000 rad/s^2; the rate quantum of a 4096-count encoder
differenced at 1 kHz is 1.5 rad/s) and 0.25 m of deflection (three times the rig gauge's
noise step). Each bound is a parameter (``plausibility.*`` of the node).

A refused sample never reaches the adaptive laws; the last accepted one stays the reference,
so one outlier is refused alone and a real, persistent change is accepted once the time since
the last accepted sample allows it.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

from .validation import FromMapping, positive


@dataclass(frozen=True)
class PlausibilityBounds(FromMapping):

    WHERE = "plausibility"
    xi_max: float = 2 * math.pi  # rad
    xi_dot_max: float = 50.0  # rad/s
    c_l_max: float = 0.5  # m
    d_xi_max: float = 0.1  # rad per sample
    d_xi_dot_max: float = 5.0  # rad/s per sample
    d_c_l_max: float = 0.25  # m per sample

    def __post_init__(self) -> None:
        for f in fields(self):
            object.__setattr__(self, f.name,
                               positive("plausibility", f.name, getattr(self, f.name)))


DEFAULTS: dict[str, float] = asdict(PlausibilityBounds())
"""The ``plausibility.*`` parameters of the plant, the driver and the controller."""

DESCRIPTIONS: dict[str, str] = {
    "plausibility.xi_max": "rad: |xi| beyond this is not a possible sample (refused)",
    "plausibility.xi_dot_max": "rad/s: |xi_dot| beyond this is refused",
    "plausibility.c_l_max": "m: |c_l| beyond this is refused",
    "plausibility.d_xi_max": "rad per sample: a larger change of xi from the last accepted "
                             "sample is refused (encoder glitch)",
    "plausibility.d_xi_dot_max": "rad/s per sample: a larger change of xi_dot is refused",
    "plausibility.d_c_l_max": "m per sample: a larger change of c_l is refused",
}


class Plausibility:
    """The check of one stream of samples, with its last accepted sample and its counts."""

    def __init__(self, bounds: PlausibilityBounds, period_ns: int) -> None:
        if period_ns <= 0:
            raise ValueError(f"plausibility: period must be > 0 ns, got {period_ns}")
        self.bounds = bounds
        self.period_ns = int(period_ns)
        self.refused = 0  # in all
        self.consecutive = 0  # refused since the last accepted sample
        self.reset()

    def reset(self) -> None:
        """Forget the last accepted sample (a new run)."""
        self._last: tuple[int, float, float, float] | None = None
        self.consecutive = 0

    def check(self, t_ns: int, xi: float, xi_dot: float, c_l: float) -> str:
        """'' when the sample is plausible (it becomes the reference), else why not (the
        sample is counted as refused)."""
        why = self._why(t_ns, xi, xi_dot, c_l)
        if why:
            self.refused += 1
            self.consecutive += 1
        else:
            self._last = (t_ns, xi, xi_dot, c_l)
            self.consecutive = 0
        return why

    def _why(self, t_ns: int, xi: float, xi_dot: float, c_l: float) -> str:
        b = self.bounds
        if not (abs(xi) <= b.xi_max and abs(xi_dot) <= b.xi_dot_max
                and abs(c_l) <= b.c_l_max):  # also catches NaN
            for name, v, lim in (("xi", xi, b.xi_max), ("xi_dot", xi_dot, b.xi_dot_max),
                                 ("c_l", c_l, b.c_l_max)):
                if not abs(v) <= lim:
                    return f"|{name}| = {abs(v):.6g} beyond {name}_max = {lim}"
        last = self._last
        if last is None:
            return ""
        n = max(1, (t_ns - last[0]) // self.period_ns)
        for name, v, v0, lim in (("xi", xi, last[1], b.d_xi_max),
                                 ("xi_dot", xi_dot, last[2], b.d_xi_dot_max),
                                 ("c_l", c_l, last[3], b.d_c_l_max)):
            if abs(v - v0) > n * lim:
                return (f"{name} changed by {v - v0:+.6g} in {n} sample(s), more than "
                        f"d_{name}_max = {lim} per sample")
        return ""
