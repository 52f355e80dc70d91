"""The driver node as an installed process, with the fake HIL card, driven from this test
process (a probe node that answers each joint_states sample with a torque, as a controller
would). What the card was told is read back from the fake card's call log."""

from __future__ import annotations

import json
import math
import threading
import time
from pathlib import Path

import pytest
import rclpy
import yaml
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState, GetState
from rclpy.executors import SingleThreadedExecutor
from ros_harness import NodeProcess, share
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from flexlink_common import topics
from flexlink_common.qos import CONTROL_QOS
from flexlink_hardware.fake_hil import last_writes, motor_output

PKG = "flexlink_hardware"


# -- helpers (also used by test_hardware_graph) ---------------------------------------
def params_file(tmp_path: Path, base: str = "driver_fake.yaml", name: str = "driver.yaml",
                **overrides: object) -> Path:
    """The installed params file with dotted overrides (fake.log_path=...) applied."""
    data = yaml.safe_load(share(PKG, "config", base).read_text())
    params = data["/**"]["ros__parameters"]
    for key, value in overrides.items():
        node = params
        *parents, leaf = key.split(".")
        for p in parents:
            node = node.setdefault(p, {})
        node[leaf] = value
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def start_driver(tmp_path: Path, domain: int, params: Path, tag: str = "driver"
                 ) -> NodeProcess:
    return NodeProcess(PKG, "driver", ["--ros-args", "--params-file", str(params)], domain,
                       tmp_path, tag=tag)


def wait_for(pred, timeout: float, period: float = 0.05) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(period)
    return bool(pred())


def hold(xi_ref: float = 0.3, k_p: float = 0.5, k_d: float = 0.1):
    """A gentle PD law for the probe: holds the hub near xi_ref with |u| <= ~0.15 N·m (a
    constant torque would spin the hub up: the driver cancels the motor's back-EMF)."""
    return lambda s: k_p * (xi_ref - s.xi) - k_d * s.xi_dot


class Probe:
    """A node in the test process: records joint_states and driver_status, answers samples
    with torque_applied = ``answer`` (a number, a function of the sample, or None: silent),
    calls the driver's services."""

    def __init__(self, domain: int, answer=None, samples: bool = True) -> None:
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.node = rclpy.create_node("probe", namespace=topics.NAMESPACE, context=self.ctx)
        self.answer = answer
        self.lock = threading.Lock()
        self.samples: list[topics.SensorSample] = []
        self.status: list[dict[str, float]] = []
        if samples:  # joint_states at 1 kHz (samples=False: driver_status only)
            self.pub = self.node.create_publisher(JointState, topics.TORQUE_APPLIED,
                                                  CONTROL_QOS)
            self.node.create_subscription(JointState, topics.JOINT_STATES, self._on_sample,
                                          CONTROL_QOS)
        self.node.create_subscription(JointState, "driver_status", self._on_status,
                                      CONTROL_QOS)
        self.reset = self.node.create_client(Trigger, "driver/reset_trip")
        self.change = self.node.create_client(ChangeState, "driver/change_state")
        self.get = self.node.create_client(GetState, "driver/get_state")
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        try:
            self.executor.spin()
        except Exception:  # the context was shut down by close()
            pass

    def _on_sample(self, msg: JointState) -> None:
        s = topics.sensor_sample(msg)
        with self.lock:
            self.samples.append(s)
            n = len(self.samples)
        # every 4th sample is enough for the driver's 0.1 s watchdog, and keeps this
        # Python process light on a shared 2-core machine
        answer = self.answer
        if answer is not None and n % 4 == 0:
            value = answer(s) if callable(answer) else answer
            self.pub.publish(topics.torque_msg(s.t_ns, value))

    def _on_status(self, msg: JointState) -> None:
        _, values = topics.named_values(msg)
        with self.lock:
            self.status.append(values)

    def n_samples(self) -> int:
        with self.lock:
            return len(self.samples)

    def last_status(self) -> dict[str, float]:
        with self.lock:
            return dict(self.status[-1]) if self.status else {}

    def recent(self, n: int) -> list[topics.SensorSample]:
        with self.lock:
            return list(self.samples[-n:])

    def call(self, client, request, timeout: float = 10.0):
        assert client.wait_for_service(timeout_sec=timeout), f"no service {client.srv_name}"
        future = client.call_async(request)
        assert wait_for(future.done, timeout), f"{client.srv_name} did not answer"
        return future.result()

    def transition(self, transition_id: int) -> bool:
        req = ChangeState.Request()
        req.transition.id = transition_id
        return self.call(self.change, req).success

    def state(self) -> str:
        return self.call(self.get, GetState.Request()).current_state.label

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)
        self.thread.join(2.0)


