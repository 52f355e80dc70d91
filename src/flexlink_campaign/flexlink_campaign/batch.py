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

import numpy as np

from flexlink_control.bc import boundary_feedback
from flexlink_control.boundary import boundary_signal, tracking_error
from flexlink_control.factory import make_controller
from flexlink_control.pdc import pd_law
from flexlink_faults.batch import BatchInjector
from flexlink_sim.batch import BatchPlant
from flexlink_study.closed_loop import Scenario
from flexlink_study.rundata import RunData

SERIES = ("xi", "xi_dot", "c_l", "c_l_dot", "u", "U", "varpi", "fault_active")
METRIC_SERIES = ("xi", "c_l", "u", "U", "varpi", "fault_active")  # what metrics read


def stack_gains(gains: Sequence[object]) -> SimpleNamespace:
    """The members' gains dataclasses as one namespace of arrays (a vector gain: B × 4)."""
    out = SimpleNamespace()
    for f in fields(gains[0]):  # type: ignore[arg-type]
        values = [getattr(g, f.name) for g in gains]
        if isinstance(values[0], str):
            if len(set(values)) != 1:
                raise ValueError(f"gain {f.name} must be the same for every member of a "
                                 f"batch, got {sorted(set(values))}")
            setattr(out, f.name, values[0])
        else:
            setattr(out, f.name, np.array(values, dtype=float))
    return out


class BatchLaw:
    """One controller over its members: update(xi, xi_dot, c_l) -> (u, named signals)."""

    name = ""

    def __init__(self, gains: Sequence[object], sample_period: float,
                 xi_d: np.ndarray) -> None:
        self.g = stack_gains(gains)
        self.h = sample_period
        self.xi_d = xi_d

    def update(self, xi: np.ndarray, xi_dot: np.ndarray,
               c_l: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        raise NotImplementedError


class BatchPDC(BatchLaw):
    """PDC (section 6) on arrays: :func:`flexlink_control.pdc.pd_law`."""

    name = "pdc"

    def update(self, xi: np.ndarray, xi_dot: np.ndarray,
               c_l: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        u = pd_law(xi_dot, tracking_error(xi, self.xi_d), self.g.k_d, self.g.k_p)
        return u, {"u": u}


class BatchBC(BatchLaw):
    """BC (section 6) on arrays: :func:`flexlink_control.bc.boundary_feedback`."""

    name = "bc"

    def update(self, xi: np.ndarray, xi_dot: np.ndarray,
               c_l: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        g = self.g
        xi_e = tracking_error(xi, self.xi_d)
        U_b = boundary_signal(xi_dot, xi_e, g.eta, g.delta)
        u = -boundary_feedback(g, U_b, xi_dot, xi_e, c_l)
        return u, {"U_b": U_b, "u": u}


LAWS: dict[str, type[BatchLaw]] = {"pdc": BatchPDC, "bc": BatchBC}


@dataclass
class BatchResult:
    """Per-sample series of every member: series[name] is (n, B); state per controller."""

    scenarios: list[Scenario]
    t: np.ndarray
    series: dict[str, np.ndarray]
    state: dict[str, dict[str, np.ndarray]]  # controller -> signal -> (n, B_c)
    members: dict[str, np.ndarray]  # controller -> its members' indices
    clipped: np.ndarray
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
              group: int | None = None) -> BatchResult:
    """Simulate every scenario together (same period and duration); see the module doc.

    ``group``: members per plant group (:class:`flexlink_sim.batch.BatchPlant`)."""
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
    inj = BatchInjector([sc.injector for sc in scenarios], h, n)
    names = [sc.controller for sc in scenarios]
    members = {c: np.array([b for b in range(B) if names[b] == c], dtype=np.intp)
               for c in dict.fromkeys(names)}
    laws = {}
    for c, idx in members.items():
        if c not in LAWS:
            raise ValueError(f"controller {c!r} is not batched yet (batched: {', '.join(LAWS)})")
        gains = [make_controller(c, scenarios[b].gains, sample_period=h,
                                 xi_d=scenarios[b].xi_d).gains for b in idx]
        laws[c] = LAWS[c](gains, h, np.array([scenarios[b].xi_d for b in idx]))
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
            for name, v in sig.items():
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
    return BatchResult(scenarios, t, rec, state, members, plant.clipped, plant.nonfinite)
