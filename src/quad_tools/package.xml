<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>quad_tools</name>
  <version>0.1.0</version>
  <description>Generic ROS 2 tools, the stand-ins for ros2cli and rosbag2: topic list/echo/hz/pub, rosbag2 record, bag info/play, the message-type registry, a Foxglove server of raw CDR messages. No quadrotor in them.</description>
  <maintainer email="dev@quadflight.example.org">quadflight developers</maintainer>
  <license>MIT</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>quad_common</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rosidl_parser</exec_depend>
  <exec_depend>python3-foxglove-sdk</exec_depend>
  <exec_depend>python3-rosbags</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
