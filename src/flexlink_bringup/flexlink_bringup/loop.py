"""loop: the control loop in ONE process and ONE real-time thread (ros2_control's pattern).

    loop --mode realtime --duration 60 [--priority 30] [--busy-wait-us 200]
    loop --mode lockstep --duration 10 [--controller pdc] [--param NODE:NAME:=VALUE]
    loop --plant driver --params-file plant:driver_fake.yaml     (the rig, or its fake card)

Every period the tick thread does read → ``controller.update`` → ``injector.apply`` →
write, with the library calls flexlink_study.closed_loop.run makes, in its order:

    m_k = plant.sample()                      read (the rig: the HIL task's blocking read)
    u_k = ControlStep.command(t_k, m_k)       flexlink_control.step (the controller node's)
    ϖ_k = ActuatorStep.apply(t_k, u_k)        flexlink_faults.step (the injector node's)
    plant.advance(ϖ_k)                        write (the rig: DriverCore → the DAQ voltage)

The plant (or the driver), the controller and the injector are still ROS nodes of this
process, /flexlink/plant, /flexlink/controller and /flexlink/injector, built from the same
classes, parameter files and checks as the separate executables; ``ros2 param set`` on
them works while the loop runs, and a change is applied between two ticks (queued by the
parameter callback, taken by the tick thread before its next read), never inside one.
They publish the topics of the separate graph, every sample, with the same stamps
(joint_states, torque_command, torque_applied, controller_state and fault_state when
subscribed, deflection_profile, link_shape, /clock in lockstep).

Publishing never delays a tick and never drops a sample: the tick thread only appends one
tuple per sample to the :class:`Outbox`; a publisher thread turns it into pre-serialized
CDR (flexlink_common.cdr) and publishes it, but only while the tick thread is asleep and
the next tick is more than ``guard`` away (:class:`TickGate`): rclpy holds the GIL while it
publishes, and a thread that holds it delays the tick thread's wake-up by up to the
switch interval (measured in the README). The executor (parameter services) runs on the
main thread, a SingleThreadedExecutor (its wait releases the GIL).

Time modes: realtime (absolute monotonic deadlines; ``--priority`` SCHED_FIFO for the tick
thread, with one warning and normal scheduling where it is refused; ``--busy-wait-us`` the
last part of each period spun instead of slept) and lockstep (no clock: as fast as the
machine goes, publishing from the tick thread itself; bit-identical to closed_loop.run).
"""

from __future__ import annotations

import argparse
import json
import sys
import threading
import time
from collections import deque
from collections.abc import Callable, Sequence
from typing import Any

from rclpy.duration import Duration

from flexlink_common import topics as tp
from flexlink_common.node_main import EXIT_CONFIG, ConfigError, run_nodes, when_ready
from flexlink_common.rt import tune_thread
from flexlink_faults.injector_node import fault_values
from flexlink_sim.plant import sanitize_torque
from flexlink_sim.plant_node import wait_until

from . import graph
from .graph import LOOP_OPTIONS, OptionError, RunOptions

SWITCH_INTERVAL = 1e-4  # s: a thread waiting for the GIL gets it within this (default 5 ms)
GUARD_NS = 150_000  # the publisher thread stops this long before the next tick
ACK_EVERY = 50  # lockstep: samples between waits for the readers' acknowledgements (well
# within the 1000 messages the display topics keep)
ACK_TIMEOUT = 5.0  # s


def parse_args(argv: Sequence[str]) -> tuple[RunOptions, argparse.Namespace]:
    """The run's options (flexlink_bringup.graph.LOOP_OPTIONS, as run_graph passes them:
    --priority is the tick thread's, --busy-wait-us the plant's busy_wait; --mode defaults
    to realtime) and --min-subscribers (composed's)."""
    from .composed import parse_args as composed_args

    # the loop's own default is real time (run_graph and launch always say which)
    return composed_args(argv, "loop", LOOP_OPTIONS,
                         lambda p: p.set_defaults(mode="realtime"))


