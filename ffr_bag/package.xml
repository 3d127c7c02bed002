<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ffr_bag</name>
  <version>0.1.0</version>
  <description>Bags of the flexible-spacecraft bench: the recorder (raw CDR into rosbag2 MCAP), bag reading, replay of a bag with its timing, and the run summary (bag to results) for the run scripts.</description>
  <maintainer email="ffr-bench@example.com">ffr bench team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>ffr_ros</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- The recorder and replay import the message classes of the recorded types by name -->
  <!-- (the bench topics' types; ffr_msgs' .msg files are also read from its share/). -->
  <exec_depend>ffr_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <!-- The physics, guidance and control live in the pure-Python library ffr (src/ of this
       repository), installed with pip beside the ROS packages. -->

  <!-- Bag writing and reading: the rosbags library (PyPI rosbags==0.11.9); on a Jazzy
       machine install it with pip, it has no rosdep key of its own. -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
