"""The simulated plant: model + integrator + sensors + torque safety, one period at a time.

This is what both the offline study and the plant node step, so the two cannot differ:
sample k is taken at t_k = k·period (integer ns, :mod:`timebase`), the torque answering it
is sanitized (:func:`sanitize_torque`) and held over [t_k, t_{k+1}).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from flexlink_common.timebase import period_to_ns, seconds
from flexlink_common.validation import FromMapping, integer, positive, real

from .fd_model import FDLinkModel, Outputs
from .fd_scheme import PAPER_DT, FDStepper
from .params import LinkParams
from .sensors import IdealSensors, Measurement, RigSensorConfig, RigSensors, Sensors
from .zoh import ZOHStepper

INTEGRATORS = ("zoh", "fd")
SENSOR_KINDS = ("ideal", "rig")
INITIAL_STATES = ("paper", "rest")


def sanitize_torque(varpi: float, limit: float) -> tuple[float, str]:
    """The torque that may be applied for a requested one, and why it changed.

    Non-finite → 0 ("nonfinite"); |ϖ| > limit → clipped to ±limit ("clipped"); else "ok".
    """
    try:
        value = float(varpi)
    except (TypeError, ValueError):
        return 0.0, "nonfinite"
    if not math.isfinite(value):
        return 0.0, "nonfinite"
    if value > limit:
        return limit, "clipped"
    if value < -limit:
        return -limit, "clipped"
    return value, "ok"


def sanitize_torques(varpi: np.ndarray, limit: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`sanitize_torque` over a batch: (values, non-finite mask, clipped mask)."""
    nonfinite = ~np.isfinite(varpi)
    value = np.where(nonfinite, 0.0, varpi)
    clipped = np.abs(value) > limit
    return np.clip(value, -limit, limit), nonfinite, clipped


@dataclass(frozen=True)
class PlantConfig(FromMapping):
    """Everything that defines a simulated plant; validated, with the paper's defaults."""

    WHERE = "plant parameter"
    SECTIONS = {"link": LinkParams, "rig": RigSensorConfig}

    link: LinkParams = field(default_factory=LinkParams)
    n_elements: int = 19
    integrator: str = "zoh"
    period: float = 1e-3  # s, the hardware (control) rate
    fd_dt: float = PAPER_DT  # s, largest FD step (integrator "fd")
    sensors: str = "ideal"
    rig: RigSensorConfig = field(default_factory=RigSensorConfig)
    initial_state: str = "paper"
    xi0: float = 0.0
    torque_limit: float = 10.0  # N·m

    def __post_init__(self) -> None:
        if self.integrator not in INTEGRATORS:
            raise ValueError(f"integrator must be one of {INTEGRATORS}, got {self.integrator!r}")
        if self.sensors not in SENSOR_KINDS:
            raise ValueError(f"sensors must be one of {SENSOR_KINDS}, got {self.sensors!r}")
        if self.initial_state not in INITIAL_STATES:
            raise ValueError(
                f"initial_state must be one of {INITIAL_STATES}, got {self.initial_state!r}")
        where = "plant parameter"
        object.__setattr__(self, "n_elements", integer(where, "n_elements", self.n_elements))
        for name in ("period", "fd_dt", "torque_limit"):
            object.__setattr__(self, name, positive(where, name, getattr(self, name)))
        object.__setattr__(self, "xi0", real(where, "xi0", self.xi0))
        period_to_ns(self.period, "period")


class Plant:
    """A simulated link advanced one control period per :meth:`advance`."""

    def __init__(self, config: PlantConfig | None = None) -> None:
        self.config = c = config if config is not None else PlantConfig()
        self.model = FDLinkModel(c.link, c.n_elements)
        self.period_ns = period_to_ns(c.period)
        if c.integrator == "zoh":
            self.stepper: ZOHStepper | FDStepper = ZOHStepper(self.model, c.period)
        else:
            self.stepper = FDStepper(self.model, c.period, c.fd_dt)
        if c.sensors == "ideal":
            self.sensors: Sensors = IdealSensors()
        else:
            self.sensors = RigSensors(c.period, self.model.tip_per_root_curvature(), c.rig)
        self.reset()

    def reset(self) -> None:
        """Back to the configured initial state at k = 0."""
        c = self.config
        if c.initial_state == "paper":
            self.x = self.model.paper_initial_state()
        else:
            self.x = np.zeros(self.model.n_state)
        self.x[0] = c.xi0
        self.k = 0
        self.varpi = 0.0  # the torque held over the current period
        self.rejected = {"nonfinite": 0, "clipped": 0}
        self.sensors.reset()

    @property
    def t_ns(self) -> int:
        return self.k * self.period_ns

    @property
    def t(self) -> float:
        return seconds(self.t_ns)

    def outputs(self) -> Outputs:
        """The true outputs at t_k."""
        return self.model.outputs(self.x)

    def sample(self) -> Measurement:
        """The sensor sample at t_k (call once per k: rig sensors are stateful)."""
        return self.sensors.measure(self.outputs())

    def profile(self) -> np.ndarray:
        return self.model.profile(self.x)

    def energy(self) -> float:
        return self.model.energy(self.x)

    def advance(self, varpi: float) -> str:
        """Hold the (sanitized) torque over [t_k, t_{k+1}) and step; returns its status."""
        value, status = sanitize_torque(varpi, self.config.torque_limit)
        if status != "ok":
            self.rejected[status] += 1
        self.varpi = value
        self.x = self.stepper.step(self.x, value)
        self.k += 1
        if not math.isfinite(self.x @ self.x):  # NaN/inf anywhere; cannot happen, be loud
            raise FloatingPointError(f"plant state became non-finite at k = {self.k}")
        return status
