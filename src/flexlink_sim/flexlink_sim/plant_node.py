"""The plant node: the simulated link on the topic contract (interfaces.md), in either time mode.

    plant --ros-args --params-file share/flexlink_sim/config/plant.yaml [-p mode:=lockstep]

Publishes joint_states for every sample k (stamp t_k = k·period, from the start of the run),
deflection_profile and link_shape at their reduced rates; applies torque_applied with a
zero-order hold. The physics, the sensors and the torque sanitizing are flexlink_sim.plant's.

* mode "realtime": a dedicated thread ticks on absolute monotonic deadlines at the hardware
  rate (an rclpy timer shares the executor with the subscription and jitters more); the
  torque for the period that ends at a tick is the one answering the sample of the previous
  tick if it came in time, else the latest one (counted late); the watchdog zeroes the
  torque when nothing fresh comes for ``watchdog_timeout`` (flexlink_common.torque_hold).
* mode "lockstep": publishes /clock (every ``clock_period`` of sample time: each /clock
  costs every sim-time node a callback) and sample k, and integrates to k+1 only when the
  torque_applied stamped t_k arrives (from the executor: one callback per sample). A sample
  whose answer does not come within ``lockstep_resend`` s is published again (the relays
  answer a repeated stamp without stepping twice).

Both modes wait until joint_states has ``min_subscribers`` matched subscriptions and
torque_applied a matched publisher before sample 0. With ``duration`` > 0 the node ends by
itself after round(duration/period)+1 samples (as flexlink_study.closed_loop.run); with
``samples_file`` set it writes every sample (and the real-time timing) to that .npz.
"""

from __future__ import annotations

import json
import sys
import threading
import time
from typing import Any

import numpy as np
from rclpy.node import Node
from rclpy.task import Future
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from visualization_msgs.msg import Marker

from flexlink_common import topics as tp
from flexlink_common.counted_log import CountedLog
from flexlink_common.node_main import ConfigError, run, steady_timer, when_ready
from flexlink_common.params import read_parameters
from flexlink_common.plausibility import PlausibilityBounds
from flexlink_common.qos import CLOCK_QOS, CONTROL_QOS, DISPLAY_QOS, LOOP_INPUT_QOS
from flexlink_common.relay import WRITER_EVIDENCE, WRITERS_EXIT_CODE
from flexlink_common.rt import NoCycleCollection, tune_thread
from flexlink_common.timebase import period_to_ns
from flexlink_common.torque_hold import REFUSED, TorqueHold
from flexlink_common.validation import boolean, integer, positive
from flexlink_common.writable import check_writable
from flexlink_sim.guard import TRIP_EXIT_CODE, PlantGuard, TripConfig
from flexlink_sim.plant import Plant, PlantConfig, sanitize_torque
from flexlink_sim.plant_params import DEFAULTS, DESCRIPTIONS, MODES, RANGES, RUNTIME


def _positive(p: dict, name: str) -> float:
    try:
        return positive("parameter", name, p[name])
    except ValueError as e:
        raise ConfigError(str(e)) from None


