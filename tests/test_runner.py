"""run_graph (the runner), composed (one process) and the launch file that names the same
nodes: each start, stop and exit report, refusals, and the graph they describe."""

import os
import signal
import subprocess
import time

import numpy as np
import pytest
from ros_harness import allocate_domain, executable, ros_env

from flexlink_bringup import graph, run_graph
from flexlink_study.closed_loop import Scenario, run


def runner(domain, *args, timeout=120):
    p = subprocess.run([str(executable("flexlink_bringup", "run_graph")), "--domain-id",
                        str(domain), *args], env=ros_env(domain), stdout=subprocess.PIPE,
                       stderr=subprocess.STDOUT, text=True, timeout=timeout)
    return p.returncode, p.stdout


def test_lockstep_run_stops_every_node_and_reports_its_exit(tmp_path):
    samples = tmp_path / "s.npz"
    with allocate_domain() as domain:
        code, out = runner(domain, "--mode", "lockstep", "--duration", "0.3",
                           "--samples-file", str(samples), "--log-dir", str(tmp_path))
    assert code == 0, out
    assert "plant: exit 0" in out
    assert "controller: exit 0 after SIGINT" in out and "injector: exit 0 after SIGINT" in out
    assert f"ROS_DOMAIN_ID={domain}" in out
    # the loopback profile keeps discovery and every socket here (tests/test_network.py)
    assert "ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT" in out
    assert "DDS on loopback only" in out
    assert len(np.load(samples)["t_ns"]) == 301
    assert "run complete" in (tmp_path / "plant.log").read_text()


def test_composed_graph_equals_the_offline_study(tmp_path):
    """The same three nodes in one process (run_graph --composed), the paper's DIFTC."""
    samples = tmp_path / "s.npz"
    with allocate_domain() as domain:
        code, out = runner(domain, "--composed", "--mode", "lockstep", "--duration", "1.1",
                           "--samples-file", str(samples), "--quiet")
    assert code == 0, out
    assert "graph: exit 0" in out
    d = np.load(samples)
    ref = run(Scenario(controller="diftc", duration=1.1))
    assert len(d["xi"]) == len(ref.xi) == 1101
    assert np.max(np.abs(d["xi"] - ref.xi)) <= 1e-9 and np.max(np.abs(d["c_l"] - ref.c_l)) <= 1e-9


def test_a_node_that_fails_fails_the_run_and_is_named(tmp_path):
    with allocate_domain() as domain:
        code, out = runner(domain, "--mode", "lockstep", "--duration", "0.3",
                           "--controller", "nope", "--stop-timeout", "5")
    assert code == 1, out
    assert "unknown controller 'nope'" in out and "controller: exit 2" in out


