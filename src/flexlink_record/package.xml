<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>flexlink_record</name>
  <version>0.2.0</version>
  <description>Every flexlink run recorded to MCAP (the layout `ros2 bag record -s mcap` writes), replayed, and turned into the study's figures and metrics: executables recorder, replay, report, and live (the running graph in Foxglove).</description>
  <maintainer email="dev@flexlink.invalid">flexlink developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>flexlink_common</exec_depend>
  <exec_depend>flexlink_study</exec_depend>
  <!-- from PyPI (requirements.txt): mcap, mcap-ros2-support, zstandard, lz4, PyYAML, numpy,
       foxglove-sdk (the live node) -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