# -- the publisher side -------------------------------------------------------------------
class TickGate:
    """When the publisher thread may hold the GIL: from the end of a tick's work (its
    write) until ``guard_ns`` before the next tick."""

    def __init__(self, guard_ns: int) -> None:
        self.guard_ns = guard_ns
        self.closes_ns = 0  # monotonic ns after which the publisher must wait
        self.ticked = threading.Event()

    def opened(self, next_tick_ns: int) -> None:
        """Tick thread: this tick's write is done; the next tick is at next_tick_ns."""
        self.closes_ns = next_tick_ns - self.guard_ns
        self.ticked.set()

    def is_open(self) -> bool:
        return time.monotonic_ns() < self.closes_ns


Item = tuple  # (t_ns, SensorSample, Command, Applied, (flags, x_k) or None, clock?)


class Outbox:
    """Everything the loop publishes, in order, none dropped; from a thread of its own
    that publishes only while the gate is open (realtime), or inline (lockstep:
    :meth:`publish_now`)."""

    def __init__(self, plant: Any, controller: Any, injector: Any, gate: TickGate | None,
                 priority: int = 0) -> None:
        self.plant, self.controller, self.injector = plant, controller, injector
        self.gate = gate
        self.priority = priority
        self.queue: deque[Item] = deque()
        self.published = dict.fromkeys((tp.JOINT_STATES, tp.TORQUE_COMMAND,
                                        tp.TORQUE_APPLIED, tp.CONTROLLER_STATE,
                                        tp.FAULT_STATE, tp.DEFLECTION_PROFILE,
                                        tp.LINK_SHAPE, tp.CLOCK), 0)
        self.max_backlog = 0
        self.pub_clock = getattr(plant, "pub_clock", None)
        self._closing = False
        self._thread: threading.Thread | None = None
        if gate is not None:
            self._thread = threading.Thread(target=self._run, name="loop-publish", daemon=True)
            self._thread.start()

    def put(self, item: Item) -> None:
        """Tick thread: one sample's worth of messages (a deque append, no wake-up: the
        gate's opening wakes the publisher)."""
        self.queue.append(item)

    def close(self, timeout: float = 10.0) -> None:
        """Publish what is left, then end the thread."""
        self._closing = True
        if self._thread is not None:
            assert self.gate is not None
            self.gate.ticked.set()
            self._thread.join(timeout)

    def _run(self) -> None:
        q, gate = self.queue, self.gate
        assert gate is not None
        fifo(self.priority - 1)  # above the machine's other work: it holds the GIL
        while True:
            gate.ticked.wait(0.05)
            gate.ticked.clear()
            if len(q) > self.max_backlog:
                self.max_backlog = len(q)
            while q and (self._closing or gate.is_open()):
                self.publish_now(q.popleft())
            if self._closing and not q:
                return

    def publish_now(self, item: Item) -> None:
        t_ns, s, cmd, applied, profile, clock = item
        pl, c, inj, n = self.plant, self.controller, self.injector, self.published
        if clock and self.pub_clock is not None:
            from rosgraph_msgs.msg import Clock

            self.pub_clock.publish(Clock(clock=tp.stamp_from_ns(t_ns)))
            n[tp.CLOCK] += 1
        pl.pub_states.publish(tp.joint_states_bytes(s))
        c.pub_cmd.publish(tp.torque_bytes(t_ns, cmd.u))
        n[tp.JOINT_STATES] += 1
        n[tp.TORQUE_COMMAND] += 1
        if cmd.state is not None:
            c.pub_state.publish(tp.named_values_bytes(t_ns, cmd.state))
            n[tp.CONTROLLER_STATE] += 1
        inj.pub_applied.publish(tp.torque_bytes(t_ns, applied.varpi))
        n[tp.TORQUE_APPLIED] += 1
        if applied.fault is not None:
            inj.pub_fault.publish(tp.named_values_bytes(t_ns, fault_values(applied)))
            n[tp.FAULT_STATE] += 1
        if profile is not None:
            every, x_k = profile
            model = pl.plant.model
            nu, values = model.nu, model.profile(x_k)
            if every & 1:
                pl.pub_profile.publish(tp.profile_bytes(t_ns, nu, values))
                n[tp.DEFLECTION_PROFILE] += 1
            if every & 2:
                pl.pub_shape.publish(tp.link_shape_msg(t_ns, nu, values))
                n[tp.LINK_SHAPE] += 1


