"""Bags as attacks on report and replay: each sends a crafted bag and counts what got through.

* garbage after the MCAP magic: exit 1, one line, nothing analysed;
* a schema name that is a module (``this/msg/Foo``, ``os/path/join``): never imported
  (``import this`` would print the Zen of Python), the topic left out with a warning;
* a wrong type on a contract topic (std_msgs/String on joint_states): one line, exit 1;
* CDR that does not match its schema: those messages left out and counted, the hole they
  leave refused in the metrics;
* holes and truncation: every metric whose window they touch is refused ("(hole)",
  "(truncated)", null in the JSON), the others equal the whole run's;
* the time mode comes from the plant's recorded ``mode``, not from /clock.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from rclpy.serialization import serialize_message
from ros_harness import executable, ros_env
from std_msgs.msg import String

from flexlink_common import topics as T
from flexlink_record import msg_types, qos_yaml, schema
from flexlink_record.info import format_summary, summarize
from flexlink_record.offline_bag import write_offline_bag
from flexlink_record.reader import BagReader
from flexlink_record.report import main as report_main
from flexlink_record.rundata_bag import run_data
from flexlink_record.storage import PARAMETERS_METADATA, BagWriter, parameters_yaml
from flexlink_study.closed_loop import Scenario, run
from flexlink_study.metrics import compute_metrics

ZEN = "Beautiful is better than ugly"
JS = msg_types.JOINT_STATE
DURATION = 3.0
PLANT = {"mode": "lockstep", "duration": DURATION, "plant.period": 0.001}


@pytest.fixture(scope="module")
def whole(tmp_path_factory):
    d = tmp_path_factory.mktemp("attacks")
    rd = run(Scenario(duration=DURATION))
    bag = d / "whole.mcap"
    write_offline_bag(rd, bag, plant_parameters=PLANT)
    return rd, bag


def copy_bag(src, dst, keep=lambda m: True, mangle=None) -> int:
    """src's topics, metadata and the messages ``keep`` keeps (``mangle(m)`` may replace
    their bytes) into dst; returns the number left out."""
    r = BagReader(src)
    w = BagWriter(dst, overwrite=True)
    for name, recs in r.metadata.items():
        if name != "rosbag2":
            for rec in recs:
                w.add_metadata(name, rec)
    ch = {t: w.add_topic(t, i.type, i.offered_qos_profiles, definition=i.schema.data.decode())
          for t, i in r.topics.items()}
    dropped = 0
    for m in r.messages(sort=False):
        if not keep(m):
            dropped += 1
            continue
        data = mangle(m) if mangle else m.data
        w.write(ch[m.topic], m.log_time, m.publish_time, data)
    w.close()
    return dropped


def _report(*args) -> subprocess.CompletedProcess:
    return subprocess.run([str(executable("flexlink_record", "report")), *map(str, args)],
                          capture_output=True, text=True, timeout=120, env=ros_env(0))


def _replay(domain, *args) -> subprocess.CompletedProcess:
    return subprocess.run([str(executable("flexlink_record", "replay")), *map(str, args)],
                          capture_output=True, text=True, timeout=120, env=ros_env(domain))


def _one_line_error(p: subprocess.CompletedProcess) -> None:
    assert p.returncode == 1, (p.stdout, p.stderr)
    assert "Traceback" not in p.stdout + p.stderr
    assert p.stderr.strip().count("\n") == 0 and p.stderr.strip(), p.stderr


def test_garbage_after_the_magic_is_exit_1(whole, tmp_path, domain):
    _, bag = whole
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(bag.read_bytes()[:8] + bytes(range(256)) * 40)
    only_magic = tmp_path / "magic.mcap"
    only_magic.write_bytes(bag.read_bytes()[:8])
    from mcap.stream_reader import StreamReader

    with open(bag, "rb") as f:  # the end of the header record: magic + opcode + length + body
        r = StreamReader(f)
        next(r.records)
        header_end = f.tell()
    after_header = tmp_path / "header_then_junk.mcap"
    after_header.write_bytes(bag.read_bytes()[:header_end] + b"\xff" * 5000)
    for path in (junk, only_magic, after_header):
        p = _report(path, "--no-figures")
        _one_line_error(p)
        assert "not an MCAP bag" in p.stderr and "metric" not in p.stdout
    p = _replay(domain, junk)
    _one_line_error(p)


def _typed_bag(path, topic: str, type_name: str, definition: str, n: int = 50) -> None:
    """A valid joint_states run of n samples, plus n messages of ``type_name`` on ``topic``
    (their bytes: a std_msgs/String)."""
    w = BagWriter(path, overwrite=True)
    q = [qos_yaml.profile(history="unknown", depth=0)]
    odd = w.add_topic(topic, type_name, q, definition=definition)
    js = w.add_topic("/flexlink/joint_states", JS, q) if topic != \
        "/flexlink/joint_states" else odd
    t0 = 10**18
    for k in range(n):
        t = k * 1_000_000
        if odd != js:
            d = serialize_message(T.joint_states_msg(T.SensorSample(t, 0.1 * k, 0, 0, 0, 0)))
            w.write(js, t0 + t, schema.header_stamp_ns(d), d)
        w.write(odd, t0 + t + 1000, t, serialize_message(String(data=f"hostile {k}")))
    w.close()


def test_schema_names_are_never_imported(tmp_path, domain):
    string_def = schema.message_definition("std_msgs/msg/String")
    for type_name in ("this/msg/Foo", "os/path/join"):
        bag = tmp_path / f"{type_name.split('/')[0]}.mcap"
        _typed_bag(bag, "/flexlink/extra", type_name, string_def)
        p = _replay(domain, bag, "--quiet")
        out = p.stdout + p.stderr
        assert p.returncode == 0, out
        assert ZEN not in out and "Traceback" not in out
        assert f"/flexlink/extra is not replayed: type '{type_name}' is not allowed" in out
        assert "published 50 messages {'/flexlink/joint_states': 50}" in out  # the rest
        p = _report(bag, "--no-figures")  # report decodes from the schema text: no import
        assert ZEN not in p.stdout + p.stderr and "Traceback" not in p.stdout + p.stderr
        # named explicitly: refused with one line
        p = _replay(domain, bag, "--topics", "/flexlink/extra")
        _one_line_error(p)
        assert "not allowed" in p.stderr and ZEN not in p.stdout + p.stderr
    # in this process too: the allowlist refuses before any import
    code = ("import sys\nfrom flexlink_record.msg_types import message_class, TypeNotAllowed\n"
            "bad = 0\nfor n in ('this/msg/Foo', 'os/path/join', 'sensor_msgs/msg/_joint_state',"
            " 'std_msgs/msg/Nope', 'builtins/msg/Eval'):\n"
            "    try:\n        message_class(n)\n        bad += 1\n"
            "    except TypeNotAllowed:\n        pass\n"
            "print(bad, 'this' in sys.modules)\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=60, env=ros_env(0))
    assert p.stdout.strip() == "0 False", p.stdout + p.stderr


def test_wrong_type_on_a_contract_topic(tmp_path, domain):
    string_def = schema.message_definition("std_msgs/msg/String")
    cases = {"string": ("/flexlink/joint_states", "std_msgs/msg/String", string_def),
             "module": ("/flexlink/joint_states", "os/path/join", string_def),
             "torque": ("/flexlink/torque_command", "std_msgs/msg/String", string_def)}
    for tag, (topic, type_name, definition) in cases.items():
        bag = tmp_path / f"{tag}.mcap"
        _typed_bag(bag, topic, type_name, definition)
        for p in (_report(bag, "--no-figures"), _replay(domain, bag, "--quiet")):
            _one_line_error(p)
            assert f"{topic} carries '{type_name}'" in p.stderr, p.stderr
            assert "the topic contract says sensor_msgs/msg/JointState" in p.stderr
    # the right name, a wrong definition: refused before a byte is published
    bag = tmp_path / "liar.mcap"
    _typed_bag(bag, "/flexlink/joint_states", JS, string_def)
    p = _replay(domain, bag, "--quiet")
    assert "joint_states is not replayed: schema of sensor_msgs/msg/JointState defines " \
           "sensor_msgs/msg/JointState differently from the installed one" in p.stderr
    assert "published" not in p.stderr and "Traceback" not in p.stderr
    assert p.returncode == 2 and "no topic of the bag is selected" in p.stderr
    p = _report(bag, "--no-figures")
    _one_line_error(p)
    assert "defines sensor_msgs/msg/JointState differently" in p.stderr


def test_undecodable_messages_are_counted_and_refused(whole, tmp_path):
    rd, bag = whole
    bad = tmp_path / "bad_cdr.mcap"
    hit = {"n": 0}

    def mangle(m):
        if m.topic.endswith("joint_states") and 1.0e9 <= m.publish_time < 1.1e9:
            hit["n"] += 1
            return m.data[:10]  # a torn message
        return m.data

    copy_bag(bag, bad, mangle=mangle)
    assert hit["n"] == 100
    back = run_data(BagReader(bad))
    assert len(back) == len(rd) - 100
    assert any("100 messages do not decode" in w for w in back.meta["warnings"])
    assert back.meta["integrity"].holes == [(0.999, 1.1, 100)]


def _metrics_json(bag, tmp_path, name) -> dict:
    out = tmp_path / f"{name}.json"
    assert report_main([str(bag), "--no-figures", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    (label,) = data["metrics"]
    return data["metrics"][label], data["refused"][label]


def test_holes_and_truncation_refuse_the_metrics_they_touch(whole, tmp_path, capsys):
    rd, bag = whole
    full = compute_metrics(rd)
    got, refused = _metrics_json(bag, tmp_path, "whole")
    assert refused == {} and got["peak_abs_varpi_Nm"] == full["peak_abs_varpi_Nm"]
    capsys.readouterr()
    # a hole: joint_states 2.5 .. 2.6 s lost
    holed = tmp_path / "holed.mcap"
    n = copy_bag(bag, holed, keep=lambda m: not (m.topic.endswith("joint_states")
                                                  and 2.5e9 <= m.publish_time < 2.6e9))
    assert n == 100
    got, refused = _metrics_json(holed, tmp_path, "holed")
    out = capsys.readouterr().out
    assert "INCOMPLETE 1 hole in the samples (100 missing; the first between 2.4990 and " \
           "2.6000 s)" in out
    # windows reaching 2.5..2.6 s are refused; the point at 5 s and 8-10 s are not reached
    # (NaN, as in the whole run), and nothing else is claimed
    touching = {"cl_settle_time_s", "max_abs_cl_after_2s_m", "peak_abs_varpi_Nm",
                "total_variation_u_Nm", "max_abs_U_minus_U_d_after_0_5s_Nm", "bounded"}
    assert refused == dict.fromkeys(touching, "hole")
    assert all(got[k] is None for k in touching)
    assert "(hole)" in out and "REFUSED" in out
    # truncated at 1.5 s of 3 s (a recorder killed, a file cut): closed or not
    cut = tmp_path / "cut.mcap"
    copy_bag(bag, cut, keep=lambda m: m.log_time - 1_700_000_000_000_000_000 < 1.5e9)
    got, refused = _metrics_json(cut, tmp_path, "cut")
    out = capsys.readouterr().out
    assert "INCOMPLETE the run stops at 1.4990 s of the plant's 3.0000 s duration" in out
    assert set(refused) == touching and set(refused.values()) == {"truncated"}
    assert "(truncated)" in out
    torn = tmp_path / "torn.mcap"
    torn.write_bytes(bag.read_bytes()[: bag.stat().st_size // 2])
    got, refused = _metrics_json(torn, tmp_path, "torn")
    assert set(refused) == touching and "truncated" in capsys.readouterr().out


def test_time_mode_is_the_plants_parameter(whole, tmp_path):
    _, bag = whole
    assert "mode lockstep (/flexlink/plant parameter mode)" in format_summary(
        summarize(BagReader(bag)))
    # a real-time run that happens to carry /clock is still real time; no parameter: unknown
    w = BagWriter(tmp_path / "rt.mcap")
    q = [qos_yaml.profile(history="unknown", depth=0)]
    w.add_metadata(PARAMETERS_METADATA, {"node": "/flexlink/plant", "parameters":
                                         parameters_yaml({"mode": "realtime"})})
    clock = w.add_topic("/clock", "rosgraph_msgs/msg/Clock", q)
    from rosgraph_msgs.msg import Clock

    for k in range(10):
        d = serialize_message(Clock(clock=T.stamp_from_ns(k * 10_000_000)))
        w.write(clock, 10**18 + k, schema.header_stamp_ns(d), d)
    w.close()
    assert summarize(BagReader(tmp_path / "rt.mcap")).mode.startswith("realtime")
    copy_bag(tmp_path / "rt.mcap", tmp_path / "noparam.mcap")
    r = BagReader(tmp_path / "noparam.mcap")
    r.metadata.pop(PARAMETERS_METADATA)
    assert summarize(r).mode.startswith("unknown")


def test_integrity_check_counts():
    from flexlink_record.integrity import check

    t = np.arange(0, 1001) * 1e-3
    assert check(t, {"plant.period": 1e-3, "duration": 1.0}, True).whole
    gap = np.delete(t, range(100, 150))
    w = check(gap, {"plant.period": 1e-3, "duration": 1.0}, True)
    assert [h[2] for h in w.holes] == [50] and w.truncated_at is None
    w = check(t[200:700], {"plant.period": 1e-3, "duration": 1.0}, True)
    assert [h[2] for h in w.holes] == [200] and w.truncated_at == t[699]
    assert check(t, {}, False).truncated_at == 1.0  # not closed, no duration: cut
