# quad_control parameters for odometry as noisy as rotorpy's motion capture (quad-fly
# --odom-noise mocap applies this file after the vehicle's gains, before --params). Its velocity
# noise, 5e-3 m/s/sqrt(Hz) (7.9 cm/s a sample at 500 Hz), is more than the disturbance observer
# of the shipped gains can differentiate: over the ~20 ms its 50 rad/s look at, the noise is
# ~1 m/s^2, twice a 2 m/s gust's drag, and the estimate's rate fed forward as jerk multiplied
# the rotor-command jitter by 4.6 (docs/realism.md). A slow observer without the rate keeps the
# jitter within 3 % of the observer-off law's and still halves the error in Dryden gusts.
quad_control:
  ros__parameters:
    disturbance_observer_bandwidth: 15.0   # [rad/s] w of H(s) (docs/realism.md's noise sweep)
    disturbance_rate_feedforward: false
