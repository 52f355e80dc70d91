"""The shipped Foxglove layout (share/flexlink_record/layouts/flexlink.json), made here.

    python -m flexlink_record.foxglove_layout [--out PATH]    # write it (default: stdout)

One layout for the live view (flexlink_record live) and for bags (every flexlink bag opened
in Foxglove): it names only the graph's ROS topics, with the sample time (header.stamp) as
the time axis, plus the live node's two 3D channels where only live data has them.

* ξ against ξ_d (joint_states position[0]; controller_state's last value, xi_d, for every
  controller), the tip deflection c_l (joint_states position[1]);
* the torques U_d (DIFTC's desired torque), U (the dead-zone's output, fault_state), u (the
  command) and ϖ (what reached the link), and the fault state (active, φ) beside them;
* DIFTC's adaptive states ω̂, ℵ̂ and σ̂_0..3;
* the link in 3D: in the world frame, turned by ξ (live: the hub frame transform and the
  link scene entity), and in the hub frame (live and bags: the link_shape marker);
* the live node's parameters (ξ_d; settable when the node allows it).

The file is Foxglove's layout export format (what "Import from file…" in the layout menu
reads: configById + globalVariables + userNodes + playbackConfig + the panel tree), the
panel configurations written by the Foxglove SDK's own layout classes (foxglove.layouts),
so their keys are the app's. controller_state is a named-values JointState: the layout
reads DIFTC's values by their place in it (:data:`DIFTC_STATE`, checked against a DIFTC
run's names by the tests); with another controller those places hold other values.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from typing import Any

import foxglove.layouts as fl

from flexlink_common import topics as T
from flexlink_common.topics import FAULT_STATE_NAMES

from .live import HUB_FRAME, LINK_SCENE_TOPIC, WORLD_FRAME

JOINT_STATES = f"{T.NAMESPACE}/{T.JOINT_STATES}"
TORQUE_COMMAND = f"{T.NAMESPACE}/{T.TORQUE_COMMAND}"
TORQUE_APPLIED = f"{T.NAMESPACE}/{T.TORQUE_APPLIED}"
CONTROLLER_STATE = f"{T.NAMESPACE}/{T.CONTROLLER_STATE}"
FAULT_STATE = f"{T.NAMESPACE}/{T.FAULT_STATE}"
LINK_SHAPE = f"{T.NAMESPACE}/{T.LINK_SHAPE}"

# controller_state's names in DIFTC's order (flexlink_control.diftc), then xi_d (last, for
# every controller: controller_node appends it)
DIFTC_STATE = ("U_b", "iota", "U_d", "u", "omega_hat", "aleph_hat", "sigma_hat_0",
               "sigma_hat_1", "sigma_hat_2", "sigma_hat_3", "xi_d")
TITLE_KEY = "foxglovePanelTitle"  # where the app keeps a panel's title in a layout file


def state(name: str) -> str:
    """controller_state's value `name` (DIFTC's order; xi_d is the last for any)."""
    if name == "xi_d":
        return f"{CONTROLLER_STATE}.position[-1]"
    return f"{CONTROLLER_STATE}.position[{DIFTC_STATE.index(name)}]"


def fault(name: str) -> str:
    return f"{FAULT_STATE}.position[{FAULT_STATE_NAMES.index(name)}]"


def _config(cfg: Any, title: str) -> dict[str, Any]:
    out = json.loads(cfg.to_json())
    out[TITLE_KEY] = title
    return out


def _series(value: str, label: str, color: str | None = None,
            step: bool = False) -> fl.PlotSeries:
    return fl.PlotSeries(value=value, label=label, enabled=True, color=color,
                         timestamp_method="headerStamp",
                         line_interpolation="step" if step else None)


def _plot(title: str, y_label: str, series: Sequence[fl.PlotSeries]) -> dict[str, Any]:
    return _config(fl.PlotConfig(
        paths=list(series), show_legend=True, legend_display="floating",
        floating_legend_position="top-right", show_x_axis_labels=True,
        show_y_axis_labels=True, is_synced=True, x_axis_val="timestamp",
        time_window_mode="automatic", y_axis_label=y_label), title)


def _scene(title: str, follow: str, topics: dict[str, bool]) -> dict[str, Any]:
    return _config(fl.ThreeDeeConfig(
        follow_tf=follow, follow_mode="follow-pose",
        camera_state=fl.ThreeDeeCameraState(
            perspective=False, distance=1.2, phi=0.0, theta_offset=90.0,
            target=(0.0, 0.0, 0.0), target_offset=(0.2, 0.0, 0.0),
            target_orientation=(0.0, 0.0, 0.0, 1.0), fovy=45.0, near=0.01, far=100.0),
        topics={t: fl.BaseRendererRosMarkerTopicSettings(visible=v) if t == LINK_SHAPE
                else fl.BaseRendererSceneUpdateTopicSettings(visible=v)
                for t, v in topics.items()}), title)


def layout() -> dict[str, Any]:
    """The layout, as the app's export format."""
    panels = {
        "3D!flexlink_world": _scene("link, world frame (live: turned by ξ)", WORLD_FRAME,
                                    {LINK_SCENE_TOPIC: True, LINK_SHAPE: False}),
        "3D!flexlink_hub": _scene("link, hub frame (live and bags)", HUB_FRAME,
                                  {LINK_SHAPE: True, LINK_SCENE_TOPIC: False}),
        "Plot!flexlink_xi": _plot("ξ against ξ_d", "rad", [
            _series(f"{JOINT_STATES}.position[0]", "ξ", "#1f77b4"),
            _series(state("xi_d"), "ξ_d", "#7f7f7f", step=True)]),
        "Plot!flexlink_tip": _plot("tip deflection c_l", "m", [
            _series(f"{JOINT_STATES}.position[1]", "c_l", "#2ca02c")]),
        "Plot!flexlink_torques": _plot("torques U_d, U, u, ϖ", "N·m", [
            _series(state("U_d"), "U_d (desired)", "#9467bd"),
            _series(fault("U"), "U (dead-zone output)", "#8c564b"),
            _series(f"{TORQUE_COMMAND}.effort[0]", "u (command)", "#1f77b4"),
            _series(f"{TORQUE_APPLIED}.effort[0]", "ϖ (applied)", "#d62728")]),
        "StateTransitions!flexlink_fault": _config(fl.StateTransitionsConfig(
            paths=[fl.StateTransitionsSeries(value=fault("active"), label="fault active",
                                             enabled=True, timestamp_method="headerStamp"),
                   fl.StateTransitionsSeries(value=fault("phi"), label="φ (efficiency)",
                                             enabled=True, timestamp_method="headerStamp")],
            is_synced=True, show_legend=True), "fault state"),
        "Parameters!flexlink_params": {TITLE_KEY: "parameters (live: ξ_d; settable with "
                                                  "live --allow-set-parameters)"},
        "Plot!flexlink_adaptive": _plot("adaptive states (DIFTC)", "", [
            _series(state("omega_hat"), "ω̂"), _series(state("aleph_hat"), "ℵ̂")] + [
            _series(state(f"sigma_hat_{i}"), f"σ̂_{i}") for i in range(4)]),
    }
    right = _column(["Plot!flexlink_xi", "Plot!flexlink_tip", "Plot!flexlink_torques",
                     "StateTransitions!flexlink_fault", "Plot!flexlink_adaptive"],
                    [24, 16, 24, 12, 24])
    left = _column(["3D!flexlink_world", "3D!flexlink_hub", "Parameters!flexlink_params"],
                   [42, 42, 16])
    return {"configById": panels, "globalVariables": {}, "userNodes": {},
            "playbackConfig": {"speed": 1}, "layout": {
                "first": left, "second": right, "direction": "row", "splitPercentage": 40}}


