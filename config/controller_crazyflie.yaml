# quad_control parameters for the 'crazyflie' preset (config/vehicles/crazyflie.yaml, rotorpy's
# Crazyflie: X layout, k_M 7.8e-10, a 72 ms motor time constant that the simulator models).
# quad-fly --vehicle crazyflie applies this file after config/controller.yaml; by hand:
#   quad-sim-node --ros-args -p vehicle:=crazyflie
#   quad-controller-node --ros-args --params-file config/controller.yaml \
#       --params-file config/controller_crazyflie.yaml
# Only what differs from config/controller.yaml (the dataclass defaults) is set. The shipped
# 25 rad/s attitude loop is unstable with a 72 ms motor lag; these slower, overdamped attitude
# gains (close to rotorpy's own kp_att 310, kd_att 57) keep it stable, lightly damped
# (quad_control/config.py; tests/quad_control/test_stability.py). The integral action, the
# rotor-drag feed-forward and the motor-lag lead of config/controller.yaml act on this vehicle
# (its k_d, k_z and tau_m); docs/realism.md has what they buy.
quad_control:
  ros__parameters:
    vehicle: crazyflie
    attitude_gain: [400.0, 400.0, 100.0]   # [1/s^2] K_R, inertia-scaled
    angular_rate_gain: [50.0, 50.0, 25.0]  # [1/s]   K_w, inertia-scaled
    seed_attitude_gain: [5.72e-3, 5.72e-3, 2.89e-3]        # [N m] the same, times the inertia
    seed_angular_rate_gain: [7.15e-4, 7.15e-4, 7.225e-4]   # [N m s/rad]
    # The disturbance observer (issue 22; quad_control/disturbance.py): gusts the integral
    # action is too slow for. The defaults of its bandwidth, damping, bound and rate
    # feed-forward are the ones docs/realism.md measured on this vehicle.
    disturbance_observer: true