def test_realtime_until_ctrl_c(tmp_path):
    with allocate_domain() as domain:
        p = subprocess.Popen([str(executable("flexlink_bringup", "run_graph")), "--domain-id",
                              str(domain), "--mode", "realtime", "--duration", "0",
                              "--log-dir", str(tmp_path), "--quiet"], env=ros_env(domain),
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        try:
            plant_log = tmp_path / "plant.log"
            end = time.monotonic() + 60
            while time.monotonic() < end and not (
                    plant_log.exists() and "graph matched" in plant_log.read_text()):
                time.sleep(0.1)
            time.sleep(0.5)
            p.send_signal(signal.SIGINT)
            out, _ = p.communicate(timeout=60)
        finally:
            if p.poll() is None:
                p.kill()
    assert p.returncode == 0, out
    assert "stopped by the user" in out
    for name in ("plant", "controller", "injector"):
        assert f"{name}: exit 0 after SIGINT" in out, out


def test_record_is_refused_clearly_without_the_recorder(monkeypatch, capsys):
    real = graph.find_executable
    monkeypatch.setattr(run_graph, "find_executable",
                        lambda pkg, exe: None if pkg == "flexlink_record" else real(pkg, exe))
    a = run_graph.parse_args(["--record", "run.mcap"])
    with pytest.raises(SystemExit) as e:
        run_graph.plan(a)
    assert e.value.code == 2
    assert "--record needs the recorder executable of package flexlink_record" in \
        capsys.readouterr().err


@pytest.mark.skipif(graph.find_executable(*graph.RECORDER) is None,
                    reason="flexlink_record's recorder is not installed")
def test_record_starts_the_recorder_first_and_stops_it_last(tmp_path):
    bag = tmp_path / "run.mcap"
    with allocate_domain() as domain:
        code, out = runner(domain, "--mode", "lockstep", "--duration", "0.3", "--record",
                           str(bag), "--quiet")
    assert code == 0, out
    lines = [ln for ln in out.splitlines() if ": exit" in ln]
    assert "recorder: exit 0 after SIGINT" in lines[0]  # started first, reported first
    assert bag.exists() and bag.stat().st_size > 0


def test_discovery_stays_local_unless_asked(monkeypatch):
    from flexlink_common.network import PROFILE_VARS, loopback_profile

    monkeypatch.delenv("ROS_DOMAIN_ID", raising=False)
    for v in (*PROFILE_VARS, "FLEXLINK_NETWORK", "ROS_AUTOMATIC_DISCOVERY_RANGE"):
        monkeypatch.delenv(v, raising=False)
    env = run_graph.graph_env(run_graph.parse_args([]))
    # the loopback-only profile, with the range it needs (LOCALHOST would add a transport
    # on every interface: flexlink_common.network)
    assert env[PROFILE_VARS[0]] == str(loopback_profile())
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SYSTEM_DEFAULT"
    assert env["ROS_DOMAIN_ID"] == str(graph.DEFAULT_DOMAIN_ID)
    env = run_graph.graph_env(run_graph.parse_args(["--discovery-range", "SUBNET",
                                                    "--domain-id", "7"]))
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SUBNET" and env["ROS_DOMAIN_ID"] == "7"
    assert env[PROFILE_VARS[0]] == str(loopback_profile())  # still listening on loopback
    # opting in to a network: no profile of ours, discovery on the subnet
    monkeypatch.setenv("FLEXLINK_NETWORK", "1")
    env = run_graph.graph_env(run_graph.parse_args([]))
    assert PROFILE_VARS[0] not in env and env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SUBNET"


def test_bad_runner_options_are_refused():
    for args in (["--param", "nobody:x:=1"], ["--param", "plant:x=1"],
                 ["--params-file", "plant"], ["--duration", "nan"], ["--duration", "-1"],
                 ["--plant", "driver"], ["--layout", "composed", "--plant", "driver",
                                         "--mode", "realtime"]):
        with pytest.raises(SystemExit) as e:
            run_graph.plan(run_graph.parse_args(args))
        assert e.value.code == 2, args


def test_every_layout_is_installed():
    assert os.access(executable("flexlink_bringup", "composed"), os.X_OK)
    assert os.access(executable("flexlink_bringup", "loop"), os.X_OK)
    for s in graph.NODES:  # the files the description names are the ones installed
        assert graph.share_file(s.package, "config", s.params_file) is not None


def test_run_graph_starts_the_in_process_loop(tmp_path):
    """run_graph --loop: one process, the loop; lockstep as the offline study."""
    samples = tmp_path / "samples.npz"
    with allocate_domain() as domain:
        code, out = runner(domain, "--loop", "--mode", "lockstep", "--duration", "0.5",
                           "--samples-file", str(samples))
    assert code == 0, out
    assert "graph: exit 0" in out and "in-process loop" in out
    d = np.load(samples)
    ref = run(Scenario(controller="diftc", duration=0.5))
    assert np.array_equal(d["xi"], ref.xi) and np.array_equal(d["varpi"], ref.varpi)
    a = run_graph.parse_args(["--loop", "--priority", "30", "--busy-wait-us", "200"])
    (loop,) = graph.processes(a.run)
    assert loop.executable == "loop" and loop.priority == 0  # it sets its threads' own
    argv = list(loop.arguments)
    assert argv[argv.index("--priority") + 1] == "30" and "--busy-wait-us" in argv
    plant = graph.run_parameters(graph.spec("plant"), a.run)
    assert plant["realtime_priority"] == 30 and plant["busy_wait"] == 200e-6
    with pytest.raises(SystemExit):
        run_graph.parse_args(["--loop", "--composed"])


def test_driver_takes_the_plants_seat_with_the_fake_card(tmp_path):
    """run_graph --plant driver: the rig's driver (here on its fake HIL card) with the same
    controller and injector; real time only, the injector's dead-zone off."""
    fake = graph.share_file("flexlink_hardware", "config", "driver_fake.yaml")
    if fake is None:
        pytest.skip("flexlink_hardware is not installed")
    with allocate_domain() as domain:
        code, out = runner(domain, "--plant", "driver", "--mode", "realtime", "--duration",
                           "1.0", "--params-file", f"plant:{fake}", "--log-dir", str(tmp_path))
    assert code == 0, out
    assert "plant: exit 0" in out and "injector: exit 0 after SIGINT" in out
    assert "fake" in (tmp_path / "plant.log").read_text().lower()
    a = run_graph.parse_args(["--plant", "driver", "--mode", "realtime"])
    inj = graph.run_parameters(graph.spec("injector"), a.run)
    assert inj["deadzone.enabled"] is False
    for bad in (["--plant", "driver"], ["--plant", "driver", "--mode", "realtime",
                                        "--composed"]):
        with pytest.raises(SystemExit):
            run_graph.parse_args(bad)


@pytest.mark.parametrize("argv, n", [
    ([], 0),
    (["--record", "run.mcap"], 1),
    (["--live", "0"], 1),
    (["--record", "run.mcap", "--live", "0"], 1),  # the recorder serves the view
    (["--record", "run.mcap", "--observers", "2"], 3),
])
def test_every_node_waits_for_the_observers(argv, n):
    """The wait rule: the recorder, a live node of its own and the observers outside the run
    are waited for by every node (plant: joint_states' min_subscribers 1 + n and its display
    topics; controller and injector: their outputs), in every layout."""
    o = run_graph.parse_args(argv).run
    assert graph.observers(o) == n
    plant = graph.run_parameters(graph.spec("plant"), o)
    assert (plant["min_subscribers"], plant["observers"]) == (1 + n, n)
    for name in ("controller", "injector"):
        assert graph.run_parameters(graph.spec(name), o)["observers"] == n
    for layout in (["--composed"], ["--loop"]):
        (proc,) = [p for p in graph.processes(run_graph.parse_args(argv + layout).run)
                   if p.name == "graph"]
        args = list(proc.arguments)
        assert (args[args.index("--observers") + 1] == str(o.observers)) if o.observers \
            else "--observers" not in args
    with pytest.raises(SystemExit):
        run_graph.parse_args(["--observers", "-1"])
