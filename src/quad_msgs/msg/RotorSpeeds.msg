# Angular speeds of the four rotors of a quadrotor, commanded (/cmd_rotor_speeds) or measured.
#
# header.stamp    lock-step: the stamp of the /odom message this command answers; the simulator
#                 applies it from that time until the next command (zero-order hold).
# header.frame_id "base_link".
#
# Index i is rotor i of the vehicle's rotor layout (quad_model VehicleParams.rotor_positions).
# For the default plus layout of the seed's mixer, eq. (10), in the body frame FLU:
#   rotor_speeds[0]  rotor 1, on +x (front), spins clockwise seen from above
#   rotor_speeds[1]  rotor 2, on +y (left),  spins counter-clockwise
#   rotor_speeds[2]  rotor 3, on -x (back),  spins clockwise
#   rotor_speeds[3]  rotor 4, on -y (right), spins counter-clockwise
# so that the yaw moment is k_M * (w1^2 - w2^2 + w3^2 - w4^2) about +z.
# For the X layout (rotor_layout 'x', rotorpy's Crazyflie numbering): [0] front-left (+x, +y),
# [1] front-right (+x, -y), [2] back-right (-x, -y), [3] back-left (-x, +y), spinning
# clockwise, counter-clockwise, clockwise, counter-clockwise seen from above.

std_msgs/Header header

float64[4] rotor_speeds  # [rad/s], >= 0
