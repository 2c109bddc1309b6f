# crazyflie_interfaces as Crazyswarm2 defines them (IMRCLab/crazyswarm2 at
# f6154e2d51791a41e6f320c1ee166f782be02a20): the msg/ and srv/ files are copies, byte for byte, so
# that the type hashes equal Crazyswarm2's and crazyflie_py talks to quad-fly --crazyswarm2
# unchanged. This build file is the project's own (no linter tests).
cmake_minimum_required(VERSION 3.8)
project(crazyflie_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/ConnectionStatistics.msg"
  "msg/ConnectionStatisticsArray.msg"
  "msg/FullState.msg"
  "msg/LogDataGeneric.msg"
  "msg/Hover.msg"
  "msg/LogBlock.msg"
  "msg/Position.msg"
  "msg/Status.msg"
  "msg/TrajectoryPolynomialPiece.msg"
  "msg/VelocityWorld.msg"
  "srv/GoTo.srv"
  "srv/Land.srv"
  "srv/NotifySetpointsStop.srv"
  "srv/SetGroupMask.srv"
  "srv/StartTrajectory.srv"
  "srv/Stop.srv"
  "srv/Takeoff.srv"
  "srv/UpdateParams.srv"
  "srv/UploadTrajectory.srv"
  "srv/RemoveLogging.srv"
  "srv/AddLogging.srv"
  "srv/Arm.srv"
  DEPENDENCIES builtin_interfaces geometry_msgs std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
