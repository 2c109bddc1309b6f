# Tracking error of the controller at one control step: actual minus desired.
#
# header.stamp    the stamp of the /odom message the error was computed from (the same stamp as
#                 the /reference and /cmd_rotor_speeds it pairs with).
# header.frame_id "map": position and velocity errors are in the world frame.

std_msgs/Header header

geometry_msgs/Vector3 position_error          # [m], world frame
geometry_msgs/Vector3 velocity_error          # [m/s], world frame
geometry_msgs/Vector3 attitude_error          # [rad], e_R = vee(R_d^T R - R^T R_d) / 2, body frame
geometry_msgs/Vector3 angular_velocity_error  # [rad/s], body frame
float64 position_error_norm                   # [m], |position_error|