# -- the loop -----------------------------------------------------------------------------
class SimLoop:
    """The simulated link's loop over a PlantNode(in_loop=True) and the two relay nodes."""

    def __init__(self, plant_node: Any, controller: Any, injector: Any) -> None:
        self.node, self.controller, self.injector = plant_node, controller, injector
        self.changes: deque[Callable[[], None]] = deque()
        controller.apply_change = injector.apply_change = self.changes.append
        self.lockstep = plant_node.mode == "lockstep"
        self.gate = None if self.lockstep else TickGate(GUARD_NS)
        self.outbox = Outbox(plant_node, controller, injector, self.gate,
                             int(plant_node.priority))
        self.stop = threading.Event()
        self.thread: threading.Thread | None = None
        self.counts = {"on_time": 0, "late": 0}
        self.wall_s = 0.0
        self.failed = ""
        self._want = (False, False)
        self.gc = plant_node._nogc  # the plant's hold, on the loop's tick thread
        self.outputs = (plant_node.pub_states, controller.pub_cmd, injector.pub_applied,
                        controller.pub_state, injector.pub_fault, plant_node.pub_profile,
                        plant_node.pub_shape)  # every topic the loop publishes but /clock
        plant_node.executor_kind = "single"  # see the module docstring
        when_ready(plant_node, self._graph_ready, self._start)

    def _graph_ready(self) -> bool:
        """joint_states read by min_subscribers (counting the in-process controller, which
        reads it without a subscription) and every topic the loop publishes by the
        observers (a recorder, a live view)."""
        return (self.node.pub_states.get_subscription_count() + 1 >= self.node.min_subscribers
                and all(p.get_subscription_count() >= self.node.observers
                        for p in self.outputs))

    def _start(self) -> None:
        self.node.get_logger().info(
            f"{self.node.mode} in-process loop: sample 0 goes out"
            + (f" (busy-wait {self.node.busy_ns / 1e3:g} µs)" if self.node.busy_ns else ""))
        self.thread = threading.Thread(target=self._run, name="loop-tick", daemon=True)
        self.thread.start()

    def _wants(self) -> tuple[bool, bool]:
        """controller_state and fault_state only when subscribed (as the relay nodes)."""
        return (self.controller.pub_state.get_subscription_count() > 0,
                self.injector.pub_fault.get_subscription_count() > 0)

    def _run(self) -> None:
        old = sys.getswitchinterval()
        try:
            if not self.lockstep:
                sys.setswitchinterval(SWITCH_INTERVAL)
                self.node._tune_thread()  # timer slack; SCHED_FIFO or its one warning
            with self.gc:  # no collector pauses in the ticks
                self._ticks()
        except Exception as e:  # a bug must end the run loudly, never hang it
            if not self.stop.is_set():
                self.failed = f"{type(e).__name__}: {e}"
                self.node.get_logger().error(f"in-process loop failed: {self.failed}")
                self.node.exit_code = 1
        finally:
            sys.setswitchinterval(old)
            self.outbox.close()
            if not self.failed:
                self.node.get_logger().info(
                    f"run complete: {self.node.plant.k + 1} samples; {self.stats()}")
            if not self.node.done.done():
                self.node.done.set_result(True)

    def _ticks(self) -> None:
        node, pl = self.node, self.node.plant
        ctrl, inj = self.controller.step, self.injector.step
        log, outbox, gate, changes = node.log, self.outbox, self.gate, self.changes
        period, n_samples, busy = node.period_ns, node.n_samples, node.busy_ns
        profile_every, shape_every = node.profile_every, node.shape_every
        clock_every = node.clock_every if self.lockstep else 0
        limit = pl.config.torque_limit
        want_state, want_fault = self._wants()
        now_ns = time.monotonic_ns
        t0 = now_ns()
        log.t0_ns = node._first_ns = t0
        k = 0
        while not self.stop.is_set():
            deadline = t0 + k * period
            if gate is not None:  # real time: sleep, then spin the last busy ns
                woke = wait_until(deadline, busy)
            while changes:  # parameter changes: between two ticks
                changes.popleft()()
            if k % 100 == 0:
                want_state, want_fault = self._wants()
            # read → update → apply → write: closed_loop.run's calls, in its order
            t_ns, varpi, x_k = pl.t_ns, pl.varpi, pl.x  # advance makes a new x: x_k stays
            m = pl.sample()
            cmd = ctrl.command(t_ns, m.xi, m.xi_dot, m.c_l, want_state)
            a = inj.apply(t_ns, cmd.u, want_fault)
            last = n_samples > 0 and k + 1 >= n_samples
            if not last:
                pl.advance(a.varpi)
            done = now_ns()
            s = tp.SensorSample(t_ns, m.xi, m.xi_dot, m.c_l, m.c_l_dot, varpi)
            log.sample(s)
            log.applied(pl.varpi if not last else sanitize_torque(a.varpi, limit)[0])
            flags = (k % profile_every == 0) | (k % shape_every == 0) << 1
            profile = (flags, x_k) if flags else None
            item = (t_ns, s, cmd, a, profile, clock_every and k % clock_every == 0)
            if gate is None:
                outbox.publish_now(item)
                if k % ACK_EVERY == ACK_EVERY - 1:
                    self._wait_acked()
            else:
                outbox.put(item)
                gate.opened(t0 + (k + 1) * period)
                on_time = done - deadline < period
                self.counts["on_time" if on_time else "late"] += 1
                log.tick(on_time, woke - deadline, False)
                log.latency(t_ns, done)
            if a.refused or cmd.refused:
                self._say(cmd, a)
            k += 1
            if last:
                break
        self.wall_s = (now_ns() - t0) / 1e9

    def _wait_acked(self) -> None:
        """Lockstep: never more unacknowledged messages than the writers' history keeps
        (a slow reader, e.g. the recorder, still gets every one)."""
        for pub in (*self.outputs, self.node.pub_clock):
            pub.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT))

    def _say(self, cmd: Any, a: Any) -> None:
        if cmd.refused:
            self.controller.answer_msgs(cmd)  # logs it as the node does
        if a.refused:
            self.injector.answer_msgs(a)

    def stats(self) -> str:
        c: dict[str, Any] = dict(self.counts) if not self.lockstep else {}
        c["samples"] = self.node.plant.k + 1
        c["wall_s"] = round(self.wall_s, 6)
        c["published"] = {k: v for k, v in self.outbox.published.items() if v}
        c["max_backlog"] = self.outbox.max_backlog
        if self.gc.found:  # reference cycles left by the run (none expected)
            c["gc_found"] = self.gc.found
        c.update({k: v for k, v in self.node.plant.rejected.items() if v})
        c["controller"] = {k: v for k, v in self.controller.counts.items() if v}
        c["injector"] = {k: v for k, v in self.injector.counts.items() if v}
        return json.dumps(c)

    def finish(self) -> None:
        """Stop the tick thread, publish what is left, write the samples file."""
        if self.stop.is_set():
            return
        self.stop.set()
        if self.thread is not None:
            self.thread.join(5.0)
        self.outbox.close()
        if self.node.samples_file:
            self.node.log.save(self.node.samples_file, self.stats())


