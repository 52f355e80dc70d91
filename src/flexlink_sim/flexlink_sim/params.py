"""Physical parameters of the rotary flexible link, validated (model.md §1)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields

from flexlink_common.validation import FromMapping, non_negative, positive

POSITIVE = {"EI", "l", "m", "I"}  # C and T may be 0


@dataclass(frozen=True)
class LinkParams(FromMapping):
    """Parameters of the PDE (1)–(4); defaults are the paper's (Quanser rotary flexible link).

    EI  bending stiffness (N·m²), > 0
    T   axial tension (N), >= 0
    l   link length (m), > 0
    m   linear density (kg/m), > 0
    C   viscous damping per unit length (N·s/m²), >= 0
    I   hub inertia (kg·m²), > 0
    """

    WHERE = "link parameter"

    EI: float = 0.157
    T: float = 0.01
    l: float = 0.419
    m: float = 0.1
    C: float = 0.04
    I: float = 0.0038

    def __post_init__(self) -> None:
        for f in fields(self):
            check = positive if f.name in POSITIVE else non_negative
            object.__setattr__(self, f.name, check("link parameter", f.name,
                                                   getattr(self, f.name)))

    def as_dict(self) -> dict[str, float]:
        return asdict(self)
