<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>quad_deconfliction</name>
  <version>0.1.0</version>
  <description>Swarm planning without collisions: the separation of trajectories in space-time on the exact polynomials, prioritized space-time planning on the inflated voxel map with smoothing and repair, and live replanning from a switch time (pure Python, no ROS).</description>
  <maintainer email="dev@quadflight.example.org">quadflight developers</maintainer>
  <license>MIT</license>

  <exec_depend>quad_config</exec_depend>
  <exec_depend>quad_model</exec_depend>
  <exec_depend>quad_world</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
