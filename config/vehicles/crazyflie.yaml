# Preset 'crazyflie': the Crazyflie 2.x as rotorpy 3.0.0 models it
# (rotorpy/vehicles/crazyflie_params.py, which cites Forster 2015 "System Identification of the
# Crazyflie 2.0 Nano Quadrocopter" for k_eta and k_m, and Eschmann et al. 2024 for motor delays).
# Differences from 'meam620': X layout, arm 0.043 m, a ten times larger yaw-moment coefficient,
# a motor time constant, rotor aerodynamics. Fields of quad_model.vehicle.VehicleParams, SI
# units; gravity is its default (9.81 m/s^2, rotorpy's Multirotor.g).
mass: 0.03                  # [kg] 'mass'
inertia_xx: 1.43e-5         # [kg m^2] 'Ixx' (rotorpy's products of inertia are 0)
inertia_yy: 1.43e-5         # [kg m^2] 'Iyy'
inertia_zz: 2.89e-5         # [kg m^2] 'Izz'
arm_length: 0.043           # [m] 'd': rotors at d * (+-0.7071, +-0.7071, 0)
thrust_coefficient: 2.3e-08     # [N/(rad/s)^2] 'k_eta'
moment_coefficient: 7.8e-10     # [N m/(rad/s)^2] 'k_m'
rotor_speed_min: 0.0        # [rad/s] 'rotor_speed_min'
rotor_speed_max: 2500.0     # [rad/s] 'rotor_speed_max'
# rotorpy's 'rotor_pos' r1..r4: front-left, front-right, back-right, back-left, with
# 'rotor_directions' [1, -1, 1, -1] (+1: reaction moment about +z): VehicleParams' 'x' layout.
rotor_layout: x
motor_time_constant: 0.072  # [s] 'tau_m' (used when the simulator's motor_lag is on)
# Aerodynamics (rotorpy's Multirotor model, used when the simulator's drag option is on): per
# rotor i with speed w_i and hub velocity u_i relative to the air (body frame), the rotor drag
# (H force) and induced inflow H_i = -w_i diag(k_d, k_d, k_z) u_i act at the hub; the frame's
# parasitic drag -|u| diag(c_D) u at the centre of mass. Values 'k_d', 'k_z' (rotorpy, which
# cites Forster 2015 for the Crazyflie's rotor drag); rotorpy's c_Dx/y/z and its translational
# lift k_h and flapping k_flap are 0 for the Crazyflie.
rotor_drag_coefficient: 10.2506e-07      # [kg/rad] 'k_d'
induced_inflow_coefficient: 7.553e-07    # [kg/rad] 'k_z'
frame_drag_coefficient_xy: 0.0           # [kg/m] 'c_Dx', 'c_Dy'
frame_drag_coefficient_z: 0.0            # [kg/m] 'c_Dz'
