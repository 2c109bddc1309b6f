<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>quad_hardware</name>
  <version>0.1.0</version>
  <description>Real Crazyflies: quad-cf flies exported trajectories through cflib (with a dry run) and exports every trajectory a recorded flight used.</description>
  <maintainer email="dev@quadflight.example.org">quadflight developers</maintainer>
  <license>MIT</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>quad_common</exec_depend>
  <exec_depend>quad_crazyflie</exec_depend>
  <exec_depend>quad_msgs</exec_depend>
  <exec_depend>quad_trajectory</exec_depend>
  <exec_depend>python3-cflib</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-rosbags</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
