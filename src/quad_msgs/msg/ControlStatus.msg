# State of quad_control (/control/status, latched; published on every change and periodically).
#
# header.stamp    sim time of the state it describes. header.frame_id "map".

std_msgs/Header header

uint8 WAITING=0     # no odometry yet
uint8 HOVERING=1    # no trajectory: holding the first position seen
uint8 TRACKING=2    # following the trajectory
uint8 HOLDING=3     # the trajectory has ended: holding its final reference
uint8 FAULT=4       # refuses to fly (no commands): the message says why, e.g. a vehicle mismatch
uint8 state

string message

builtin_interfaces/Time trajectory_stamp  # header stamp of the /trajectory in force (0 if none)
builtin_interfaces/Time accepted_stamp    # header stamp of the last /trajectory accepted: in
                                          # force from accepted_start_s (0 if none)
float64 accepted_start_s      # [s] sim time it takes over (its stamp, or its arrival at rest)
float64 trajectory_start_s    # [s] sim time the current trajectory starts (0 if none)
float64 trajectory_end_s      # [s] sim time it ends
float64 position_error_norm   # [m] latest |p - p_d|
float64 position_error_rms    # [m] RMS of |p - p_d| over the current trajectory so far
float64 position_error_max    # [m] max of |p - p_d| over the current trajectory so far
uint64 commands               # commands published since start
uint32 saturated_commands     # commands whose rotor speeds were clipped by the mixer
uint32 dropped_trajectories   # trajectories refused: after their switch time while tracking, or
                              # not starting where the reference is at their switch time
builtin_interfaces/Time last_dropped_stamp  # the header stamp of the last one refused
