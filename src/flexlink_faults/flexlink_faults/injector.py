"""The actuator between the controller and the plant: dead-zone (5), then faults (16).

u (commanded) -> U = D(u) -> varpi (applied). Either stage can be switched off, e.g. with real
hardware, whose dead-zone is physical.

One configuration schema, the fault-injector node's parameters (``injector_node.yaml``) and the
study's ``injector:`` entries alike (:data:`DEFAULTS`, :func:`make_injector`)::

    deadzone: {enabled, d_r, d_l, rho_r, rho_l}
    faults:
      enabled: true
      kind: paper40            # none | paper40 | intervals | random | stuck
      paper40: {phi, amplitude, rate, horizon}          # (40); horizon 0: for ever
      intervals: {t_s: [..], t_e: [..], phi: [..], bias: [..],
                  bias_kind: [..], bias_rate: [..], bias_frequency_hz: [..]}
      random: {seed, horizon, gap, length, phi, bias}   # ranges as [low, high]
      stuck: {t_s: [..], t_e: [..]}

In ``intervals`` and ``stuck`` a list of length 1 applies to every interval; ``bias_kind`` is
constant | exp_decay | sine, with ``bias`` the value or amplitude, ``bias_rate`` the decay
rate (1/s) and ``bias_frequency_hz`` the sine's frequency.
"""

from __future__ import annotations

import inspect
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

from flexlink_common.timebase import period_to_ns
from flexlink_common.validation import boolean, check_keys, positive, real_vector
from flexlink_faults.biases import ConstantBias, ExpDecayBias, SineBias
from flexlink_faults.deadzone import DeadZone
from flexlink_faults.schedules import (
    NO_FAULT,
    FaultInterval,
    FaultSchedule,
    FaultState,
    IntervalFaults,
    NoFaults,
    PaperFaults40,
    RandomRecurringFaults,
    StuckActuator,
)
from flexlink_sim.plant import PlantConfig, sanitize_torque

KINDS = ("none", "paper40", "intervals", "random", "stuck")
BIAS_KINDS = ("constant", "exp_decay", "sine")


def _defaults_of(cls: type, **given: Any) -> dict[str, Any]:
    """The keyword defaults of cls (tuples as lists, None as 0.0), with ``given`` instead."""
    out: dict[str, Any] = {}
    for name, prm in inspect.signature(cls).parameters.items():
        v = given.get(name, prm.default)
        out[name] = list(v) if isinstance(v, tuple) else (0.0 if v is None else v)
    return out


TORQUE_LIMIT = PlantConfig.torque_limit
"""Default actuator range (N m): the simulated plant's torque_limit."""

DEFAULTS: dict[str, Any] = {
    "deadzone": {"enabled": True, **asdict(DeadZone())},
    "faults": {
        "enabled": True,
        "kind": "paper40",
        "paper40": _defaults_of(PaperFaults40),
        "intervals": {"t_s": [1.0], "t_e": [2.0], "phi": [0.5], "bias": [0.0],
                      "bias_kind": ["constant"], "bias_rate": [0.0],
                      "bias_frequency_hz": [0.0]},
        "random": _defaults_of(RandomRecurringFaults, seed=0, horizon=10.0),
        "stuck": {"t_s": [1.0], "t_e": [2.0]},
    },
}
"""Every key of the schema with the paper's values: dead-zone (5) and faults (40)."""


@dataclass(frozen=True)
class InjectorOutput:
    """One actuator sample: applied torque varpi, dead-zone output U, and the fault record."""

    varpi: float
    U: float
    fault: FaultState


class Injector:
    """Dead-zone and fault schedule in series; None switches that stage off.

    ``period`` is the hold interval of each command (the controller's sample period): the
    fault law is applied to the whole of [t_k, t_k + period). ``limit`` is the actuator's
    range (N m): the command is brought inside it first and so is varpi (non-finite -> 0,
    beyond -> clipped, as the plant's sanitize_torque), so what leaves is always finite and
    in range (a command of -1.7e308 gave -inf through the dead-zone's slope).
    """

    def __init__(self, deadzone: DeadZone | None, schedule: FaultSchedule | None,
                 period: float = 1e-3, limit: float = TORQUE_LIMIT) -> None:
        self.deadzone = deadzone
        self.schedule = schedule
        self.period_ns = period_to_ns(period, "injector period")
        self.limit = positive("injector", "torque_limit", limit)

    def apply(self, t_ns: int, u: float) -> InjectorOutput:
        """u into the range, U = D(u) (or u), then varpi over [t_k, t_k + period) (or U),
        into the range."""
        u = sanitize_torque(u, self.limit)[0]
        U = self.deadzone(u) if self.deadzone is not None else u
        if self.schedule is None:
            varpi, fault = U, NO_FAULT
        else:
            varpi, fault = self.schedule.apply(t_ns, t_ns + self.period_ns, U)
        return InjectorOutput(varpi=sanitize_torque(varpi, self.limit)[0], U=U, fault=fault)

    def reset(self) -> None:
        """Clear the schedule's state (a stuck actuator's frozen value)."""
        if self.schedule is not None:
            self.schedule.reset()

    def __repr__(self) -> str:
        return f"Injector(deadzone={self.deadzone!r}, schedule={self.schedule!r})"


