"""Every configuration dataclass is built from a plain mapping by one rule
(flexlink_common.validation.FromMapping): unknown keys refused naming the section and the
key, nested sections built by their own class, a non-mapping refused."""

from __future__ import annotations

import pytest

from flexlink_common.plausibility import PlausibilityBounds
from flexlink_common.validation import FromMapping
from flexlink_hardware.config import DriverConfig
from flexlink_hardware.fake_hil import FakeCardConfig
from flexlink_hardware.motor import MotorParams
from flexlink_hardware.safety import SafetyConfig
from flexlink_hardware.wiring import Amplifier, Channels, Encoder, Gauge
from flexlink_sim.guard import TripConfig
from flexlink_sim.params import LinkParams
from flexlink_sim.plant import PlantConfig
from flexlink_sim.sensors import RigSensorConfig

CLASSES = [PlausibilityBounds, DriverConfig, FakeCardConfig, MotorParams, SafetyConfig,
           Amplifier, Channels, Encoder, Gauge, TripConfig, LinkParams, PlantConfig,
           RigSensorConfig]


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
def test_each_builds_its_defaults_and_refuses_an_unknown_key_by_name(cls):
    assert issubclass(cls, FromMapping)
    assert cls.from_mapping({}) == cls()
    with pytest.raises(ValueError, match=rf"^{cls.WHERE}: unknown key\(s\) 'bogus'"):
        cls.from_mapping({"bogus": 1})
    with pytest.raises(ValueError, match=rf"^{cls.WHERE}: expected a mapping"):
        cls.from_mapping([("bogus", 1)])


def test_nested_sections_are_built_by_their_own_class_and_named_there():
    c = DriverConfig.from_mapping({"card_type": "fake", "motor": {"R_m": 2.5},
                                   "plausibility": PlausibilityBounds(xi_max=3.0)})
    assert isinstance(c.motor, MotorParams) and c.motor.R_m == 2.5
    assert c.plausibility.xi_max == 3.0  # an instance is taken as it is
    with pytest.raises(ValueError, match=r"^motor: unknown key\(s\) 'Rm'"):
        DriverConfig.from_mapping({"motor": {"Rm": 2.5}})
    p = PlantConfig.from_mapping({"link": {"EI": 0.2}, "rig": {}})
    assert p.link == LinkParams(EI=0.2) and p.rig == RigSensorConfig()
    with pytest.raises(ValueError, match=r"^link parameter: must|^link parameter: EI"):
        PlantConfig.from_mapping({"link": {"EI": -1.0}})
