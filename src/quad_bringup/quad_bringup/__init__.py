"""quad_bringup: the bring-up of the quadflight graph, in two rooms.

mission  quad-fly: the mission, the graph's launch and processes, the flight monitor, the bag
         and the report of a flight
view     quad-foxglove: the live Foxglove view of the graph and its shipped layout

The generic ROS tools (topic, record, bag) are the package quad_tools; the closed loop without
ROS is quad_harness.
"""
