"""The installed replay executable against subscribers of the test's own.

Bags are written with the project's BagWriter (no graph needed to make them): topic
selection, remapping, start offset, duration, rate, /clock from the bag's time, QoS from
the recorded profiles, loop, pacing by answers, and its errors.
"""

from __future__ import annotations

import subprocess
import threading
import time

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from ros_harness import executable, ros_env
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from flexlink_common import topics as T
from flexlink_common.qos import CONTROL_QOS
from flexlink_record import qos_yaml, schema
from flexlink_record.storage import BagWriter

JS = "sensor_msgs/msg/JointState"
T0 = 1_750_000_000 * 10**9  # wall time of the recording's first message
N = 200                      # samples, 5 ms apart in log time: 1 s of bag


def make_bag(path, n: int = N, period_ns: int = 5_000_000):
    w = BagWriter(path)
    latched = [qos_yaml.profile(history="unknown", depth=0, durability="transient_local")]
    plain = [qos_yaml.profile(history="unknown", depth=0)]
    js = w.add_topic("/flexlink/joint_states", JS, latched)
    tc = w.add_topic("/flexlink/torque_command", JS, plain)
    ck = w.add_topic("/clock", "rosgraph_msgs/msg/Clock", plain)
    for k in range(n):
        t = k * 1_000_000
        d = serialize_message(T.joint_states_msg(T.SensorSample(t, 0.01 * k, 0, 0, 0, 0)))
        w.write(js, T0 + k * period_ns, schema.header_stamp_ns(d), d)
        w.write(tc, T0 + k * period_ns + 1000, t, serialize_message(T.torque_msg(t, k)))
        w.write(ck, T0 + k * period_ns + 2000, t,
                serialize_message(Clock(clock=T.stamp_from_ns(t))))
    w.close()


class Listener:
    """Subscriptions in the test process; every message with its arrival time."""

    def __init__(self, domain: int) -> None:
        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.node = rclpy.create_node("listener", context=self.ctx)
        self.got: dict[str, list] = {}
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self.thread = threading.Thread(target=self.ex.spin, daemon=True)

    def listen(self, topic: str, cls: type, qos=CONTROL_QOS) -> None:
        self.got[topic] = []
        self.node.create_subscription(
            cls, topic, lambda m, t=topic: self.got[t].append((time.monotonic(), m)), qos)

    def start(self) -> None:
        self.thread.start()

    def close(self) -> None:
        self.ex.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.ctx)



