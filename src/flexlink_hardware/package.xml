<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>flexlink_hardware</name>
  <version>0.2.0</version>
  <description>Hardware driver for the Quanser SRV02 + rotary flexible link: a lifecycle node with the simulated plant's topics (joint_states out, torque_applied in) over the Quanser HIL Python API (quanser.hardware, from the Quanser SDK, imported lazily), the SRV02 motor model, watchdog/limit/trip safety, and a fake HIL card driven by the flexlink_sim plant for tests without the rig.</description>
  <maintainer email="dev@flexlink.invalid">flexlink developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>flexlink_common</exec_depend>
  <exec_depend>flexlink_sim</exec_depend>
  <exec_depend>flexlink_faults</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
