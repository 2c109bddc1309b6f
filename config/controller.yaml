# Parameters of the quad_control node (quad-controller-node), ROS 2 --params-file format:
#   quad-controller-node --ros-args --params-file config/controller.yaml
# Every key is a field of quad_control.config.ControllerGains or ControllerNodeConfig (units and
# meaning there); per-axis lists are x, y, z (world frame for position, body frame for attitude).
# Gains: translational poles ~4 rad/s (x, y) and ~5.5 rad/s (z), attitude 25 rad/s (roll, pitch)
# and 10 rad/s (yaw), damping 0.9, for the lag-free 'meam620' vehicle. For the 'crazyflie' preset
# with its 72 ms motor lag, config/controller_crazyflie.yaml holds the gains (quad-fly --vehicle
# crazyflie applies it; see quad_control/config.py); tests/quad_control/test_stability.py checks
# both.
quad_control:
  ros__parameters:
    law: geometric                   # 'geometric' (Lee 2010 + feed-forward) or 'seed' (eq. (15))
    position_gain: [16.0, 16.0, 30.0]      # [1/s^2] K_p, mass-normalised
    velocity_gain: [7.2, 7.2, 10.0]        # [1/s]   K_v, mass-normalised
    attitude_gain: [625.0, 625.0, 100.0]   # [1/s^2] K_R, inertia-scaled (geometric law)
    angular_rate_gain: [45.0, 45.0, 18.0]  # [1/s]   K_w, inertia-scaled (geometric law)
    seed_attitude_gain: [8.9375e-3, 8.9375e-3, 2.89e-3]     # [N m] K_R of the seed law
    seed_angular_rate_gain: [6.435e-4, 6.435e-4, 5.202e-4]  # [N m s/rad] K_w of the seed law
    max_tilt: 1.0472           # [rad] (60 deg) largest tilt of the desired thrust axis
    min_force_norm: 1.0e-3     # [m/s^2] below: keep the current thrust axis (free fall)
    min_heading_norm: 1.0e-3   # [-] below |b3_d x c1|: heading from the current body x axis
    # Terms for a real vehicle (sources in quad_control/config.py; each a no-op where the
    # vehicle lacks what it compensates):
    integral: true                   # disturbance estimate d = K_i * integral of e_p
    integral_gain: [12.0, 12.0, 30.0]      # [1/s^3] K_i: slowest PID pole -1.7 rad/s
    integral_limit: [3.0, 3.0, 3.0]        # [m/s^2] bound of d per axis (anti-windup)
    integral_error_band: 0.1         # [m] integrate only while |e_p| is below (anti-windup)
    drag_compensation: true          # rotor-drag feed-forward (Faessler et al. 2018)
    motor_lag_compensation: true     # feed-forward taken one motor time constant ahead
    vehicle: meam620           # preset (config/vehicles/) or vehicle file; = the simulated one
    require_vehicle_description: true  # command only once /vehicle_description came and matches
    switch_tolerance_m: 0.01   # [m] a trajectory starts this close to the reference at its switch
    switch_tolerance_mps: 0.05 # [m/s] and this close in velocity, else it is dropped
    map_frame: map
    base_frame: base_link
    status_period_s: 1.0       # [s] sim time between periodic /control/status messages
    reference_marker_rate_hz: 50.0  # [Hz of sim time] /reference_marker for viewers; 0 = none
    view_rate_hz: 50.0         # [Hz of sim time] copies for viewers (/_view/...); 0 = none
    vehicles: []               # a swarm's namespaces served, one law each; [] = global topics
    vehicle_presets: []        # each of vehicles' preset or file; [] = `vehicle` for all
