"""The rig driver node: the simulated plant's topics over a Quanser HIL card (lifecycle node).

    ros2 run flexlink_hardware driver --ros-args --params-file <driver.yaml>

Topics (namespace /flexlink, as the plant): publishes joint_states (one sample per period of
the card's hardware-clocked task, stamped k·period from the task's start, as the plant) and
driver_status (flags and counters, a JointState of stamped names + values, every
status_period and on every event); subscribes torque_applied. Service ~/reset_trip
(/flexlink/driver/reset_trip, std_srvs/Trigger) clears a latched trip. No /clock: hardware
runs in real time.

Lifecycle (rclpy.lifecycle; ``autostart`` runs configure + activate at start):
  configure   open the card, 0 V, amplifier off, zero the encoder, measure the gauge offset
  activate    once joint_states has min_subscribers subscriptions and torque_applied a
              publisher: create and start the reader task, amplifier on, start the loop
  deactivate  stop the loop, 0 V, amplifier off, stop and delete the task (card stays open)
  cleanup     0 V, close the card
  shutdown    from any state: as deactivate + cleanup; also on SIGINT/SIGTERM and whenever
              the process ends
A failure in the loop (an HILError on read or write, an exception) writes 0 V and closes
the card from the loop thread at once; the node then moves to unconfigured and, with
autostart, the process exits with code 1. With ``duration`` the loop ends after
round(duration/period)+1 samples, writes 0 V and (autostart) the process exits 0.

The read loop runs in its own thread, paced by the blocking task read: read sample k →
publish joint_states → wait (at most command_wait after the sample's due time) for the
torque_applied answering it → safety and torque → voltage (:class:`core.DriverCore`) →
write. torque_applied is taken in that wait by the loop thread itself, through an executor
of its own on a node of its own (driver_loop); everything else (lifecycle, reset_trip, the
supervising timer) runs on the process executor, and the two threads share the core under
one lock.
"""

from __future__ import annotations

import json
import sys
import threading
import time
import traceback
from collections.abc import Callable, Sequence
from typing import Any

from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from rclpy.node import Node
from rclpy.task import Future
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from flexlink_common import topics
from flexlink_common.counted_log import CountedLog
from flexlink_common.node_main import ConfigError, make_executor, run
from flexlink_common.params import read_parameters
from flexlink_common.qos import CONTROL_QOS, LOOP_INPUT_QOS
from flexlink_common.relay import WRITER_EVIDENCE
from flexlink_common.rt import NoCycleCollection, tune_thread
from flexlink_common.torque_hold import REFUSED
from flexlink_common.writable import check_writable
from flexlink_sim.sensors import Measurement

from .config import DriverConfig
from .core import DriverCore, Event, SamplePhase
from .driver_params import DEFAULTS, DESCRIPTIONS, RANGES, RUNTIME
from .fake_hil import fake_api
from .hil import CardSession, HardwareUnavailable, HilApi, error_text, load_quanser
from .samples import SampleLog

DRIVER_STATUS = "driver_status"
RESET_TRIP = "~/reset_trip"  # /flexlink/driver/reset_trip
JOIN_TIMEOUT = 2.0  # s to wait for the loop thread to end (it blocks ≤ one period)
EXIT_GRACE = 0.5  # s between the end of a run (or a failure) and the process's end
SUPERVISE_PERIOD = 0.02  # s: the executor-side check of the loop and of a pending start
SWITCH_INTERVAL = 2.5e-4  # s: let the loop thread take the GIL promptly after its read


