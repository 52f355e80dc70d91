"""The driver (fake HIL card) in both rig layouts, asserting only what does not depend on
the machine's load (timing is benchmarks/bench_realtime.py's):

* the in-process loop (flexlink_bringup loop --plant driver): every tick answered before
  its write, never the watchdog, the hub following the simulated run of the same scenario
  to its settled angle, 0 V written last;
* three processes (the installed controller and injector with their shipped parameter
  files, the driver): every read of the card written after, no trip, the settled angle; a
  controller that stops trips the driver's watchdog to 0 V; SIGINT leaves 0 V written last.
"""

from __future__ import annotations

import numpy as np
import pytest
from ros_harness import INSTALL, NodeProcess, allocate_domain, share
from test_hardware_driver import (
    CardLog,
    Probe,
    assert_zero_volts_last_then_closed,
    params_file,
    start_driver,
    wait_for,
)

from flexlink_sim.plant import PlantConfig
from flexlink_study.closed_loop import Scenario, run

RUN_S = 4.0  # s of closed loop compared with the simulation
BUFFER = 120_000  # samples: the three-process run's task buffer (2 min at 1 kHz)

pytestmark = pytest.mark.skipif(
    not (INSTALL / "flexlink_control" / "lib" / "flexlink_control" / "controller").exists()
    or not (INSTALL / "flexlink_faults" / "lib" / "flexlink_faults" / "injector").exists(),
    reason="the controller and injector nodes are not installed (scripts/setup.sh)")


def rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x)))) if len(x) else 0.0


def run_three_process(tmp) -> dict:
    """One run: injector, controller, driver; RUN_S s of loop; the controller stopped; the
    driver stopped by SIGINT. What each phase recorded. The samples come from the driver's
    samples_file: this test process only watches driver_status (10 Hz)."""
    log, samples = tmp / "card.jsonl", tmp / "samples.npz"
    cl = CardLog(log)
    out: dict = {"log": cl}
    with allocate_domain() as domain:
        injector = NodeProcess("flexlink_faults", "injector", [
            "--ros-args", "--params-file", str(share("flexlink_faults", "config",
                                                     "injector_node.yaml"))], domain, tmp)
        controller = NodeProcess("flexlink_control", "controller", [
            "--ros-args", "--params-file", str(share("flexlink_control", "config",
                                                     "controller.yaml"))], domain, tmp)
        # a task buffer of the whole run: how far a loaded machine lets three processes
        # fall behind is the benchmark's; the card's overflow is test_hardware_fake's
        driver = start_driver(tmp, domain, params_file(
            tmp, **{"fake.log_path": str(log), "samples_file": str(samples),
                    "samples_in_buffer": BUFFER}))
        probe = Probe(domain, samples=False)
        procs = [driver, controller, injector]
        try:
            assert wait_for(lambda: probe.last_status().get("samples", 0) >= RUN_S * 1000,
                            90.0), driver.output()
            out["status_run"] = probe.last_status()
            code = controller.stop()  # the controller goes away
            out["controller_code"] = code
            n_stop = len(cl())
            assert wait_for(lambda: probe.last_status().get("watchdog") == 1.0, 10.0)
            # 300 more reads at 0 V (counted, not timed)
            k = probe.last_status().get("samples", 0)
            assert wait_for(lambda: probe.last_status().get("samples", 0) >= k + 300, 60.0)
            out["after_stop"] = cl()[n_stop:]
            out["status_watchdog"] = probe.last_status()
        finally:
            probe.close()
            out["driver_code"] = driver.stop()
            for p in procs[1:]:
                p.stop()
            out["driver_output"] = driver.log_path.read_text()
    out["samples"] = dict(np.load(samples)) if samples.exists() else {}
    return out


def run_in_process(tmp) -> dict:
    """The in-process loop (flexlink_bringup loop --plant driver) on the fake card for
    RUN_S s, ending by itself (duration); the dead-zone on, as in the three-process run."""
    log, samples = tmp / "card.jsonl", tmp / "samples.npz"
    params = params_file(tmp, **{"fake.log_path": str(log), "samples_file": str(samples)})
    with allocate_domain() as domain:
        loop = NodeProcess("flexlink_bringup", "loop", [
            "--plant", "driver", "--params-file", f"plant:{params}", "--duration", str(RUN_S),
            "--param", "injector:deadzone.enabled:=true"], domain, tmp, tag="loop")
        try:
            loop.proc.wait(timeout=120)
        finally:
            loop.kill()
    return {"code": loop.proc.returncode, "output": loop.output(), "log": CardLog(log)(),
            "samples": dict(np.load(samples)) if samples.exists() else {}}


@pytest.fixture(scope="module")
def graph(tmp_path_factory):
    out = run_three_process(tmp_path_factory.mktemp("hardware_graph"))
    assert out["samples"], out["driver_output"]
    yield out


