# Outcome of one trajectory build of quad_trajectory (/trajectory/status, latched).
#
# header.stamp    when the build finished, on the node's clock. header.frame_id "map".

std_msgs/Header header

uint8 IDLE=0       # no path received yet
uint8 BUILDING=1   # a path is being smoothed
uint8 SUCCEEDED=2  # /trajectory holds the result
uint8 FAILED=3     # error_code and message say why; nothing was published
uint8 state

uint8 ERROR_NONE=0
uint8 ERROR_INVALID_PATH=1   # fewer than two distinct waypoints, NaN, wrong frame
uint8 ERROR_SOLVER=2         # the min-snap problem could not be solved
uint8 ERROR_INFEASIBLE=3     # no time scaling meets the vehicle limits
uint8 ERROR_COLLISION=4      # still in collision after the allowed repair rounds
uint8 ERROR_INTERNAL=5
uint8 ERROR_NO_MAP=6         # collision checking is on, but no /occupancy_map has come yet
uint8 ERROR_VEHICLE_MISMATCH=7  # this node's vehicle differs from /vehicle_description
uint8 ERROR_LATE=8            # not ready by its switch time (or dropped by the controller as late)
uint8 error_code

uint8 KIND_PLAN=0   # through the planner's waypoints, from the reference at the switch time
uint8 KIND_HOLD=1   # to a single point (a goal at the current position) and hold there
uint8 KIND_STOP=2   # brake to a hover along the current trajectory (no path remains)
uint8 kind

builtin_interfaces/Time switch_time  # t_s: when it takes over (the /trajectory stamp)

string message

uint32 num_waypoints       # waypoints after merging near-duplicates and repair insertions
float64 total_time_s       # [s] trajectory duration
float64[] segment_times_s  # [s] per segment, after optimisation and feasibility scaling

# Integral of squared snap over the trajectory, [m^2/s^7]
float64 cost_x
float64 cost_y
float64 cost_z
float64 cost_mean          # mean over x, y, z, as the seed reports it

uint32 iterations          # time-optimisation iterations
float64 min_snap_time_s            # [s] wall time of the first min-snap solve
float64 time_optimization_time_s   # [s] wall time of the segment-time optimisation
float64 feasibility_time_s         # [s] wall time of the feasibility check and scaling
float64 repair_time_s              # [s] wall time of collision checking and repair
uint32 repair_rounds               # repair rounds that inserted waypoints

float64 time_scale     # feasibility stretch alpha >= 1 applied to all segment times (1: none)
string binding_limit   # the vehicle limit that set time_scale ("" when none was violated)
float64 max_speed_mps              # [m/s] along the final trajectory
float64 max_acceleration_mps2      # [m/s^2] along the final trajectory