class PlantNode(Node):
    def __init__(self, in_loop: bool = False, **node_options: Any) -> None:
        """node_options go to rclpy's Node (e.g. parameter_overrides, when composed).
        ``in_loop``: the in-process loop (flexlink_bringup.loop) drives the plant and these
        publishers itself; the node then only reads and checks its parameters and offers
        its topics (no torque_applied subscription, no tick thread of its own)."""
        super().__init__("plant", namespace=tp.NAMESPACE,
                         automatically_declare_parameters_from_overrides=True, **node_options)
        p = read_parameters(self, DEFAULTS, DESCRIPTIONS, RANGES, RUNTIME)
        if p["mode"] not in MODES:
            raise ConfigError(f"parameter mode must be one of {MODES}, got {p['mode']!r}")
        self.mode = p["mode"]
        self.executor_kind = p["executor"]
        self.wire = tp.Wire(p["cdr"])
        try:
            self.plant = Plant(PlantConfig.from_mapping(p["plant"]))
        except ValueError as e:
            raise ConfigError(f"plant parameters: {e}") from None
        self.period_ns = self.plant.period_ns
        duration = p["duration"]
        if isinstance(duration, bool) or not isinstance(duration, (int, float)) or duration < 0:
            raise ConfigError(f"parameter duration must be >= 0 s, got {duration!r}")
        self.n_samples = round(duration * 1e9 / self.period_ns) + 1 if duration > 0 else 0
        watchdog_ns = period_to_ns(_positive(p, "watchdog_timeout"), "watchdog_timeout")
        if watchdog_ns <= self.period_ns:
            raise ConfigError(f"parameter watchdog_timeout must exceed the period "
                              f"({self.period_ns} ns), got {p['watchdog_timeout']!r}")
        self.resend_ns = period_to_ns(_positive(p, "lockstep_resend"), "lockstep_resend")
        self.profile_every = max(1, round(_positive(p, "profile_period") * 1e9 / self.period_ns))
        self.shape_every = max(1, round(_positive(p, "shape_period") * 1e9 / self.period_ns))
        self.clock_every = max(1, round(_positive(p, "clock_period") * 1e9 / self.period_ns))
        self.min_subscribers = int(p["min_subscribers"])
        if self.min_subscribers < 1:
            raise ConfigError(f"parameter min_subscribers must be >= 1, got {self.min_subscribers}")
        self.observers = int(p["observers"])
        if self.observers < 0:
            raise ConfigError(f"parameter observers must be >= 0, got {self.observers}")
        self.priority = int(p["realtime_priority"])
        if not 0 <= self.priority <= 99:
            raise ConfigError(f"parameter realtime_priority must be in 0..99, got {self.priority}")
        bw = p["busy_wait"]
        if isinstance(bw, bool) or not isinstance(bw, (int, float)) \
                or not 0 <= bw * 1e9 < self.period_ns:
            raise ConfigError(f"parameter busy_wait must be in [0, period) s, got {bw!r}")
        self.busy_ns = round(bw * 1e9)
        try:
            self.samples_file = check_writable("samples_file", p["samples_file"])
            self.guard = PlantGuard(TripConfig.from_mapping(p["trips"]),
                                    self.plant.config.torque_limit,
                                    PlausibilityBounds.from_mapping(p["plausibility"]),
                                    self.period_ns)
            self.stall_periods = integer("parameter", "stall_periods", p["stall_periods"],
                                         minimum=2)
            self.one_writer = boolean("parameter", "one_writer", p["one_writer"])
        except ValueError as e:
            raise ConfigError(str(e)) from None
        self.stalls = 0
        self._ending: str | None = None  # why the run ends early (trip, second writer)
        self._writers_since: int | None = None  # stale count when a 2nd publisher appeared
        limit = self.plant.config.torque_limit
        self.hold = TorqueHold(lambda v: sanitize_torque(v, limit), watchdog_ns)
        self.lock = threading.Lock()
        self.log = Log(self.samples_file != "")
        self.rejected = {"nonfinite": 0, "clipped": 0, "layout": 0, "stale": 0, "resent": 0}
        self.said = CountedLog(self.get_logger(), self.rejected)
        self.done = Future()
        self.exit_code = 0
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._waiting_ns: int | None = None  # lockstep: stamp of the sample awaiting its torque
        self._sent_at = 0
        self._first_ns = 0  # when sample 0 went out
        self._wall_s = 0.0  # from sample 0 to the end of the run
        self._last_msgs: tuple[Clock | None, Any] | None = None
        self._nogc = NoCycleCollection()  # the real-time ticks run without collector pauses

        self.pub_states = self.create_publisher(JointState, tp.JOINT_STATES, CONTROL_QOS)
        self.pub_profile = self.create_publisher(JointState, tp.DEFLECTION_PROFILE, DISPLAY_QOS)
        self.pub_shape = self.create_publisher(Marker, tp.LINK_SHAPE, DISPLAY_QOS)
        self.pub_clock = (self.create_publisher(Clock, tp.CLOCK, CLOCK_QOS)
                          if self.mode == "lockstep" else None)
        self.pub_status: Any = None  # plant_status, created at the first event (a trip...)
        self.create_service(Trigger, "~/reset_trip", self._on_reset_trip)
        if in_loop:
            return
        self.sub_torque = self.create_subscription(JointState, tp.TORQUE_APPLIED,
                                                   self._on_torque, LOOP_INPUT_QOS,
                                                   raw=self.wire.raw)
        self._rt_done = threading.Event()  # set by the tick thread; the executor finishes
        steady_timer(self, 0.05, lambda: self._rt_done.is_set() and self._finish())
        steady_timer(self, 0.05, self._check_writers)
        self.get_logger().info(
            f"{self.mode} plant: period {self.period_ns} ns, {self.plant.model.N} elements, "
            f"{self.plant.config.integrator} step, {self.plant.config.sensors} sensors, "
            f"duration {'until stopped' if not self.n_samples else f'{duration} s'}; "
            "waiting for the controller and the injector")
        when_ready(self, self._graph_ready, self._start)

    # -- start ------------------------------------------------------------------------
    def _graph_ready(self) -> bool:
        """joint_states read by min_subscribers (the controller and the observers), the
        display topics by the observers, and a torque_applied publisher."""
        return (self.pub_states.get_subscription_count() >= self.min_subscribers
                and self.pub_profile.get_subscription_count() >= self.observers
                and self.pub_shape.get_subscription_count() >= self.observers
                and self.sub_torque.get_publisher_count() >= 1)

    def _start(self) -> None:
        self.get_logger().info("graph matched: sample 0 goes out")
        if self.mode == "lockstep":
            steady_timer(self, min(0.1, self.resend_ns / 2e9), self._check_resend)
            self._publish_sample()
        else:
            self._thread = threading.Thread(target=self._realtime_loop, name="plant-tick",
                                            daemon=True)
            self._thread.start()

    # -- one sample out ----------------------------------------------------------------
    def _publish_sample(self) -> None:
        pl = self.plant
        k, t_ns = pl.k, pl.t_ns
        m = pl.sample()
        s = tp.SensorSample(t_ns, m.xi, m.xi_dot, m.c_l, m.c_l_dot, pl.varpi)
        self.log.sample(s)
        clock = None
        if self.pub_clock is not None and k % self.clock_every == 0:
            clock = Clock(clock=tp.stamp_from_ns(t_ns))
            self.pub_clock.publish(clock)
        detail = self.guard.sample(t_ns, m.xi, m.xi_dot, m.c_l)
        if detail:
            self._tripped(detail)
        msg = self.wire.joint_states(s)
        self._waiting_ns, self._sent_at = t_ns, time.monotonic_ns()
        if k == 0:
            self._first_ns = self._sent_at
        self._last_msgs = (clock, msg)
        self.pub_states.publish(msg)
        if k % self.profile_every == 0 or k % self.shape_every == 0:
            c = pl.profile()
            if k % self.profile_every == 0:
                self.pub_profile.publish(self.wire.profile(t_ns, pl.model.nu, c))
            if k % self.shape_every == 0:
                self.pub_shape.publish(tp.link_shape_msg(t_ns, pl.model.nu, c))

    def _last_sample(self) -> bool:
        return self.n_samples > 0 and self.plant.k + 1 >= self.n_samples

    # -- torque in ---------------------------------------------------------------------
    def _on_torque(self, msg: JointState | bytes) -> None:
        now = time.monotonic_ns()
        try:
            t_ns, value = self.wire.torque_value(msg)
        except tp.MessageLayoutError as e:
            self._count("layout", f"torque_applied refused: {e}")
            return
        if self.mode == "lockstep":
            self._lockstep_answer(t_ns, value)
            return
        with self.lock:
            status, recovered = self.hold.receive(t_ns, value, now, self.plant.t_ns)
            if status not in REFUSED:
                self.log.latency(t_ns, now)
        if recovered:
            self.get_logger().info("torque_applied is back: watchdog released")
        if status != "ok":
            self._count(status, f"torque_applied {value!r} at t={t_ns} ns: {status}")

    def _count(self, what: str, text: str) -> None:
        self.said.warn(what, text)

    # -- lockstep ----------------------------------------------------------------------
    def _lockstep_answer(self, t_ns: int, value: float) -> None:
        if t_ns != self._waiting_ns:
            self._count("stale", f"torque_applied for t={t_ns} ns while waiting for "
                        f"{self._waiting_ns}: ignored")
            return
        self._waiting_ns = None
        value, detail = self.guard.torque(value)
        if detail:
            self._tripped(detail)
        if self._ending is not None:
            self._finish()
            return
        if self._last_sample():
            applied, status = sanitize_torque(value, self.plant.config.torque_limit)
            if status != "ok":
                self._count(status, f"torque_applied {value!r} at t={t_ns} ns: {status}")
            self.log.applied(applied)
            self._finish()
            return
        status = self.plant.advance(value)
        if status != "ok":
            self._count(status, f"torque_applied {value!r} at t={t_ns} ns: {status}")
        self.log.applied(self.plant.varpi)
        self._publish_sample()

    def _check_resend(self) -> None:
        if self._waiting_ns is None or self._last_msgs is None or self.done.done():
            return
        if time.monotonic_ns() - self._sent_at > self.resend_ns:
            self._count("resent", f"no torque_applied for t={self._waiting_ns} ns after "
                        f"{self.resend_ns / 1e9} s: sample published again")
            clock, msg = self._last_msgs
            if clock is not None and self.pub_clock is not None:
                self.pub_clock.publish(clock)
            self._sent_at = time.monotonic_ns()
            self.pub_states.publish(msg)

    # -- real time ---------------------------------------------------------------------
    def _realtime_loop(self) -> None:
        try:
            with self._nogc:  # no collector pauses in the ticks
                self._ticks()
        except Exception as e:  # at shutdown the context goes first: end quietly then
            if self._stop.is_set() or not self.context.ok():
                return
            self.get_logger().error(f"real-time loop failed: {type(e).__name__}: {e}")
            self.exit_code = 1
        self._rt_done.set()

    def _ticks(self) -> None:
        self._tune_thread()
        period = self.period_ns
        t0 = time.monotonic_ns()
        with self.lock:
            self.log.t0_ns = t0
            self.hold.start(t0)
        self._publish_sample()
        stall_ns = self.stall_periods * period
        stalled_at: int | None = None  # torque stamp held when a stall was met
        while not self._stop.is_set() and self._ending is None:
            k = self.plant.k
            deadline = t0 + (k + 1) * period
            now = wait_until(deadline, self.busy_ns)
            with self.lock:
                tick = self.hold.tick(k * period, now)
                held = self.hold.stamp_ns
            self.log.tick(tick.on_time, now - deadline, self.hold.tripped)
            if tick.tripped:
                self.get_logger().warning(
                    f"watchdog: no torque_applied for {self.hold.watchdog_ns / 1e9} s: "
                    "applying zero torque until commands return")
            varpi = tick.varpi
            if now - deadline > stall_ns:  # a stall: do not replay the missed ticks
                missed = (now - deadline) // period
                t0 = now - (k + 1) * period  # this tick is now on time; the next one period on
                self.stalls += 1
                stalled_at = held if held is not None else -1
                self.get_logger().warning(
                    f"stall: {missed} deadlines missed at sample {k}; deadlines re-anchored "
                    f"(not replayed), zero torque until a fresh torque_applied "
                    f"(stall #{self.stalls})")
                self._publish_status()
            if stalled_at is not None:
                if held is not None and held > stalled_at and held >= k * period:
                    stalled_at = None  # a command answering a sample after the stall
                else:
                    varpi = 0.0
            varpi, detail = self.guard.torque(varpi)
            if detail:
                self._tripped(detail)
                if self._ending is not None:
                    break
            if self._last_sample():
                self.log.applied(varpi)
                break
            self.plant.advance(varpi)
            self.log.applied(self.plant.varpi)
            self._publish_sample()

    # -- trips, writers, status -------------------------------------------------------
    def _tripped(self, detail: str) -> None:
        """A trip latched now: said, published; with trips.end_run the run ends (exit 3)."""
        if self.guard.config.end_run:
            self.get_logger().error(f"{detail}; the run ends (exit {TRIP_EXIT_CODE})")
            self._end_early(detail, TRIP_EXIT_CODE)
        else:
            self.get_logger().error(f"{detail}; zero torque until reset_trip")
        self._publish_status()

    def _end_early(self, why: str, code: int) -> None:
        if self._ending is None:
            self._ending, self.exit_code = why, code
            if self.mode == "realtime":
                self._rt_done.set()  # the executor finishes; the tick thread stops
            elif self._waiting_ns is None or self.done.done():
                pass
            else:
                self._finish()

    def _check_writers(self) -> None:
        """One writer per loop topic: a second torque_applied publisher that also writes
        (answers arrive twice or out of order, WRITER_EVIDENCE of them, after it appeared)
        stops the torque and ends the run (exit 4); said once. The evidence keeps a killed
        injector, whose endpoint lingers in discovery while a new one starts, from counting."""
        if not self.one_writer or self._ending is not None or self.done.done():
            return
        n = self.sub_torque.get_publisher_count()
        if n <= 1:
            self._writers_since = None
            return
        with self.lock:
            stale = self.rejected["stale"] + self.hold.counts["stale"]
        if self._writers_since is None:
            self._writers_since = stale
        if stale - self._writers_since >= WRITER_EVIDENCE:
            self.get_logger().error(
                f"{n} publishers on {tp.TORQUE_APPLIED}: one writer per loop topic; zero "
                f"torque, the run ends (exit {WRITERS_EXIT_CODE})")
            self._end_early(f"{n} writers on {tp.TORQUE_APPLIED}", WRITERS_EXIT_CODE)
            self._publish_status()

    def _publish_status(self) -> None:
        values = {**self.guard.status_values(), "stalls": float(self.stalls),
                  "samples": float(self.plant.k + 1),
                  "ended_early": float(self._ending is not None),
                  "exit_code": float(self.exit_code)}
        try:
            if self.pub_status is None:  # a run without events has no plant_status topic
                self.pub_status = self.create_publisher(JointState, tp.PLANT_STATUS,
                                                        CONTROL_QOS)
            self.pub_status.publish(tp.named_values_msg(self.plant.t_ns, values))
        except Exception:  # the context may already be down (SIGINT)
            pass

    def _on_reset_trip(self, request: Trigger.Request, response: Trigger.Response
                       ) -> Trigger.Response:
        with self.lock:
            response.success, response.message = self.guard.reset()
        (self.get_logger().info if response.success else self.get_logger().warning)(
            f"reset_trip: {response.message}")
        self._publish_status()
        return response

    def _tune_thread(self) -> None:
        refused = tune_thread(self.priority)
        if refused:
            self.get_logger().warning(refused)

    # -- end ---------------------------------------------------------------------------
    def _finish(self) -> None:
        if self.done.done():
            return
        self._wall_s = (time.monotonic_ns() - self._first_ns) / 1e9 if self._first_ns else 0.0
        if self._ending is not None:
            self.get_logger().error(f"run ended early ({self._ending}) after "
                                    f"{self.plant.k + 1} samples, exit {self.exit_code}; "
                                    f"{self.stats()}")
        else:
            self.get_logger().info(f"run complete: {self.plant.k + 1} samples; {self.stats()}")
        if self.pub_status is not None:  # the events' final word
            self._publish_status()
        self.done.set_result(True)

    def stats(self) -> str:
        with self.lock:
            c = dict(self.hold.counts) if self.mode == "realtime" else {}
        c.update({k: v for k, v in self.rejected.items() if v})
        c["samples"] = self.plant.k + 1
        if self.stalls:
            c["stalls"] = self.stalls
        if self.guard.latch.count:
            c["trips"] = self.guard.latch.count
            c["trip"] = self.guard.latch.reason
        if self._wall_s:
            c["wall_s"] = round(self._wall_s, 6)
        if self._nogc.found:  # reference cycles left by the ticks (none expected)
            c["gc_found"] = self._nogc.found
        return json.dumps(c)

    def finish_run(self) -> None:
        """At the end of the process, before the node is destroyed."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        if not self._wall_s and self._first_ns:
            self._wall_s = (time.monotonic_ns() - self._first_ns) / 1e9
        if self.samples_file:
            self.log.save(self.samples_file, self.stats())


def wait_until(deadline_ns: int, busy_ns: int = 0) -> int:
    """Sleep until ``busy_ns`` before the monotonic deadline, spin the rest (a sleep wakes
    tens of µs late; a spin does not); returns the time it returned at."""
    now = time.monotonic_ns()
    if deadline_ns - busy_ns > now:
        time.sleep((deadline_ns - busy_ns - now) / 1e9)
        now = time.monotonic_ns()
    while now < deadline_ns:
        now = time.monotonic_ns()
    return now


class Log:
    """Every sample (when a samples_file is asked for) and the real-time timing."""

    def __init__(self, keep: bool) -> None:
        self.keep = keep
        self.t0_ns = 0
        self.rows: list[tuple[int, float, float, float, float]] = []
        self.varpi: list[float] = []
        self.on_time: list[bool] = []
        self.tick_late_ns: list[int] = []
        self.tripped: list[bool] = []
        self.latencies: list[tuple[int, int]] = []

    def sample(self, s: tp.SensorSample) -> None:
        if self.keep:
            self.rows.append((s.t_ns, s.xi, s.xi_dot, s.c_l, s.c_l_dot))

    def applied(self, varpi: float) -> None:
        if self.keep:
            self.varpi.append(varpi)

    def tick(self, on_time: bool, late_ns: int, tripped: bool) -> None:
        """Tick k+1: did the answer to sample k come in time, how late the tick woke up,
        and whether the watchdog held zero torque over [t_k, t_{k+1})."""
        if self.keep:
            self.on_time.append(on_time)
            self.tick_late_ns.append(late_ns)
            self.tripped.append(tripped)

    def latency(self, stamp_ns: int, now_ns: int) -> None:
        """Receipt of the answer to a sample, from that sample's nominal tick time."""
        if self.keep:
            self.latencies.append((stamp_ns, now_ns - (self.t0_ns + stamp_ns)))

    def save(self, path: str, stats: str) -> None:
        rows = np.array(self.rows, dtype=float).reshape(-1, 5)
        lat = np.array(self.latencies, dtype=np.int64).reshape(-1, 2)
        np.savez(path, t_ns=np.array([r[0] for r in self.rows], dtype=np.int64),
                 xi=rows[:, 1], xi_dot=rows[:, 2], c_l=rows[:, 3], c_l_dot=rows[:, 4],
                 varpi=np.array(self.varpi, dtype=float),
                 on_time=np.array(self.on_time, dtype=bool),
                 tick_late_ns=np.array(self.tick_late_ns, dtype=np.int64),
                 tripped=np.array(self.tripped, dtype=bool),
                 latency_stamp_ns=lat[:, 0], latency_ns=lat[:, 1], stats=np.array(stats))


def main(args: list[str] | None = None) -> int:
    return run(PlantNode, args, on_shutdown=lambda n: n.finish_run())


if __name__ == "__main__":
    sys.exit(main())
