"""The box Omega for sigma_hat of (24) (model.md section 5); its projection Proj_Omega,
one component at a time, is flexlink_control.adaptive.proj."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from flexlink_common.validation import real_vector
from flexlink_faults.deadzone import SIGMA_NAMES

_SLOPES = (0, 2)  # d_r, d_l: their lower bounds must be > 0 so the inverse (10) exists


@dataclass(frozen=True)
class Box:
    """Omega = {lower <= sigma_hat <= upper}, componentwise, in the layout of sigma."""

    lower: tuple[float, ...]
    upper: tuple[float, ...]

    def __post_init__(self) -> None:
        n = len(SIGMA_NAMES)
        if len(self.lower) == 0 or len(self.upper) == 0:
            raise ValueError(f"Omega: empty box, lower={self.lower!r}, upper={self.upper!r}")
        lower = real_vector("Omega", "lower", self.lower, n)
        upper = real_vector("Omega", "upper", self.upper, n)
        for i, (lo, hi) in enumerate(zip(lower, upper, strict=True)):
            if lo > hi:
                raise ValueError(
                    f"Omega: inverted bounds for {SIGMA_NAMES[i]}: "
                    f"lower[{i}]={lo} > upper[{i}]={hi}"
                )
            if lo == hi:
                raise ValueError(
                    f"Omega: empty interior for {SIGMA_NAMES[i]}: lower[{i}]=upper[{i}]={lo}"
                )
        for i in _SLOPES:
            if lower[i] <= 0.0:
                raise ValueError(
                    f"Omega: the bound of {SIGMA_NAMES[i]} must be > 0, got lower[{i}]={lower[i]}"
                )
        object.__setattr__(self, "lower", tuple(float(v) for v in lower))
        object.__setattr__(self, "upper", tuple(float(v) for v in upper))

    # Plain-float loops over the 4 components: these run once per control sample.
    def contains(self, x: Sequence[float] | np.ndarray) -> bool:
        """lower <= x <= upper componentwise."""
        return all(lo <= float(v) <= hi for v, lo, hi in zip(x, self.lower, self.upper,
                                                             strict=True))


