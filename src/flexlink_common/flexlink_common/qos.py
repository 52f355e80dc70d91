"""QoS profiles of the flexlink graph (stated in the README, docs/graph.md).

Publishers of the control loop (joint_states → torque_command → torque_applied) and of the
state topics are RELIABLE, VOLATILE, KEEP_LAST 1000: a reader that falls behind for up to
1 s at 1 kHz (a recorder stalled by a loaded machine: 80–250 ms stalls were measured, and
at depth 100 they lost messages) still gets every message; nothing ever blocks the loop.

The loop's own subscriptions (controller ← joint_states, injector ← torque_command,
plant ← torque_applied) are RELIABLE with KEEP_LAST 1: a relay always acts on the newest
message. In lockstep there is exactly one message in flight, so depth 1 loses nothing; in
real time a relay that fell behind skips the stale samples instead of working through a
queue of them (a backlog would add its length to every later command's delay).

Display topics (link_shape, deflection_profile) are RELIABLE too, at their low rates, so a
recorder sees every one. /clock is published reliable, depth 1000; rclpy's time source
subscribes best effort, which matches.
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

CONTROL_DEPTH = 1000

CONTROL_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=CONTROL_DEPTH,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)

LOOP_INPUT_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)

DISPLAY_QOS = QoSProfile(  # deep as the loop's: a lockstep run outpaces a reader of depth 10
    history=HistoryPolicy.KEEP_LAST,
    depth=CONTROL_DEPTH,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)

CLOCK_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=CONTROL_DEPTH,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
