<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>quad_crazyswarm</name>
  <version>0.1.0</version>
  <description>A Crazyswarm2 crazyflie_server for the simulator (quad-fly --crazyswarm2): simulated Crazyflies, each with the firmware's high-level commander, the SE(3) controller and the Crazyflie dynamics on board, served with Crazyswarm2's interfaces so that its scripts run unchanged.</description>
  <maintainer email="dev@quadflight.example.org">quadflight developers</maintainer>
  <license>MIT</license>

  <depend>rclpy</depend>
  <depend>crazyflie_interfaces</depend>
  <depend>geometry_msgs</depend>
  <depend>rcl_interfaces</depend>
  <depend>std_srvs</depend>
  <depend>tf2_msgs</depend>
  <exec_depend>quad_common</exec_depend>
  <exec_depend>quad_config</exec_depend>
  <exec_depend>quad_control</exec_depend>
  <exec_depend>quad_crazyflie</exec_depend>
  <exec_depend>quad_model</exec_depend>
  <exec_depend>quad_sim</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
