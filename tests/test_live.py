"""The Foxglove live view (flexlink_record live), seen by a client this project did not write.

* the conversions (flexlink_record.live): display-rate choice by stamp, the hub rotation,
  the options, the gate that holds joint_states back for a client;
* a lockstep run with --record and --live: @foxglove/ws-protocol's FoxgloveClient (node,
  tests/foxglove_client, decoding with @foxglove/rosmsg2-serialization and protobufjs)
  connects, subscribes to every channel, and what it decodes is the bag of the same run:
  the advertised channels and their schemas, each message's bytes and values, the hub
  frame from ξ, the link scene from link_shape, the time messages;
* xi_d through the protocol's parameters: read-only by default, forwarded to the
  controller (which validates it) with --allow-set-parameters.
"""

from __future__ import annotations

import base64
import json
import math
import shutil
import subprocess
import threading
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader
from ros_harness import ROOT, NodeProcess, allocate_domain, executable, ros_env

from flexlink_record.live import (
    HUB_TF_TOPIC,
    LINK_SCENE_TOPIC,
    Decimator,
    LiveOptions,
    SubscriptionGate,
    address,
    hub_rotation,
    is_loopback,
)

CLIENT = ROOT / "tests" / "foxglove_client"
NS = "/flexlink"
ROS_TOPICS = {
    f"{NS}/joint_states": "sensor_msgs/msg/JointState",
    f"{NS}/torque_command": "sensor_msgs/msg/JointState",
    f"{NS}/torque_applied": "sensor_msgs/msg/JointState",
    f"{NS}/controller_state": "sensor_msgs/msg/JointState",
    f"{NS}/fault_state": "sensor_msgs/msg/JointState",
    f"{NS}/deflection_profile": "sensor_msgs/msg/JointState",
    f"{NS}/link_shape": "visualization_msgs/msg/Marker",
    "/clock": "rosgraph_msgs/msg/Clock",
}


# -- the conversions ------------------------------------------------------------------
def test_decimator_keeps_one_stamp_per_period_by_stamp_only():
    d = Decimator(10_000_000)
    stamps = [k * 1_000_000 for k in range(35)]
    assert [t for t in stamps if d.due(t)] == [0, 10_000_000, 20_000_000, 30_000_000]
    d = Decimator(10_000_000)
    # a resent sample (same stamp) is not shown twice; an irregular stream keeps one per
    # period boundary crossed
    assert [t for t in (0, 0, 3, 9_999_999, 10_000_001, 10_000_001, 25_000_000, 26_000_000)
            if d.due(t)] == [0, 10_000_001, 25_000_000]
    # time far back (a new run) starts over
    assert d.due(0) and not d.due(1_000_000)
    assert all(Decimator(0).due(t) for t in (5, 5, 1))


def test_hub_rotation_is_xi_about_z():
    for xi in (0.0, math.pi / 4, -1.0, 3.0):
        x, y, z, w = hub_rotation(xi)
        assert (x, y) == (0.0, 0.0)
        assert math.isclose(2 * math.atan2(z, w), xi, abs_tol=1e-12)
        assert math.isclose(z * z + w * w, 1.0)


def test_options_are_checked_and_loopback_is_the_default():
    o = LiveOptions()
    assert o.host == "127.0.0.1" and o.loopback and o.display_period_ns == 10_000_000
    assert LiveOptions(display_rate=0).display_period_ns == 0
    for bad in ({"port": 70000}, {"port": -1}, {"port": True}, {"display_rate": -1.0},
                {"display_rate": math.inf}, {"host": ""}, {"client_backlog": 0},
                {"wait_for_client": "yes"}):
        with pytest.raises(ValueError) as e:
            LiveOptions(**bad)
        assert next(iter(bad)) in str(e.value)
    assert is_loopback("localhost") and is_loopback("127.0.0.2") and is_loopback("::1")
    assert not is_loopback("0.0.0.0") and not is_loopback("192.0.2.1")
    assert address("::1", 8765) == "ws://[::1]:8765"


