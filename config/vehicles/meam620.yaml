# Preset 'meam620': the Crazyflie 2.0 as simulated by the MEAM 620 flightsim that the seed paper
# used (flightsim/crazyflie_params.py: "k_thrust is inferred from 14.5 g thrust at 2500 rad/s,
# k_drag is mostly made up"). The ideal vehicle: no motor model and no drag, so the seed's results
# can be reproduced. Fields of quad_model.vehicle.VehicleParams, SI units; gravity is its default
# (9.81 m/s^2). Select with quad-fly --vehicle meam620 or the nodes' `vehicle` parameter.
mass: 0.030                 # [kg] flightsim 'mass'
inertia_xx: 1.43e-5         # [kg m^2] flightsim 'Ixx'
inertia_yy: 1.43e-5         # [kg m^2] flightsim 'Iyy'
inertia_zz: 2.89e-5         # [kg m^2] flightsim 'Izz'
arm_length: 0.046           # [m] flightsim 'arm_length': centre of mass to rotor axis
thrust_coefficient: 2.3e-08     # [N/(rad/s)^2] k_F, flightsim 'k_thrust'
moment_coefficient: 7.8e-11     # [N m/(rad/s)^2] k_M, flightsim 'k_drag'
rotor_speed_min: 0.0        # [rad/s] flightsim 'rotor_speed_min'
rotor_speed_max: 2500.0     # [rad/s] flightsim 'rotor_speed_max'
rotor_layout: plus          # seed eq. (10): rotors on +x, +y, -x, -y; spins CW, CCW, CW, CCW
# flightsim has no motor model and no frame drag: the rotors reach their command at once.
motor_time_constant: 0.0    # [s]
rotor_drag_coefficient: 0.0       # [kg/rad]
induced_inflow_coefficient: 0.0   # [kg/rad]
frame_drag_coefficient_xy: 0.0    # [kg/m]
frame_drag_coefficient_z: 0.0     # [kg/m]