def _column(ids: Sequence[str], weights: Sequence[float]) -> Any:
    """A column of panels with these relative heights (the app's split tree is binary)."""
    if len(ids) == 1:
        return ids[0]
    head = 100.0 * weights[0] / sum(weights)
    return {"first": ids[0], "second": _column(ids[1:], weights[1:]), "direction": "column",
            "splitPercentage": round(head, 3)}


def text() -> str:
    return json.dumps(layout(), indent=2, ensure_ascii=False) + "\n"


def message_paths(data: dict[str, Any]) -> list[str]:
    """Every message path the layout's panels read."""
    out = []
    for cfg in data["configById"].values():
        out += [p["value"] for p in cfg.get("paths", [])]
    return out


def topics(data: dict[str, Any]) -> set[str]:
    """Every topic the layout names (paths and 3D topics)."""
    names = {p.split(".", 1)[0] for p in message_paths(data)}
    for cfg in data["configById"].values():
        names |= set(cfg.get("topics", {}))
    return names


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="foxglove_layout", description=__doc__.split("\n\n")[0])
    p.add_argument("--out", help="write the layout here (default: standard output)")
    a = p.parse_args(sys.argv[1:] if argv is None else argv)
    if a.out:
        with open(a.out, "w", encoding="utf-8") as f:
            f.write(text())
    else:
        sys.stdout.write(text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
