"""Topic, service and frame names of the node graph: the one home of the topic table of
docs/topics.md (docs/architecture.md draws the graph)."""

# Frames (REP-105): the world frame `map` (ENU, z up), the body frame `base_link` (FLU); `odom`
# coincides with `map` (the simulated odometry does not drift); rotor_1..rotor_4 sit at the rotor
# hubs, rotor i + 1 being entry i of quad_msgs/RotorSpeeds.
MAP_FRAME = 'map'
ODOM_FRAME = 'odom'
BASE_FRAME = 'base_link'


def rotor_frame(index: int) -> str:
    """The tf frame of rotor `index` (0-based, as in RotorSpeeds): 'rotor_1' for index 0."""
    return f'rotor_{index + 1}'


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
TF = '/tf'                  # map -> base_link (tf2_msgs/TFMessage), stamped as /odom
TF_STATIC = '/tf_static'    # map -> odom, base_link -> rotor_i (latched)
VEHICLE_MARKER = '/vehicle_marker'      # body and rotors in base_link (MarkerArray, latched)
FLOWN_PATH = '/flown_path'              # the track flown so far (nav_msgs/Path, latched)
REFERENCE_MARKER = '/reference_marker'  # the controller's reference position (Marker)
PLANNER_STATUS = '/planner/status'
TRAJECTORY_STATUS = '/trajectory/status'
SIM_STATUS = '/sim/status'
CONTROL_STATUS = '/control/status'

POSE = '/pose'  # geometry_msgs/PoseStamped of a swarm's vehicle, as Crazyswarm2 publishes it
ALL_NAMESPACE = 'all'  # Crazyswarm2's namespace of broadcasts to every vehicle


def vehicle_topic(vehicle, topic: str) -> str:
    """`topic` of one vehicle of a swarm, under its namespace as Crazyswarm2 names them:
    '/cf1/odom' for ('cf1', '/odom'); a one-vehicle world's vehicle is None and keeps the
    global name ('/odom')."""
    return topic if vehicle is None else f'/{vehicle}{topic}'


def vehicle_frame(vehicle) -> str:
    """The body frame of one vehicle of a swarm ('cf1': /tf carries map -> cf1, as
    Crazyswarm2's); base_link for a one-vehicle world (vehicle None)."""
    return BASE_FRAME if vehicle is None else vehicle


# Decimated copies of the control-rate streams, for viewers (quad_common.view_copies): the copy
# of /odom is /_view/odom. A name with a token that starts with '_' is hidden in ROS (`ros2 topic
# list`, rosbag2 and quad-record leave such topics out unless asked: quad_tools.graph.is_hidden),
# so the copies are not graph topics of their own: the Foxglove bridge shows each under its
# stream's name.
VIEW_NAMESPACE = '/_view'


def view_topic(topic: str) -> str:
    """The hidden topic of `topic`'s copy for viewers: '/_view/odom' for '/odom'."""
    return VIEW_NAMESPACE + topic


def viewed_topic(name: str):
    """The stream that `name` is the copy of ('/odom' for '/_view/odom'), else None."""
    prefix = VIEW_NAMESPACE + '/'
    return name[len(VIEW_NAMESPACE):] if name.startswith(prefix) else None


# Node names (also the keys of their parameter YAML files in config/).
PLANNER_NODE = 'quad_planner'
TRAJECTORY_NODE = 'quad_trajectory'
CONTROLLER_NODE = 'quad_control'
SIM_NODE = 'quad_sim'
