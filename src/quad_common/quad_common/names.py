"""Topic, service and frame names of the node graph: the one home of the README's topic table
(docs/architecture.md draws the graph)."""

# Frames (REP-105): the world frame `map` (ENU, z up), the body frame `base_link` (FLU).
MAP_FRAME = 'map'
BASE_FRAME = 'base_link'

GOAL_POSE = '/goal_pose'
PLANNED_PATH = '/planned_path'
GRID_PATH = '/planner/grid_path'  # the full A* cell path, for RViz and the report
WORLD_MARKERS = '/world_markers'
OCCUPANCY_MAP = '/occupancy_map'  # the planner's inflated map, shared (quad_msgs/OccupancyMap)
WORLD_UPDATES = '/world_updates'  # obstacles that appear and vanish (quad_msgs/WorldUpdate)
VEHICLE_DESCRIPTION = '/vehicle_description'  # YAML of the simulated VehicleParams
TRAJECTORY = '/trajectory'
TRAJECTORY_PATH = '/trajectory_path'
ODOM = '/odom'  # what the vehicle's odometry measures (noise and latency when asked)
GROUND_TRUTH = '/sim/ground_truth'  # the simulated true state, same layout and stamps as /odom
SIM_WIND = '/sim/wind'  # geometry_msgs/Vector3Stamped, the wind applied [m/s], decimated
CMD_ROTOR_SPEEDS = '/cmd_rotor_speeds'
REFERENCE = '/reference'
TRACKING_ERROR = '/tracking_error'
CLOCK = '/clock'
PLANNER_STATUS = '/planner/status'
TRAJECTORY_STATUS = '/trajectory/status'
SIM_STATUS = '/sim/status'
CONTROL_STATUS = '/control/status'

# Node names (also the keys of their parameter YAML files in config/).
PLANNER_NODE = 'quad_planner'
TRAJECTORY_NODE = 'quad_trajectory'
CONTROLLER_NODE = 'quad_control'
SIM_NODE = 'quad_sim'
