# Parameters of the quad_sim node (quad-sim-node), ROS 2 --params-file format:
#   quad-sim-node --ros-args --params-file config/sim.yaml
# Every key is a field of quad_sim.config.SimNodeConfig, quad_sim.wind.WindConfig or
# quad_sim.sensors.OdometryNoiseConfig (units and meaning there); the values below are their
# defaults. The vehicle constants are not here but in config/vehicles/*.yaml; the sim
# publishes its vehicle on /vehicle_description for the other nodes to check against.
quad_sim:
  ros__parameters:
    control_rate_hz: 500.0     # [Hz] /odom rate; one lock-step round trip per period
    physics_rate_hz: 1000.0    # [Hz] RK4 sub-steps (the seed: 1 kHz)
    clock_rate_hz: 100.0       # [Hz of sim time] /clock rate; >= control_rate_hz: every period
    mode: lock_step            # lock_step (deterministic, as fast as the graph allows) | real_time
    real_time_factor: 1.0      # [-] real_time mode: sim seconds per wall second
    wait_for_controller: true  # no step before someone subscribes /odom and publishes commands
    initial_position: []       # [m] x, y, z; [] = the world file's start (else origin, floor)
    initial_yaw: 0.0           # [rad]
    start_hovering: true       # rotors start at the hover speed when airborne (motor lag)
    world_file: ''             # world JSON file or shipped name (default, ...); '' = floor z = 0 only
    vehicle: meam620           # preset (config/vehicles/: meam620, crazyflie) or vehicle file
    motor_lag: true            # model the vehicle's motor lag, if it has one
    drag: true                 # model the vehicle's aerodynamics (rotor and frame drag), if any
    ground: true               # the floor stops a descent
    status_period_s: 1.0       # [s] /sim/status period besides every change
    wind_rate_hz: 50.0         # [Hz of sim time] /sim/wind rate
    # The wind (quad_sim.wind.WindConfig; quad-fly --wind-speed, --turbulence, --seed):
    wind_speed: [0.0, 0.0, 0.0]     # [m/s] mean wind, world frame
    turbulence: 0.0                 # [m/s] Dryden sigma_u = sigma_v (MIL-HDBK-1797); 0 = none
    turbulence_altitude: 2.0        # [m] altitude of the Dryden length scales (>= 10 ft used)
    turbulence_min_airspeed: 1.0    # [m/s] least speed of the turbulence past the vehicle
    seed: 0                         # turbulence and odometry noise
    # Odometry noise and latency on /odom (quad_sim.sensors.OdometryNoiseConfig; quad-fly
    # --odom-noise mocap sets rotorpy's MotionCapture densities); /sim/ground_truth is exact:
    position_noise_density: 0.0          # [m/sqrt(Hz)]
    attitude_noise_density: 0.0          # [rad/sqrt(Hz)]
    velocity_noise_density: 0.0          # [m/s/sqrt(Hz)]
    angular_velocity_noise_density: 0.0  # [rad/s/sqrt(Hz)]
    latency_periods: 0                   # [control periods]
    tf_rate_hz: 100.0          # [Hz of sim time] map -> base_link on /tf; 0 = none
    flown_path_rate_hz: 10.0   # [Hz of sim time] poses per second of /flown_path; 0 = none
    flown_path_publish_rate_hz: 2.0  # [Hz of sim time] /flown_path republished
    flown_path_duration_s: 300.0     # [s of sim time] the newest poses kept in /flown_path
    view_rate_hz: 50.0         # [Hz of sim time] copies for viewers: /_view/odom, ...; 0 = none
    # The vehicle's failsafe (quad_sim.failsafe.FailsafeConfig), after the Crazyflie's commander
    # watchdog (crazyflie-firmware supervisor.c: COMMANDER_WDT_TIMEOUT_STABILIZE, _SHUTDOWN):
    command_timeout_s: 0.5     # [s] real_time: no command this long (sim time): level at hover
                               #   thrust; lock_step: republish the waiting state (wall time)
    motor_stop_timeout_s: 2.0  # [s of sim time] real_time: no command this long: motors stopped
    levelling_frequency_rad_s: 10.0  # [rad/s] the failsafe's attitude law (PD) natural frequency
    levelling_damping: 1.0     # [-] its damping ratio
