"""A campaign: distributions over the scenario, crossed with controllers and gain sets.

campaign.yaml (every key optional but ``histories``; a range [lo, hi] is drawn uniformly,
a single number is fixed, a list of words is a uniform choice)::

    name: faults-2500
    seed: 1                 # history i draws from numpy.random.default_rng([seed, i])
    histories: 2500
    duration: 10.0          # s per run, at the plant's period
    xi_d: 0.7853981633974483
    controllers:            # each history runs under each of these (a gain set each)
      - {label: diftc, controller: diftc}
      - {label: pdc_soft, controller: pdc, gains: {k_p: 4.0}}
    scenario:
      faults:               # recurring intervals: gap, length, phi, bias kind and size
        enabled: true
        gap: [0.5, 2.0]
        length: [0.2, 1.0]
        phi: [0.3, 1.0]
        bias_kind: [constant, exp_decay, sine]
        bias: [-0.1, 0.1]
        bias_rate: [0.1, 1.0]           # exp_decay, 1/s
        bias_frequency_hz: [0.5, 5.0]   # sine
      deadzone: {enabled: true, d_r: [0.9, 1.1], d_l: [1.0, 1.2], rho_r: [0.1, 0.3],
                 rho_l: [-0.3, -0.1]}
      plant:
        fraction: 0.1       # each link parameter (EI, T, l, m, C, I) times U(1-f, 1+f)
        initial_state: [paper, rest]
        xi0: [0.0, 0.0]
        sensors: [ideal, rig]           # rig: encoder + gauge, noise seeded per history
        noise_std_v: [0.0, 0.01]
        torque_limit: 10.0
    worst: {n: 4, metric: max_abs_cl_after_2s_m}   # per controller label, largest first
    chunk: 8                # histories per task

Run r is history r // C under controller entry r % C (C entries), so every run's
scenario follows from (spec, r) alone: results do not depend on how the runs are
chunked or where they run, and any row reruns alone (:func:`scenario_of`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import yaml

from flexlink_common.validation import check_keys
from flexlink_control.factory import CONTROLLERS
from flexlink_sim.params import LinkParams
from flexlink_sim.plant import PlantConfig
from flexlink_sim.sensors import RigSensorConfig
from flexlink_study.closed_loop import Scenario
from flexlink_study.metrics import METRIC_LABELS

TOP_KEYS = ("name", "seed", "histories", "duration", "xi_d", "controllers", "scenario",
            "worst", "chunk")
FAULT_DEFAULTS: dict[str, Any] = {
    "enabled": True, "gap": [0.5, 2.0], "length": [0.2, 1.0], "phi": [0.3, 1.0],
    "bias_kind": ["constant", "exp_decay", "sine"], "bias": [-0.1, 0.1],
    "bias_rate": [0.1, 1.0], "bias_frequency_hz": [0.5, 5.0]}
DEADZONE_DEFAULTS: dict[str, Any] = {
    "enabled": True, "d_r": [0.9, 1.1], "d_l": [1.0, 1.2], "rho_r": [0.1, 0.3],
    "rho_l": [-0.3, -0.1]}
PLANT_DEFAULTS: dict[str, Any] = {
    "fraction": 0.1, "initial_state": ["paper", "rest"], "xi0": 0.0,
    "sensors": ["ideal", "rig"], "noise_std_v": [0.0, 0.01], "torque_limit": 10.0}
WORST_DEFAULTS: dict[str, Any] = {"n": 4, "metric": "max_abs_cl_after_2s_m"}


def _draw(rng: np.random.Generator, where: str, spec: Any) -> Any:
    """A number (fixed), [lo, hi] (uniform), or a list of words (uniform choice)."""
    if isinstance(spec, bool) or isinstance(spec, str):
        return spec
    if isinstance(spec, (int, float)):
        return float(spec)
    if isinstance(spec, Sequence) and spec and all(isinstance(v, str) for v in spec):
        return spec[int(rng.integers(len(spec)))]
    if isinstance(spec, Sequence) and len(spec) == 2 and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) for v in spec):
        lo, hi = float(spec[0]), float(spec[1])
        if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
            raise ValueError(f"campaign: {where} must be [low, high] with low <= high, "
                             f"got {list(spec)}")
        return lo if lo == hi else float(rng.uniform(lo, hi))
    raise ValueError(f"campaign: {where} must be a number, [low, high] or a list of words, "
                     f"got {spec!r}")


def _section(where: str, given: Any, defaults: Mapping[str, Any]) -> dict[str, Any]:
    given = {} if given is None else given
    check_keys(f"campaign {where}", given, tuple(defaults))
    return {**defaults, **dict(given)}


@dataclass(frozen=True)
class Entry:
    """One controller and gain set a history runs under."""

    label: str
    controller: str
    gains: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class CampaignSpec:
    """A validated campaign.yaml (see the module doc)."""

    histories: int
    name: str = "campaign"
    seed: int = 0
    duration: float = 10.0
    xi_d: float = math.pi / 4
    entries: tuple[Entry, ...] = ()
    faults: Mapping[str, Any] = field(default_factory=lambda: dict(FAULT_DEFAULTS))
    deadzone: Mapping[str, Any] = field(default_factory=lambda: dict(DEADZONE_DEFAULTS))
    plant: Mapping[str, Any] = field(default_factory=lambda: dict(PLANT_DEFAULTS))
    worst: Mapping[str, Any] = field(default_factory=lambda: dict(WORST_DEFAULTS))
    chunk: int = 8

    @property
    def n_runs(self) -> int:
        return self.histories * len(self.entries)

    def as_dict(self) -> dict[str, Any]:
        """The plain form (written next to the results; the resume check compares it)."""
        return {"name": self.name, "seed": self.seed, "histories": self.histories,
                "duration": self.duration, "xi_d": self.xi_d,
                "controllers": [{"label": e.label, "controller": e.controller,
                                 "gains": dict(e.gains)} for e in self.entries],
                "scenario": {"faults": dict(self.faults), "deadzone": dict(self.deadzone),
                             "plant": dict(self.plant)},
                "worst": dict(self.worst), "chunk": self.chunk}


def parse_spec(doc: Mapping[str, Any]) -> CampaignSpec:
    """A CampaignSpec from a mapping; bad keys and values are refused by name."""
    if not isinstance(doc, Mapping):
        raise ValueError("campaign: the spec must be a mapping")
    check_keys("campaign", doc, TOP_KEYS)
    if "histories" not in doc:
        raise ValueError("campaign: histories (the number of fault histories) is required")
    histories = doc["histories"]
    if isinstance(histories, bool) or not isinstance(histories, int) or histories < 1:
        raise ValueError(f"campaign: histories must be a positive integer, got {histories!r}")
    entries = []
    for i, e in enumerate(doc.get("controllers") or [{"controller": c} for c in CONTROLLERS]):
        check_keys(f"campaign controllers[{i}]", e, ("label", "controller", "gains"))
        if e.get("controller") not in CONTROLLERS:
            raise ValueError(f"campaign controllers[{i}]: controller must be one of "
                             f"{', '.join(CONTROLLERS)}, got {e.get('controller')!r}")
        entries.append(Entry(str(e.get("label", e["controller"])), e["controller"],
                             dict(e.get("gains") or {})))
    labels = [e.label for e in entries]
    if len(set(labels)) != len(labels):
        raise ValueError(f"campaign: controller labels must be unique, got {labels}")
    scenario = doc.get("scenario") or {}
    check_keys("campaign scenario", scenario, ("faults", "deadzone", "plant"))
    worst = _section("worst", doc.get("worst"), WORST_DEFAULTS)
    if worst["metric"] not in METRIC_LABELS or worst["metric"] == "bounded":
        raise ValueError(f"campaign worst: metric must be one of the study's metrics, got "
                         f"{worst['metric']!r}")
    chunk = doc.get("chunk", 8)
    if isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1:
        raise ValueError(f"campaign: chunk must be a positive integer, got {chunk!r}")
    seed = doc.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"campaign: seed must be a non-negative integer, got {seed!r}")
    spec = CampaignSpec(
        histories=histories, name=str(doc.get("name", "campaign")), seed=seed,
        duration=float(doc.get("duration", 10.0)), xi_d=float(doc.get("xi_d", math.pi / 4)),
        entries=tuple(entries),
        faults=_section("scenario.faults", scenario.get("faults"), FAULT_DEFAULTS),
        deadzone=_section("scenario.deadzone", scenario.get("deadzone"), DEADZONE_DEFAULTS),
        plant=_section("scenario.plant", scenario.get("plant"), PLANT_DEFAULTS),
        worst=worst, chunk=chunk)
    for r in range(len(entries)):  # every draw and every gain set checked before a run
        scenario_of(spec, r)
    return spec


def load_spec(path: str) -> CampaignSpec:
    with open(path, encoding="utf-8") as fh:
        return parse_spec(yaml.safe_load(fh) or {})


def _faults(rng: np.random.Generator, f: Mapping[str, Any], duration: float) -> dict:
    """Recurring fault intervals up to the run's end, as the injector's ``intervals``."""
    if not f["enabled"]:
        return {"enabled": False, "kind": "none"}
    rows: dict[str, list] = {k: [] for k in ("t_s", "t_e", "phi", "bias", "bias_kind",
                                             "bias_rate", "bias_frequency_hz")}
    t = 0.0
    while True:
        t_s = t + _draw(rng, "faults.gap", f["gap"])
        if t_s >= duration:
            break
        length = _draw(rng, "faults.length", f["length"])
        if length <= 0:
            raise ValueError(f"campaign: faults.length must be > 0, got {f['length']!r}")
        rows["t_s"].append(t_s)
        rows["t_e"].append(t_s + length)
        rows["phi"].append(_draw(rng, "faults.phi", f["phi"]))
        rows["bias_kind"].append(_draw(rng, "faults.bias_kind", f["bias_kind"]))
        rows["bias"].append(_draw(rng, "faults.bias", f["bias"]))
        rows["bias_rate"].append(_draw(rng, "faults.bias_rate", f["bias_rate"]))
        rows["bias_frequency_hz"].append(_draw(rng, "faults.bias_frequency_hz",
                                               f["bias_frequency_hz"]))
        t = t_s + length
    if not rows["t_s"]:
        return {"enabled": True, "kind": "none"}
    return {"enabled": True, "kind": "intervals", "intervals": rows}


def history(spec: CampaignSpec, i: int) -> tuple[PlantConfig, dict]:
    """History i's plant and actuator (its own generator: default_rng([seed, i]))."""
    rng = np.random.default_rng([spec.seed, i])
    p = spec.plant
    frac = _draw(rng, "plant.fraction", p["fraction"])
    if not 0.0 <= frac < 1.0:
        raise ValueError(f"campaign: plant.fraction must be in [0, 1), got {frac!r}")
    base = LinkParams().as_dict()
    link = LinkParams(**{k: v * (1.0 + frac * (2.0 * rng.random() - 1.0))
                         for k, v in base.items()})
    sensors = _draw(rng, "plant.sensors", p["sensors"])
    noise = _draw(rng, "plant.noise_std_v", p["noise_std_v"])
    plant = PlantConfig(link=link, sensors=sensors,
                        rig=RigSensorConfig(noise_std_v=noise,
                                            seed=int(rng.integers(2**31))),
                        initial_state=_draw(rng, "plant.initial_state", p["initial_state"]),
                        xi0=_draw(rng, "plant.xi0", p["xi0"]),
                        torque_limit=_draw(rng, "plant.torque_limit", p["torque_limit"]))
    d = spec.deadzone
    deadzone = {"enabled": bool(d["enabled"])}
    for k in ("d_r", "d_l", "rho_r", "rho_l"):
        deadzone[k] = _draw(rng, f"deadzone.{k}", d[k])
    return plant, {"deadzone": deadzone, "faults": _faults(rng, spec.faults, spec.duration)}


