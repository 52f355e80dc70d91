"""Topic names and message layouts of the flexlink graph (../shared/spec/interfaces.md).

JointState below is sensor_msgs/JointState.

One module says how every sample is laid into a message and read back, so the plant,
a hardware driver, the controller, the injector, the recorder and the report cannot
disagree. No rclpy here: only the message classes.

| topic | type | layout |
|---|---|---|
| joint_states | JointState | name [hub, tip]; position [ξ, c_l]; velocity [ξ̇, ċ_l]; effort [ϖ, 0] |
| torque_command | JointState | name [hub]; effort [u]; stamp of the sample answered |
| torque_applied | JointState | name [hub]; effort [ϖ]; stamp of the command |
| controller_state | JointState | name = state names; position = values |
| fault_state | JointState | name [active, phi, U_f, U]; position = values |
| deflection_profile | JointState | name = node positions ν_i (m, "%.6f"); position = c(ν_i) |
| link_shape | visualization_msgs/Marker | LINE_STRIP of (ν_i, c(ν_i), 0) in frame "hub" |
| /clock | rosgraph_msgs/Clock | lockstep simulation time |

The two "self-describing" topics use JointState as a stamped list of (name, float64):
every generic MCAP tool shows the names and plots the values, nothing private is encoded.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point
from sensor_msgs.msg import JointState
from visualization_msgs.msg import Marker

from . import cdr
from .timebase import split_ns

NAMESPACE = "/flexlink"
JOINT_STATES = "joint_states"
TORQUE_COMMAND = "torque_command"
TORQUE_APPLIED = "torque_applied"
CONTROLLER_STATE = "controller_state"
FAULT_STATE = "fault_state"
DEFLECTION_PROFILE = "deflection_profile"
LINK_SHAPE = "link_shape"
PLANT_STATUS = "plant_status"  # the simulated plant's trips, stalls and writers (named values)
CLOCK = "/clock"

HUB_FRAME = "hub"
FAULT_STATE_NAMES = ("active", "phi", "U_f", "U")


# -- time -------------------------------------------------------------------------------
def stamp_from_ns(t_ns: int) -> Time:
    """builtin_interfaces/Time of an integer-nanosecond time."""
    sec, nanosec = split_ns(int(t_ns))
    return Time(sec=sec, nanosec=nanosec)


def ns_from_stamp(stamp: Time) -> int:
    """Integer nanoseconds of a builtin_interfaces/Time."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


# -- joint_states ---------------------------------------------------------------------
@dataclass(frozen=True)
class SensorSample:
    """One joint_states sample: what a plant or a driver measured at t_ns."""

    t_ns: int
    xi: float
    xi_dot: float
    c_l: float
    c_l_dot: float
    varpi: float = 0.0  # the torque being applied when the sample was taken


def joint_states_msg(s: SensorSample) -> JointState:
    msg = JointState()
    msg.header.stamp = stamp_from_ns(s.t_ns)
    msg.header.frame_id = HUB_FRAME
    msg.name = ["hub", "tip"]
    msg.position = [float(s.xi), float(s.c_l)]
    msg.velocity = [float(s.xi_dot), float(s.c_l_dot)]
    msg.effort = [float(s.varpi), 0.0]
    return msg


class MessageLayoutError(ValueError):
    """A message that does not have the layout its topic promises."""


def sensor_sample(msg: JointState) -> SensorSample:
    """Read joint_states back; a malformed message raises MessageLayoutError."""
    if list(msg.name) != ["hub", "tip"] or len(msg.position) != 2 or len(msg.velocity) != 2:
        raise MessageLayoutError(
            f"joint_states must carry name [hub, tip] with 2 positions and 2 velocities, got "
            f"name {list(msg.name)}, {len(msg.position)} positions, {len(msg.velocity)} "
            "velocities")
    effort = float(msg.effort[0]) if len(msg.effort) else 0.0
    return SensorSample(ns_from_stamp(msg.header.stamp), float(msg.position[0]),
                        float(msg.velocity[0]), float(msg.position[1]),
                        float(msg.velocity[1]), effort)


