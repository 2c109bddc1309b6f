<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>crazyflie_interfaces</name>
  <version>1.0.5</version>
  <description>Crazyswarm2's crazyflie_interfaces (messages and services of the crazyflie_server), for quad-fly --crazyswarm2: the msg/ and srv/ files are copied unchanged from IMRCLab/crazyswarm2 at f6154e2d51791a41e6f320c1ee166f782be02a20 (MIT, Copyright (c) 2014 whoenig), so that their type hashes equal Crazyswarm2's; a Crazyswarm2 workspace's crazyflie_interfaces replaces it.</description>
  <maintainer email="dev@quadflight.example.org">quadflight developers</maintainer>
  <license>MIT</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>builtin_interfaces</depend>
  <depend>geometry_msgs</depend>
  <depend>std_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
