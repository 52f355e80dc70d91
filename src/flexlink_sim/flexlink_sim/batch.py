"""B simulated plants stepped together: one state array, one (stacked) matrix product a step.

Member b is the plant :class:`~flexlink_sim.plant.Plant` of its own :class:`PlantConfig`,
with the same exact zero-order-hold step x(k+1) = Φx(k) + Γϖ(k) (model.md §1), the same
sensors and the same torque sanitizing, so a member reproduces its single plant to
round-off. The state is X (B × n) with the held torque as an extra column, [X ϖ], so a step
is [X ϖ] [Φ Γ]ᵀ.

Members whose plant configurations are equal share one Φ. Runs of consecutive equal
configurations of one common length m form G = B/m groups, and a step is the stacked
product (G, m, n+1) @ (G, n+1, n): one matrix product when every member has the same
plant (G = 1), one small product per group when their parameters differ. Each group's
product depends on its own members only, so a member's trajectory does not depend on how
many groups share the batch (the campaign's results do not depend on its chunk size).
Otherwise (unequal runs) every member is its own group (m = 1). A caller that wants its
members' results independent of what else shares the batch gives the group size itself
(``group``; the campaign: one history's runs), so equal plants in two histories do not merge.

Only the exact ZOH integrator is batched (the FD scheme is the paper's reference, not a
campaign's workhorse).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import lru_cache

import numpy as np

from flexlink_common.timebase import period_to_ns

from .fd_model import FDLinkModel
from .params import LinkParams
from .plant import PlantConfig, sanitize_torques
from .sensors import FilteredDifference, encoder_reading, gauge_reading
from .zoh import zoh_discretize

NOISE_BLOCK = 1024  # rig-sensor noise drawn per member in blocks of this many samples


@lru_cache(maxsize=4096)
def _model(link: LinkParams, n_elements: int) -> FDLinkModel:
    return FDLinkModel(link, n_elements)


@lru_cache(maxsize=4096)
def _phi_gamma_t(link: LinkParams, n_elements: int, period: float) -> np.ndarray:
    """[Φ Γ]ᵀ of one plant, (n+1) × n, the matrix a member's [x ϖ] row multiplies."""
    model = _model(link, n_elements)
    Phi, Gamma = zoh_discretize(model.A, model.B, period)
    return np.ascontiguousarray(np.column_stack((Phi, Gamma)).T)


def _runs(configs: Sequence[PlantConfig]) -> int:
    """Length m of the runs of equal consecutive configs if they all have one, else 1."""
    lengths, start = [], 0
    for b in range(1, len(configs) + 1):
        if b == len(configs) or configs[b] != configs[start]:
            lengths.append(b - start)
            start = b
    return lengths[0] if len(set(lengths)) == 1 else 1


