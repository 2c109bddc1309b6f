# The shipped configuration as an ament package: colcon installs every parameter file, vehicle,
# world and layout of this directory to share/quadflight_config/, where quad_config.paths finds
# them through the ament index when the code does not run from a checkout.
cmake_minimum_required(VERSION 3.8)
project(quadflight_config NONE)

find_package(ament_cmake REQUIRED)

install(DIRECTORY ./ DESTINATION share/${PROJECT_NAME}
  FILES_MATCHING PATTERN "*.yaml" PATTERN "*.json")

ament_package()
