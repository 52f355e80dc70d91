<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>flexlink_bringup</name>
  <version>0.2.0</version>
  <description>Starts the flexlink graph (plant, controller, fault injector, optionally the recorder) with the shipped parameter files: a launch file for full ROS installs and the run_graph runner, in real time or in lockstep.</description>
  <maintainer email="dev@flexlink.invalid">flexlink developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>flexlink_sim</exec_depend>
  <exec_depend>flexlink_control</exec_depend>
  <exec_depend>flexlink_faults</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
