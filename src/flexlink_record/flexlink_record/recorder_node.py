"""The recorder node: every topic of the graph (or a selection) into one MCAP bag.

    recorder --output run.mcap [--topics joint_states torque_command ...] [--regex RE]
             [--exclude RE] [--scenario NAME] [--meta KEY=VALUE ...] [--overwrite]
             [--ros-args --params-file share/flexlink_record/config/recorder.yaml]

SIGINT or SIGTERM: the messages still queued are taken, the bag is closed (summary,
indexes, rosbag2 metadata) and the process exits 0. SIGKILL: every chunk closed before it
stays readable (see storage.py for the flush policy). A bad option or parameter stops the
recorder at start with exit code 2 and a message naming it.

rclpy's own signal handlers are not installed: the recorder must still take messages
after SIGINT, which rclpy's handler would make impossible by shutting the context down.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import rclpy
import yaml
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import remove_ros_args

from flexlink_common.node_main import EXIT_CONFIG, ConfigError, default_network_env
from flexlink_common.params import read_parameters

from . import losses
from .recorder import (
    ParameterCollector,
    Recording,
    TopicFilter,
    discover,
    presubscribe_topics,
)
from .recorder_params import DEFAULTS, DESCRIPTIONS
from .storage import RUN_METADATA, BagWriter, WriteFailed, WriterOptions, project_version


def parse_cli(argv: Sequence[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="recorder", description=__doc__.split("\n\n")[0])
    p.add_argument("-o", "--output", help="bag path: NAME.mcap, or a directory")
    p.add_argument("--topics", nargs="+", metavar="TOPIC", help="record only these")
    p.add_argument("--regex", help="record topics whose full name matches")
    p.add_argument("--exclude", help="never record topics whose full name matches")
    p.add_argument("--include-hidden", action="store_true", default=None)
    p.add_argument("--compression", choices=["zstd", "lz4", "none"])
    p.add_argument("--chunk-size", type=int)
    p.add_argument("--flush-period", type=float)
    p.add_argument("--scenario", help="name of the scenario, stored in the bag")
    p.add_argument("--meta", action="append", default=[], metavar="KEY=VALUE",
                   help="extra run metadata stored in the bag")
    p.add_argument("--overwrite", action="store_true", default=None)
    return p.parse_args(list(argv))


def _git_commit() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                             text=True, timeout=2, cwd=Path(__file__).resolve().parent)
        return out.stdout.strip() if out.returncode == 0 else ""
    except (OSError, subprocess.SubprocessError):
        return ""


class RecorderNode(Node):
    """Pre-subscribes the contract's topics, discovers the rest, records node parameters."""

    def __init__(self, cli: argparse.Namespace, argv: Sequence[str]) -> None:
        super().__init__("recorder", namespace="/flexlink",
                         automatically_declare_parameters_from_overrides=True)
        p = read_parameters(self, DEFAULTS, DESCRIPTIONS)
        cfg = self._merge(p, cli)
        if not cfg["output"]:
            raise ConfigError("no output: give --output PATH (or the parameter output)")
        try:
            options = WriterOptions(cfg["compression"], int(cfg["chunk_size"]),
                                    float(cfg["flush_period"]))
        except (TypeError, ValueError) as e:
            raise ConfigError(str(e)) from e
        for key in ("queue_depth",):
            if not isinstance(cfg[key], int) or cfg[key] < 1:
                raise ConfigError(f"{key} must be a positive integer, got {cfg[key]!r}")
        if not isinstance(cfg["nice"], int) or not 0 <= cfg["nice"] <= 19:
            raise ConfigError(f"nice must be an integer in [0, 19], got {cfg['nice']!r}")
        if not 0 <= cfg["batch_period"] <= 0.1:
            raise ConfigError(f"batch_period must be in [0, 0.1] s, got {cfg['batch_period']!r}")
        if not cfg["discovery_period"] > 0:
            raise ConfigError(f"discovery_period must be > 0, got {cfg['discovery_period']!r}")
        names = frozenset(self.resolve_topic_name(t) for t in cfg["topics"])
        self.filter = TopicFilter(names, cfg["regex"], cfg["exclude_regex"],
                                  bool(cfg["include_hidden"]))
        extra = {}
        for kv in cfg["meta"]:
            key, sep, value = kv.partition("=")
            if not sep or not key:
                raise ConfigError(f"--meta takes KEY=VALUE, got {kv!r}")
            extra[key] = value
        try:
            self.writer = BagWriter(cfg["output"], options, overwrite=bool(cfg["overwrite"]))
        except FileExistsError as e:
            raise ConfigError(f"{e} (use --overwrite)") from e
        except OSError as e:
            raise ConfigError(f"cannot create {cfg['output']}: {e.strerror}") from e
        self.scenario = cfg["scenario"]
        self.run_meta = {"flexlink_version": project_version(), "git_commit": _git_commit(),
                         "scenario": self.scenario, "started_wall_ns": str(time.time_ns()),
                         "command": " ".join(argv), "recorder_node":
                         self.get_fully_qualified_name(),
                         "topic_filter": ("all" if self.filter.records_all else
                                          f"topics={sorted(names)} regex={cfg['regex']!r}")}
        self.run_meta.update(extra)
        self.recording = Recording(self, self.writer, cfg["queue_depth"], self._warn,
                                   float(cfg["batch_period"]), cfg["nice"])
        self.record_metadata(RUN_METADATA, self.run_meta)
        if cfg["presubscribe"]:
            for topic, type_name in presubscribe_topics(self.get_namespace()).items():
                if self.filter.matches(topic):
                    self.recording.subscribe(topic, type_name, [])
        self.params = ParameterCollector(self, self.record_metadata, self._warn)
        self._matched: dict[str, int] = {}
        self._refused: set[str] = set()
        self.recording.start()
        self.timer = self.create_timer(cfg["discovery_period"], self.look_at_graph)
        self.get_logger().info(
            f"recording to {self.writer.file_path} ({len(self.recording.subscribed())} topics "
            "subscribed; ready)")

    @staticmethod
    def _merge(p: dict[str, Any], cli: argparse.Namespace) -> dict[str, Any]:
        cfg = dict(p)
        cfg["topics"] = [t for t in str(p["topics"]).replace(",", " ").split() if t]
        for key, value in (("output", cli.output), ("topics", cli.topics),
                           ("regex", cli.regex), ("exclude_regex", cli.exclude),
                           ("include_hidden", cli.include_hidden),
                           ("compression", cli.compression), ("chunk_size", cli.chunk_size),
                           ("flush_period", cli.flush_period), ("scenario", cli.scenario),
                           ("overwrite", cli.overwrite)):
            if value is not None:
                cfg[key] = value
        cfg["meta"] = list(cli.meta)
        return cfg

    def _warn(self, text: str) -> None:
        self.get_logger().warning(text)

    def record_metadata(self, name: str, data: dict[str, str]) -> None:
        with self.recording.lock:
            try:
                self.writer.add_metadata(name, data)
            except WriteFailed as e:  # ends the main loop; finish() says it
                self.recording.error = self.recording.error or e

    def look_at_graph(self) -> None:
        with self.recording.graph_lock:
            new = discover(self, self.filter, self.recording.subscribed() | self._refused)
            for topic, type_name, offers in new:
                try:
                    self.recording.subscribe(topic, type_name, offers)
                except (LookupError, ValueError) as e:  # TypeNotAllowed, no definition
                    self._refused.add(topic)
                    self._warn(f"{topic} ({type_name}) is not recorded: {e}")
            self.params.poll()
        for topic, n in self.recording.matched().items():
            if n != self._matched.get(topic, 0):
                self.get_logger().info(f"{topic}: {n} publisher{'s' if n != 1 else ''} matched")
            self._matched[topic] = n

    def finish(self) -> int:
        """Take what is left, close the bag; returns the process exit code."""
        self.destroy_timer(self.timer)
        self.recording.stop()
        if self.writer.failed is not None:
            try:
                self.writer.close()
            except WriteFailed:
                pass
            print(f"[recorder] error: {self.writer.failed} ({self.writer.unwritten} messages "
                  "taken were not written)", file=sys.stderr, flush=True)
            return 1
        seqs = self.recording.sequences()
        lost = {topic: s.lost for topic, s in seqs.items()}
        custom = {"flexlink_version": self.run_meta["flexlink_version"],
                  "scenario": self.scenario, "controller": self.params.controller or "",
                  "lost_messages": str(sum(n or 0 for n in lost.values()))}
        try:
            self.writer.add_metadata(losses.RECORD, {
                "losses": yaml.safe_dump({t: s.as_dict() for t, s in seqs.items()},
                                         sort_keys=True)})
            meta = self.writer.close(custom)
        except WriteFailed as e:
            print(f"[recorder] error: {e}", file=sys.stderr, flush=True)
            return 1
        counts = {t["topic_metadata"]["name"]: t["message_count"]
                  for t in meta["topics_with_message_count"]}
        self.get_logger().info(
            f"closed {self.writer.file_path}: {meta['message_count']} messages, "
            f"{os.path.getsize(self.writer.file_path)} bytes; per topic {counts}")
        said = losses.summary_line(seqs)
        if said:
            self.get_logger().warning(f"lost messages (from the stamps): {said}")
        else:
            self.get_logger().info(f"no message lost (stamps of {sorted(seqs)} unbroken)")
        if self.recording.error is not None:
            self.get_logger().error(f"recording thread failed: {self.recording.error!r}")
            return 1
        return 0


def main(args: Sequence[str] | None = None) -> int:
    argv = list(sys.argv if args is None else args)
    cli = parse_cli(remove_ros_args(argv)[1:])
    default_network_env()
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    node: RecorderNode | None = None
    code = 0
    try:
        try:
            node = RecorderNode(cli, argv)
        except (ConfigError, ValueError) as e:
            print(f"[recorder] configuration error: {e}", file=sys.stderr, flush=True)
            return EXIT_CONFIG
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while not stop.is_set() and rclpy.ok() and node.recording.error is None:
            executor.spin_once(timeout_sec=0.1)
    finally:
        if node is not None:
            code = node.finish()
            node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == "__main__":
    sys.exit(main())
