"""A recorded run → :class:`flexlink_study.rundata.RunData` (no rclpy).

The same container the offline study fills, so metrics and figures are computed by one
piece of code whatever the run came from. Sample k of the run is the joint_states message
with stamp t_k; the torque_command, torque_applied, controller_state and fault_state that
answer it carry the same stamp (interfaces.md), and are joined on it. Messages are read
back with flexlink_common.topics' own layout functions (the decoded messages have the
fields of sensor_msgs/JointState), times converted with flexlink_common.timebase.seconds.

A sample whose answers are not all in the bag (typically the last one, in flight when the
graph stopped) is left out and counted in ``meta["incomplete_samples"]``. Holes and
truncation are in ``meta["integrity"]`` (integrity.py); the time mode, from the plant's
recorded ``mode`` parameter, in ``meta["time_mode"]``. A contract topic of another type
(a std_msgs/String on joint_states) raises BagContentError, one line.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from flexlink_common import topics as T
from flexlink_common.timebase import seconds
from flexlink_study.rundata import RunData

from . import integrity
from .msg_types import contract_problems
from .reader import BagContentError, BagReader

ANSWERS = (T.TORQUE_COMMAND, T.TORQUE_APPLIED, T.CONTROLLER_STATE, T.FAULT_STATE)


def find_topic(reader: BagReader, name: str) -> str | None:
    """The bag's topic for a contract name: exact, else the one whose last part matches
    (any namespace); None if absent or empty."""
    if name.startswith("/"):
        return name if name in reader.topics else None
    hits = [t for t, info in reader.topics.items()
            if t.rsplit("/", 1)[-1] == name and info.message_count]
    if len(hits) > 1:
        pref = [t for t in hits if t == f"{T.NAMESPACE}/{name}"]
        if pref:
            return pref[0]
        raise ValueError(f"several topics named {name}: {hits}; choose a namespace")
    return hits[0] if hits else None


def _by_stamp(reader: BagReader, topic: str, read: Any, warnings: list[str]) -> dict[int, Any]:
    out: dict[int, Any] = {}
    dup = bad = 0
    for _, msg in reader.decoded(topic, sort=False):
        try:
            t_ns, value = read(msg)
        except T.MessageLayoutError as e:
            bad += 1
            if bad == 1:
                warnings.append(f"{topic}: message with a wrong layout ignored: {e}")
            continue
        if t_ns in out:
            dup += 1
            continue
        out[t_ns] = value
    if dup:
        warnings.append(f"{topic}: {dup} messages repeat an earlier stamp; the first is used")
    if bad > 1:
        warnings.append(f"{topic}: {bad} messages with a wrong layout ignored in all")
    return out


def _sample(msg: Any) -> tuple[int, T.SensorSample]:
    s = T.sensor_sample(msg)
    return s.t_ns, s


def _profile(msg: Any) -> tuple[int, tuple[list[float], list[float]]]:
    t_ns, nu, c = T.profile_values(msg)
    return t_ns, (nu, c)


def controller_parameters(reader: BagReader) -> tuple[str | None, dict[str, Any]]:
    """(node name, parameters) of the node that has a ``controller`` parameter."""
    for node, values in reader.node_parameters().items():
        if isinstance(values.get("controller"), str):
            return node, values
    return None, {}


PLANT_MODES = ("realtime", "lockstep")


def plant_parameters(reader: BagReader) -> tuple[str | None, dict[str, Any]]:
    """(node name, parameters) of the plant or hardware driver: the node whose ``mode``
    parameter is one of PLANT_MODES."""
    for node, values in reader.node_parameters().items():
        if values.get("mode") in PLANT_MODES:
            return node, values
    return None, {}


def time_mode(reader: BagReader) -> str:
    """The run's time mode, read from the plant's (or driver's) recorded ``mode``
    parameter; never guessed from which topics the bag holds."""
    return _time_mode(*plant_parameters(reader))


def _time_mode(node: str | None, values: dict[str, Any]) -> str:
    if node is None:
        return "unknown (no plant or driver parameters in the bag)"
    return f"{values['mode']} ({node} parameter mode)"


def _xi_d_changes(reader: BagReader, node: str | None) -> list[tuple[int, float]]:
    """(stamp ns, value) of every change of the controller's xi_d on /parameter_events."""
    if node is None or "/parameter_events" not in reader.topics:
        return []
    out = []
    for _, ev in reader.decoded("/parameter_events"):
        if ev.node != node:
            continue
        for p in list(ev.changed_parameters) + list(ev.new_parameters):
            if p.name == "xi_d" and p.value.type == 3:  # PARAMETER_DOUBLE
                out.append((int(ev.stamp.sec) * 1_000_000_000 + int(ev.stamp.nanosec),
                            float(p.value.double_value)))
    return sorted(out)


def run_data(reader: BagReader) -> RunData:
    """The bag as a RunData; ``meta`` says where it came from and what was left out."""
    wrong = contract_problems({t: (i.type, i.schema.data.decode(errors="replace"))
                               for t, i in reader.topics.items()
                               if i.message_count and i.schema is not None})
    if wrong:
        raise BagContentError(f"{reader.path.name}: {wrong[0]}")
    warnings: list[str] = list(reader.warnings)
    n_read = len(reader.warnings)
    js_topic = find_topic(reader, T.JOINT_STATES)
    if js_topic is None:
        raise ValueError(f"{reader.path.name}: no {T.JOINT_STATES} messages: not a run of "
                         "the flexlink graph")
    samples = _by_stamp(reader, js_topic, _sample, warnings)
    answers: dict[str, dict[int, Any]] = {}
    readers = {T.TORQUE_COMMAND: T.torque_value, T.TORQUE_APPLIED: T.torque_value,
               T.CONTROLLER_STATE: T.named_values, T.FAULT_STATE: T.named_values}
    for name in ANSWERS:
        topic = find_topic(reader, name)
        if topic is not None:
            answers[name] = _by_stamp(reader, topic, readers[name], warnings)
    for name in (T.TORQUE_COMMAND, T.TORQUE_APPLIED):
        if name not in answers:
            raise ValueError(f"{reader.path.name}: no {name} messages: cannot build the run")
    stamps = sorted(samples)
    complete = [t for t in stamps if all(t in a for a in answers.values())]
    incomplete = len(stamps) - len(complete)
    if incomplete:
        cset = set(complete)
        missing_inside = sum(1 for t in stamps if t < complete[-1] and t not in cset) \
            if complete else incomplete
        warnings.append(
            f"{incomplete} of {len(stamps)} samples have no complete answer in the bag and are "
            f"left out ({missing_inside} before the last complete one)")
    node, params = controller_parameters(reader)
    run_meta = reader.run_metadata()
    custom = (reader.rosbag2_metadata() or {}).get("custom_data") or {}
    controller = (run_meta.get("controller") or params.get("controller")
                  or custom.get("controller") or "unknown")
    n = len(complete)
    t = np.array([seconds(k) for k in complete], dtype=float)

    def col(get: Any) -> np.ndarray:
        return np.array([get(k) for k in complete], dtype=float)

    state_names: list[str] = []
    cs = answers.get(T.CONTROLLER_STATE, {})
    for k in complete[:1] + complete[-1:]:
        for name in cs.get(k, {}):
            if name not in state_names:
                state_names.append(name)
    for k in complete:
        if len(cs.get(k, ())) != len(state_names):
            for name in cs[k]:
                if name not in state_names:
                    state_names.append(name)
    state = {name: col(lambda k, nm=name: cs[k].get(nm, math.nan)) for name in state_names}
    fs = answers.get(T.FAULT_STATE)
    if fs is not None:
        U = col(lambda k: fs[k].get("U", math.nan))
        fault_active = np.array([fs[k].get("active", 0.0) > 0.0 for k in complete], dtype=bool)
        fault_values = {nm: col(lambda k, nm=nm: fs[k].get(nm, math.nan))
                        for nm in T.FAULT_STATE_NAMES if nm != "U"}
    else:
        warnings.append(f"no {T.FAULT_STATE} in the bag: U is NaN, no fault is shaded")
        U = np.full(n, math.nan)
        fault_active = np.zeros(n, dtype=bool)
        fault_values = {}
    xi_d = _xi_d_series(cs, complete, params, _xi_d_changes(reader, node), warnings)
    prof_topic = find_topic(reader, T.DEFLECTION_PROFILE)
    profile_t, profile_nu, profile_c = np.empty(0), np.empty(0), np.empty((0, 0))
    if prof_topic is not None:
        prof = _by_stamp(reader, prof_topic, _profile, warnings)
        if prof:
            ks = sorted(prof)
            profile_t = np.array([seconds(k) for k in ks], dtype=float)
            profile_nu = np.asarray(prof[ks[0]][0], dtype=float)
            profile_c = np.array([prof[k][1] for k in ks], dtype=float)
    pnode, plant = plant_parameters(reader)  # read once: each reading warns again
    whole = integrity.check(t, plant, reader.finalized)
    warnings.extend(reader.warnings[n_read:])  # what decoding found
    S = samples
    A = answers
    return RunData(
        controller=str(controller), t=t,
        xi=col(lambda k: S[k].xi), xi_dot=col(lambda k: S[k].xi_dot),
        c_l=col(lambda k: S[k].c_l), c_l_dot=col(lambda k: S[k].c_l_dot), xi_d=xi_d,
        u=col(lambda k: A[T.TORQUE_COMMAND][k]), U=U,
        varpi=col(lambda k: A[T.TORQUE_APPLIED][k]), fault_active=fault_active,
        state=state, profile_t=profile_t, profile_nu=profile_nu, profile_c=profile_c,
        meta={"source": str(reader.path), "controller": str(controller),
              "scenario": run_meta.get("scenario") or custom.get("scenario", ""),
              "flexlink_version": run_meta.get("flexlink_version", ""),
              "git_commit": run_meta.get("git_commit", ""),
              "controller_node": node, "parameters": reader.node_parameters(),
              "run": run_meta, "incomplete_samples": incomplete, "warnings": warnings,
              "integrity": whole, "time_mode": _time_mode(pnode, plant),
              "fault_values": fault_values},
    )


def _xi_d_series(cs: dict[int, dict[str, float]], complete: list[int], params: dict,
                 changes: list[tuple[int, float]], warnings: list[str]) -> np.ndarray:
    if complete and all("xi_d" in cs.get(k, {}) for k in complete):
        return np.array([cs[k]["xi_d"] for k in complete], dtype=float)
    value = params.get("xi_d")
    if not isinstance(value, (int, float)):
        if not changes:
            warnings.append("the controller's xi_d is not in the bag: xi_d is NaN")
        value = math.nan
    out = np.empty(len(complete))
    j = 0
    for i, k in enumerate(complete):
        while j < len(changes) and changes[j][0] <= k:
            value = changes[j][1]
            j += 1
        out[i] = value
    return out
