"""The closed loop offline: plant → controller → injector → plant, one sample at a time.

This is the same chain the three nodes run (plant node, controller node, injector node):
the same library calls in the same order, with times in integer nanoseconds, so a lockstep
run through the ROS graph reproduces :func:`run` sample for sample.

    sample k:  m_k = plant.sample()             (sensors at t_k)
               u_k = controller.update(m_k)     (adaptive states advance to k+1)
               ϖ_k = injector.apply(t_k, u_k)   (dead-zone, then the fault law over the
                                                 hold interval [t_k, t_k+1))
               plant.advance(ϖ_k)               (ϖ_k held over [t_k, t_{k+1}))
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from flexlink_control.base import Sample
from flexlink_control.factory import make_controller
from flexlink_faults.injector import make_injector
from flexlink_sim.plant import Plant, PlantConfig

from .rundata import RunData, RunRecorder


@dataclass(frozen=True)
class Scenario:
    """One run: plant, controller (and gain overrides), actuator model, duration.

    The controller is sampled at the plant's period (one command per sensor sample).
    """

    controller: str = "diftc"
    gains: Mapping[str, Any] | None = None
    plant: PlantConfig = field(default_factory=PlantConfig)
    injector: Mapping[str, Any] = field(default_factory=dict)  # {}: the paper's (5) + (40)
    duration: float = 10.0
    xi_d: float = math.pi / 4
    profile_period: float = 0.01  # s between stored deflection profiles
    name: str = "paper"

    def __post_init__(self) -> None:
        if not math.isfinite(self.duration) or self.duration <= 0:
            raise ValueError(f"duration must be positive, got {self.duration!r}")
        if not math.isfinite(self.profile_period) or self.profile_period <= 0:
            raise ValueError(f"profile_period must be positive, got {self.profile_period!r}")
        # build the parts once so that a bad controller name, gain or fault config is
        # refused here, with its message, before any run starts
        make_controller(self.controller, self.gains, sample_period=self.plant.period,
                        xi_d=self.xi_d)
        make_injector(self.injector, self.plant.period)

    @property
    def n_samples(self) -> int:
        return round(self.duration / self.plant.period) + 1

    def describe(self) -> dict[str, Any]:
        """Plain-data description (for metadata in results and bags)."""
        from dataclasses import asdict

        return {
            "name": self.name,
            "controller": self.controller,
            "gains": dict(self.gains or {}),
            "plant": asdict(self.plant),
            "injector": dict(self.injector),
            "duration": self.duration,
            "xi_d": self.xi_d,
        }


def run(sc: Scenario, progress: Callable[[float], None] | None = None) -> RunData:
    """Simulate a scenario; ``progress(fraction)`` is called about 20 times."""
    plant = Plant(sc.plant)
    ctrl = make_controller(sc.controller, sc.gains, sample_period=sc.plant.period,
                           xi_d=sc.xi_d, u_max=sc.plant.torque_limit)
    inj = make_injector(sc.injector, sc.plant.period, sc.plant.torque_limit)
    rec = RunRecorder(sc.controller, sc.describe())
    n = sc.n_samples
    profile_every = max(1, round(sc.profile_period / sc.plant.period))
    tick = max(1, n // 20)
    nu = plant.model.nu
    for k in range(n):
        t = plant.t
        m = plant.sample()
        out = ctrl.update(Sample(t, m.xi, m.xi_dot, m.c_l, plant.t_ns))
        a = inj.apply(plant.t_ns, out.u)
        rec.add(t=t, xi=m.xi, xi_dot=m.xi_dot, c_l=m.c_l, c_l_dot=m.c_l_dot, xi_d=ctrl.xi_d,
                u=out.u, U=a.U, varpi=a.varpi, fault_active=a.fault.active, state=out.state)
        if k % profile_every == 0:
            rec.add_profile(t, nu, plant.profile())
        if k + 1 < n:
            plant.advance(a.varpi)
        if progress is not None and k % tick == 0:
            progress(k / n)
    if progress is not None:
        progress(1.0)
    return rec.finish()
