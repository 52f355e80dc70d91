"""launch/flexlink.launch.py, run for real over launch_stub (launch and launch_ros with the
Jazzy classes' signatures and type checks, and a LaunchService for what the file uses):
the launch file starts the processes run_graph starts, with the same command lines, ends
when the plant ends, fails when a node fails, and its recordings hold every sample."""

import pytest
from launch_stub import ExecuteProcess, Node, OnProcessExit, Service, load
from ros_harness import ROOT, allocate_domain, ros_env

from flexlink_bringup import graph, run_graph
from flexlink_record.reader import BagReader

LAUNCH_FILE = ROOT / "src" / "flexlink_bringup" / "launch" / "flexlink.launch.py"


def launch(monkeypatch, timeout=90, **arguments):
    mod = load(LAUNCH_FILE, monkeypatch)
    with allocate_domain() as domain:
        service = Service(mod.generate_launch_description(), arguments, ros_env(domain),
                          timeout=timeout)
        code = service.run()
    return code, "".join(service.lines), service


def test_launch_declares_every_option_of_the_runner(monkeypatch):
    ld = load(LAUNCH_FILE, monkeypatch).generate_launch_description()
    declared = {e.name: e for e in ld.entities if hasattr(e, "default_value")}
    assert list(declared) == list(graph.OPTION_NAMES)
    runner = run_graph.parse_args([])
    for o in graph.OPTIONS:
        assert hasattr(runner, o.name), o.name  # run_graph has the same option
        assert declared[o.name].default_value == o.default
        assert (declared[o.name].choices or []) == list(o.choices)


def test_launch_starts_the_command_lines_the_runner_starts(monkeypatch, tmp_path):
    """The one description: launch's processes and their arguments are run_graph's."""
    bag = str(tmp_path / "run.mcap")
    code, out, service = launch(monkeypatch, mode="lockstep", duration="0.2", record=bag)
    assert code == 0, out
    planned = [argv for _, argv in run_graph.plan(run_graph.parse_args(
        ["--mode", "lockstep", "--duration", "0.2", "--record", bag]))]
    # launch_ros adds the node's name and namespace: --ros-args -r __node:=N -r __ns:=/flexlink
    launched = [cmd[:-5] if cmd[-4] == "-r" else cmd for cmd in service.started]
    assert launched == planned
    for cmd in service.started:  # each node under its own name in /flexlink
        assert cmd[-5:] == ["--ros-args", "-r", f"__node:={cmd[0].rsplit('/', 1)[-1]}", "-r",
                            "__ns:=/flexlink"]


def test_launch_recording_holds_every_sample(monkeypatch, tmp_path):
    """Issue 10.1: every node waits for the recorder (the plant's min_subscribers 2, each
    node's observers 1), as in run_graph, so the bag holds every message of every topic."""
    bag = tmp_path / "run.mcap"
    code, out, service = launch(monkeypatch, mode="lockstep", duration="0.5",
                                record=str(bag))
    assert code == 0, out
    b = BagReader(bag)
    assert b.finalized  # the recorder was stopped cleanly and closed the bag
    counts = {t: b.topics[f"/flexlink/{t}"].message_count for t in (
        "joint_states", "torque_command", "torque_applied", "controller_state",
        "fault_state", "deflection_profile", "link_shape")}
    assert counts == {"joint_states": 501, "torque_command": 501, "torque_applied": 501,
                      "controller_state": 501, "fault_state": 501, "deflection_profile": 51,
                      "link_shape": 26}, counts
    started = {c[0].rsplit("/", 1)[-1]: c for c in service.started}
    assert "min_subscribers:=2" in started["plant"]
    assert all("observers:=1" in started[n] for n in ("plant", "controller", "injector"))


def test_launch_ends_when_the_plant_ends(monkeypatch):
    """Issue 10.3: duration:=... ends the launch, every node stopped cleanly, exit 0."""
    code, out, _ = launch(monkeypatch, mode="lockstep", duration="0.3")
    assert code == 0, out
    assert "plant: exit 0; stopping the graph" in out
    assert "controller: exit 0 after SIGINT" in out and "injector: exit 0 after SIGINT" in out
    assert "run complete" in out