class DriverNode(LifecycleNode):
    def __init__(self, in_loop: bool = False, **node_options: Any) -> None:
        """node_options go to rclpy's Node (parameter_overrides, in the in-process loop).
        ``in_loop``: flexlink_bringup.loop sets :attr:`local_answer`, which the read loop
        calls for each sample's torque instead of publishing joint_states and waiting for
        torque_applied (the loop's controller and injector are in this process)."""
        super().__init__("driver", namespace=topics.NAMESPACE,
                         automatically_declare_parameters_from_overrides=True,
                         **node_options)
        self.in_loop = in_loop
        # in the loop: (t_ns, measurement, torque being applied, next sample due) → ϖ
        self.local_answer: Callable[[int, Measurement, float, int], float] | None = None
        self.local_outputs: tuple[Any, ...] = ()  # the loop's controller/injector publishers
        self.local_written: Callable[[int], None] | None = None  # after the write: next due
        try:
            self.cfg = cfg = DriverConfig.from_mapping(
                read_parameters(self, DEFAULTS, DESCRIPTIONS, RANGES, RUNTIME))
            check_writable("samples_file", cfg.samples_file)
        except ValueError as e:
            raise ConfigError(str(e)) from e
        # node_main.run's executor. Default "single": rclpy 7.1.6's EventsExecutor keeps the
        # GIL while it waits, which starves the read-loop thread (measured: a 1 ms sleeper
        # thread beside it sees 43 ms gaps, p99 8.9 ms; beside "single" 3.5 ms, p99 1.4 ms)
        self.executor_kind = cfg.executor
        self.api: HilApi = (fake_api(cfg.fake, cfg.wiring, cfg.motor, cfg.period)
                            if cfg.is_fake else load_quanser())
        self.session: CardSession | None = None
        self.core = DriverCore(cfg.wiring, cfg.motor, cfg.safety, cfg.period_ns,
                               cfg.velocity_cutoff_hz, cfg.plausibility)
        self.gauge_offset = 0.0
        self.exit_code = 0  # with ``done``: what node_main.run exits with
        self.done = Future()  # completed when the process should end
        self.last_error = ""
        self._exit_at: float | None = None
        self._base_ns = 0
        self._lock = threading.Lock()  # guards core: loop thread vs executor thread
        self._session_lock = threading.RLock()  # serializes the card's shutdown paths
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._supervisor: threading.Thread | None = None
        self._write_lock = threading.Lock()  # a write and the supervisor's 0 V never cross
        self._read_since: int | None = None  # monotonic ns the loop's pending read began
        self._writers_since: int | None = None  # stale count when a 2nd publisher appeared
        self._writers_said = False
        self._pending_start = False  # active, waiting for the graph before the task starts
        self._ended: str | None = None  # set by the loop thread: "finished" or a failure
        self._said = CountedLog(self.get_logger())
        self._status_every = max(1, round(cfg.status_period / cfg.period))
        self.samples = SampleLog(bool(cfg.samples_file))
        self._samples_saved = False

        self.pub_states = self.create_publisher(JointState, topics.JOINT_STATES, CONTROL_QOS)
        self.pub_status = self.create_publisher(JointState, DRIVER_STATUS, CONTROL_QOS)
        # torque_applied is taken by the read loop itself, between its sample's publish and
        # its write, through an executor of its own on a node of its own (driver_loop):
        # the process executor's per-message cost (~0.3 ms of Python each, measured) at
        # 1 kHz left the loop a period behind on this 2-core machine
        self._loop_node = Node("driver_loop", namespace=topics.NAMESPACE,
                               context=self.context, start_parameter_services=False)
        self.sub_torque = self._loop_node.create_subscription(
            JointState, topics.TORQUE_APPLIED, self._on_torque, LOOP_INPUT_QOS)
        self._loop_executor = make_executor(cfg.loop_executor, self.context)
        self._loop_executor.add_node(self._loop_node)
        self.create_service(Trigger, RESET_TRIP, self._on_reset_trip)
        self.create_timer(SUPERVISE_PERIOD, self._supervise)
        s = cfg.safety
        self.get_logger().info(
            f"driver for card {cfg.card_type!r} #{cfg.card_id} at {cfg.frequency:g} Hz; "
            f"limits: {s.voltage_limit} V, {s.torque_limit} N·m, |c_l| {s.deflection_limit} "
            f"m, |xi| {s.angle_limit} rad, watchdog {s.watchdog_timeout} s")
        if cfg.autostart:
            self._autostart()

    def _autostart(self) -> None:
        for name, trigger in (("configure", self.trigger_configure),
                              ("activate", self.trigger_activate)):
            if trigger() != TransitionCallbackReturn.SUCCESS:
                self.release()
                raise HardwareUnavailable(f"autostart: {name} failed: {self.last_error}")

    # -- lifecycle ---------------------------------------------------------------------
    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        cfg = self.cfg
        session = CardSession(self.api, cfg.card_type, cfg.card_id, cfg.wiring)
        try:
            session.open()
            offset, std = session.measure_offset(cfg.gauge.offset_samples)
        except Exception as e:  # HILError or a bug: report, release, refuse
            return self._refuse("configure", f"card {cfg.card_type} #{cfg.card_id}: "
                                f"{error_text(e)}", session)
        if abs(offset) > cfg.gauge.max_offset:
            return self._refuse("configure", f"strain-gauge offset {offset:.3f} V exceeds "
                                f"gauge.max_offset = {cfg.gauge.max_offset} V: is the link at "
                                "rest and the gauge wired and balanced?", session)
        self.session, self.gauge_offset = session, offset
        self.get_logger().info(f"configured: card open, 0 V, encoder zeroed, gauge offset "
                               f"{offset:+.4f} V (std {std:.4f} V over "
                               f"{cfg.gauge.offset_samples} readings)")
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        if self.session is None or not self.session.is_open:
            return self._refuse("activate", "the card is not open", None)
        self._ended = None
        if self._graph_ready():
            return self._start_task()
        self._pending_start = True
        self.get_logger().info(
            f"active: waiting for {self.cfg.min_subscribers} {topics.JOINT_STATES} "
            f"subscription(s) and a {topics.TORQUE_APPLIED} publisher before starting the "
            "task (0 V meanwhile)")
        return TransitionCallbackReturn.SUCCESS

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._pending_start = False
        errors = self._stop_loop()
        with self._session_lock:
            if self.session is not None and self.session.is_open:
                errors += self.session.safe_idle() + self.session.stop()
        self._report_errors("deactivate", errors)
        report = self.session.output_report() if self.session is not None else "no card"
        self.get_logger().info(f"inactive: {report}, amplifier disabled, task stopped; "
                               f"{self._summary()}")
        return TransitionCallbackReturn.SUCCESS

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._close("cleanup")
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.release()
        return TransitionCallbackReturn.SUCCESS

    def on_error(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.get_logger().error("lifecycle error: releasing the card")
        self.release()
        return TransitionCallbackReturn.SUCCESS

    def destroy_node(self) -> None:
        self._loop_executor.shutdown(timeout_sec=1.0)
        self._loop_node.destroy_node()
        super().destroy_node()

    def release(self) -> None:
        """Stop the loop, write 0 V, close the card: safe to call any time, more than once.
        Then write the samples file, if one is asked for."""
        self._pending_start = False
        self._report_errors("release", self._stop_loop())
        self._close("shutdown")
        if self.cfg.samples_file and not self._samples_saved:
            self._samples_saved = True
            try:
                self.samples.save(self.cfg.samples_file, self._stats_json())
            except OSError as e:
                self.get_logger().error(f"samples_file {self.cfg.samples_file}: {e}")

    def _graph_ready(self) -> bool:
        n = self.cfg.min_subscribers
        if self.in_loop:  # the loop's own controller counts as one joint_states reader,
            # the others are observers (a recorder, a live view): the loop's topics too
            return self.local_answer is not None and (
                self.pub_states.get_subscription_count() + 1 >= n) and all(
                p.get_subscription_count() >= n - 1 for p in self.local_outputs)
        return n == 0 or (self.pub_states.get_subscription_count() >= n
                          and self.sub_torque.get_publisher_count() >= 1)

    def _start_task(self) -> TransitionCallbackReturn:
        cfg, session = self.cfg, self.session
        self._pending_start = False
        self._base_ns = self.get_clock().now().nanoseconds if cfg.stamps == "ros" else 0
        try:
            session.create_task(cfg.samples_in_buffer)
            no_watchdog = session.arm_watchdog(cfg.safety.card_watchdog)
            if no_watchdog:
                self.get_logger().warning(
                    f"the card's watchdog is not available ({no_watchdog}): only the "
                    f"driver's supervisor (safety.read_timeout = {cfg.safety.read_timeout} s) "
                    "guards against a hung read")
            session.write(0.0)
            session.amplifier(True)
            with self._lock:
                self.core.start(self.gauge_offset, time.monotonic_ns())
            session.start(cfg.frequency)
        except Exception as e:
            with self._session_lock:
                errors = session.safe_idle() + session.stop()
            return self._refuse("activate", error_text(e) + _also(errors), None)
        self._stop.clear()
        self._read_since = None
        self._thread = threading.Thread(target=self._loop, name="hil-read-loop", daemon=True)
        self._thread.start()
        self._supervisor = threading.Thread(target=self._watch_reads, name="hil-supervisor",
                                            daemon=True)
        self._supervisor.start()
        self.get_logger().info(
            f"running: amplifier enabled, task started at {cfg.frequency:g} Hz"
            + (f" for {cfg.duration} s" if cfg.duration else ""))
        return TransitionCallbackReturn.SUCCESS

    # -- the read loop (its own thread) ------------------------------------------------
    def _loop(self) -> None:
        """The read loop without collector pauses (its 0 V paths run before the collector
        is back)."""
        nogc = NoCycleCollection()
        with nogc:
            self._read_loop()
        if nogc.found:
            self.get_logger().warning(f"the read loop left {nogc.found} reference cycles")

    def _read_loop(self) -> None:
        core, session, lock = self.core, self.session, self._lock
        local = self.local_answer
        executor = self._loop_executor
        wait_ns = round(self.cfg.command_wait * 1e9)
        phase = SamplePhase(self.cfg.period_ns)
        n_samples = self.cfg.n_samples
        ended: str | None = None
        old_interval = sys.getswitchinterval()
        sys.setswitchinterval(SWITCH_INTERVAL)
        self._tune_thread()
        try:
            while not self._stop.is_set():
                self._read_since = time.monotonic_ns()
                sample = session.read()
                self._read_since = None
                if sample is None or self._stop.is_set():  # the supervisor may have ended it
                    break
                read_ns = time.monotonic_ns()
                due = phase.due(core.k, read_ns)
                self.samples.due(core.k, due)
                m = core.measure(*sample)
                t_ns = self._base_ns + core.t_ns()
                varpi = core.applied
                if core.refused_why:  # an implausible sample is neither published nor answered
                    publish_ns = time.monotonic_ns()
                elif local is not None:  # the in-process loop: controller and injector here
                    answer = local(t_ns, m, varpi, due + self.cfg.period_ns)
                    now = time.monotonic_ns()
                    with lock:
                        core.receive(t_ns - self._base_ns, answer, now)
                    self.samples.latency(core.k, t_ns, now)
                    publish_ns = now
                else:
                    self.pub_states.publish(topics.joint_states_msg(topics.SensorSample(
                        t_ns, m.xi, m.xi_dot, m.c_l, m.c_l_dot, varpi)))
                    publish_ns = time.monotonic_ns()
                # wait for this sample's torque until command_wait after its due time (a
                # read that returned late, the loop behind, does not wait at all)
                remote = local is None and not core.refused_why
                if remote:
                    executor.spin_once(timeout_sec=0)  # what came in during the read
                while remote and not core.answered():
                    left = due + wait_ns - time.monotonic_ns()
                    if left <= 0:
                        break
                    executor.spin_once(timeout_sec=left / 1e9)
                with lock:
                    actuation, events = core.actuate(time.monotonic_ns(), m)
                    held = core.hold.stamp_ns
                with self._write_lock:
                    if self._stop.is_set():
                        break
                    session.write(actuation.daq_volts)
                if local is not None and self.local_written is not None:
                    self.local_written(due + self.cfg.period_ns)
                self.samples.sample(t_ns, due, m, varpi, actuation, held, read_ns,
                                    publish_ns, time.monotonic_ns())
                if events or core.k % self._status_every == 0:
                    self._events(t_ns, events)
                if n_samples and core.k >= n_samples:
                    ended = "finished"
                    break
        except self.api.HILError as e:
            ended = f"HIL error in the read loop: {error_text(e)}"
        except Exception:  # any failure must still leave 0 V and a closed card
            if self.context.ok() and not self._stop.is_set():
                ended = f"exception in the read loop:\n{traceback.format_exc()}"
            # else: ROS is shutting down under the loop: a normal stop
        finally:
            sys.setswitchinterval(old_interval)
            if ended is not None and ended != "finished":
                with self._session_lock:
                    errors = session.close()  # 0 V, amplifier off, task deleted, closed
                self.get_logger().error(f"{ended}\n{session.output_report()}; card closed"
                                        f"{_also(errors)}")
                self._publish_status({"hil_error": 1.0})
            else:
                with self._session_lock:
                    errors = session.safe_idle()  # 0 V at once; deactivate does the rest
                self._report_errors("loop end", errors)
                if ended == "finished":
                    self.get_logger().info(f"run complete: {core.k} samples; "
                                           f"{session.output_report()}")
                    self._publish_status({})
            if self._ended is None:  # the supervisor's verdict, if it ended the run, stays
                self._ended = ended

    def _watch_reads(self) -> None:
        """The supervisor (its own thread): a read that has not returned within
        safety.read_timeout gets 0 V written from here, the card closed (which ends the
        read), and the run ended with a failure; it does not depend on the read returning."""
        timeout_ns = round(self.cfg.safety.read_timeout * 1e9)
        thread = self._thread
        while thread is not None and thread.is_alive() and not self._stop.wait(
                self.cfg.safety.read_timeout / 4):
            since = self._read_since
            if since is None or time.monotonic_ns() - since <= timeout_ns:
                continue
            with self._write_lock:
                if self._stop.is_set():
                    return
                self._stop.set()  # the loop writes nothing more
            with self._session_lock:
                session = self.session
                errors = session.close() if session is not None else []
                report = session.output_report() if session is not None else "no card"
            why = (f"HIL read did not return within safety.read_timeout = "
                   f"{self.cfg.safety.read_timeout} s (sample {self.core.k})")
            self.get_logger().error(f"{why}: supervisor: {report}; card closed{_also(errors)}")
            self._publish_status({"hil_error": 1.0})
            self._ended = why
            return

    def _tune_thread(self) -> None:
        refused = tune_thread(self.cfg.realtime_priority)
        if refused:
            self.get_logger().warning(refused)

    def _events(self, t_ns: int, events: Sequence[Event]) -> None:
        log = self.get_logger()
        for e in events:
            if e.kind == "trip":
                log.error(e.detail)
            else:
                log.warning(e.detail)
        self._publish_status({}, t_ns)

    def _publish_status(self, extra: dict[str, float], t_ns: int | None = None) -> None:
        with self._lock:
            values = {"active": float(self._thread is not None and self._thread.is_alive()),
                      "hil_error": 0.0, **self.core.status_values()}
            t = self._base_ns + self.core.t_ns() if t_ns is None else t_ns
        values.update(extra)
        try:
            self.pub_status.publish(topics.named_values_msg(t, values))
        except Exception:  # the context may already be shut down (SIGINT)
            pass

    # -- executor-thread callbacks -----------------------------------------------------
    def _on_torque(self, msg: JointState) -> None:
        try:
            t_ns, value = topics.torque_value(msg)
        except topics.MessageLayoutError as e:
            self._say("malformed", f"ignored a malformed torque_applied: {e}")
            return
        now = time.monotonic_ns()
        with self._lock:
            status, recovered = self.core.receive(t_ns - self._base_ns, value, now)
        if status not in REFUSED:
            self.samples.latency((t_ns - self._base_ns) // self.cfg.period_ns, t_ns, now)
        if status in ("nonfinite", "clipped"):
            self._say(status, f"torque_applied {value!r} at t={t_ns} ns: "
                      f"{'replaced by 0' if status == 'nonfinite' else 'clipped'}")
        elif status in ("future", "negative"):
            self._say(status, f"torque_applied stamped t={t_ns} ns refused: {status} "
                      "(the driver's sample clock is the reference)")
        if recovered:
            self.get_logger().info("watchdog: torque_applied is back; driving")

    def _on_reset_trip(self, request: Trigger.Request, response: Trigger.Response
                       ) -> Trigger.Response:
        with self._lock:
            ok, message = self.core.reset_trip()
        response.success, response.message = ok, message
        if ok:
            self.get_logger().info(f"reset_trip: {message}")
        else:
            self.get_logger().warning(f"reset_trip: {message}")
        self._publish_status({})
        return response

    def _check_writers(self) -> None:
        """One writer per loop topic: a second torque_applied publisher that writes (stale
        torques keep coming after it appeared) ends the run with 0 V (exit 1), said once."""
        if self._thread is None or self._ended is not None or self._writers_said:
            return
        n = self.sub_torque.get_publisher_count()
        with self._lock:
            stale = self.core.hold.counts["stale"]
        if n <= 1:
            self._writers_since = None
            return
        if self._writers_since is None:
            self._writers_since = stale
        if stale - self._writers_since >= WRITER_EVIDENCE:
            self._writers_said = True
            why = (f"{n} publishers on {topics.TORQUE_APPLIED}, and their torques interleave: "
                   "one writer per loop topic")
            with self._write_lock:
                self._stop.set()  # the loop writes nothing more
            with self._session_lock:
                errors = self.session.close() if self.session is not None else []
                report = self.session.output_report() if self.session is not None else ""
            self.get_logger().error(f"{why}: {report}; card closed{_also(errors)}")
            self._ended = why

    def _supervise(self) -> None:
        """On the executor thread: start a pending task, follow a loop that ended."""
        self._check_writers()
        if self._pending_start and self._graph_ready():
            if self._start_task() != TransitionCallbackReturn.SUCCESS:
                self._ended = self.last_error
        if self._exit_at is not None and time.monotonic() >= self._exit_at:
            self._exit_at = None
            self.done.set_result(True)  # node_main.run ends the process with exit_code
        if self._ended is None:
            return
        ended, self._ended = self._ended, None
        finished = ended == "finished"
        if not finished:
            self.last_error = ended
        if self._state_machine.current_state[1] == "active":
            self.trigger_deactivate()
        if self.cfg.autostart:
            if self._state_machine.current_state[1] == "inactive":
                self.trigger_cleanup()
            if not finished:
                self.get_logger().error("stopping the driver (autostart) after the failure "
                                        "above")
            self.exit_code = 0 if finished else 1
            self._exit_at = time.monotonic() + EXIT_GRACE  # let driver_status get out
        elif not finished and self._state_machine.current_state[1] == "inactive":
            self.trigger_cleanup()

    # -- helpers -----------------------------------------------------------------------
    def _stop_loop(self) -> list[str]:
        thread = self._thread
        if thread is None:
            return []
        self._stop.set()
        thread.join(JOIN_TIMEOUT)
        self._thread = None
        supervisor, self._supervisor = self._supervisor, None
        if supervisor is not None and supervisor is not threading.current_thread():
            supervisor.join(JOIN_TIMEOUT)
        if thread.is_alive():
            return [f"read loop did not end within {JOIN_TIMEOUT} s"]
        return []

    def _close(self, why: str) -> None:
        with self._session_lock:
            session, self.session = self.session, None
            errors = session.close() if session is not None else []
        if session is not None:
            self._report_errors(why, errors)
            self.get_logger().info(f"{why}: {session.output_report()}, card closed")

    def _refuse(self, transition: str, why: str, session: CardSession | None
                ) -> TransitionCallbackReturn:
        errors = session.close() if session is not None else []
        self.last_error = why + _also(errors)
        self.get_logger().error(f"{transition} failed: {self.last_error}")
        return TransitionCallbackReturn.FAILURE

    def _report_errors(self, where: str, errors: Sequence[str]) -> None:
        for e in errors:
            self.get_logger().error(f"{where}: {e}")

    def _say(self, key: str, text: str) -> None:
        self._said.warn(key, text)

    def _stats_json(self) -> str:
        with self._lock:
            v = self.core.status_values()
        return json.dumps({k: int(v[k]) for k in (
            "samples", "on_time", "late", "stale", "watchdog_trips", "torque_clipped",
            "torque_nonfinite", "voltage_clipped", "trips")})

    def _summary(self) -> str:
        with self._lock:
            v = self.core.status_values()
        return ", ".join(f"{k} {int(v[k])}" for k in (
            "samples", "on_time", "late", "watchdog_trips", "torque_clipped",
            "torque_nonfinite", "voltage_clipped", "trips"))


def _also(errors: Sequence[str]) -> str:
    return f" (also: {'; '.join(errors)})" if errors else ""


def main(args: Sequence[str] | None = None) -> int:
    nodes: list[DriverNode] = []

    def make() -> DriverNode:
        node = DriverNode()
        nodes.append(node)
        return node

    code = run(make, args, on_shutdown=lambda node: node.release())
    if code == 0 and nodes and nodes[0].exit_code:
        code = nodes[0].exit_code
    return code


if __name__ == "__main__":
    sys.exit(main())