def test_gate_opens_for_a_client_on_every_channel_or_after_its_burst():
    g = SubscriptionGate(3, settle=1.0)
    assert not g.open(0.0)
    g.subscribed(1, 10, 0.0)
    g.subscribed(1, 11, 0.1)
    assert not g.open(0.5)
    g.subscribed(1, 12, 0.2)
    assert g.open(0.2)  # every channel
    g = SubscriptionGate(3, settle=1.0)
    g.subscribed(7, 10, 5.0)
    assert not g.open(5.5) and g.open(6.0)  # some channels, then quiet for `settle`
    g = SubscriptionGate(3, settle=1.0)
    g.subscribed(7, 10, 5.0)
    g.unsubscribed(7, 10)
    assert not g.open(9.0)


def test_the_tee_writes_the_bag_first_and_never_fails_it_for_the_view():
    import foxglove

    from flexlink_record.live import LiveSink, TeeWriter

    class Bag:
        options = object()

        def __init__(self):
            self.topics, self.written, self.ticks = [], [], 0

        def add_topic(self, name, type_name, offers=None, type_hash="", definition=None):
            self.topics.append(name)
            return len(self.topics) - 1

        def write(self, channel, log_time, pub, data, seq=0):
            self.written.append((channel, pub))

        def tick(self):
            self.ticks += 1

        def close(self):
            return "closed"

    def broken(type_name, data):
        raise ValueError("not CDR")

    sink = LiveSink(foxglove.Context(), 10_000_000, broken, "/a", "/shape")
    sink.advertise([("/a", "sensor_msgs/msg/JointState", "Header header\n")])
    bag = Bag()
    tee = TeeWriter(bag, sink)
    a = tee.add_topic("/a", "sensor_msgs/msg/JointState")
    b = tee.add_topic("/rosout", "rcl_interfaces/msg/Log")  # recorded, not served
    for k in range(25):
        tee.write(a, 0, k * 1_000_000, b"\x00\x01\x00\x00")
    tee.write(b, 0, 0, b"")
    tee.tick()
    assert bag.written == [(a, k * 1_000_000) for k in range(25)] + [(b, 0)]
    assert bag.ticks == 1 and tee.options is bag.options and tee.close() == "closed"
    # the view took what the bag got, showed 1 in 10, and could not draw them (said, not
    # raised)
    assert sink.taken() == {"/a": 25} and sink.counts()["/a"] == 3
    assert "not CDR" in sink.errors["/a"] and tee.view_failures == 0


# -- a lockstep run, watched ----------------------------------------------------------
def _node() -> str:
    node = shutil.which("node")
    if node is None or not (CLIENT / "node_modules" / "@foxglove" / "ws-protocol").is_dir():
        pytest.fail("the Foxglove client needs Node.js and its npm packages: run "
                    "scripts/setup.sh (npm ci in tests/foxglove_client)")
    return node


def _read_address(proc: subprocess.Popen, lines: list[str], timeout: float) -> str:
    """The ws:// address the live node prints, from run_graph's echoed output."""
    found: list[str] = []
    ready = threading.Event()

    def read() -> None:
        assert proc.stdout is not None
        for line in proc.stdout:
            lines.append(line)
            if "Foxglove: open connection" in line and not found:
                found.append(line.rsplit("→", 1)[-1].strip())
                ready.set()
        ready.set()

    threading.Thread(target=read, daemon=True).start()
    ready.wait(timeout)
    assert found, "no address printed by the live node:\n" + "".join(lines)
    return found[0]