# -- torque_command / torque_applied ---------------------------------------------------
def torque_msg(t_ns: int, value: float) -> JointState:
    """torque_command (u) or torque_applied (ϖ): name [hub], effort [value]."""
    msg = JointState()
    msg.header.stamp = stamp_from_ns(t_ns)
    msg.header.frame_id = HUB_FRAME
    msg.name = ["hub"]
    msg.effort = [float(value)]
    return msg


def torque_value(msg: JointState) -> tuple[int, float]:
    """(t_ns, value) of a torque message. The value may be non-finite: the receiver decides
    (a plant or driver sanitizes it, never applies it). A wrong layout raises."""
    if len(msg.effort) != 1 or (len(msg.name) and list(msg.name) != ["hub"]):
        raise MessageLayoutError(
            f"torque message must carry name [hub] and exactly one effort, got name "
            f"{list(msg.name)} and {len(msg.effort)} efforts")
    return ns_from_stamp(msg.header.stamp), float(msg.effort[0])


# -- self-describing state topics -----------------------------------------------------
def named_values_msg(t_ns: int, values: Mapping[str, float]) -> JointState:
    """controller_state / fault_state: name = keys, position = values."""
    msg = JointState()
    msg.header.stamp = stamp_from_ns(t_ns)
    msg.header.frame_id = HUB_FRAME
    msg.name = list(values.keys())
    msg.position = [float(v) for v in values.values()]
    return msg


def named_values(msg: JointState) -> tuple[int, dict[str, float]]:
    if len(msg.name) != len(msg.position):
        raise MessageLayoutError(
            f"named-values message has {len(msg.name)} names and {len(msg.position)} values")
    return ns_from_stamp(msg.header.stamp), dict(zip(msg.name, map(float, msg.position),
                                                     strict=True))


def fault_state_values(active: float, phi: float, U_f: float, U: float) -> dict[str, float]:
    """active: the fraction of the hold interval inside a fault (1.0 wholly, 0.0 healthy)."""
    return dict(zip(FAULT_STATE_NAMES, (float(active), phi, U_f, U), strict=True))


# -- deflection profile and link shape ------------------------------------------------
def profile_msg(t_ns: int, nu: Sequence[float], c: Sequence[float]) -> JointState:
    """deflection_profile: name = ν_i formatted "%.6f" (m), position = c(ν_i) (m)."""
    if len(nu) != len(c):
        raise ValueError(f"profile has {len(nu)} nodes and {len(c)} values")
    msg = JointState()
    msg.header.stamp = stamp_from_ns(t_ns)
    msg.header.frame_id = HUB_FRAME
    msg.name = [f"{float(v):.6f}" for v in nu]
    msg.position = [float(v) for v in c]
    return msg


def profile_values(msg: JointState) -> tuple[int, list[float], list[float]]:
    """(t_ns, ν_i, c(ν_i)) of a deflection_profile message."""
    try:
        nu = [float(n) for n in msg.name]
    except ValueError as e:
        raise MessageLayoutError(f"deflection_profile names must be node positions: {e}") from e
    if len(nu) != len(msg.position):
        raise MessageLayoutError("deflection_profile: names and positions differ in length")
    return ns_from_stamp(msg.header.stamp), nu, [float(v) for v in msg.position]


def link_shape_msg(t_ns: int, nu: Sequence[float], c: Sequence[float],
                   frame_id: str = HUB_FRAME) -> Marker:
    """The deflected link as a LINE_STRIP in the hub frame (x along the undeformed link)."""
    m = Marker()
    m.header.stamp = stamp_from_ns(t_ns)
    m.header.frame_id = frame_id
    m.ns = "flexlink"
    m.id = 0
    m.type = Marker.LINE_STRIP
    m.action = Marker.ADD
    m.pose.orientation.w = 1.0
    m.scale.x = 0.005
    m.color.r, m.color.g, m.color.b, m.color.a = 0.1, 0.4, 0.9, 1.0
    m.points = [Point(x=float(a), y=float(b), z=0.0) for a, b in zip(nu, c, strict=True)]
    return m


def is_finite(*values: float) -> bool:
    return all(math.isfinite(v) for v in values)