class CardLog:
    """The fake card's call log, read incrementally (re-parsing a growing 1 kHz log on
    every poll would starve the probe's executor of the GIL)."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.entries: list[dict] = []
        self._offset = 0

    def __call__(self) -> list[dict]:
        if self.path.exists():
            with open(self.path) as f:
                f.seek(self._offset)
                chunk = f.read()
            end = chunk.rfind("\n") + 1  # a partial last line waits for the next poll
            self._offset += len(chunk[:end].encode())
            self.entries += [json.loads(line) for line in chunk[:end].splitlines() if line]
        return self.entries

    def writes(self) -> list[float]:
        return last_writes(self())


def assert_zero_volts_last_then_closed(log: list[dict]) -> None:
    """The card was closed, last; every write after the last non-zero one... is 0 V, and
    nothing was written after the last 0 V but task teardown and close."""
    calls = [e["call"] for e in log]
    assert calls and calls[-1] == "close", calls[-5:]
    writes = [i for i, c in enumerate(calls) if c == "write_analog"]
    assert writes and log[writes[-1]]["volts"] == [0.0]
    assert set(calls[writes[-1] + 1:]) <= {"write_digital", "task_stop", "task_delete",
                                           "watchdog_stop", "close"}



# -- start-up refusals ----------------------------------------------------------------
def test_missing_quanser_sdk_stops_with_install_instructions(tmp_path, domain):
    p = start_driver(tmp_path, domain, params_file(tmp_path, base="driver.yaml"))
    p.proc.wait(30)
    out = p.output()
    assert p.stop() == 2, out
    assert "quanser.hardware" in out and "Quanser SDK" in out
    assert "pip install" in out and "card_type: fake" in out


@pytest.mark.parametrize("override,message", [
    ({"amplifier.sign": 2}, "amplifier: sign"),
    ({"safety.current_limit": 1.0}, "safety.current_limit"),
    ({"fake.fail_open": True}, "injected open error"),
])
def test_bad_start_stops_with_a_message_naming_it(tmp_path, domain, override, message):
    p = start_driver(tmp_path, domain, params_file(tmp_path, **override))
    p.proc.wait(30)
    out = p.output()
    assert p.stop() == 2, out
    assert message in out


# -- lifecycle ------------------------------------------------------------------------
def test_lifecycle_transitions_drive_and_release_the_card(tmp_path, domain):
    log = tmp_path / "card.jsonl"
    cl = CardLog(log)
    p = start_driver(tmp_path, domain, params_file(
        tmp_path, autostart=False, **{"fake.log_path": str(log)}))
    probe = Probe(domain, answer=0.05)  # constant: the first voltage is known exactly
    try:
        assert probe.state() == "unconfigured"
        assert not log.exists() and probe.n_samples() == 0

        assert probe.transition(Transition.TRANSITION_CONFIGURE)
        assert probe.state() == "inactive"
        calls = [e["call"] for e in cl()]
        assert calls[:3] == ["open", "write_analog", "set_encoder_counts"]
        time.sleep(0.2)
        assert probe.n_samples() == 0  # inactive: no task, no samples

        assert probe.transition(Transition.TRANSITION_ACTIVATE)
        assert wait_for(lambda: probe.n_samples() > 300, 10.0)
        assert wait_for(lambda: any(v != 0.0 for v in cl.writes()), 5.0)
        volts = [v for v in cl.writes() if v != 0.0]
        # 0.05 N·m through the motor model: 0.05/0.1284 V (+ the back-EMF, nil at rest)
        assert volts[0] == pytest.approx(0.05 / 0.12840, rel=0.05)
        assert wait_for(lambda: probe.recent(1)[0].varpi != 0.0, 5.0)
        assert probe.recent(1)[0].varpi == pytest.approx(0.05, abs=1e-3)  # being applied
        probe.answer = hold()

        assert probe.transition(Transition.TRANSITION_DEACTIVATE)
        assert probe.state() == "inactive"
        time.sleep(0.3)  # samples already in flight arrive
        n = probe.n_samples()
        time.sleep(0.3)
        assert probe.n_samples() == n
        entries = cl()
        assert last_writes(entries)[-1] == 0.0
        assert [e["call"] for e in entries][-2:] == ["task_stop", "task_delete"]

        assert probe.transition(Transition.TRANSITION_CLEANUP)
        assert probe.state() == "unconfigured"
        assert_zero_volts_last_then_closed(cl())
    finally:
        probe.close()
        code = p.stop()
    assert code == 0, p.output()


# -- watchdog, SIGINT -----------------------------------------------------------------
def test_watchdog_zeroes_a_silent_command_and_sigint_writes_zero_last(tmp_path, domain):
    log = tmp_path / "card.jsonl"
    cl = CardLog(log)
    p = start_driver(tmp_path, domain, params_file(tmp_path, **{"fake.log_path": str(log)}))
    probe = Probe(domain, answer=hold())
    try:
        assert wait_for(lambda: probe.last_status().get("watchdog") == 0.0, 15.0), p.output()
        n_driving = len(cl())
        probe.answer = None  # the "controller" stops
        assert wait_for(lambda: probe.last_status().get("watchdog") == 1.0, 5.0)
        writes = [e for e in cl()[n_driving:] if e["call"] == "write_analog"]
        zero_from = next(i for i, e in enumerate(writes) if e["volts"] == [0.0])
        # 0 V within the watchdog time (0.1 s = 100 samples) plus the lost samples' margin
        assert writes[zero_from]["k"] - writes[0]["k"] < 250
        assert all(e["volts"] == [0.0] for e in writes[zero_from:])
        assert "watchdog: no torque_applied" in p.output()

        probe.answer = hold()  # commands return: the loop recovers
        assert wait_for(lambda: probe.last_status().get("watchdog") == 0.0, 5.0)
        assert wait_for(lambda: cl.writes()[-1] != 0.0, 5.0)
        assert probe.last_status()["watchdog_trips"] >= 1.0
    finally:
        probe.close()
        code = p.stop()  # SIGINT while driving a non-zero voltage
    assert code == 0, p.output()
    assert_zero_volts_last_then_closed(cl())


# -- trip latch -----------------------------------------------------------------------
def test_over_deflection_trips_and_stays_tripped_until_reset(tmp_path, domain):
    log = tmp_path / "card.jsonl"
    cl = CardLog(log)
    p = start_driver(tmp_path, domain, params_file(
        tmp_path, **{"fake.log_path": str(log), "safety.deflection_limit": 0.02}))
    probe = Probe(domain, answer=0.4)  # a hard shove: the link bends past 2 cm
    try:
        assert wait_for(lambda: probe.last_status().get("tripped") == 1.0, 15.0), p.output()
        status = probe.last_status()
        assert status["trip_deflection"] == 1.0 and status["trip_angle"] == 0.0
        assert "TRIPPED (deflection)" in p.output()
        tripped_at = len(cl())
        answer = probe.call(probe.reset, Trigger.Request())  # at once: refused
        assert not answer.success and "reset_hold" in answer.message

        # still commanded, back inside the limits after a while: still 0 V
        assert wait_for(lambda: all(abs(s.c_l) < 0.015 for s in probe.recent(600)), 20.0)
        writes = [e for e in cl()[tripped_at:] if e["call"] == "write_analog"]
        assert len(writes) > 500 and all(e["volts"] == [0.0] for e in writes)
        assert probe.last_status()["tripped"] == 1.0

        probe.answer = hold(0.0)  # a gentle law, then reset: it drives again
        answer = probe.call(probe.reset, Trigger.Request())
        assert answer.success, answer.message
        assert wait_for(lambda: probe.last_status().get("tripped") == 0.0, 5.0)
        assert wait_for(lambda: cl.writes()[-1] != 0.0, 5.0)
    finally:
        probe.close()
        code = p.stop()
    assert code == 0, p.output()
    assert_zero_volts_last_then_closed(cl())


# -- HIL error ------------------------------------------------------------------------
def run_to_its_end(tmp_path: Path, domain: int, overrides: dict, timeout: float = 30.0
                   ) -> tuple[int, str, list[dict], Probe]:
    """The driver on the fake card with these parameter overrides, a probe answering with
    hold(), until the driver ends by itself: (exit code, its log, the card's log, the
    probe)."""
    log = tmp_path / "card.jsonl"
    p = start_driver(tmp_path, domain, params_file(
        tmp_path, **{"fake.log_path": str(log), **overrides}))
    probe = Probe(domain, answer=hold())
    try:
        assert wait_for(lambda: p.proc.poll() is not None, timeout), p.output()
    finally:
        probe.close()
        code = p.stop()
    return code, p.log_path.read_text(), CardLog(log)(), probe


def test_hil_error_on_read_leaves_zero_volts_and_the_card_closed(tmp_path, domain):
    code, out, entries, probe = run_to_its_end(tmp_path, domain,
                                                 {"fake.fail_read_after": 3.0})
    assert code == 1, out
    assert "HIL error in the read loop" in out and "injected read error" in out
    assert "0 V written; card closed" in out
    assert any(v != 0.0 for v in last_writes(entries))  # it was driving
    assert "task_read_error" in [e["call"] for e in entries]
    assert_zero_volts_last_then_closed(entries)
    assert math.isclose(entries[-1]["k"], 3000, abs_tol=1)


# -- the driver never leaves voltage on (issue 14) --------------------------------------
def test_card_watchdog_is_armed_at_activate(tmp_path, domain):
    code, out, entries, probe = run_to_its_end(tmp_path, domain, {"duration": 0.5})
    assert code == 0, out
    calls = [e["call"] for e in entries]
    armed = calls.index("watchdog_start")
    assert calls.index("watchdog_set_analog_expiration_state") < armed < calls.index(
        "task_start")
    assert "watchdog_expired" not in calls  # reloaded at every write
    assert_zero_volts_last_then_closed(entries)


def test_hung_read_ends_the_run_with_zero_volts_from_the_supervisor(tmp_path, domain):
    """The read blocked at sample 3000 and 2.39 V stayed on for 8.2 s, with no log line."""
    code, out, entries, probe = run_to_its_end(tmp_path, domain,
                                                 {"fake.hang_read_after": 1.5})
    assert code == 1, out
    assert "HIL read did not return within safety.read_timeout" in out, out
    assert "supervisor: 0 V written" in out
    calls = [e["call"] for e in entries]
    hang = calls.index("task_read_hang")
    assert any(v != 0.0 for v in last_writes(entries[:hang]))  # it was driving
    after = [e for e in entries[hang:] if e["call"] == "write_analog"]
    assert after and after[0]["volts"] == [0.0]  # the first write after the hang: 0 V
    assert motor_output(entries) == 0.0 and calls[-1] == "close"


def test_failing_writes_are_reported_and_the_card_watchdog_sets_zero(tmp_path, domain):
    """When every write failed, the log said "0 V written and card closed" with 1.32 V on."""
    code, out, entries, probe = run_to_its_end(tmp_path, domain,
                                                 {"fake.fail_write_after": 1.5})
    assert code == 1, out
    assert "injected write error" in out
    assert "0 V written" not in out.replace("0 V NOT written", "")
    assert "0 V NOT written" in out and "the card's watchdog expired: it set 0 V itself" in out
    assert "watchdog_expired" in [e["call"] for e in entries]
    assert motor_output(entries) == 0.0  # the card's watchdog, not a write, zeroed it


def test_encoder_glitch_is_refused_not_published_and_zero_volts_for_it(tmp_path, domain):
    """One 400-count glitch put 3000 samples at the torque limit: now it is refused."""
    code, out, entries, probe = run_to_its_end(
        tmp_path, domain, {"fake.glitch_at": 1.0, "duration": 2.0, "fake.initial_state": "rest"},
        timeout=40.0)
    assert code == 0, out
    assert "implausible sample refused" in out and "TRIPPED" not in out
    stamps = [s.t_ns for s in probe.samples]
    assert 1000 * 1_000_000 not in stamps and 999 * 1_000_000 in stamps
    xs = [s.xi for s in probe.samples]
    assert max(abs(b - a) for a, b in zip(xs, xs[1:], strict=False)) < 0.05
    assert max(abs(s.xi_dot) for s in probe.samples) < 5.0  # the filter never saw it
    writes = [e for e in entries if e["call"] == "write_analog"]
    assert max(abs(e["volts"][0]) for e in writes) < 5.0
