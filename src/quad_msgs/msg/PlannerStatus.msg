# Outcome of one planning request of quad_planner (/planner/status, latched).
#
# header.stamp    when the request finished, on the planner's clock. header.frame_id "map".

std_msgs/Header header

uint8 IDLE=0       # no request yet (the map is loaded)
uint8 PLANNING=1   # a request is being searched
uint8 SUCCEEDED=2  # /planned_path holds the result
uint8 FAILED=3     # error_code and message say why; the node waits for the next goal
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
uint8 error_code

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