def test_a_node_that_fails_at_start_ends_the_launch_with_its_message(monkeypatch):
    """Issue 10.4: controller:=lqr exits 2 with its message; launch ends, non-zero."""
    code, out, _ = launch(monkeypatch, mode="lockstep", duration="0.3", controller="lqr")
    assert code == 1, out
    assert "unknown controller 'lqr'" in out
    assert "controller failed: exit 2" in out
    assert "plant: exit 0 after SIGINT" in out or "plant-" in out


def test_launch_refuses_options_no_run_can_start_with(monkeypatch):
    code, out, service = launch(monkeypatch, plant="driver", mode="lockstep")
    assert code == 1 and service.started == []
    assert "real time only" in out
    code, out, _ = launch(monkeypatch, mode="sometimes")
    assert code == 1 and "is not valid" in out


def test_launch_runs_the_composed_layout(monkeypatch, tmp_path):
    samples = tmp_path / "s.npz"
    code, out, service = launch(monkeypatch, layout="composed", mode="lockstep",
                                duration="0.3", samples_file=str(samples))
    assert code == 0, out
    assert len(service.started) == 1 and service.started[0][0].endswith("/composed")
    import numpy as np

    assert len(np.load(samples)["t_ns"]) == 301


def test_launch_runs_the_in_process_loop(monkeypatch, tmp_path):
    """layout:=loop (issue 9): one process, recorded, every sample in the bag."""
    bag = tmp_path / "run.mcap"
    code, out, service = launch(monkeypatch, layout="loop", mode="lockstep", duration="0.3",
                                record=str(bag))
    assert code == 0, out
    assert [c[0].rsplit("/", 1)[-1] for c in service.started] == ["recorder", "loop"]
    assert BagReader(bag).topics["/flexlink/joint_states"].message_count == 301
    assert "in-process loop" in out


def test_launch_runs_the_driver_on_the_fake_card(monkeypatch, tmp_path):
    fake = graph.share_file("flexlink_hardware", "config", "driver_fake.yaml")
    if fake is None:
        pytest.skip("flexlink_hardware is not installed")
    code, out, _ = launch(monkeypatch, plant="driver", mode="realtime", duration="0.5",
                          params_file=f"plant:{fake}")
    assert code == 0, out
    assert "plant: exit 0; stopping the graph" in out and "fake" in out.lower()
    assert "deadzone.enabled:=false" in " ".join(
        graph.processes(graph.options_from_text({"plant": "driver", "mode": "realtime"}))[0]
        .ros_arguments)


def test_the_stub_refuses_what_jazzy_refuses():
    """The stub's checks are the real classes' (so the tests above can fail)."""
    with pytest.raises(TypeError):
        Node(package="p", executable="e", arguments=[1.0])  # launch wants text
    with pytest.raises(TypeError):
        Node(package="p", executable="e", no_such_option=True)
    with pytest.raises(TypeError):
        OnProcessExit(target_action=object(), on_exit=[])
    with pytest.raises(TypeError):
        OnProcessExit(target_action=Node(package="p", executable="e"), on_exit=["text"])
    assert isinstance(Node(package="p", executable="e"), ExecuteProcess)


def test_every_reader_of_the_run_is_waited_for_and_stopped_last():
    """The wait rule and the stop order, one place for the launch file and the runner: the
    recorder (serving the live view too, if asked) or the live node start first, the plant
    waits for them, they stop last."""
    o = graph.options_from_text({"record": "run.mcap", "live": "127.0.0.1:0",
                                 "live_wait": "true"})
    procs = graph.processes(o)
    assert [p.name for p in procs] == ["recorder", "injector", "controller", "plant"]
    assert procs[0].stops_last and "--live-wait" in procs[0].arguments
    assert "min_subscribers:=2" in procs[-1].ros_arguments
    a = run_graph.parse_args(["--record", "run.mcap", "--live", "0", "--live-wait"])
    assert [p.name for p in graph.processes(a.run)] == [p.name for p in procs]
    live = graph.processes(graph.options_from_text({"live": "0", "live_wait": "true"}))
    assert [p.name for p in live][:2] == ["live", "injector"] and live[0].stops_last
    assert "--wait-for-client" in live[0].arguments
    assert "min_subscribers:=2" in live[-1].ros_arguments
    for bad in ({"live_wait": "true"}, {"live": "host:port"}, {"live_wait": "maybe"}):
        with pytest.raises(graph.OptionError):
            graph.options_from_text(bad)
