<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>quad_crazyflie</name>
  <version>0.1.0</version>
  <description>The Crazyflie firmware's side of a trajectory: the high-level commander's trajectory memory, its float32 piecewise-polynomial evaluation and planner, and exports a real Crazyflie can fly (pure Python, no ROS).</description>
  <maintainer email="dev@quadflight.example.org">quadflight developers</maintainer>
  <license>MIT</license>

  <exec_depend>quad_model</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
