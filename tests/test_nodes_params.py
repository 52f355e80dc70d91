"""The shipped parameter files are the code's defaults (written by the build from them), every
parameter is described, and the injector's parameters are the library's one schema."""

import math

import pytest
import yaml
from ros_harness import share

from flexlink_common.param_file import check_described, flatten, render
from flexlink_common.ros_args import load_params_file, node_parameters
from flexlink_control import controller_params
from flexlink_faults import injector_params
from flexlink_faults.injector import make_injector
from flexlink_hardware import driver_params
from flexlink_record import recorder_params
from flexlink_sim import plant_params

NODES = [
    ("flexlink_sim", plant_params),
    ("flexlink_control", controller_params),
    ("flexlink_faults", injector_params),
    ("flexlink_hardware", driver_params),
    ("flexlink_record", recorder_params),
]


@pytest.mark.parametrize("package, module", NODES, ids=[n[0] for n in NODES])
def test_installed_parameter_files_are_the_code_defaults(package, module):
    for name, _title, defaults, descriptions, *_ in module.PARAM_FILES:
        doc = yaml.safe_load(share(package, "config", name).read_text())
        assert flatten(doc["/**"]["ros__parameters"]) == flatten(defaults), name
        check_described(defaults, descriptions)


def test_a_parameter_without_description_fails_the_build():
    with pytest.raises(KeyError, match="undescribed.*'b'"):
        render({"a": 1, "b": 2}, {"a": "one"}, "t")
    with pytest.raises(KeyError, match="unknown.*'c'"):
        render({"a": 1}, {"a": "one", "c": "three"}, "t")


def test_driver_fake_file_is_the_driver_file_on_the_fake_card():
    fake = dict(flatten(driver_params.FAKE_DEFAULTS))
    assert fake.pop("card_type") == "fake"
    real = dict(flatten(driver_params.DEFAULTS))
    real.pop("card_type")
    assert fake == real


@pytest.mark.parametrize("kind", ["none", "paper40", "intervals", "random", "stuck"])
def test_every_fault_kind_builds_from_the_node_parameters(kind):
    p = yaml.safe_load(yaml.safe_dump(injector_params.DEFAULTS))
    p["faults"]["kind"] = kind
    lib = {k: p[k] for k in ("deadzone", "faults")}
    inj = make_injector(lib)
    assert inj.schedule is not None and inj.deadzone is not None
    assert math.isfinite(inj.apply(1_500_000_000, 0.5).varpi)
    p["deadzone"]["enabled"] = p["faults"]["enabled"] = False  # each part switchable
    off = make_injector(lib)
    assert off.deadzone is None and off.schedule is None
    assert off.apply(1_500_000_000, 0.5).varpi == 0.5


def test_intervals_of_unequal_length_are_refused():
    p = yaml.safe_load(yaml.safe_dump(injector_params.DEFAULTS))
    p["faults"]["kind"] = "intervals"
    p["faults"]["intervals"]["t_e"] = [2.0, 3.0]
    p["faults"]["intervals"]["t_s"] = [1.0, 2.0, 3.0]
    with pytest.raises(ValueError, match="faults.intervals"):
        make_injector({k: p[k] for k in ("deadzone", "faults")})


def test_composed_reads_the_node_sections_of_a_parameter_file(tmp_path):
    f = tmp_path / "p.yaml"
    f.write_text("/**:\n  ros__parameters:\n    a: 1\n    b: {c: 2}\n"
                 "/**/plant:\n  ros__parameters:\n    a: 3\n"
                 "controller:\n  ros__parameters:\n    a: 4\n")
    doc = load_params_file(f)
    assert node_parameters(doc, "plant", "flexlink") == {"a": 3, "b.c": 2}
    assert node_parameters(doc, "controller", "flexlink") == {"a": 4, "b.c": 2}
    assert node_parameters(doc, "injector", "flexlink") == {"a": 1, "b.c": 2}
