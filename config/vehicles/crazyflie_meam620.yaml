# Crazyflie 2.0 as simulated by the MEAM 620 flightsim that the seed paper used
# (flightsim/crazyflie_params.py; "k_thrust is inferred from 14.5 g thrust at 2500 rad/s,
# k_drag is mostly made up"). These are the CrazyflieParams defaults (quad_sim/params.py), written
# out so that the vehicle choice is explicit. Load with CrazyflieParams.from_yaml(path) or the
# vehicle_file parameter of quad_sim / quad_control. SI units throughout.
mass: 0.030                 # [kg]
inertia_xx: 1.43e-5         # [kg m^2]
inertia_yy: 1.43e-5         # [kg m^2]
inertia_zz: 2.89e-5         # [kg m^2]
arm_length: 0.046           # [m] centre of mass to rotor axis
thrust_coefficient: 2.3e-08     # [N/(rad/s)^2] k_F
moment_coefficient: 7.8e-11     # [N m/(rad/s)^2] k_M (flightsim "k_drag")
rotor_speed_min: 0.0        # [rad/s]
rotor_speed_max: 2500.0     # [rad/s]
rotor_layout: plus          # seed eq. (10): rotors on +x, +y, -x, -y; spins CW, CCW, CW, CCW
gravity: 9.81               # [m/s^2]
# flightsim has no motor model and no frame drag: the rotors reach their command at once.
# Enabling the simulator's motor_lag or drag with this vehicle is a configuration error.
motor_time_constant: 0.0    # [s]
drag_coefficient_xy: 0.0    # [N/(m/s)]
drag_coefficient_z: 0.0     # [N/(m/s)]
