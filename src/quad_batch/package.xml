<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>quad_batch</name>
  <version>0.1.0</version>
  <description>Batches of quad-fly missions on Ray (local or a cluster), with a table and a summary of their outcomes, and a core engine that flies the pure cores without ROS.</description>
  <maintainer email="dev@quadflight.example.org">quadflight developers</maintainer>
  <license>MIT</license>

  <exec_depend>quad_bringup</exec_depend>
  <exec_depend>quad_common</exec_depend>
  <exec_depend>quad_config</exec_depend>
  <exec_depend>quad_control</exec_depend>
  <exec_depend>quad_harness</exec_depend>
  <exec_depend>quad_model</exec_depend>
  <exec_depend>quad_planner</exec_depend>
  <exec_depend>quad_sim</exec_depend>
  <exec_depend>quad_trajectory</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-pyarrow</exec_depend>
  <exec_depend>python3-ray</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
