"""Every parameter a node is given is checked by the node itself, at start, however it came
(a --params-file, a -p after it, the file's YAML), with exit 2 and a message naming it; and
every parameter is declared with its description, range and read-only flag, as
`ros2 param describe` shows them (the describe_parameters service it calls)."""

import math
import subprocess

import pytest
from probe import Probe
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import DescribeParameters, SetParameters
from ros_harness import NodeProcess, executable, ros_env, share

from flexlink_bringup import graph
from flexlink_common.param_file import check_value, range_text, render
from flexlink_common.ros_args import requested_parameters, scalar
from flexlink_control import controller_params


def start(domain, name, *ros, timeout=60):
    """The node's executable with its shipped file, then ros: (exit code, output)."""
    s = graph.spec(name)
    args = [str(executable(s.package, s.executable)), "--ros-args", "--params-file",
            str(share(s.package, "config", s.params_file)), *ros]
    p = subprocess.run(args, env=ros_env(domain), capture_output=True, text=True,
                       timeout=timeout)
    return p.returncode, p.stdout + p.stderr


@pytest.mark.parametrize("node, assignment, name", [
    ("controller", "xi_d:=abc", "xi_d"),
    ("controller", "sample_period:=abc", "sample_period"),
    ("injector", "deadzone.d_r:=abc", "deadzone.d_r"),
    ("plant", "plant.period:=abc", "plant.period"),
    ("plant", "duration:=abc", "duration"),
    ("plant", "duration:=.nan", "duration"),
    ("plant", "duration:=nan", "duration"),
    ("plant", "plant.n_elements:=19.5", "plant.n_elements"),
    ("plant", "min_subscribers:=true", "min_subscribers"),
    ("controller", "xi_d:=1e6", "xi_d"),  # outside its range
])
def test_an_override_after_the_file_is_checked_by_the_node(domain, node, assignment, name):
    """Issue 14.8: rcl keeps the file's value when -p gives another type; the node refuses."""
    code, out = start(domain, node, "-p", assignment)
    assert code == 2, out
    line = next(ln for ln in out.splitlines() if "configuration error" in ln)
    assert f"parameter {name}" in line and "Traceback" not in out, out


def test_a_file_value_is_checked_too(domain, tmp_path):
    bad = tmp_path / "plant.yaml"
    bad.write_text("/**:\n  ros__parameters:\n    plant:\n      n_elements: 19.5\n"
                   "      torque_limit: .inf\n")
    code, out = start(domain, "plant", "--params-file", str(bad))
    assert code == 2 and "parameter plant.n_elements" in out, out


@pytest.mark.parametrize("text, expect", [
    ("/**:\n  ros__parameters:\n    duration: [1\n", "not valid YAML (line"),
    ("/**:\n  ros__parameters:\n    duration: .inf\n", "parameter duration"),
    ("just text\n", "expected a mapping"),
])
def test_a_bad_parameter_file_is_one_line_and_exit_2(domain, tmp_path, text, expect):
    bad = tmp_path / "bad.yaml"
    bad.write_text(text)
    code, out = start(domain, "plant", "--params-file", str(bad))
    assert code == 2, out
    assert expect in out and "Traceback" not in out and "RCLError" not in out, out


def test_an_unwritable_samples_file_is_refused_at_start(domain, tmp_path):
    for path in (tmp_path / "no" / "such" / "dir" / "s.npz", tmp_path):
        code, out = start(domain, "plant", "-p", f"samples_file:={path}")
        assert code == 2 and "parameter samples_file" in out, out
    ok = tmp_path / "s.npz"
    from flexlink_common.writable import check_writable

    assert check_writable("samples_file", str(ok)) == str(ok) and not ok.exists()


