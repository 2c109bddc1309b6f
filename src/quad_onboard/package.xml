<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>quad_onboard</name>
  <version>0.1.0</version>
  <description>Control on board for a swarm: the simulator node stepping every vehicle's SE(3) controller (the compiled batch law) inside its step, as the Crazyflie's firmware does; trajectories down, odometry and poses up.</description>
  <maintainer email="dev@quadflight.example.org">quadflight developers</maintainer>
  <license>MIT</license>

  <exec_depend>quad_common</exec_depend>
  <exec_depend>quad_control</exec_depend>
  <exec_depend>quad_model</exec_depend>
  <exec_depend>quad_msgs</exec_depend>
  <exec_depend>quad_sim</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
