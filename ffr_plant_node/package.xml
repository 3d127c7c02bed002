<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ffr_plant_node</name>
  <version>0.1.0</version>
  <description>ROS 2 node of the flexible-spacecraft bench that integrates the flexible multibody plant, emulates its sensors, publishes its states and checks the torque commands it applies.</description>
  <maintainer email="ffr-bench@example.com">ffr bench team</maintainer>
  <license>Apache-2.0</license>

  <!-- Topic names, QoS, wire encoding, parameter declarations, the node process. -->
  <exec_depend>ffr_ros</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>ffr_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- The physics, guidance and control live in the pure-Python library ffr (src/ of this
       repository), installed with pip beside the ROS packages. -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
