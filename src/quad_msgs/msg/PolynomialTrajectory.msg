# A piecewise-polynomial trajectory of position (x, y, z) and yaw, as /trajectory carries it.
#
# header.stamp    the time at which the trajectory starts (t = 0 of segment 0), on the publisher's
#                 clock: sim time when quad_sim runs.
# header.frame_id the world frame the positions are in, "map" (ENU, z up).
#
# Segment i covers t in [t_i, t_i + segment_durations[i]] where t_0 = 0 and
# t_(i+1) = t_i + segment_durations[i]. Within segment i, with tau = t - t_i in seconds
# (0 <= tau <= segment_durations[i]), each axis a of x, y, z, yaw is
#
#     a(tau) = sum_{k=0}^{order} a[i * (order + 1) + k] * tau^k
#
# Coefficients are segment-major and lowest order first: coefficient k of segment i is at index
# i * (order + 1) + k, in SI units (m/s^k for x, y, z; rad/s^k for yaw). Velocity, acceleration
# and every higher derivative follow by differentiating term by term. This is the layout of
# mav_trajectory_generation's PolynomialSegment4D and of one row of the Crazyflie
# uav_trajectories CSV, flattened over segments.

std_msgs/Header header

# Polynomial order N (7 for minimum snap); every segment has N + 1 coefficients per axis.
uint32 order

# [s] Duration of each segment, all > 0; the trajectory lasts their sum.
float64[] segment_durations

# Coefficients, each of length len(segment_durations) * (order + 1), layout as above.
float64[] x    # [m, m/s, m/s^2, ...]
float64[] y    # [m, m/s, m/s^2, ...]
float64[] z    # [m, m/s, m/s^2, ...]
float64[] yaw  # [rad, rad/s, rad/s^2, ...]
