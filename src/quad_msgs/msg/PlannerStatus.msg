# Outcome of one planning request of quad_planner (/planner/status, latched), or of a world
# update.
#
# header.stamp    when the request finished, on the planner's clock. header.frame_id "map".
#
# Every goal replaces the current one and is planned from the current reference at the switch
# time t_s (switch_time, the stamp of the /planned_path it produces); a bad new goal is refused
# (FAILED) and the vehicle keeps its trajectory. When no path to the current goal remains after
# a world update, the state is BLOCKED: the vehicle brakes to a hover, and the planner tries again
# on every later update.

std_msgs/Header header

uint8 IDLE=0       # no request yet (the map is loaded)
uint8 PLANNING=1   # a request is being searched
uint8 SUCCEEDED=2  # /planned_path holds the result
uint8 FAILED=3     # error_code and message say why; the node waits for the next goal
uint8 BLOCKED=4    # no path remains to the current goal: braking to a hover until the map changes
uint8 UPDATED=5    # a world update was applied (world_version) and needs no new plan: what is in
                   # force stays clear of it, or no goal is being flown
uint8 state

uint8 ERROR_NONE=0
uint8 ERROR_INVALID_GOAL=1           # NaN/inf coordinates or a frame other than the map frame
uint8 ERROR_NO_ODOMETRY=2            # a goal arrived before any /odom gave the start
uint8 ERROR_START_OUT_OF_BOUNDS=3
uint8 ERROR_START_OCCUPIED=4         # inside an obstacle inflated by the margin
uint8 ERROR_GOAL_OUT_OF_BOUNDS=5
uint8 ERROR_GOAL_OCCUPIED=6          # inside an obstacle inflated by the margin
uint8 ERROR_UNREACHABLE=7            # no collision-free grid path joins start and goal
uint8 ERROR_INTERNAL=8
uint8 ERROR_INVALID_UPDATE=9         # a /world_updates message that cannot be applied
uint8 ERROR_LATE=10                  # every attempt missed its switch time: the old plan goes on
uint8 error_code

uint8 TRIGGER_GOAL=0     # a new goal
uint8 TRIGGER_MAP=1      # a world update touched the rest of the trajectory (or freed a path)
uint8 TRIGGER_RETRY=2    # the previous attempt missed its switch time
uint8 TRIGGER_SERVICE=3  # a GetPlan request (answered, not flown)
uint8 trigger

builtin_interfaces/Time switch_time  # t_s: when the plan takes over, on the sim clock
uint32 world_version     # world updates applied to the map
bool start_adjusted      # the start lay inside the margin: the search began at the nearest free voxel
float64 start_adjustment_m  # [m] from the start to that voxel's centre

string message  # human-readable summary or precise failure

geometry_msgs/Point start  # [m] map frame
geometry_msgs/Point goal   # [m] map frame

float64 map_time_s       # [s] wall time to build the occupancy map (once, at start-up)
float64 search_time_s    # [s] wall time of the A*/Dijkstra search
float64 pruning_time_s   # [s] wall time of the waypoint reduction
float64 path_length_m    # [m] length of the grid path
float64 waypoints_length_m  # [m] length of the pruned polyline
uint32 expanded_nodes    # cells expanded by the search
uint32 num_path_cells    # cells on the grid path
uint32 num_waypoints     # waypoints after pruning (what /planned_path holds)
