"""The closed loop over a batch: B scenarios stepped together, sample by sample.

The chain of :func:`flexlink_study.closed_loop.run`, on arrays over the batch:

    sample k:  m_k = plant.sample()                  (BatchPlant: every member's sensors)
               u_k = law.update(m_k)                 (each controller on its own members,
                                                      each member with its own gains)
               ϖ_k = injector.apply(k, u_k)          (BatchInjector: dead-zone, fault law)
               plant.advance(ϖ_k)                    (one stacked matrix product)

The laws are the controllers' own functions, called with arrays (flexlink_control), so a
member reproduces its single run to round-off (tests/test_campaign_batch.py: 1e-12).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields
from types import SimpleNamespace
from typing import Any

import numpy as np

from flexlink_control.bc import bc_output
from flexlink_control.diftc import diftc_step
from flexlink_control.factory import make_controller
from flexlink_control.ftc import ftc_step
from flexlink_control.ops import ARRAY
from flexlink_control.pdc import pdc_output
from flexlink_faults.batch import BatchInjector
from flexlink_sim.batch import BatchPlant
from flexlink_study.closed_loop import Scenario
from flexlink_study.rundata import RunData

SERIES = ("xi", "xi_dot", "c_l", "c_l_dot", "u", "U", "varpi", "fault_active")
METRIC_SERIES = ("xi", "c_l", "u", "U", "varpi", "fault_active")  # what metrics read
METRIC_SIGNALS = ("U_d",)  # the controller signal the metrics read (DIFTC's)


def stack(values: Sequence[Any]) -> Any:
    """The members' coefficients (NamedTuples or gains dataclasses) as one of arrays:
    each number field an array over the members, each tuple field a tuple of arrays."""
    first = values[0]
    names = first._fields if hasattr(first, "_fields") else [f.name for f in fields(first)]
    out = {}
    for name in names:
        col = [getattr(v, name) for v in values]
        if isinstance(col[0], str):
            if len(set(col)) != 1:
                raise ValueError(f"{name} must be the same for every member of a batch, "
                                 f"got {sorted(set(col))}")
            out[name] = col[0]
        elif isinstance(col[0], tuple):
            out[name] = tuple(np.array(c, dtype=float) for c in zip(*col, strict=True))
        else:
            out[name] = np.array(col, dtype=float)
    return first._replace(**out) if hasattr(first, "_fields") else SimpleNamespace(**out)


class BatchLaw:
    """One controller over its members: update(xi, xi_dot, c_l) -> (u, named signals).

    ``controllers`` are the members' own controller objects (validated, with their gains
    and actuator range u_max); the law runs on arrays through the controllers' own step
    functions (flexlink_control, ops.ARRAY). A sample's states advance by h right after
    its output, which is what the single controller does at the next sample."""

    name = ""

    def __init__(self, controllers: Sequence[Any], h: float, xi_d: np.ndarray) -> None:
        self.h = h
        self.xi_d = xi_d
        self.u_max = np.array([c.u_max for c in controllers])
        self.setup(controllers)

    def setup(self, controllers: Sequence[Any]) -> None:
        self.g = stack([c.gains for c in controllers])

    def update(self, xi: np.ndarray, xi_dot: np.ndarray,
               c_l: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        raise NotImplementedError

    def limited(self, u: np.ndarray, signals: dict[str, np.ndarray]
                ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """A static law's u limited to the actuator's range, 0 where it is not finite
        (flexlink_control.base.ControllerBase.output, on arrays)."""
        ok = np.isfinite(u)
        u = np.where(ok, ARRAY.clip(u, -self.u_max, self.u_max), 0.0)
        signals["u"] = u
        signals["fault"] = np.where(ok, 0.0, 1.0)
        return u, signals


class BatchPDC(BatchLaw):
    """PDC (section 6) on arrays: :func:`flexlink_control.pdc.pdc_output`."""

    name = "pdc"

    def update(self, xi: np.ndarray, xi_dot: np.ndarray,
               c_l: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        return self.limited(*pdc_output(self.g, self.xi_d, xi, xi_dot))


class BatchBC(BatchLaw):
    """BC (section 6) on arrays: :func:`flexlink_control.bc.bc_output`."""

    name = "bc"

    def update(self, xi: np.ndarray, xi_dot: np.ndarray,
               c_l: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        return self.limited(*bc_output(self.g, self.xi_d, xi, xi_dot, c_l))


class BatchFTC(BatchLaw):
    """FTC (section 6) on arrays: :func:`flexlink_control.ftc.ftc_step`."""

    name = "ftc"

    def setup(self, controllers: Sequence[Any]) -> None:
        self.c = stack([c.coeffs for c in controllers])
        self.x = np.array([c.initial_state() for c in controllers], dtype=float)

    def update(self, xi: np.ndarray, xi_dot: np.ndarray,
               c_l: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        u, self.x, signals = ftc_step(self.c, self.xi_d, self.x, xi, xi_dot, c_l, self.h, ARRAY)
        return u, signals


class BatchDIFTC(BatchLaw):
    """DIFTC (19)-(24) on arrays: :func:`flexlink_control.diftc.diftc_step`."""

    name = "diftc"

    def setup(self, controllers: Sequence[Any]) -> None:
        self.c = stack([c.coeffs for c in controllers])
        self.x = stack([c.initial_state() for c in controllers])

    def update(self, xi: np.ndarray, xi_dot: np.ndarray,
               c_l: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        u, self.x, signals = diftc_step(self.c, self.xi_d, self.x, xi, xi_dot, c_l, self.h,
                                        ARRAY)
        return u, signals


LAWS: dict[str, type[BatchLaw]] = {"diftc": BatchDIFTC, "pdc": BatchPDC, "bc": BatchBC,
                                   "ftc": BatchFTC}


@dataclass
class BatchResult:
    """Per-sample series of every member: series[name] is (n, B); state per controller."""

    scenarios: list[Scenario]
    t: np.ndarray
    series: dict[str, np.ndarray]
    state: dict[str, dict[str, np.ndarray]]  # controller -> signal -> (n, B_c)
    members: dict[str, np.ndarray]  # controller -> its members' indices
    clipped: np.ndarray  # per member: samples whose torque was brought into the range
    nonfinite: np.ndarray

    def run(self, b: int) -> RunData:
        """Member b as the RunData its single run gives (without deflection profiles)."""
        sc = self.scenarios[b]
        c = sc.controller
        j = int(np.searchsorted(self.members[c], b))
        n = len(self.t)
        get = {k: v[:, b] for k, v in self.series.items()}
        nan = np.full(n, np.nan)
        return RunData(
            controller=c, t=self.t, xi_d=np.full(n, sc.xi_d),
            xi=get.get("xi", nan), xi_dot=get.get("xi_dot", nan), c_l=get.get("c_l", nan),
            c_l_dot=get.get("c_l_dot", nan), u=get.get("u", nan), U=get.get("U", nan),
            varpi=get.get("varpi", nan),
            fault_active=get.get("fault_active", np.zeros(n, dtype=bool)),
            state={k: v[:, j] for k, v in self.state[c].items()},
            meta=sc.describe())


def run_batch(scenarios: Sequence[Scenario], series: Sequence[str] = SERIES,
              progress: Callable[[float], None] | None = None,
              group: int | None = None,
              signals: Sequence[str] | None = None) -> BatchResult:
    """Simulate every scenario together (same period and duration); see the module doc.

    ``series``: the per-sample series kept; ``signals``: the controllers' signals kept
    (None: all); ``group``: members per plant group (:class:`flexlink_sim.batch.BatchPlant`).
    What is kept is n × B floats a name, so a campaign keeps only what its metrics read."""
    scenarios = list(scenarios)
    if not scenarios:
        raise ValueError("run_batch needs at least one scenario")
    s0 = scenarios[0]
    n = s0.n_samples
    for i, sc in enumerate(scenarios):
        if sc.n_samples != n or sc.plant.period != s0.plant.period:
            raise ValueError(f"scenario {i}: every member of a batch needs the same period "
                             f"and duration")
    unknown = sorted(set(series) - set(SERIES))
    if unknown:
        raise ValueError(f"unknown series {unknown} (known: {', '.join(SERIES)})")
    B, h = len(scenarios), s0.plant.period
    plant = BatchPlant([sc.plant for sc in scenarios], group)
    inj = BatchInjector([sc.injector for sc in scenarios], h, n,
                        [sc.plant.torque_limit for sc in scenarios])
    names = [sc.controller for sc in scenarios]
    members = {c: np.array([b for b in range(B) if names[b] == c], dtype=np.intp)
               for c in dict.fromkeys(names)}
    laws, made = {}, {}
    for c, idx in members.items():
        ctrls = []
        for b in idx:  # one validated controller per distinct set of gains (its states unused)
            sc = scenarios[b]
            key = (c, repr(sc.gains), sc.xi_d, sc.plant.torque_limit)
            if key not in made:
                made[key] = make_controller(c, sc.gains, sample_period=h, xi_d=sc.xi_d,
                                            u_max=sc.plant.torque_limit)
            ctrls.append(made[key])
        laws[c] = LAWS[c](ctrls, plant.period_ns / 1e9,
                          np.array([scenarios[b].xi_d for b in idx]))
    rec = {k: np.zeros((n, B), dtype=bool if k == "fault_active" else float) for k in series}
    state: dict[str, dict[str, np.ndarray]] = {c: {} for c in members}
    u = np.zeros(B)
    tick = max(1, n // 20)
    for k in range(n):
        xi, xi_dot, c_l, c_l_dot = plant.sample()
        for c, idx in members.items():
            u_c, sig = laws[c].update(xi[idx], xi_dot[idx], c_l[idx])
            u[idx] = u_c
            st = state[c]
            fault = sig.pop("fault")
            if fault.any():  # as the single controller: no signals on a faulted sample
                sig = {name: np.where(fault != 0.0, np.nan, v) for name, v in sig.items()}
            for name, v in sig.items():
                if signals is not None and name not in signals:
                    continue
                if name not in st:
                    st[name] = np.zeros((n, len(idx)))
                st[name][k] = v
        varpi, U, active = inj.apply(k, u)
        row = {"xi": xi, "xi_dot": xi_dot, "c_l": c_l, "c_l_dot": c_l_dot, "u": u, "U": U,
               "varpi": varpi, "fault_active": active}
        for name, arr in rec.items():
            arr[k] = row[name]
        if k + 1 < n:
            plant.advance(varpi)
        if progress is not None and k % tick == 0:
            progress(k / n)
    plant.check_finite()
    if progress is not None:
        progress(1.0)
    t = np.arange(n) * plant.period_ns / 1e9
    # the injector brings varpi into the plant's own range, so the plant (whose guard stays)
    # never has to: the counts are the injector's
    return BatchResult(scenarios, t, rec, state, members, inj.clipped, inj.nonfinite)