class DriverLoop:
    """The rig's loop: the driver's own read loop thread (paced by the HIL task's blocking
    read, with the driver's safety, watchdog and 0 V paths) calls :meth:`answer` for each
    sample instead of publishing it and waiting for torque_applied."""

    def __init__(self, driver: Any, controller: Any, injector: Any) -> None:
        self.driver, self.controller, self.injector = driver, controller, injector
        self.changes: deque[Callable[[], None]] = deque()
        controller.apply_change = injector.apply_change = self.changes.append
        self.gate = TickGate(GUARD_NS)
        self.outbox = Outbox(driver, controller, injector, self.gate,
                             int(driver.cfg.realtime_priority))
        self.ctrl, self.inj = controller.step, injector.step
        self._k = 0
        self._want = (False, False)
        self._finished = False
        driver.local_written = self.gate.opened
        driver.local_outputs = (controller.pub_cmd, controller.pub_state,
                                injector.pub_applied, injector.pub_fault)
        driver.local_answer = self.answer  # the driver starts its task once this is set

    def answer(self, t_ns: int, m: Any, varpi: float, next_due_ns: int) -> float:
        """One sample: parameter changes, then u_k and ϖ_k; its messages queued."""
        changes = self.changes
        while changes:  # between two ticks
            changes.popleft()()
        if self._k % 100 == 0:
            self._want = (self.controller.pub_state.get_subscription_count() > 0,
                          self.injector.pub_fault.get_subscription_count() > 0)
        self._k += 1
        cmd = self.ctrl.command(t_ns, m.xi, m.xi_dot, m.c_l, self._want[0])
        a = self.inj.apply(t_ns, cmd.u, self._want[1])
        self.outbox.put((t_ns, tp.SensorSample(t_ns, m.xi, m.xi_dot, m.c_l, m.c_l_dot,
                                                varpi), cmd, a, None, False))
        if a.refused or cmd.refused:
            if cmd.refused:
                self.controller.answer_msgs(cmd)
            if a.refused:
                self.injector.answer_msgs(a)
        return a.varpi

    def finish(self) -> None:
        """The driver's release (loop stopped, 0 V, card closed), then what is left to
        publish."""
        if self._finished:
            return
        self._finished = True
        self.driver.release()
        self.outbox.close()
        self.driver.get_logger().info(
            f"in-process loop: published {json.dumps(self.outbox.published)}, "
            f"controller {self.controller.counts}, injector {self.injector.counts}")


