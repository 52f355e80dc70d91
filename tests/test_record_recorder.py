"""The installed recorder as a process, fed by a publisher node of the test's own.

* 1 kHz real time: every published message is in the bag (count per topic), values equal,
  the discovered topic too, the publisher node's parameters in the run metadata;
* SIGKILL in the middle of a run: the bag is read (a warning, not a traceback), and holds
  an unbroken prefix of what was published, at least all it was seen to hold before;
* holes in the stamps and a SIGSTOP stall: every lost sample counted, per topic;
* a full disk (RLIMIT_FSIZE): one line, exit 1, the complete chunks readable;
* bad options and parameters stop it at start with exit code 2 and a message naming them.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import threading
import time

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from ros_harness import NodeProcess, executable, ros_env
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from visualization_msgs.msg import Marker

from flexlink_common import topics as T
from flexlink_common.qos import CONTROL_QOS
from flexlink_record.reader import BagReader


class Source:
    """A node in the test process: publishers on the contract's topics, a topic the
    recorder must discover, /clock, and parameters (served by an executor thread)."""

    def __init__(self, domain: int) -> None:
        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.node = rclpy.create_node("source", namespace="/flexlink", context=self.ctx,
                                      parameter_overrides=[])
        self.node.declare_parameter("controller", "diftc")
        self.node.declare_parameter("xi_d", 0.5)
        self.pubs = {
            "js": self.node.create_publisher(JointState, T.JOINT_STATES, CONTROL_QOS),
            "tc": self.node.create_publisher(JointState, T.TORQUE_COMMAND, CONTROL_QOS),
            "extra": self.node.create_publisher(Marker, "extra_marker", CONTROL_QOS),
            "clock": self.node.create_publisher(Clock, T.CLOCK, CONTROL_QOS),
        }
        self.count = dict.fromkeys(self.pubs, 0)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self.spin = threading.Thread(target=self.ex.spin, daemon=True)
        self.spin.start()
        self.stop = threading.Event()

    def wait_matched(self, keys: tuple[str, ...] | None = None, timeout: float = 20.0) -> None:
        """Until the recorder subscribes to the publishers ``keys`` (None: all)."""
        keys = tuple(self.pubs) if keys is None else keys
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if all(self.pubs[k].get_subscription_count() >= 1 for k in keys):
                time.sleep(0.3)  # discovery of the reverse direction settles
                return
            time.sleep(0.05)
        missing = [k for k in keys if not self.pubs[k].get_subscription_count()]
        raise AssertionError(f"recorder never subscribed to {missing}")

    def publish(self, n: int | None, rate: float = 1000.0, skip: frozenset = frozenset(),
                start: int = 0) -> None:
        """Samples start..start+n-1 (n None: until stopped); joint_states leaves out the
        samples in ``skip`` (a hole the recorder must see)."""
        period = 1.0 / rate
        t0 = time.perf_counter()
        k = start
        while (n is None or k < start + n) and not self.stop.is_set():
            t_ns = k * 1_000_000
            if k not in skip:
                self.pubs["js"].publish(T.joint_states_msg(T.SensorSample(
                    t_ns, 0.001 * k, 0.5, -1e-4 * k, 0.0, 0.01 * k)))
                self.count["js"] += 1
            self.pubs["tc"].publish(T.torque_msg(t_ns, -0.002 * k))
            self.count["tc"] += 1
            self.pubs["clock"].publish(Clock(clock=T.stamp_from_ns(t_ns)))
            self.count["clock"] += 1
            if k % 20 == 0:
                self.pubs["extra"].publish(T.link_shape_msg(t_ns, [0.0, 0.5], [0.0, 1e-3 * k]))
                self.count["extra"] += 1
            k += 1
            delay = t0 + (k - start) * period - time.perf_counter()
            if delay > 0:
                time.sleep(delay)

    def close(self) -> None:
        self.ex.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.ctx)



def _recorder(tmp_path, domain, *args, tag="recorder") -> NodeProcess:
    rec = NodeProcess("flexlink_record", "recorder", list(args), domain, tmp_path, tag=tag)
    assert rec.wait_for_output("ready", 30), rec.output()
    return rec


def test_1khz_run_loses_nothing(tmp_path, domain):
    bag = tmp_path / "run.mcap"
    rec = _recorder(tmp_path, domain, "--output", str(bag), "--scenario", "unit")
    src = Source(domain)
    try:
        src.wait_matched()
        src.publish(2000)
        time.sleep(0.5)
    finally:
        code = rec.stop(timeout=20)
        src.close()
    log = rec.log_path.read_text()
    assert code == 0, log
    assert "closed" in log
    b = BagReader(bag)
    assert b.warnings == [] and b.finalized
    counts = {t: i.message_count for t, i in b.topics.items()}
    assert counts["/flexlink/joint_states"] == src.count["js"] == 2000
    assert counts["/flexlink/torque_command"] == src.count["tc"]
    assert counts["/clock"] == src.count["clock"]
    assert counts["/flexlink/extra_marker"] == src.count["extra"]  # discovered, not declared
    # values and order, by mcap-ros2-support
    got = [(m.publish_time, d.position[0], d.effort[0])
           for m, d in b.decoded("/flexlink/joint_states")]
    assert got == [(k * 1_000_000, 0.001 * k, 0.01 * k) for k in range(2000)]
    # log_time is the receive time (wall clock, after the stamp's epoch here)
    logs = [m.log_time for m in b.messages(["/flexlink/torque_command"])]
    assert logs == sorted(logs) and logs[0] > 1_600_000_000 * 10**9
    # the offered QoS and the graph's type hash, which rosbags recomputes from our text
    info = b.topics["/flexlink/joint_states"]
    assert info.offered_qos_profiles[0]["reliability"] == "reliable"
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    ts = get_typestore(Stores.EMPTY)
    ts.register(get_types_from_msg(info.schema.data.decode(), info.type))
    assert ts.hash_rihs01(info.type) == info.type_hash
    # run metadata: the source node's parameters, controller, scenario, version
    params = b.node_parameters()["/flexlink/source"]
    assert params["controller"] == "diftc" and params["xi_d"] == 0.5
    run = b.run_metadata()
    assert run["controller"] == "diftc" and run["scenario"] == "unit"
    assert run["flexlink_version"]
    meta = b.rosbag2_metadata()
    assert meta["custom_data"]["controller"] == "diftc"
    # rosbags reads it message by message too
    from rosbags.highlevel import AnyReader

    with AnyReader([bag]) as r:
        conns = [c for c in r.connections if c.topic == "/flexlink/torque_command"]
        vals = [r.deserialize(raw, c.msgtype).effort[0] for c, _, raw in r.messages(conns)]
    assert vals == [-0.002 * k for k in range(2000)]


def _count_in_file(bag, topic: str = "/flexlink/joint_states") -> int:
    try:
        info = BagReader(bag).topics.get(topic)
    except ValueError:  # nothing but the magic yet
        return 0
    return info.message_count if info else 0


def test_sigkill_leaves_a_readable_prefix(tmp_path, domain):
    """Counts, not times: the 1500 samples the file is seen to hold before the kill are
    all read back after it, in an unbroken prefix with whatever else made it."""
    bag = tmp_path / "killed.mcap"
    rec = _recorder(tmp_path, domain, "--output", str(bag), "--flush-period", "0.25",
                    "--topics", "joint_states")
    src = Source(domain)
    try:
        src.wait_matched(("js",))
        src.publish(1500)
        end = time.monotonic() + 30  # a bound on waiting, not an assertion on time
        while _count_in_file(bag) < 1500 and time.monotonic() < end:
            time.sleep(0.05)
        flushed = _count_in_file(bag)
        src.publish(300, rate=1e5, start=1500)  # in flight when the recorder dies
        rec.kill()
        published = src.count["js"]
    finally:
        rec.stop()
        src.close()
    assert flushed == 1500
    b = BagReader(bag)
    assert not b.finalized and b.warnings
    n = b.topics["/flexlink/joint_states"].message_count
    stamps = [m.publish_time for m in b.messages(["/flexlink/joint_states"])]
    assert stamps == [k * 1_000_000 for k in range(n)]
    assert flushed <= n <= published == 1800, (n, published)
    assert set(b.topics) == {"/flexlink/joint_states"}
    out = subprocess.run([str(executable("flexlink_record", "report")), str(bag),
                          "--no-figures"], capture_output=True, text=True, timeout=60,
                         env=ros_env(domain))
    assert out.returncode == 0, out.stderr
    assert "WARNING" in out.stdout and "Traceback" not in out.stdout + out.stderr
    assert "NOT CLOSED" in out.stdout and "no loss record" in out.stdout


def test_lost_messages_are_counted_from_the_stamps(tmp_path, domain):
    """Holes the source leaves in joint_states (100 + 10 samples), then a recorder
    stalled by SIGSTOP for 2 s at 1 kHz: the bag's loss record and the log count every
    sample not in the bag (published - recorded), per topic, whatever the stall cost."""
    bag = tmp_path / "lossy.mcap"
    rec = _recorder(tmp_path, domain, "--output", str(bag), "--topics", "joint_states",
                    "torque_command")
    src = Source(domain)
    try:
        src.wait_matched(("js", "tc"))
        src.publish(2000, skip=frozenset(range(500, 600)) | frozenset(range(1200, 1210)))
        os.kill(rec.proc.pid, signal.SIGSTOP)
        try:
            src.publish(2000, start=2000)
        finally:
            os.kill(rec.proc.pid, signal.SIGCONT)
        src.publish(500, start=4000)
        time.sleep(0.5)
    finally:
        code = rec.stop(timeout=30)
        src.close()
    log = rec.log_path.read_text()
    assert code == 0, log
    b = BagReader(bag)
    lost = b.recorded_losses()
    js, tc = lost["/flexlink/joint_states"], lost["/flexlink/torque_command"]
    n_js = b.topics["/flexlink/joint_states"].message_count
    n_tc = b.topics["/flexlink/torque_command"].message_count
    assert js["received"] == n_js and tc["received"] == n_tc
    # every sample published (0..4499, less the 110 never sent) is in the bag or counted
    assert js["lost"] + js["head_missing"] == 4500 - n_js >= 110
    assert tc["lost"] + tc["head_missing"] == 4500 - n_tc
    assert js["period_ns"] == 1_000_000
    # the source's two holes are among those the record lists and the log tells (on a
    # loaded machine a hole may grow by samples the middleware lost around it)
    said = [(float(end) - (int(n) + 1) * 1e-3, float(end)) for n, end in re.findall(
        r"/flexlink/joint_states: (\d+) messages? lost before the one stamped ([\d.]+) s",
        log)]
    for before, after in ((0.499, 0.600), (1.199, 1.210)):
        assert any(lo <= before * 1e9 and hi >= after * 1e9
                   for lo, hi in js["first_holes_ns"]), js
        assert any(lo <= before + 1e-9 and hi >= after - 1e-9 for lo, hi in said), said
    assert f"lost messages (from the stamps): /flexlink/joint_states {js['lost']}" in log
    meta = b.rosbag2_metadata()
    assert int(meta["custom_data"]["lost_messages"]) == js["lost"] + tc["lost"]
    out = subprocess.run([str(executable("flexlink_record", "report")), str(bag),
                          "--no-figures"], capture_output=True, text=True, timeout=60,
                         env=ros_env(domain))
    assert f"lost       /flexlink/joint_states {js['lost']}" in out.stdout, out.stdout


def test_full_disk_is_one_line_a_readable_bag_and_exit_1(tmp_path, domain):
    """RLIMIT_FSIZE (what a full disk does to write(): EFBIG here, ENOSPC there): the
    recorder says so in one line, exits 1, and the file holds every complete chunk."""
    import resource

    bag = tmp_path / "full.mcap"
    limit = 200_000

    def small_disk() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    log_path = tmp_path / "full.log"
    with open(log_path, "w") as log:
        proc = subprocess.Popen(
            [str(executable("flexlink_record", "recorder")), "--output", str(bag),
             "--topics", "joint_states", "--compression", "none", "--chunk-size", "16384"],
            env=ros_env(domain), stdout=log, stderr=subprocess.STDOUT,
            preexec_fn=small_disk)
    src = Source(domain)
    try:
        src.wait_matched(("js",))
        sent = threading.Thread(target=src.publish, args=(None,), daemon=True)
        sent.start()
        code = proc.wait(timeout=60)  # it ends by itself once the file is full
        src.stop.set()
        sent.join()
    finally:
        if proc.poll() is None:
            proc.kill()
        src.close()
    out = log_path.read_text()
    assert code == 1, out
    assert "Traceback" not in out
    (line,) = [ln for ln in out.splitlines() if ln.startswith("[recorder]")]
    assert "cannot write" in line and "File too large" in line
    kept = int(line.split("(at least ")[1].split(")")[0])
    assert kept > 0
    assert bag.stat().st_size <= limit
    b = BagReader(bag)
    assert not b.finalized and b.warnings
    stamps = [m.publish_time for m in b.messages(["/flexlink/joint_states"])]
    assert len(stamps) >= kept and stamps == [k * 1_000_000 for k in range(len(stamps))]


def test_bad_configuration_stops_with_exit_2(tmp_path, domain):
    (tmp_path / "exists.mcap").write_bytes(b"x")
    cases = {
        "compression": ["--output", str(tmp_path / "a.mcap"), "--compression", "gzip"],
        "chunk_size": ["--output", str(tmp_path / "b.mcap"), "--ros-args", "-p",
                       "chunk_size:=10"],
        "bogus_param": ["--output", str(tmp_path / "c.mcap"), "--ros-args", "-p",
                        "bogus_param:=1"],
        "exists": ["--output", str(tmp_path / "exists.mcap")],
        "regex": ["--output", str(tmp_path / "d.mcap"), "--regex", "("],
        "output": [],
    }
    procs = {k: subprocess.Popen([str(executable("flexlink_record", "recorder")), *args],
                                 env=ros_env(domain), stdout=subprocess.PIPE,
                                 stderr=subprocess.STDOUT, text=True)
             for k, args in cases.items()}
    for name, p in procs.items():
        out, _ = p.communicate(timeout=60)
        assert p.returncode == 2, (name, out)
        assert name.split("_")[0] in out or name == "exists" and "exists" in out, (name, out)
        assert "Traceback" not in out, out
    assert (tmp_path / "exists.mcap").read_bytes() == b"x"
    assert not (tmp_path / "b.mcap").exists() and not (tmp_path / "c.mcap").exists()
