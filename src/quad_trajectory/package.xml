<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>quad_trajectory</name>
  <version>0.1.0</version>
  <description>Minimum-snap piecewise polynomials with optimised segment times, trajectory server node.</description>
  <maintainer email="dev@quadflight.example.org">quadflight developers</maintainer>
  <license>MIT</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>quad_common</exec_depend>
  <exec_depend>quad_config</exec_depend>
  <exec_depend>quad_crazyflie</exec_depend>
  <exec_depend>quad_deconfliction</exec_depend>
  <exec_depend>quad_model</exec_depend>
  <exec_depend>quad_msgs</exec_depend>
  <exec_depend>quad_world</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-osqp</exec_depend>
  <exec_depend>python3-scipy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