def test_a_good_override_after_the_file_is_the_value_used(domain, tmp_path):
    """An integer where a number is meant is taken (as rcl would drop it after a file's
    double): the plant runs 0.05 s, not the file's 'until stopped'."""
    p = NodeProcess("flexlink_sim", "plant", ["--ros-args", "--params-file",
                    str(share("flexlink_sim", "config", "plant.yaml")), "-p", "duration:=1",
                    "-p", "mode:=lockstep"], domain, tmp_path)
    try:
        assert p.wait_for_output("duration 1.0 s", timeout=30), p.output()
    finally:
        p.stop()


def test_the_parsing_is_rcls():
    assert scalar("1e-3") == 0.001 and scalar("3") == 3 and scalar("yes") is True
    assert scalar("abc") == "abc" and scalar("1", quoted=True) == "1"
    assert math.isnan(scalar("nan")) and scalar("-.inf") == -math.inf
    argv = ["plant", "--ros-args", "-p", "a:=1", "-p", "controller:b:=2", "-p", "plant:c:=x",
            "-r", "__node:=plant", "--", "-p", "d:=4"]
    assert requested_parameters(argv, "plant", "/flexlink") == {
        "a": (1, "-p a:=1"), "c": ("x", "-p plant:c:=x")}


def test_check_value_takes_the_defaults_type():
    assert check_value("a", 2, 1.0) == 2.0 and isinstance(check_value("a", 2, 1.0), float)
    assert check_value("a", [1, 2], [0.5]) == [1.0, 2.0]
    for value, default in ((19.5, 19), (True, 1), ("1", 1.0), (math.inf, 1.0), (1, "x"),
                           ([1, "a"], [1.0])):
        with pytest.raises(ValueError, match="parameter a"):
            check_value("a", value, default)
    with pytest.raises(ValueError, match=r"in \[0, 99\]"):
        check_value("a", 100, 1, (0, 99))


def test_the_generated_files_show_each_range():
    text = render({"a": 1.0, "b": 2}, {"a": "one", "b": "two"}, "t", ranges={"a": (0.0, None)})
    assert "a: 1.0  # one [range [0, inf)]" in text and "b: 2  # two\n" in text
    xml = share("flexlink_control", "config", "controller.yaml").read_text()
    assert f"[range {range_text(controller_params.RANGES['xi_d'])}]" in xml


def _call(probe, srv_type, name, request, timeout=20):
    client = probe.node.create_client(srv_type, name)
    assert client.wait_for_service(timeout_sec=timeout), name
    future = client.call_async(request)
    assert probe.wait_until(future.done, timeout), name
    return future.result()


def test_ros2_param_describe_shows_description_range_and_read_only(domain, tmp_path):
    """Issue 10.7: each parameter's descriptor (what `ros2 param describe` prints)."""
    p = NodeProcess("flexlink_control", "controller", graph.ros_args(
        graph.spec("controller"), "realtime"), domain, tmp_path)
    try:
        assert p.wait_for_output("waiting for a torque_command subscriber"), p.output()
        with Probe(domain) as probe:
            names = ["xi_d", "sample_period", "controller", "diftc.gamma", "diftc.sigma_hat0"]
            got = {d.name: d for d in _call(probe, DescribeParameters,
                                            "/flexlink/controller/describe_parameters",
                                            DescribeParameters.Request(names=names)).descriptors}
            xi = got["xi_d"]
            assert "reference hub angle" in xi.description and not xi.read_only
            r = xi.floating_point_range[0]
            assert (r.from_value, r.to_value) == (-2 * math.pi, 2 * math.pi)
            assert got["sample_period"].read_only and got["controller"].read_only
            assert got["diftc.gamma"].floating_point_range[0].from_value == 0.0
            assert got["diftc.sigma_hat0"].description.startswith("diftc:")
            result = _call(probe, SetParameters, "/flexlink/controller/set_parameters",
                           SetParameters.Request(parameters=[
                               _double("sample_period", 0.002), _double("xi_d", 1e6),
                               _double("xi_d", 0.5)])).results
            assert [r.successful for r in result] == [False, False, True]
    finally:
        assert p.stop() == 0, p.output()


def _double(name, value):
    return ParameterMsg(name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE,
                                                        double_value=value))
