"""replay: publish a recorded bag's messages on their topics.

    replay BAG [--rate R] [--start-offset S] [--duration D] [--loop]
               [--topics joint_states ...] [--regex RE] [--exclude RE]
               [--remap FROM:=TO ...] [--clock [HZ]] [--pace TOPIC:ANSWER]
               [--answer-timeout S] [--wait-subscribers S] [--quiet]

Recorded timing (log time) scaled by --rate; QoS from the recorded offered profiles;
--clock publishes /clock with the bag's time (default 100 Hz) for nodes on sim time;
--pace joint_states:torque_command publishes the next sample only once the node under
test has answered the previous one (every sample delivered in order). Progress on stderr.
Relative topic names are in the node's namespace (/flexlink). Message classes come from
an allowlist (msg_types.py), never from the bag's schema names; a topic whose type is not
allowed, or whose schema text is not the installed definition, is left out with a warning.
Exit codes: 0 done (or interrupted with SIGINT), 1 unreadable bag, a contract topic of
the wrong type, or a paced message without answer, 2 a bad option.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from collections.abc import Sequence

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from flexlink_common.node_main import EXIT_CONFIG, default_network_env

from .player import Player, PlayError, PlayOptions
from .reader import BagReader, NotMcapError


def parse_cli(argv: Sequence[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="replay", description=__doc__.split("\n\n")[0])
    p.add_argument("bag")
    p.add_argument("--rate", type=float, default=1.0)
    p.add_argument("--start-offset", type=float, default=0.0, metavar="S")
    p.add_argument("--duration", type=float, default=None, metavar="S")
    p.add_argument("--loop", action="store_true")
    p.add_argument("--topics", nargs="+", default=[], metavar="TOPIC")
    p.add_argument("--regex", default="")
    p.add_argument("--exclude", default="")
    p.add_argument("--remap", action="append", default=[], metavar="FROM:=TO")
    p.add_argument("--clock", nargs="?", type=float, const=100.0, default=0.0, metavar="HZ")
    p.add_argument("--pace", metavar="TOPIC:ANSWER")
    p.add_argument("--answer-timeout", type=float, default=5.0, metavar="S")
    p.add_argument("--wait-subscribers", type=float, default=0.0, metavar="S",
                   help="wait up to S s for a subscriber on every played topic")
    p.add_argument("--quiet", action="store_true", help="no progress")
    return p.parse_args(list(argv))


class ReplayNode(Node):
    """The node the player publishes from."""

    def __init__(self) -> None:
        super().__init__("replay", namespace="/flexlink")


def _options(node: Node, a: argparse.Namespace) -> PlayOptions:
    q = node.resolve_topic_name
    remap = {}
    for r in a.remap:
        src, sep, dst = r.partition(":=")
        if not sep or not src or not dst:
            raise ValueError(f"--remap takes FROM:=TO, got {r!r}")
        remap[q(src)] = q(dst)
    pace = None
    if a.pace:
        topic, sep, answer = a.pace.partition(":")
        if not sep or not topic or not answer:
            raise ValueError(f"--pace takes TOPIC:ANSWER, got {a.pace!r}")
        pace = (q(topic), q(answer))
    return PlayOptions(rate=a.rate, start_offset=a.start_offset, duration=a.duration,
                       loop=a.loop, topics=frozenset(q(t) for t in a.topics), regex=a.regex,
                       exclude=a.exclude, remap=remap, clock_hz=a.clock, pace=pace,
                       answer_timeout=a.answer_timeout, wait_subscribers=a.wait_subscribers)


def split_ros_args(argv: Sequence[str]) -> tuple[list[str], list[str]]:
    """(our arguments, the ``--ros-args ... [--]`` parts for rclpy). Not rclpy's
    remove_ros_args: it would take our ``--remap FROM:=TO`` for a (deprecated) ROS remap."""
    ours: list[str] = []
    ros: list[str] = [argv[0]] if argv else []
    inside = False
    for arg in argv[1:]:
        if arg == "--ros-args":
            inside = True
            ros.append(arg)
        elif inside and arg == "--":
            inside = False
        elif inside:
            ros.append(arg)
        else:
            ours.append(arg)
    return ours, ros


def main(args: Sequence[str] | None = None) -> int:
    ours, ros_args = split_ros_args(list(sys.argv if args is None else args))
    a = parse_cli(ours)
    try:
        reader = BagReader(a.bag)
    except NotMcapError as e:
        print(f"replay: {e}", file=sys.stderr)
        return 1
    except OSError as e:
        print(f"replay: {a.bag}: {e.strerror or e}", file=sys.stderr)
        return 1
    for w in reader.warnings:
        print(f"[replay] WARNING {w}", file=sys.stderr)
    default_network_env()
    rclpy.init(args=ros_args, signal_handler_options=SignalHandlerOptions.NO)
    node = ReplayNode()
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    spin = threading.Thread(target=executor.spin, daemon=True)
    code = 0
    try:
        try:
            player = Player(node, reader, _options(node, a),
                            progress=None if a.quiet else sys.stderr)
        except PlayError as e:  # the bag's content: a wrong or refused type
            print(f"[replay] {e}", file=sys.stderr, flush=True)
            return 1
        except ValueError as e:
            print(f"[replay] configuration error: {e}", file=sys.stderr, flush=True)
            return EXIT_CONFIG
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, lambda *_: player.stop.set())
        spin.start()
        try:
            stats = player.play()
        except PlayError as e:
            print(f"[replay] {e}", file=sys.stderr, flush=True)
            return 1
        print(f"[replay] published {sum(stats.published.values())} messages "
              f"{stats.published}, /clock {stats.clock}, in {stats.wall_s:.3f} s"
              + (f", {stats.answers} answers" if player.o.pace else "")
              + (" (interrupted)" if player.stop.is_set() else ""),
              file=sys.stderr, flush=True)
        if stats.unacked:
            print(f"[replay] WARNING not acknowledged by every subscriber within 5 s: "
                  f"{stats.unacked} (the last messages may not have arrived)",
                  file=sys.stderr, flush=True)
    finally:
        executor.shutdown(timeout_sec=1.0)
        if spin.is_alive():
            spin.join(timeout=2.0)
        node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == "__main__":
    sys.exit(main())
