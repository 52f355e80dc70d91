"""The injector over a batch: each member its own dead-zone (5) and fault schedule (16).

Member b's actuator is :func:`flexlink_faults.injector.make_injector` of its own config;
here the dead-zone runs on arrays (:func:`dead_zone`, a member without one has the identity
d = 1, rho = 0) and every member's fault law is decided for all its hold intervals before
the run (:func:`hold_interval_states`), so a step costs a few array operations.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from flexlink_common.timebase import period_to_ns
from flexlink_sim.plant import sanitize_torques

from .deadzone import dead_zone
from .injector import TORQUE_LIMIT, make_injector
from .schedules import faulted, hold_interval_states


class BatchInjector:
    """u (B) -> U = D(u) -> varpi over [t_k, t_k+1), for sample k of a run of n samples.

    ``limits``: each member's actuator range (N m; default the plant's): u and varpi are
    brought inside it as :meth:`Injector.apply` does (non-finite -> 0, beyond -> clipped);
    :attr:`nonfinite` and :attr:`clipped` count, per member, the samples whose varpi (the
    torque the plant gets) had to be."""

    def __init__(self, configs: Sequence[Mapping[str, Any]], period: float, n: int,
                 limits: Sequence[float] | None = None) -> None:
        limits = [TORQUE_LIMIT] * len(configs) if limits is None else list(limits)
        # validated as one run's; members with one config (a campaign's history under each
        # controller) share its injector and its fault states
        keys = [repr((sorted(c.items()) if isinstance(c, Mapping) else c, lim))
                for c, lim in zip(configs, limits, strict=True)]
        unique = {k: i for i, k in reversed(list(enumerate(keys)))}
        made = {k: make_injector(configs[i], period, limits[i]) for k, i in unique.items()}
        self.limit = np.array([made[k].limit for k in keys])
        self.nonfinite = np.zeros(len(keys), dtype=np.int64)
        self.clipped = np.zeros(len(keys), dtype=np.int64)
        injectors = [made[k] for k in keys]
        self.B = len(injectors)
        period_ns = period_to_ns(period, "injector period")
        dz = [(i.deadzone.d_r, i.deadzone.d_l, i.deadzone.rho_r, i.deadzone.rho_l)
              if i.deadzone is not None else (1.0, 1.0, 0.0, 0.0) for i in injectors]
        self.d_r, self.d_l, self.rho_r, self.rho_l = (np.array(v) for v in zip(*dz, strict=True))
        decided = {}
        for k, i in unique.items():
            try:
                decided[k] = hold_interval_states(made[k].schedule, n, period_ns)
            except ValueError as e:
                raise ValueError(f"injector {i}: {e}") from None
        # (n, B): row k holds every member's hold interval k (one transposing copy each)
        self.active, self.phi, self.U_f = (
            np.ascontiguousarray(np.array([decided[key][j] for key in keys]).T)
            for j in range(3))

    def apply(self, k: int, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(varpi, U, fault active) of every member for sample k's command u."""
        u = sanitize_torques(u, self.limit)[0]
        U = dead_zone(u, self.d_r, self.d_l, self.rho_r, self.rho_l)
        varpi, nonfinite, clipped = sanitize_torques(faulted(U, self.phi[k], self.U_f[k]),
                                                     self.limit)
        self.nonfinite += nonfinite
        self.clipped += clipped
        return varpi, U, self.active[k]
