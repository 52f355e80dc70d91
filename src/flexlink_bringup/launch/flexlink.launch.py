"""The flexlink graph for `ros2 launch flexlink_bringup flexlink.launch.py` (full ROS installs).

    ros2 launch flexlink_bringup flexlink.launch.py mode:=lockstep controller:=diftc

Starts the same executables with the same shipped parameter files as run_graph
(flexlink_bringup.graph.NODES); mode realtime | lockstep (lockstep: the plant publishes
/clock, the controller and the injector run on sim time); duration (s, 0: until stopped).

layout:=processes (default) starts the three nodes as three processes; layout:=loop starts
the in-process control loop instead (flexlink_bringup loop: the same three nodes, parameter
files and topics in one process, one real-time thread; run_graph --loop), with
priority:=N (SCHED_FIFO, 0: normal) and busy_wait_us:=U. The rig's recommended layout is
the loop (docs/hardware.md).
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess
from launch.conditions import IfCondition, UnlessCondition
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution, PythonExpression
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackagePrefix, FindPackageShare


def generate_launch_description() -> LaunchDescription:
    mode = LaunchConfiguration("mode")
    in_loop = PythonExpression(["'", LaunchConfiguration("layout"), "' == 'loop'"])
    recording = PythonExpression(["'", LaunchConfiguration("record"), "' != ''"])
    sim_time = PythonExpression(["'", mode, "' == 'lockstep'"])

    def params(package: str, file: str) -> PathJoinSubstitution:
        return PathJoinSubstitution([FindPackageShare(package), "config", file])

    return LaunchDescription([
        DeclareLaunchArgument("mode", default_value="realtime",
                              description="realtime | lockstep"),
        DeclareLaunchArgument("controller", default_value="diftc",
                              description="diftc | pdc | bc | ftc"),
        DeclareLaunchArgument("duration", default_value="0.0",
                              description="s of sample time, then the plant ends; 0: never"),
        DeclareLaunchArgument("record", default_value="",
                              description="record the run to this MCAP path (flexlink_record)"),
        DeclareLaunchArgument("layout", default_value="processes",
                              description="processes (three) | loop (the in-process loop)"),
        DeclareLaunchArgument("priority", default_value="0",
                              description="loop: SCHED_FIFO priority of its tick thread"),
        DeclareLaunchArgument("busy_wait_us", default_value="0",
                              description="loop: µs of each period spun instead of slept"),
        Node(package="flexlink_record", executable="recorder", name="recorder",
             namespace="flexlink", output="screen",
             arguments=["--output", LaunchConfiguration("record")],
             condition=IfCondition(recording)),
        Node(package="flexlink_faults", executable="injector", name="injector",
             namespace="flexlink", output="screen",
             parameters=[params("flexlink_faults", "injector_node.yaml"),
                         {"use_sim_time": sim_time}],
             condition=UnlessCondition(in_loop)),
        Node(package="flexlink_control", executable="controller", name="controller",
             namespace="flexlink", output="screen",
             parameters=[params("flexlink_control", "controller.yaml"),
                         {"use_sim_time": sim_time,
                          "controller": LaunchConfiguration("controller")}],
             condition=UnlessCondition(in_loop)),
        Node(package="flexlink_sim", executable="plant", name="plant",
             namespace="flexlink", output="screen",
             parameters=[params("flexlink_sim", "plant.yaml"),
                         {"mode": mode, "duration": LaunchConfiguration("duration")}],
             condition=UnlessCondition(in_loop)),
        ExecuteProcess(
            cmd=[PathJoinSubstitution([FindPackagePrefix("flexlink_bringup"), "lib",
                                       "flexlink_bringup", "loop"]),
                 "--mode", mode, "--duration", LaunchConfiguration("duration"),
                 "--controller", LaunchConfiguration("controller"),
                 "--min-subscribers", PythonExpression(["2 if ", recording, " else 1"]),
                 "--priority", LaunchConfiguration("priority"),
                 "--busy-wait-us", LaunchConfiguration("busy_wait_us")],
            output="screen", condition=IfCondition(in_loop)),
    ])