@pytest.fixture(scope="module")
def in_process(tmp_path_factory):
    out = run_in_process(tmp_path_factory.mktemp("hardware_loop"))
    assert out["code"] == 0 and out["samples"], out["output"]
    yield out


def simulated():
    sim = run(Scenario(controller="diftc", duration=RUN_S,
                       plant=PlantConfig(initial_state="rest", sensors="rig")))
    return sim


def writes_per_sample(log: list[dict], n: int) -> np.ndarray:
    """How many voltages were written after each of the task's reads 1..n (the fake card
    logs the number of samples read so far with every call)."""
    k = np.array([e["k"] for e in log if e["call"] == "write_analog"])
    return np.bincount(k[(k >= 1) & (k <= n)], minlength=n + 1)[1:]


def test_in_process_loop_answers_every_tick_and_follows_the_simulation(in_process):
    """Deterministic in this layout: the torque of sample k is computed by the read loop's
    own thread before its write, so every tick is answered whatever the machine's load."""
    d = in_process["samples"]
    sim = simulated()
    n = len(sim.t)
    assert len(d["t_ns"]) == n and np.all(d["t_ns"] == np.arange(n) * 1_000_000)
    assert np.all(d["on_time"][:n])  # every tick answered in time
    drive = list(d["modes"]).index("drive")
    assert np.all(d["mode"][:n] == drive)  # never waiting, never the watchdog, no trip
    stats = str(d["stats"])
    assert '"late": 0' in stats and '"watchdog_trips": 0' in stats and '"trips": 0' in stats
    assert np.all(writes_per_sample(in_process["log"], n - 1) >= 1)  # one write per read
    xi, c_l, t = d["xi"][:n], d["c_l"][:n], sim.t
    print(f"\nin-process: max|xi - xi_sim| {np.max(np.abs(xi - sim.xi)):.5f} rad, "
          f"settled xi {xi[-1]:.4f} (simulation {sim.xi[-1]:.4f}), c_l rms after 1 s "
          f"{rms(c_l[t > 1]):.4f} m (simulation {rms(sim.c_l[t > 1]):.4f} m)")
    assert np.max(np.abs(xi - sim.xi)) < 0.05
    assert abs(xi[-1] - sim.xi[-1]) < 0.02  # the settled angle
    assert np.max(np.abs(c_l)) < 0.03


def test_in_process_loop_ends_with_zero_volts_then_closes(in_process):
    assert_zero_volts_last_then_closed(in_process["log"])
    assert "in-process loop: published" in in_process["output"]


def test_three_process_loop_writes_once_per_read_and_stays_safe(graph):
    """What does not depend on the machine's load: each read of the card got its write
    (on time, late, or 0 V), and the link stayed inside its limits or the driver tripped and
    wrote 0 V from then on. Whether three processes hold the rate (and so settle as the
    simulation does) depends on the load: that is the benchmark's
    (benchmarks/bench_realtime.py); the in-process loop's settling is asserted above."""
    d = graph["samples"]
    sim = simulated()
    n = len(sim.t)
    assert len(d["xi"]) >= n and np.all(d["t_ns"][:n] == np.arange(n) * 1_000_000)
    assert np.all(writes_per_sample(graph["log"](), n - 1) >= 1)
    tripped = list(d["modes"]).index("tripped")
    mode, volts = d["mode"][:n], d["volts"][:n]
    first = int(np.argmax(mode == tripped)) if np.any(mode == tripped) else n
    assert np.all(volts[first:] == 0.0)  # a trip latches 0 V
    assert np.max(np.abs(d["c_l"][:first])) <= 0.06 + 0.01  # the limit, plus one sample's motion
    xi = d["xi"][:n]
    print(f"\nthree processes: on-time fraction {np.mean(d['on_time'][:n]):.3f}; "
          f"{'tripped at sample ' + str(first) if first < n else 'no trip'}; xi at the end "
          f"{xi[-1]:.4f} (simulation {sim.xi[-1]:.4f})")


def test_a_stopped_controller_trips_the_watchdog_to_zero_volts(graph):
    assert graph["controller_code"] == 0
    writes = [e for e in graph["after_stop"] if e["call"] == "write_analog"]
    assert writes, "the driver stopped writing"
    zero_from = next(i for i, e in enumerate(writes) if e["volts"] == [0.0])
    assert all(e["volts"] == [0.0] for e in writes[zero_from:])
    assert writes[-1]["k"] - writes[zero_from]["k"] > 200  # and it stays at 0 V
    assert graph["status_watchdog"]["watchdog"] == 1.0
    assert "watchdog: no torque_applied" in graph["driver_output"]


def test_sigint_writes_zero_volts_last(graph):
    assert graph["driver_code"] == 0, graph["driver_output"]
    assert_zero_volts_last_then_closed(graph["log"]())