def scenario_of(spec: CampaignSpec, r: int, plant_injector: tuple | None = None) -> Scenario:
    """Run r's Scenario (history r // C, controller entry r % C)."""
    C = len(spec.entries)
    if not 0 <= r < spec.histories * C:
        raise ValueError(f"campaign: run {r} is not in 0..{spec.histories * C - 1}")
    e = spec.entries[r % C]
    plant, injector = plant_injector or history(spec, r // C)
    return Scenario(controller=e.controller, gains=dict(e.gains) or None, plant=plant,
                    injector=injector, duration=spec.duration, xi_d=spec.xi_d,
                    name=f"{spec.name}/{r}/{e.label}")


def scenarios_of(spec: CampaignSpec, h0: int, h1: int) -> list[Scenario]:
    """The runs of histories h0..h1-1, history-major (one plant group per history)."""
    C = len(spec.entries)
    out = []
    for i in range(h0, h1):
        drawn = history(spec, i)
        out += [scenario_of(spec, i * C + j, drawn) for j in range(C)]
    return out


def scenario_from_description(d: Mapping[str, Any]) -> Scenario:
    """The Scenario a row's ``scenario`` column describes (Scenario.describe())."""
    return Scenario(controller=d["controller"], gains=d.get("gains") or None,
                    plant=PlantConfig.from_mapping(d["plant"]), injector=d["injector"],
                    duration=float(d["duration"]), xi_d=float(d["xi_d"]),
                    name=str(d.get("name", "rerun")))


__all__ = ["CampaignSpec", "Entry", "load_spec", "parse_spec", "scenario_of", "scenarios_of",
           "history", "scenario_from_description"]