def _section(where: str, given: object, defaults: Mapping[str, Any]) -> dict[str, Any]:
    """defaults updated with given (a mapping whose keys must be among the defaults')."""
    return {**defaults, **check_keys(where, given, tuple(defaults))}


def _lists(where: str, section: Mapping[str, Any], names: Sequence[str]) -> list[tuple]:
    """Parallel lists of one length (a list of length 1 applies to every entry)."""
    lists = {}
    for name in names:
        v = section[name]
        if isinstance(v, (str, bytes)) or not isinstance(v, Sequence) or len(v) == 0:
            raise ValueError(f"{where}: {name} must be a non-empty list, got {name}={v!r}")
        lists[name] = list(v)
    n = max(len(v) for v in lists.values())
    for name, v in lists.items():
        if len(v) not in (1, n):
            raise ValueError(f"{where}: the lists {list(names)} must have one length (or 1), "
                             f"got {name} of length {len(v)} where another has {n}")
        if len(v) == 1:
            lists[name] = v * n
    return list(zip(*(lists[name] for name in names), strict=True))


def _bias(where: str, kind: object, value: float, rate: float, frequency: float):
    if kind == "constant":
        return ConstantBias(value)
    if kind == "exp_decay":
        return ExpDecayBias(value, rate)
    if kind == "sine":
        return SineBias(value, frequency)
    raise ValueError(f"{where}: bias_kind must be one of {', '.join(BIAS_KINDS)}, got {kind!r}")


def make_schedule(faults: Mapping[str, Any]) -> FaultSchedule | None:
    """The schedule of a ``faults`` section (None when ``enabled`` is false)."""
    f = _section("faults", faults, DEFAULTS["faults"])
    enabled = boolean("faults", "enabled", f["enabled"])
    kind = f["kind"]
    if kind not in KINDS:
        raise ValueError(f"faults: kind must be one of {', '.join(KINDS)}, got kind={kind!r}")
    section = (_section(f"faults.{kind}", f[kind], DEFAULTS["faults"][kind])
               if kind != "none" else {})
    where = f"faults.{kind}"
    schedule: FaultSchedule
    if kind == "none":
        schedule = NoFaults()
    elif kind == "paper40":
        p = dict(section)
        p["horizon"] = p["horizon"] or None  # 0: for ever
        schedule = PaperFaults40(**p)
    elif kind == "intervals":
        rows = _lists(where, section, ("t_s", "t_e", "phi", "bias", "bias_kind", "bias_rate",
                                       "bias_frequency_hz"))
        schedule = IntervalFaults([
            FaultInterval(t_s, t_e, phi, _bias(f"{where}[{i}]", kind_j, b, rate, freq))
            for i, (t_s, t_e, phi, b, kind_j, rate, freq) in enumerate(rows)])
    elif kind == "random":
        p = dict(section)
        for name in ("gap", "length", "phi", "bias"):
            p[name] = real_vector(where, name, p[name], 2)
        schedule = RandomRecurringFaults(**p)
    else:
        schedule = StuckActuator(_lists(where, section, ("t_s", "t_e")))
    return schedule if enabled else None


def make_injector(config: Mapping[str, Any], period: float = 1e-3,
                  limit: float = TORQUE_LIMIT) -> Injector:
    """An Injector from the schema above; missing keys take :data:`DEFAULTS` (the paper's).

    Unknown keys are refused by name; ``enabled: false`` switches a stage off (its other keys
    are still checked). ``period``: the hold interval of each command (s); ``limit``: the
    actuator's range (N m).
    """
    check_keys("injector", config, ("deadzone", "faults"))
    dz = _section("deadzone", config.get("deadzone", {}), DEFAULTS["deadzone"])
    dz_on = boolean("deadzone", "enabled", dz.pop("enabled"))
    deadzone = DeadZone(**dz)
    schedule = make_schedule(config.get("faults", {}))
    return Injector(deadzone if dz_on else None, schedule, period, limit)
