"""An offline run (RunData of flexlink_study.closed_loop.run) written as the graph's bag.

Each sample becomes the messages the nodes publish for it, laid out by
flexlink_common.topics and serialized by rclpy (no ROS graph is started): joint_states,
deflection_profile (at the run's profile times), torque_command, controller_state,
fault_state, torque_applied, in the nodes' order. Useful to look at an offline run in
Foxglove next to a recorded one, and to test the bag → RunData path against the study.
"""

from __future__ import annotations

import os
from collections.abc import Mapping

from rclpy.serialization import serialize_message

from flexlink_common import topics as T
from flexlink_study.rundata import RunData

from . import qos_yaml
from .schema import header_stamp_ns
from .storage import (
    PARAMETERS_METADATA,
    RUN_METADATA,
    BagWriter,
    WriterOptions,
    parameters_yaml,
)

JOINT_STATE = "sensor_msgs/msg/JointState"


def write_offline_bag(run: RunData, path: str | os.PathLike, *, phi: float = 0.0,
                      start_wall_ns: int = 1_700_000_000_000_000_000,
                      controller_parameters: Mapping[str, object] | None = None,
                      plant_parameters: Mapping[str, object] | None = None,
                      options: WriterOptions | None = None) -> dict:
    """Write ``run`` to ``path``; log_time = start_wall_ns + stamp (+1 µs per stage).
    ``plant_parameters`` (flat, e.g. {"mode": "lockstep", "duration": 3.0,
    "plant.period": 0.001}) are recorded as the /flexlink/plant node's."""
    w = BagWriter(path, options, overwrite=True)
    offered = [qos_yaml.profile(history="unknown", depth=0)]
    names = (T.JOINT_STATES, T.DEFLECTION_PROFILE, T.TORQUE_COMMAND, T.CONTROLLER_STATE,
             T.FAULT_STATE, T.TORQUE_APPLIED)
    ch = {n: w.add_topic(f"{T.NAMESPACE}/{n}", JOINT_STATE, offered) for n in names}
    w.add_metadata(RUN_METADATA, {"controller": run.controller,
                                  "scenario": str(run.meta.get("name", "offline")),
                                  "source": "flexlink_study offline run"})
    params = dict(controller_parameters or {"controller": run.controller,
                                            "xi_d": float(run.xi_d[0]) if len(run) else 0.0})
    w.add_metadata(PARAMETERS_METADATA, {"node": f"{T.NAMESPACE}/controller",
                                         "parameters": parameters_yaml(params)})
    if plant_parameters is not None:
        w.add_metadata(PARAMETERS_METADATA, {"node": f"{T.NAMESPACE}/plant",
                                             "parameters": parameters_yaml(plant_parameters)})
    profile = {round(t * 1e9): i for i, t in enumerate(run.profile_t)}
    for k in range(len(run)):
        t_ns = round(float(run.t[k]) * 1e9)
        msgs = [(T.JOINT_STATES, T.joint_states_msg(T.SensorSample(
            t_ns, run.xi[k], run.xi_dot[k], run.c_l[k], run.c_l_dot[k],
            run.varpi[k - 1] if k else 0.0)))]
        if t_ns in profile:
            msgs.append((T.DEFLECTION_PROFILE, T.profile_msg(
                t_ns, run.profile_nu, run.profile_c[profile[t_ns]])))
        msgs += [
            (T.TORQUE_COMMAND, T.torque_msg(t_ns, run.u[k])),
            (T.CONTROLLER_STATE, T.named_values_msg(
                t_ns, {n: float(v[k]) for n, v in run.state.items()})),
            (T.FAULT_STATE, T.named_values_msg(t_ns, T.fault_state_values(
                bool(run.fault_active[k]), phi, 0.0, float(run.U[k])))),
            (T.TORQUE_APPLIED, T.torque_msg(t_ns, run.varpi[k])),
        ]
        for j, (name, msg) in enumerate(msgs):
            data = serialize_message(msg)
            w.write(ch[name], start_wall_ns + t_ns + j * 1000, header_stamp_ns(data), data)
    return w.close({"controller": run.controller})
