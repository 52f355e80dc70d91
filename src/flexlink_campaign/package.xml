<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>flexlink_campaign</name>
  <version>0.2.0</version>
  <description>Fault campaigns: the batched closed loop, campaigns on Dask distributed, CMA-ES gain design.</description>
  <maintainer email="dev@flexlink.invalid">flexlink developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>flexlink_common</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>flexlink_sim</exec_depend>
  <exec_depend>flexlink_faults</exec_depend>
  <exec_depend>flexlink_control</exec_depend>
  <exec_depend>flexlink_study</exec_depend>
  <exec_depend>flexlink_record</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-dask</exec_depend>
  <exec_depend>python3-cma</exec_depend>
  <!-- no rosdep key, from PyPI (requirements.txt): pyarrow (Parquet), dask's distributed -->
  <buildtool_depend>python3-setuptools</buildtool_depend>
  <build_depend>flexlink_common</build_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
