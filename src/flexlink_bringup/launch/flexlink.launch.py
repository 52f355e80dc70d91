"""The flexlink graph for `ros2 launch` (full ROS installs): a thin shell over
flexlink_bringup.graph, the one description run_graph uses too.

    ros2 launch flexlink_bringup flexlink.launch.py mode:=lockstep controller:=diftc \
        duration:=10 record:=run.mcap
    ros2 launch flexlink_bringup flexlink.launch.py plant:=driver mode:=realtime \
        params_file:=plant:$(ros2 pkg prefix flexlink_hardware)/share/flexlink_hardware/config/\
driver_fake.yaml
    ros2 launch flexlink_bringup flexlink.launch.py --show-args     # every option

Every option of run_graph is a launch argument of the same name (graph.OPTIONS): mode,
duration, controller, record, samples_file, plant, layout (processes | composed | loop: the
in-process control loop, the rig's recommended layout), priority, busy_wait_us, params_file
(NODE:FILE, space-separated), param (NODE:NAME:=VALUE, ';'-separated), stop_timeout. The
processes, their arguments and parameter files, the recorder first and the plant's wait for it are
graph.processes(); what each exit means is graph.exit_verdict(): the plant ending after its
duration ends the launch (every node gets SIGINT, the recorder closes its bag); a node that
fails (e.g. controller:=lqr exits 2 at start, with its message) or ends early ends the
launch with a non-zero status.
"""

from functools import partial

from launch import LaunchDescription
from launch.actions import (
    DeclareLaunchArgument,
    EmitEvent,
    LogInfo,
    OpaqueFunction,
    RegisterEventHandler,
)
from launch.event_handlers import OnProcessExit, OnShutdown
from launch.events import Shutdown
from launch.events.process import ShutdownProcess
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from flexlink_bringup import graph


def generate_launch_description() -> LaunchDescription:
    arguments = [DeclareLaunchArgument(o.name, default_value=o.default, description=o.help,
                                       **({"choices": list(o.choices)} if o.choices else {}))
                 for o in graph.OPTIONS]
    return LaunchDescription([*arguments, OpaqueFunction(function=_run)])


def _run(context) -> list:  # noqa: ANN001 (a launch.LaunchContext)
    """The run's actions, once the launch arguments have their values."""
    options = graph.options_from_text(
        {o.name: LaunchConfiguration(o.name).perform(context) for o in graph.OPTIONS})
    state: dict = {"stopping": False, "first": [], "first_names": set(), "running": set()}
    actions: list = [RegisterEventHandler(OnShutdown(
        on_shutdown=lambda event, context: state.update(stopping=True)))]
    for p in graph.processes(options):
        state["running"].add(p.name)
        node = Node(package=p.package, executable=p.executable, exec_name=p.name,
                    **({"name": p.node, "namespace": graph.NAMESPACE} if p.node else {}),
                    arguments=list(p.arguments), ros_arguments=list(p.ros_arguments) or None,
                    output="screen", sigterm_timeout=str(options.stop_timeout),
                    **({"prefix": f"chrt --fifo {p.priority}"} if p.priority else {}))
        if not p.stops_last:
            state["first"].append(node)  # stopped first; the recorder once they have ended
            state["first_names"].add(p.name)
        actions += [node, RegisterEventHandler(OnProcessExit(
            target_action=node, on_exit=partial(_on_exit, p, options, state)))]
    return actions


def _on_exit(process: graph.Process, options: graph.RunOptions, state: dict,
             event, context) -> list:  # noqa: ANN001 (launch's ProcessExited, LaunchContext)
    """graph.exit_verdict, as launch actions: a failure raises (launch then shuts down
    and exits 1, naming it); the plant's end stops the graph's other nodes (SIGINT), and
    once they have ended the launch shuts down, stopping the recorder last (exit 0)."""
    state["running"].discard(process.name)
    verdict = graph.exit_verdict(process, event.returncode, state["stopping"], options)
    if not verdict.ok:
        raise RuntimeError(f"{process.name} failed: {verdict.text}")
    out = [LogInfo(msg=f"[flexlink] {process.name}: {verdict.text}"
                   + ("; stopping the graph, the recorder last" if verdict.ends_run else ""))]
    if verdict.ends_run:
        state["stopping"] = True
        out.append(EmitEvent(event=ShutdownProcess(
            process_matcher=lambda action: any(action is n for n in state["first"]))))
    if state["stopping"] and not state["running"] & state["first_names"]:
        out.append(EmitEvent(event=Shutdown(reason="the plant ended the run")))
    return out
