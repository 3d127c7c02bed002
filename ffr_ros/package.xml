<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ffr_ros</name>
  <version>0.1.0</version>
  <description>What every ROS 2 node of the flexible-spacecraft bench shares: topic names, QoS, tick stamps, message conversions, the CDR wire encoding, parameter declarations, node process start-up and shutdown, and the helpers that start bench processes.</description>
  <maintainer email="ffr-bench@example.com">ffr bench team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>ffr_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- The physics, guidance and control live in the pure-Python library ffr (src/ of this
       repository), installed with pip beside the ROS packages. -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