# -- the same layouts as CDR bytes (publish(bytes); raw=True subscriptions) --------------
JOINT_STATES_CDR = cdr.JointStateLayout(HUB_FRAME, ("hub", "tip"), 2, 2, 2)
TORQUE_CDR = cdr.JointStateLayout(HUB_FRAME, ("hub",), 0, 0, 1)
_NAMED_CDR: dict[tuple[str, ...], cdr.JointStateLayout] = {}
_PROFILE_CDR: dict[tuple[float, ...], cdr.JointStateLayout] = {}


def joint_states_bytes(s: SensorSample) -> bytes:
    """joint_states_msg(s), serialized."""
    return JOINT_STATES_CDR.encode(s.t_ns, (s.xi, s.c_l, s.xi_dot, s.c_l_dot, s.varpi, 0.0))


def torque_bytes(t_ns: int, value: float) -> bytes:
    """torque_msg(t_ns, value), serialized."""
    return TORQUE_CDR.encode(t_ns, (value,))


def named_values_bytes(t_ns: int, values: Mapping[str, float]) -> bytes:
    """named_values_msg(t_ns, values), serialized (one layout cached per set of names)."""
    names = tuple(values)
    layout = _NAMED_CDR.get(names)
    if layout is None:
        layout = _NAMED_CDR[names] = cdr.JointStateLayout(HUB_FRAME, names, len(names), 0, 0)
    return layout.encode(t_ns, tuple(values.values()))


def profile_bytes(t_ns: int, nu: Sequence[float], c: Sequence[float]) -> bytes:
    """profile_msg(t_ns, nu, c), serialized (the names of a grid formatted once)."""
    key = tuple(map(float, nu))
    layout = _PROFILE_CDR.get(key)
    if layout is None:
        names = tuple(f"{v:.6f}" for v in key)
        layout = _PROFILE_CDR[key] = cdr.JointStateLayout(HUB_FRAME, names, len(names), 0, 0)
    return layout.encode(t_ns, c)  # a c of another length raises ValueError


def sensor_sample_of_bytes(data: bytes) -> SensorSample:
    """joint_states bytes back to a sample; another layout raises MessageLayoutError."""
    got = JOINT_STATES_CDR.decode(data)
    if got is None:
        return sensor_sample(_as_msg(data))
    t_ns, (xi, c_l, xi_dot, c_l_dot, varpi, _) = got
    return SensorSample(t_ns, xi, xi_dot, c_l, c_l_dot, varpi)


def torque_value_of_bytes(data: bytes) -> tuple[int, float]:
    """torque bytes back to (t_ns, value); another layout raises MessageLayoutError."""
    got = TORQUE_CDR.decode(data)
    if got is None:
        return torque_value(_as_msg(data))
    return got[0], got[1][0]


def _as_msg(data: bytes) -> JointState:
    """Bytes of another layout as a JointState (so the usual layout check names it)."""
    try:
        d = cdr.decode_joint_state(data)
    except cdr.CdrError as e:
        raise MessageLayoutError(str(e)) from None
    msg = JointState(name=d.name, position=d.position, velocity=d.velocity, effort=d.effort)
    msg.header.stamp = stamp_from_ns(d.t_ns)
    msg.header.frame_id = d.frame_id
    return msg


def stamp_ns_of(msg: JointState | bytes) -> int:
    """The header stamp of a JointState, or of its CDR bytes; bytes too short to hold one
    raise MessageLayoutError."""
    if isinstance(msg, (bytes, bytearray, memoryview)):
        try:
            return cdr.stamp_ns(bytes(msg))
        except cdr.CdrError as e:
            raise MessageLayoutError(str(e)) from None
    return ns_from_stamp(msg.header.stamp)


class Wire:
    """How a node puts the loop topics on the wire: pre-serialized CDR (``cdr``: publish
    bytes, raw=True subscriptions) or message objects. Both read back the same."""

    def __init__(self, cdr_bytes: bool) -> None:
        self.raw = bool(cdr_bytes)
        self.torque = torque_bytes if self.raw else torque_msg
        self.named_values = named_values_bytes if self.raw else named_values_msg
        self.joint_states = joint_states_bytes if self.raw else joint_states_msg
        self.sensor_sample = sensor_sample_of_bytes if self.raw else sensor_sample
        self.torque_value = torque_value_of_bytes if self.raw else torque_value
        self.profile = profile_bytes if self.raw else profile_msg  # deflection_profile
