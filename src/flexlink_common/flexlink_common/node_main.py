"""The one entry point every flexlink node uses (in the style of ros2/demos).

``run(make_node, args)`` initializes rclpy (rclpy 7.1 has no ``with rclpy.init()``), builds
the node, spins it, and treats Ctrl-C (SIGINT), SIGTERM and an external shutdown as a
normal end (exit 0): the node's ``on_shutdown`` runs while its context is still valid.
A :class:`ConfigError` raised while the node is built (a bad parameter, an unreadable file)
stops the process with exit code 2 and one line that names the bad value; so does a
``--params-file`` that rcl cannot read or parse.

A node may set:

* ``executor_kind``: "events" (rclpy's C++ EventsExecutor: one cheap wake-up per message,
  the default) or "single" (rclpy's SingleThreadedExecutor, which rebuilds its wait set in
  Python for every callback);
* ``done``: an rclpy Future; the node's process ends when it completes (a plant that ran
  its duration) with ``exit_code`` (default 0).
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.timer import Timer

from .network import network_env
from .ros_args import ArgumentError, check_arguments
from .rt import NoCycleCollection
from .validation import ConfigError

EXIT_CONFIG = 2
EXIT_FAILURE = 1
EXECUTORS = ("events", "single")
__all__ = ["EXIT_CONFIG", "EXIT_FAILURE", "ConfigError", "run", "run_nodes", "make_executor",
           "steady_timer", "when_ready", "default_network_env", "delivered", "unacknowledged"]


def default_network_env() -> None:
    """Keep DDS on this machine unless the user chose otherwise: the loopback-only Fast DDS
    profile and its discovery range (flexlink_common.network), before rclpy starts."""
    network_env(os.environ)


def make_executor(kind: str, context: rclpy.context.Context | None = None):  # noqa: ANN201
    """The executor named ``kind`` (see :data:`EXECUTORS`)."""
    if kind == "events":
        from rclpy.experimental import EventsExecutor

        return EventsExecutor(context=context)
    if kind == "single":
        return SingleThreadedExecutor(context=context)
    raise ConfigError(f"executor must be one of {EXECUTORS}, got {kind!r}")


def run(make_node: Callable[[], Node], args: Sequence[str] | None = None,
        on_shutdown: Callable[[Node], None] | None = None) -> int:
    """Build and spin one node; returns the process exit code."""
    return run_nodes([make_node], args, on_shutdown)


def run_nodes(makers: Sequence[Callable[[], Node]], args: Sequence[str] | None = None,
              on_shutdown: Callable[[Node], None] | None = None) -> int:
    """Build several nodes (in order) and spin them in one executor of the first one's kind.

    The process ends at SIGINT/SIGTERM, when every node that has a ``done`` future has
    completed it, or at once when a node sets a non-zero ``abort_code`` (a safety stop: the
    process exits with it); ``on_shutdown(node)`` then runs for each node, in reverse order.
    When every node says ``no_gc`` (the loop's relays: they answer each sample from the
    executor's thread), the spin runs without collector pauses (rt.NoCycleCollection).
    """
    default_network_env()
    stop = threading.Event()
    try:  # rcl would refuse these with a raw exception, or not at all
        check_arguments(sys.argv if args is None else args)
    except ArgumentError as e:
        print(f"[{_prog()}] configuration error: {e}", file=sys.stderr, flush=True)
        return EXIT_CONFIG
    try:
        # SIGINT/SIGTERM end the spin loop below with the context still valid, so the nodes
        # can log and finish (a plant writes its samples file) before rclpy shuts down
        rclpy.init(args=list(args) if args is not None else None,
                   signal_handler_options=SignalHandlerOptions.NO)
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, lambda *_: stop.set())
    except Exception as e:  # rcl refuses an unreadable or malformed --params-file here
        print(f"[{_prog()}] configuration error: cannot start rclpy (parameter file?): {e}",
              file=sys.stderr, flush=True)
        return EXIT_CONFIG
    nodes: list[Node] = []
    code = 0
    try:
        try:
            for make in makers:
                nodes.append(make())
            executor = make_executor(getattr(nodes[0], "executor_kind", "events"))
        except (ConfigError, ValueError) as e:
            print(f"[{_prog()}] configuration error: {e}", file=sys.stderr, flush=True)
            return EXIT_CONFIG
        for node in nodes:
            executor.add_node(node)
        futures = [f for f in (getattr(n, "done", None) for n in nodes) if f is not None]
        context = nodes[0].context
        nogc = NoCycleCollection() if all(getattr(n, "no_gc", False) for n in nodes) else None
        with nogc or contextlib.nullcontext():
            # spin_once in a loop: rclpy 7.1.6's EventsExecutor.spin() runs no callback at all
            while context.ok() and not stop.is_set() and not (futures and all(
                    f.done() for f in futures)) and not _aborted(nodes):
                executor.spin_once(timeout_sec=0.1)
        if nogc is not None and nogc.found:
            print(f"[{_prog()}] the spin left {nogc.found} reference cycles (collected at "
                  "the end)", file=sys.stderr, flush=True)
        if futures and all(f.done() for f in futures):
            code = max(int(getattr(n, "exit_code", 0)) for n in nodes)
        code = max(code, _aborted(nodes))
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception as e:  # a bug: say it and fail, never hang
        print(f"[{_prog()}] failed: {type(e).__name__}: {e}", file=sys.stderr, flush=True)
        code = EXIT_FAILURE
    finally:
        for node in reversed(nodes):
            try:
                if on_shutdown is not None:
                    on_shutdown(node)
                delivered(node)
            finally:
                node.destroy_node()
        rclpy.try_shutdown()
    return code


def _aborted(nodes: Sequence[Node]) -> int:
    return max((int(getattr(n, "abort_code", 0)) for n in nodes), default=0)


FLUSH_S = 2.0  # s a node that ends gives its subscribers to acknowledge what it published


def delivered(node: Node, timeout_s: float = FLUSH_S) -> bool:
    """Wait (bounded) until every reliable subscriber acknowledged what ``node`` published.

    A publisher that is destroyed takes its unacknowledged messages with it: without this, a
    plant that ends right after its last sample loses that sample for a slower reader (a
    recorder, the live view) even though the loop itself got it.
    """
    if not node.context.ok():
        return False
    return not unacknowledged({p.topic_name: p for p in node.publishers}, timeout_s)


def unacknowledged(publishers: Mapping[str, Any], timeout_s: float) -> list[str]:
    """Wait (``timeout_s`` at most, in all) until every reliable subscriber of these
    publishers ({name: publisher}) acknowledged what they published; the names of those
    that were not in time."""
    end = time.monotonic() + timeout_s
    late = []
    for name, pub in list(publishers.items()):
        left = end - time.monotonic()
        try:
            if not pub.wait_for_all_acked(Duration(nanoseconds=max(0, int(left * 1e9)))):
                late.append(name)
        except Exception:  # a publisher already gone with the context: nothing to wait for
            late.append(name)
    return late


def steady_timer(node: Node, period_s: float, callback: Callable[[], None]) -> Timer:
    """A wall-clock (steady) timer: it runs on sim time too, where ROS time may stand still."""
    return node.create_timer(period_s, callback, clock=Clock(clock_type=ClockType.STEADY_TIME))


def when_ready(node: Node, ready: Callable[[], bool], then: Callable[[], None],
               period_s: float = 0.02) -> None:
    """Call ``then()`` once, from the executor, as soon as ``ready()`` is true."""
    timer: Timer | None = None

    def poll() -> None:
        if timer is not None and ready():
            timer.cancel()
            then()

    timer = steady_timer(node, period_s, poll)


def _prog() -> str:
    return os.path.basename(sys.argv[0]) if sys.argv else "flexlink"