def _bag(path: Path) -> tuple[dict[str, tuple[str, bytes]], dict[str, list[tuple[int, bytes]]]]:
    """({topic: (schema name, schema text)}, {topic: [(publish time, CDR bytes)]})."""
    schemas: dict[str, tuple[str, bytes]] = {}
    msgs: dict[str, list[tuple[int, bytes]]] = {}
    with open(path, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages(log_time_order=False):
            schemas[channel.topic] = (schema.name, schema.data)
            msgs.setdefault(channel.topic, []).append((message.publish_time, message.data))
    return schemas, msgs


def _stamp_ns(stamp: dict) -> int:
    return int(stamp["sec"]) * 1_000_000_000 + int(stamp["nanosec"])


def _ts_ns(ts: dict) -> int:
    return int(ts["seconds"]) * 1_000_000_000 + int(ts["nanos"])


@pytest.fixture(scope="module", params=["recorder", "node"])
def watched_run(request, tmp_path_factory):
    """run_graph lockstep 2 s --live 0 --live-wait, with the node client on it, and a bag of
    the same run. "recorder": --record too, so the recorder serves the view from its own
    subscriptions; "node": the live node on its own, beside a recorder started first."""
    node = _node()
    tmp = tmp_path_factory.mktemp(f"live_{request.param}")
    bag = tmp / "run.mcap"
    lines: list[str] = []
    with allocate_domain() as domain:
        extra = ["--record", str(bag)]
        recorder = None
        if request.param == "node":
            recorder = NodeProcess("flexlink_record", "recorder", ["--output", str(bag)],
                                   domain, tmp)
            assert recorder.wait_for_output("ready", 60), recorder.output()
            # every node waits for the recorder (an observer outside the run) and the live node
            extra = ["--observers", "1"]
        graph = subprocess.Popen(
            [str(executable("flexlink_bringup", "run_graph")), "--mode", "lockstep",
             "--duration", "2", "--live", "127.0.0.1:0", "--live-wait", *extra,
             "--timeout", "200", "--domain-id", str(domain), "--log-dir", str(tmp / "logs")],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
            env=ros_env(domain), start_new_session=True)
        try:
            url = _read_address(graph, lines, 60)
            client = subprocess.run([node, str(CLIENT / "client.mjs"), url],
                                    capture_output=True, text=True, timeout=220)
            code = graph.wait(60)
        finally:
            if graph.poll() is None:
                graph.kill()
                graph.wait(5)
            if recorder is not None:
                assert recorder.stop() == 0, recorder.output()
    time.sleep(0.2)  # the reader thread's last lines
    out = "".join(lines)
    assert code == 0, out
    assert client.returncode == 0, client.stderr + out
    host = "[recorder]" if request.param == "recorder" else "[live]"
    assert any(host in x and "live view (" in x for x in out.splitlines()), out
    events = [json.loads(line) for line in client.stdout.splitlines()]
    return events, bag, out


def test_the_client_is_told_every_channel_with_its_schema(watched_run):
    events, bag, _ = watched_run
    info = next(e for e in events if e["op"] == "serverInfo")
    assert {"time", "parameters", "parametersSubscribe"} <= set(info["capabilities"])
    adv = [e for e in events if e["op"] == "advertise"]
    channels = {c["topic"]: c for e in adv for c in e["channels"]}
    assert set(channels) == set(ROS_TOPICS) | {HUB_TF_TOPIC, LINK_SCENE_TOPIC}
    schemas, _ = _bag(bag)
    for topic, type_name in ROS_TOPICS.items():
        c = channels[topic]
        assert (c["encoding"], c["schemaEncoding"], c["schemaName"]) == (
            "cdr", "ros2msg", type_name), topic
        # the very definition the bag carries, so a layout and a decoder fit both
        assert schemas[topic] == (type_name, c["schema"].encode()), topic
    for topic, name in ((HUB_TF_TOPIC, "foxglove.FrameTransform"),
                        (LINK_SCENE_TOPIC, "foxglove.SceneUpdate")):
        c = channels[topic]
        assert (c["encoding"], c["schemaEncoding"], c["schemaName"]) == (
            "protobuf", "protobuf", name), topic


def test_every_message_shown_is_the_bags_at_the_display_rate(watched_run):
    events, bag, _ = watched_run
    _, msgs = _bag(bag)
    got: dict[str, list[dict]] = {}
    for e in events:
        if e["op"] == "message":
            got.setdefault(e["topic"], []).append(e)
    for topic in ROS_TOPICS:
        d = Decimator(10_000_000)  # the default display rate, 100 Hz
        want = [(t, data) for t, data in msgs[topic] if d.due(t)]
        shown = got.get(topic, [])
        assert len(shown) == len(want) > 0, (topic, len(shown), len(want))
        for (t, data), e in zip(want, shown, strict=True):
            assert int(e["logTime"]) == t, topic
            assert base64.b64decode(e["raw"]) == bytes(data), (topic, t)
            stamp = e["data"]["clock"] if topic == "/clock" else e["data"]["header"]["stamp"]
            assert _stamp_ns(stamp) == t, topic
    # decoded values, against the bag read by rosbags (an independent reader)
    from rosbags.highlevel import AnyReader

    with AnyReader([bag]) as r:
        conns = [c for c in r.connections if c.topic in (f"{NS}/joint_states",
                                                         f"{NS}/controller_state",
                                                         f"{NS}/link_shape")]
        ref: dict[tuple[str, int], object] = {}
        for c, _, raw in r.messages(conns):
            m = r.deserialize(raw, c.msgtype)
            ref[(c.topic, m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec)] = m
    for e in got[f"{NS}/joint_states"] + got[f"{NS}/controller_state"]:
        m = ref[(e["topic"], int(e["logTime"]))]
        assert e["data"]["name"] == list(m.name)
        assert e["data"]["position"] == [float(v) for v in m.position]
    js = {int(e["logTime"]): e["data"] for e in got[f"{NS}/joint_states"]}
    assert all(d["velocity"] == [float(v) for v in ref[(f"{NS}/joint_states", t)].velocity]
               for t, d in js.items())
    # the hub frame: one per joint_states shown, world → hub turned by ξ about z
    tfs = got[HUB_TF_TOPIC]
    assert [int(e["logTime"]) for e in tfs] == sorted(js)
    for e in tfs:
        t = int(e["logTime"])
        tf = e["data"]
        assert _ts_ns(tf["timestamp"]) == t
        assert (tf["parentFrameId"], tf["childFrameId"]) == ("world", "hub")
        x, y, z, w = hub_rotation(js[t]["position"][0])
        assert [tf["rotation"][k] for k in "xyzw"] == [x, y, z, w]
    # the link: one scene entity per link_shape, the marker's points
    shapes = {int(e["logTime"]): e["data"] for e in got[f"{NS}/link_shape"]}
    scenes = got[LINK_SCENE_TOPIC]
    assert [int(e["logTime"]) for e in scenes] == sorted(shapes) and scenes
    for e in scenes:
        t = int(e["logTime"])
        (entity,) = e["data"]["entities"]
        assert (entity["id"], entity["frameId"], _ts_ns(entity["timestamp"])) == (
            "link", "hub", t)
        marker = ref[(f"{NS}/link_shape", t)]
        pts = [[p["x"], p["y"], p["z"]] for p in entity["lines"][0]["points"]]
        assert pts == [[p.x, p.y, p.z] for p in marker.points]
        tip = entity["spheres"][0]["pose"]["position"]
        assert [tip["x"], tip["y"]] == pts[-1][:2]
    # the link bends and settles: the tip's deflection is not flat
    tips = [e["data"]["entities"][0]["lines"][0]["points"][-1]["y"] for e in scenes]
    assert max(tips) - min(tips) > 1e-3
    # the graph's time, told with every joint_states shown
    times = [int(e["timestamp"]) for e in events if e["op"] == "time"]
    assert times == sorted(js)


def test_the_live_node_says_what_it_took_and_sent(watched_run):
    _, bag, out = watched_run
    _, msgs = _bag(bag)
    line = next(x for x in out.splitlines() if "live done:" in x)
    # (hosted by the recorder, it takes what the bag gets by construction; on its own,
    # through subscriptions of its own)
    taken = json.loads(line.split("taken ", 1)[1].split(", sent ", 1)[0].replace("'", '"'))
    # nothing lost on the way in: it took every message the recorder recorded
    assert taken == {t: len(msgs[t]) for t in ROS_TOPICS}


# -- bad options --------------------------------------------------------------------------
@pytest.mark.parametrize("args, name", [
    (["--port", "70000"], "port"),
    (["--display-rate", "-1"], "display_rate"),
    (["--ros-args", "-p", "client_backlog:=0"], "client_backlog"),
    (["--ros-args", "-p", "nice:=40"], "nice"),
    (["--ros-args", "-p", "colour:=red"], "colour"),
])
def test_a_bad_option_stops_the_live_node_naming_it(domain, args, name):
    p = subprocess.run([str(executable("flexlink_record", "live")), *args],
                       capture_output=True, text=True, timeout=60, env=ros_env(domain))
    assert p.returncode == 2, p.stdout + p.stderr
    assert name in p.stderr and "configuration error" in p.stderr, p.stderr


def test_a_taken_port_stops_the_live_node_saying_so(tmp_path, domain):
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        p = subprocess.run([str(executable("flexlink_record", "live")), "--port", str(port)],
                           capture_output=True, text=True, timeout=60, env=ros_env(domain))
    assert p.returncode == 2, p.stdout + p.stderr
    assert f"cannot serve on ws://127.0.0.1:{port}" in p.stderr, p.stderr


# -- xi_d through the protocol's parameters -----------------------------------------------
def _client(node: str, url: str, *args: str) -> list[dict]:
    """The client for 1.5 s (then it closes), its events."""
    p = subprocess.run([node, str(CLIENT / "client.mjs"), url, "--for", "1.5", *args],
                       capture_output=True, text=True, timeout=30)
    assert p.returncode == 0, p.stderr
    return [json.loads(line) for line in p.stdout.splitlines() if line.strip()]


def _wait_for(pred, timeout: float = 30.0) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(0.1)
    return False


XI_D = "/flexlink/controller.xi_d"


def _values(events: list[dict]) -> list[float]:
    return [p["value"] for e in events if e["op"] == "parameterValues"
            for p in e["parameters"] if p["name"] == XI_D]


def _statuses(events: list[dict]) -> list[str]:
    return [e["message"] for e in events if e["op"] == "status"]


@pytest.mark.parametrize("allow", [False, True])
def test_xi_d_is_read_only_unless_allowed_and_the_controller_decides(tmp_path, domain, allow):
    node = _node()
    ctrl = NodeProcess("flexlink_control", "controller", [], domain, tmp_path)
    live = NodeProcess("flexlink_record", "live", ["--port", "0"] + (
        ["--allow-set-parameters"] if allow else []), domain, tmp_path)
    try:
        assert live.wait_for_output("Foxglove: open connection"), live.output()
        url = live.output().split("Foxglove: open connection", 1)[1].splitlines()[0]
        url = url.rsplit("→", 1)[-1].strip()
        assert ctrl.wait_for_output("controller, xi_d"), ctrl.output()
        # the bridge reads the controller's xi_d (pi/4, the shipped value)
        assert _wait_for(lambda: math.pi / 4 in _values(_client(node, url, "--get", XI_D)))
        ev = _client(node, url, "--set", f"{XI_D}=0.5")
        if not allow:
            assert set(_values(ev)) == {math.pi / 4}
            assert any("read-only" in m for m in _statuses(ev)), ev
            time.sleep(1.0)
            assert "xi_d set to" not in ctrl.output()
            assert math.pi / 4 in _values(_client(node, url, "--get", XI_D))
            return
        assert _wait_for(lambda: "xi_d set to 0.5 rad" in ctrl.output()), ctrl.output()
        assert _wait_for(lambda: 0.5 in _values(_client(node, url, "--get", XI_D)), 10)
        # what is not a number never reaches the controller; the client is told
        ev = _client(node, url, "--set", f"{XI_D}=up")
        assert any("must be a number" in m for m in _statuses(ev)), ev
        # nor does any other name
        ev = _client(node, url, "--set", "/flexlink/injector.faults.enabled=0")
        assert any("cannot be set" in m for m in _statuses(ev)), ev
        assert ctrl.output().count("xi_d set to") == 1
    finally:
        assert live.stop() == 0, live.output()
        ctrl.stop()


# -- the shipped layout ---------------------------------------------------------------------
def _resolve(path: str, msg):
    """A layout message path (/topic.field[i]...) on a decoded message: attributes of a
    rosbags message, keys of the client's JSON."""
    import re

    value = msg
    for name, index in re.findall(r"\.(\w+)(?:\[(-?\d+)\])?", path[path.index("."):]):
        value = value[name] if isinstance(value, dict) else getattr(value, name)
        if index:
            value = list(value)[int(index)]
    return float(value)


def _tree_ids(node) -> list[str]:
    if isinstance(node, str):
        return [node]
    return _tree_ids(node["first"]) + _tree_ids(node["second"])


def test_the_shipped_layout_is_the_generated_one_and_fits_the_graph():
    from flexlink_record import foxglove_layout as L

    shipped = ROOT / "src" / "flexlink_record" / "layouts" / "flexlink.json"
    assert shipped.read_text(encoding="utf-8") == L.text(), (
        "layouts/flexlink.json is stale: python -m flexlink_record.foxglove_layout --out ...")
    installed = ROOT / "ros2_ws" / "install" / "flexlink_record" / "share" / \
        "flexlink_record" / "layouts" / "flexlink.json"
    assert installed.read_text(encoding="utf-8") == L.text()
    data = json.loads(shipped.read_text(encoding="utf-8"))
    assert set(data) == {"configById", "globalVariables", "userNodes", "playbackConfig",
                         "layout"}
    assert sorted(_tree_ids(data["layout"])) == sorted(data["configById"])
    assert {k.split("!")[0] for k in data["configById"]} == {
        "3D", "Plot", "StateTransitions", "Parameters"}
    assert L.topics(data) <= set(ROS_TOPICS) | {LINK_SCENE_TOPIC}
    for cfg in data["configById"].values():
        assert cfg[L.TITLE_KEY]
        for p in cfg.get("paths", []):
            assert p["timestampMethod"] == "headerStamp" and p["enabled"] is not False


def test_every_layout_path_reads_a_value_live_and_from_the_bag(watched_run):
    from rosbags.highlevel import AnyReader

    from flexlink_record import foxglove_layout as L

    events, bag, _ = watched_run
    data = L.layout()
    paths = L.message_paths(data)
    with AnyReader([bag]) as r:
        last = {}
        for c, _, raw in r.messages(r.connections):
            last[(c.topic, None)] = r.deserialize(raw, c.msgtype)
            m = last[(c.topic, None)]
            if c.topic == L.CONTROLLER_STATE:
                assert tuple(m.name) == L.DIFTC_STATE  # the places the layout reads
        bag_msgs = {t: m for (t, _), m in last.items()}
    live = {}
    for e in events:
        if e["op"] == "message":
            live[e["topic"]] = e
    for path in paths:
        topic = path.split(".", 1)[0]
        want = _resolve(path, bag_msgs[topic])
        got = _resolve(path, live[topic]["data"])
        assert math.isfinite(want), path
        # the last message shown live is the bag's at its stamp (the last sample on a
        # multiple of the display period is the bag's last one: 2 s, 2001 samples)
        assert got == want, (path, got, want)
    assert _resolve(L.state("xi_d"), bag_msgs[L.CONTROLLER_STATE]) == pytest.approx(math.pi / 4)
