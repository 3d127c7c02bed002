<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ffr_plant_node</name>
  <version>0.1.0</version>
  <description>ROS 2 node of the flexible-spacecraft bench that integrates the flexible multibody plant and publishes its states; also holds the bag recorder (raw CDR into rosbag2 MCAP) and bag reading helpers.</description>
  <maintainer email="ffr-bench@example.com">ffr bench team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>ffr_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- The physics, guidance and control live in the pure-Python library ffr (src/ of this
       repository), installed with pip beside the ROS packages. -->

  <!-- Bag writing and reading: the rosbags library (PyPI rosbags==0.11.9); on a Jazzy
       machine install it with pip, it has no rosdep key of its own. -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