class BatchPlant:
    """B plants advanced one control period per :meth:`advance` (see the module doc)."""

    def __init__(self, configs: Sequence[PlantConfig], group: int | None = None) -> None:
        if not configs:
            raise ValueError("a batch needs at least one plant")
        self.configs = list(configs)
        c0 = self.configs[0]
        for i, c in enumerate(self.configs):
            if c.integrator != "zoh":
                raise ValueError(f"plant {i}: the batched loop steps the exact ZOH integrator "
                                 f"only, got integrator {c.integrator!r}")
            if c.period != c0.period or c.n_elements != c0.n_elements:
                raise ValueError(f"plant {i}: every member needs the same period and "
                                 f"n_elements (got {c.period}, {c.n_elements}; the first has "
                                 f"{c0.period}, {c0.n_elements})")
        self.B = B = len(self.configs)
        self.period = c0.period
        self.period_ns = period_to_ns(c0.period)
        models = [_model(c.link, c.n_elements) for c in self.configs]
        m0 = models[0]
        self.n = n = m0.n_state
        self.nq, self.N = m0.n_q, m0.N
        if group is None:
            m = _runs(self.configs)
        else:
            m = int(group)
            if m < 1 or B % m or any(c != self.configs[g - g % m]
                                     for g, c in enumerate(self.configs)):
                raise ValueError(f"group = {group}: the batch of {B} must be groups of {group} "
                                 f"consecutive members with one plant each")
        self.m = m
        self.G = B // m
        self._PG = np.stack([_phi_gamma_t(c.link, c.n_elements, c.period)
                             for c in self.configs[::m]])  # (G, n+1, n)
        self.dnu = np.array([md.dnu for md in models])
        self.torque_limit = np.array([c.torque_limit for c in self.configs])
        self._x0 = np.zeros((B, n))
        for b, (c, md) in enumerate(zip(self.configs, models, strict=True)):
            if c.initial_state == "paper":
                self._x0[b] = md.paper_initial_state()
            self._x0[b, 0] = c.xi0
        self.sensors = BatchSensors(self.configs, models)
        self._Xa = np.zeros((B, n + 1))  # [x ϖ] of every member
        self._out = np.zeros((self.G, m, n))
        self.reset()

    def reset(self) -> None:
        self._Xa[:, : self.n] = self._x0
        self._Xa[:, self.n] = 0.0
        self.k = 0
        self.clipped = np.zeros(self.B, dtype=np.int64)
        self.nonfinite = np.zeros(self.B, dtype=np.int64)
        self.sensors.reset()

    def outputs(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """ξ, ξ̇, c_l, ċ_l, c''(0) of every member (arrays over B)."""
        X, nq, N = self._Xa, self.nq, self.N
        return X[:, 0], X[:, nq], X[:, N], X[:, nq + N], 2.0 * X[:, 1] / self.dnu**2

    def sample(self) -> tuple[np.ndarray, ...]:
        """The sensor samples at t_k (ξ, ξ̇, c_l, ċ_l over B; call once per k)."""
        return self.sensors.measure(self.k, *self.outputs())

    def advance(self, varpi: np.ndarray) -> None:
        """Hold each member's (sanitized) torque over [t_k, t_{k+1}) and step them all."""
        value, nonfinite, clipped = sanitize_torques(varpi, self.torque_limit)
        self.nonfinite += nonfinite
        self.clipped += clipped
        Xa = self._Xa
        Xa[:, self.n] = value
        np.matmul(Xa.reshape(self.G, self.m, self.n + 1), self._PG, out=self._out)
        Xa[:, : self.n] = self._out.reshape(self.B, self.n)
        self.k += 1

    def check_finite(self) -> None:
        """Loud if a state became non-finite (cannot happen with sanitized torques)."""
        bad = np.nonzero(~np.isfinite(self._Xa).all(axis=1))[0]
        if len(bad):
            raise FloatingPointError(f"plant state of members {bad.tolist()} became "
                                     f"non-finite by k = {self.k}")


class BatchSensors:
    """Each member's sensors (ideal or rig), measured for all members at once."""

    def __init__(self, configs: Sequence[PlantConfig], models: Sequence[FDLinkModel]) -> None:
        self.B = len(configs)
        self.rig = np.array([c.sensors == "rig" for c in configs])
        self.idx = np.nonzero(self.rig)[0]
        rigs = [configs[b].rig for b in self.idx.tolist()]
        h = configs[0].period
        self.seeds = [r.seed for r in rigs]
        self.noise_std = np.array([r.noise_std_v for r in rigs])
        self.m_per_volt = np.array([r.gauge_m_per_volt for r in rigs])
        self.adc_range = np.array([r.adc_range_v for r in rigs])
        self.adc_step = np.array([2 * r.adc_range_v / 2**r.adc_bits for r in rigs])
        self.count = np.array([2 * math.pi / r.encoder_counts for r in rigs])
        self.calibration = np.array([models[b].tip_per_root_curvature()
                                     for b in self.idx.tolist()])
        cutoff = np.array([r.velocity_cutoff_hz for r in rigs])
        self._xi_rate = FilteredDifference(h, cutoff)
        self._tip_rate = FilteredDifference(h, cutoff)
        self.reset()

    def reset(self) -> None:
        self._rngs = [np.random.default_rng(s) for s in self.seeds]
        self._noise = np.zeros((len(self.idx), 0))
        self._block0 = 0
        self._xi_rate.reset()
        self._tip_rate.reset()

    def _noise_at(self, k: int) -> np.ndarray:
        """Standard normal draw k of each rig member (its own generator, in order)."""
        j = k - self._block0
        if j >= self._noise.shape[1]:
            self._block0 = k
            self._noise = np.array([r.standard_normal(NOISE_BLOCK) for r in self._rngs])
            j = 0
        return self._noise[:, j]

    def measure(self, k: int, xi: np.ndarray, xi_dot: np.ndarray, c_l: np.ndarray,
                c_l_dot: np.ndarray, curvature: np.ndarray) -> tuple[np.ndarray, ...]:
        if not len(self.idx):
            return xi, xi_dot, c_l, c_l_dot
        xi, xi_dot, c_l, c_l_dot = xi.copy(), xi_dot.copy(), c_l.copy(), c_l_dot.copy()
        i = self.idx
        enc = encoder_reading(xi[i], self.count)
        gauge = gauge_reading(curvature[i], self.calibration, self.m_per_volt,
                              self.noise_std * self._noise_at(k), self.adc_range,
                              self.adc_step) * self.m_per_volt
        xi[i], xi_dot[i] = enc, self._xi_rate(enc)
        c_l[i], c_l_dot[i] = gauge, self._tip_rate(gauge)
        return xi, xi_dot, c_l, c_l_dot
