cmake_minimum_required(VERSION 3.8)
project(quad_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/PolynomialTrajectory.msg"
  "msg/RotorSpeeds.msg"
  "msg/TrackingError.msg"
  "msg/PlannerStatus.msg"
  "msg/TrajectoryStatus.msg"
  "msg/SimStatus.msg"
  "msg/ControlStatus.msg"
  "msg/OccupancyMap.msg"
  "msg/Block.msg"
  "msg/WorldUpdate.msg"
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
