"""The JointState CDR codec against rclpy's own serializer, byte for byte, both ways."""

import math

import pytest
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState

from flexlink_common import topics as tp
from flexlink_common.cdr import (
    CdrError,
    JointStateLayout,
    decode_joint_state,
    encode_joint_state,
)

SAMPLE = tp.SensorSample(1_234_567_890_123, 0.7, -1.5, 0.012, -0.3, 0.25)

MESSAGES = [
    tp.joint_states_msg(SAMPLE),
    tp.torque_msg(5_000_000, -0.125),
    tp.torque_msg(0, math.inf),
    tp.named_values_msg(7_000_000, {"u": 1.0, "omega_hat": 2.5, "xi_d": math.pi / 4}),
    tp.named_values_msg(1, tp.fault_state_values(True, 0.5, 0.1, -0.2)),
    tp.profile_msg(10_000_000, [0.0, 0.022, 0.0441], [0.0, 1e-3, 2e-3]),
    JointState(),
]


def same(a, b):
    return a == b or all(x == y or (math.isnan(x) and math.isnan(y)) for x, y in zip(
        [*a.position, *a.velocity, *a.effort], [*b.position, *b.velocity, *b.effort],
        strict=True)) and a.header == b.header and list(a.name) == list(b.name)


@pytest.mark.parametrize("msg", MESSAGES, ids=range(len(MESSAGES)))
def test_encode_is_what_rclpy_serializes(msg):
    """rclpy's bytes carry uninitialized padding (rmw does not zero it) and up to 8 bytes
    more at the end: every other byte must be the same, and the message they stand for."""
    t_ns = tp.ns_from_stamp(msg.header.stamp)
    data = encode_joint_state(t_ns, msg.header.frame_id, list(msg.name), list(msg.position),
                              list(msg.velocity), list(msg.effort))
    theirs = serialize_message(msg)
    assert 0 <= len(theirs) - len(data) <= 8
    assert same(deserialize_message(data, JointState), msg)
    assert matches(data, theirs)


def matches(ours, theirs):
    """Equal bytes, but where ours is zero padding (theirs: whatever was in the buffer)."""
    return all(x == y or x == 0 for x, y in zip(ours, theirs, strict=False))


@pytest.mark.parametrize("msg", MESSAGES, ids=range(len(MESSAGES)))
def test_decode_is_rclpy_deserialize(msg):
    d = decode_joint_state(serialize_message(msg))
    assert d.t_ns == tp.ns_from_stamp(msg.header.stamp) and d.frame_id == msg.header.frame_id
    assert d.name == list(msg.name)
    assert (d.position, d.velocity, d.effort) == (
        list(msg.position), list(msg.velocity), list(msg.effort))


def test_a_layout_encodes_many_stamps_as_rclpy_does():
    layout = JointStateLayout(tp.HUB_FRAME, ("hub", "tip"), 2, 2, 2)
    for k in range(0, 3_000_000_000, 299_999_999):
        s = tp.SensorSample(k, k * 1e-9, 2.0, -3.0, 4.0, 0.5)
        data = layout.encode(k, [s.xi, s.c_l, s.xi_dot, s.c_l_dot, s.varpi, 0.0])
        assert matches(data, serialize_message(tp.joint_states_msg(s)))
        assert deserialize_message(data, JointState) == tp.joint_states_msg(s)
        got = layout.decode(serialize_message(tp.joint_states_msg(s)))
        assert got == (k, (s.xi, s.c_l, s.xi_dot, s.c_l_dot, s.varpi, 0.0))
    assert layout.decode(serialize_message(tp.torque_msg(0, 1.0))) is None
    assert JointStateLayout(tp.HUB_FRAME, ("hub",), 0, 0, 1).decode(
        serialize_message(tp.torque_msg(9, 1.5))) == (9, (1.5,))
    with pytest.raises(ValueError, match="6 values"):
        layout.encode(0, [1.0])


@pytest.mark.parametrize("bad", [b"", b"\x00\x01\x00\x00", b"\x01\x00\x00\x00" + bytes(40),
                                 serialize_message(tp.joint_states_msg(SAMPLE))[:-3],
                                 b"\x00\x01\x00\x00" + bytes(8) + b"\xff\xff\xff\x7f"])
def test_malformed_bytes_raise_one_error(bad):
    with pytest.raises(CdrError):
        decode_joint_state(bad)


def test_the_loop_topics_bytes_read_back_as_the_messages_do():
    s = SAMPLE
    assert tp.sensor_sample_of_bytes(tp.joint_states_bytes(s)) == s
    assert deserialize_message(tp.joint_states_bytes(s), JointState) == tp.joint_states_msg(s)
    assert tp.torque_value_of_bytes(tp.torque_bytes(3, -0.5)) == (3, -0.5)
    values = {"u": 1.0, "xi_d": 0.5}
    assert deserialize_message(tp.named_values_bytes(4, values), JointState) == \
        tp.named_values_msg(4, values)
    with pytest.raises(tp.MessageLayoutError, match="exactly one effort"):
        tp.torque_value_of_bytes(tp.joint_states_bytes(s))
    with pytest.raises(tp.MessageLayoutError, match="hub, tip"):
        tp.sensor_sample_of_bytes(tp.torque_bytes(3, -0.5))
    with pytest.raises(tp.MessageLayoutError):
        tp.sensor_sample_of_bytes(b"\x00\x01\x00\x00\x01")
