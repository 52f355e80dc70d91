"""The per-sample work of the controller and of the injector (no rclpy): the nodes and the
in-process loop call these, and they must be the library's law and actuator, unchanged."""

import math

import pytest

from flexlink_control.base import Sample
from flexlink_control.factory import make_controller
from flexlink_control.step import ControlStep, check_xi_d
from flexlink_faults.injector import make_injector
from flexlink_faults.step import ActuatorStep, switchable

PERIOD_NS = 1_000_000


def test_control_step_is_the_law_sample_for_sample():
    law, ref = (make_controller("diftc", None, sample_period=1e-3, xi_d=math.pi / 4)
                for _ in range(2))
    step = ControlStep(law, PERIOD_NS)
    for k in range(50):
        t_ns = k * PERIOD_NS
        xi, xi_dot, c_l = 0.01 * k, 0.1, 0.001 * math.sin(k)
        cmd = step.command(t_ns, xi, xi_dot, c_l)
        out = ref.update(Sample(t_ns / 1e9, xi, xi_dot, c_l))
        assert cmd.u == out.u and cmd.t_ns == t_ns and not cmd.refused
        assert cmd.state == {**out.state, "xi_d": math.pi / 4}
    assert step.command(50 * PERIOD_NS, 0.0, 0.0, 0.0, want_state=False).state is None


def test_control_step_refuses_a_nonfinite_sample_without_touching_the_law():
    law, ref = (make_controller("diftc", None, sample_period=1e-3, xi_d=0.5)
                for _ in range(2))
    step = ControlStep(law, PERIOD_NS)
    step.command(0, 0.1, 0.0, 0.0)
    ref.update(Sample(0.0, 0.1, 0.0, 0.0))
    cmd = step.command(PERIOD_NS, math.nan, 0.0, 0.0)
    assert cmd.u == 0.0 and cmd.state is None and "finite" in cmd.refused
    assert step.counts["unusable"] == 1
    # the adaptive states did not move: the next sample is answered as if NaN never came
    assert step.command(PERIOD_NS, 0.2, 0.0, 0.0).u == ref.update(
        Sample(1e-3, 0.2, 0.0, 0.0)).u
    assert step.refuse(2 * PERIOD_NS, "layout").u == 0.0 and step.counts["unusable"] == 2


def test_control_step_says_an_odd_sample_spacing_once():
    step = ControlStep(make_controller("pdc", None, sample_period=1e-3, xi_d=0.0), PERIOD_NS)
    assert step.period_note(PERIOD_NS, 0) == ""
    assert "2000000 ns apart" in step.period_note(3 * PERIOD_NS, PERIOD_NS)
    assert step.period_note(5 * PERIOD_NS, 3 * PERIOD_NS) == ""


@pytest.mark.parametrize("bad", [math.nan, math.inf, True, "0.5", None])
def test_xi_d_must_be_a_finite_number(bad):
    with pytest.raises(ValueError, match="xi_d"):
        check_xi_d(bad)


def test_actuator_step_is_the_injector_and_zeroes_a_nonfinite_command():
    step, ref = switchable({}), make_injector({})
    for k in range(2000):
        t_ns = k * PERIOD_NS
        u = math.sin(k / 100)
        a, b = step.apply(t_ns, u), ref.apply(t_ns, u)
        assert a.varpi == b.varpi and a.U == b.U and a.fault == b.fault
    out = step.apply(2000 * PERIOD_NS, math.inf)
    assert math.isfinite(out.varpi) and out.kind == "nonfinite"
    assert step.counts == {"nonfinite": 1, "layout": 0}
    assert step.refuse_layout(2001 * PERIOD_NS, "two efforts").kind == "layout"
    assert step.counts["layout"] == 1


def test_each_stage_switches_off_and_on_again_while_running():
    step = switchable({"deadzone": {"enabled": False}, "faults": {"enabled": True}})
    assert not step.enabled("deadzone") and step.enabled("faults")
    step.set_enabled("deadzone", True)
    step.set_enabled("faults", False)
    assert step.apply(500 * PERIOD_NS, 0.5).varpi == make_injector(
        {"faults": {"enabled": False}}).apply(500 * PERIOD_NS, 0.5).varpi
    with pytest.raises(ValueError, match="true or false"):
        step.set_enabled("faults", 1)
    with pytest.raises(ValueError, match="stage"):
        step.set_enabled("gains", True)


def test_a_bad_enabled_value_is_refused_with_the_library_message():
    with pytest.raises(ValueError, match="enabled"):
        switchable({"faults": {"enabled": "yes"}})
    assert isinstance(switchable({}), ActuatorStep)