def fifo(priority: int) -> bool:
    """SCHED_FIFO at ``priority`` for the calling thread (threads it starts inherit it);
    False where refused or priority < 1 (the tick thread says so, once)."""
    return priority >= 1 and tune_thread(priority) is None


# -- process ------------------------------------------------------------------------------
def main(argv: Sequence[str] | None = None) -> int:
    options, a = parse_args(sys.argv[1:] if argv is None else argv)
    from .composed import node_classes, overrides

    try:
        params = {c.spec.name: overrides(c) for c in graph.node_configs(options)}
    except (ConfigError, OptionError, ValueError, TypeError) as e:
        print(f"[loop] configuration error: {e}", file=sys.stderr, flush=True)
        return EXIT_CONFIG
    classes = node_classes()
    if a.plant == "driver":
        from flexlink_hardware.driver_node import DriverNode

        classes["plant"] = DriverNode
    built: dict[str, Any] = {}
    loop: list[SimLoop | DriverLoop] = []

    def make(name: str) -> Callable[[], Any]:
        def build() -> Any:
            node = classes[name](in_loop=True, parameter_overrides=params[name],
                                 use_global_arguments=False)
            built[name] = node
            if name == "injector":  # the last one: the loop over all three
                kind = DriverLoop if a.plant == "driver" else SimLoop
                loop.append(kind(built["plant"], built["controller"], node))
            return node
        return build

    # every thread that takes the GIL runs under SCHED_FIFO when the tick thread does: a
    # normal thread holding the GIL, preempted by the machine's other work, would hold the
    # tick thread up until it runs again (priority inversion; measured in the README).
    # The executor and DDS threads (started from here) get priority - 2, the publisher
    # thread priority - 1, the tick thread the priority itself.
    if a.priority:
        fifo(a.priority - 2 if a.priority > 2 else 1)

    def on_shutdown(node: Any) -> None:
        if loop:
            loop[0].finish()  # before any node (and its publishers) is destroyed

    return run_nodes([make("plant"), make("controller"), make("injector")], ["loop"],
                     on_shutdown=on_shutdown)


if __name__ == "__main__":
    sys.exit(main())