def _replay(domain, *args) -> subprocess.Popen:
    return subprocess.Popen([str(executable("flexlink_record", "replay")), *map(str, args)],
                            env=ros_env(domain), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def test_selection_remap_offset_duration_rate_clock(tmp_path, domain):
    bag = tmp_path / "b.mcap"
    make_bag(bag)
    lis = Listener(domain)
    lis.listen("/test/js", JointState, QoSProfile(depth=1000,
               reliability=ReliabilityPolicy.RELIABLE,
               durability=DurabilityPolicy.TRANSIENT_LOCAL))
    lis.listen("/flexlink/torque_command", JointState)
    lis.listen("/clock", Clock, QoSProfile(depth=1000))
    lis.start()
    try:
        p = _replay(domain, bag, "--topics", "joint_states", "--remap",
                    "joint_states:=/test/js", "--rate", "2", "--start-offset", "0.2",
                    "--duration", "0.5", "--clock", "50", "--wait-subscribers", "30")
        out, err = p.communicate(timeout=60)
        # the publisher offered what the recorder saw (transient_local), reliably; replay
        # waits for the acknowledgements before it exits, the callbacks may still run
        end = time.monotonic() + 10
        while len(lis.got["/test/js"]) < 100 and time.monotonic() < end:
            time.sleep(0.05)
        time.sleep(0.2)  # nothing more may come
    finally:
        lis.close()
    assert p.returncode == 0, err
    got = lis.got["/test/js"]
    stamps = [T.ns_from_stamp(m.header.stamp) for _, m in got]
    # log times in [T0 + 0.2 s, T0 + 0.7 s): samples 40 .. 139, in order, each once
    assert stamps == [k * 1_000_000 for k in range(40, 140)]
    assert lis.got["/flexlink/torque_command"] == []  # not selected
    span = got[-1][0] - got[0][0]
    expected = 99 * 0.005 / 2  # rate 2
    assert span >= 0.9 * expected, span  # never faster than the rate says
    assert span <= 3 * expected + 0.5, span
    clocks = [T.ns_from_stamp(m.clock) for _, m in lis.got["/clock"]]
    assert len(clocks) >= 5 and clocks == sorted(clocks)
    assert T0 + 200_000_000 <= clocks[0] and clocks[-1] <= T0 + 700_000_000
    assert "[replay] bag time" in err and "published 100 messages" in err


def test_offered_qos_comes_from_the_bag_and_loop_repeats(tmp_path, domain):
    bag = tmp_path / "b.mcap"
    make_bag(bag, n=20, period_ns=1_000_000)
    lis = Listener(domain)
    lis.listen("/flexlink/joint_states", JointState)
    lis.start()
    p = _replay(domain, bag, "--topics", "joint_states", "--loop", "--wait-subscribers", "30")
    try:
        end = time.monotonic() + 30
        while len(lis.got["/flexlink/joint_states"]) < 50 and time.monotonic() < end:
            time.sleep(0.05)
        infos = lis.node.get_publishers_info_by_topic("/flexlink/joint_states")
    finally:
        p.send_signal(2)
        out, err = p.communicate(timeout=30)
        lis.close()
    assert p.returncode == 0, err
    assert len(lis.got["/flexlink/joint_states"]) >= 50  # more than the bag holds: looped
    assert [i.qos_profile.durability for i in infos] == [DurabilityPolicy.TRANSIENT_LOCAL]
    assert [i.qos_profile.reliability for i in infos] == [ReliabilityPolicy.RELIABLE]
    assert "interrupted" in err


class Echo:
    """Answers each joint_states with a torque_command of the same stamp (the first
    ``limit`` only), like a controller would."""

    def __init__(self, domain: int, limit: int | None = None) -> None:
        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.node = rclpy.create_node("echo", namespace="/flexlink", context=self.ctx)
        self.pub = self.node.create_publisher(JointState, T.TORQUE_COMMAND, CONTROL_QOS)
        self.seen: list[int] = []
        self.limit = limit
        self.node.create_subscription(JointState, T.JOINT_STATES, self.on, CONTROL_QOS)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        threading.Thread(target=self.ex.spin, daemon=True).start()

    def on(self, msg: JointState) -> None:
        t = T.ns_from_stamp(msg.header.stamp)
        self.seen.append(t)
        if self.limit is None or len(self.seen) <= self.limit:
            self.pub.publish(T.torque_msg(t, 0.0))

    def close(self) -> None:
        self.ex.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.ctx)


def test_pacing_delivers_every_sample_in_order(tmp_path, domain):
    bag = tmp_path / "b.mcap"
    make_bag(bag, n=500, period_ns=1)  # recorded timing would burst: pacing must not care
    echo = Echo(domain)
    try:
        p = _replay(domain, bag, "--topics", "joint_states", "--pace",
                    "joint_states:torque_command", "--quiet")
        out, err = p.communicate(timeout=120)
    finally:
        echo.close()
    assert p.returncode == 0, err
    assert echo.seen == [k * 1_000_000 for k in range(500)]
    assert "500 answers" in err


def test_pacing_without_answer_fails_loudly(tmp_path, domain):
    bag = tmp_path / "b.mcap"
    make_bag(bag, n=100)
    echo = Echo(domain, limit=30)
    try:
        p = _replay(domain, bag, "--topics", "joint_states", "--pace",
                    "joint_states:torque_command", "--answer-timeout", "1", "--quiet")
        out, err = p.communicate(timeout=120)
    finally:
        echo.close()
    assert p.returncode == 1, err
    assert "no answer on /flexlink/torque_command" in err and "Traceback" not in err
    assert len(echo.seen) == 31


def test_bad_input(tmp_path, domain):
    (tmp_path / "text.mcap").write_text("not a bag\n")
    bag = tmp_path / "b.mcap"
    make_bag(bag, n=5)
    procs = {
        "not mcap": (_replay(domain, tmp_path / "text.mcap"), 1, "not an MCAP file"),
        "rate": (_replay(domain, bag, "--rate", "0"), 2, "rate"),
        "topic": (_replay(domain, bag, "--topics", "nope"), 2, "not in the bag"),
        "remap": (_replay(domain, bag, "--remap", "joint_states"), 2, "FROM:=TO"),
    }
    for name, (p, code, text) in procs.items():
        out, err = p.communicate(timeout=60)
        assert p.returncode == code, (name, err)
        assert text in err and "Traceback" not in err, (name, err)
        if name == "not mcap":
            assert len(err.strip().splitlines()) == 1, err
