# Parameters of the quad_trajectory node (quad-trajectory-node), ROS 2 --params-file format:
#   quad-trajectory-node --ros-args --params-file config/trajectory.yaml
# Every key is a field of quad_trajectory.config.TrajectoryConfig (units and meaning there); the
# values are its defaults. The CLI reads the same section with
# `quad-traj --config config/trajectory.yaml`. Relative paths are from the working directory.
quad_trajectory:
  ros__parameters:
    # Segment times and limits
    total_time_s: 0.0            # [s] duration before the feasibility stretch; 0 = from the limits
    max_speed_mps: 1.5           # [m/s] sets the duration (total_time_s 0) and is enforced
    max_acceleration_mps2: 3.0   # [m/s^2] likewise
    # Min-snap problem
    solver: direct               # direct (banded KKT solve, ~20x faster) | osqp (the seed's QP)
    free_end: false              # true: velocity/acceleration/jerk free at the goal; false: stop
    merge_distance_m: 0.005      # [m] a waypoint closer than this to the previous one is merged
    # Segment-time optimisation at fixed total time (seed section 3.3)
    optimize_durations: true
    gradient: analytic           # analytic (exact) | finite-difference (the seed's)
    min_segment_duration_s: 0.02     # [s] lower bound of every segment duration
    step_tolerance_s: 0.0001     # [s] stop when no segment duration moves by more than this
    max_iterations: 100
    time_budget_s: 0.03          # [s] wall-time budget; the best times so far are kept
    initial_step_fraction: 0.1   # first trial step: at most this fraction of the mean time
    sufficient_decrease: 0.0001  # Armijo constant
    backtracking_factor: 0.5     # line-search step shrink factor
    max_backtracks: 30
    finite_difference_step: 1.0e-05  # relative to the shortest segment duration
    # Feasibility (uniform time stretch until the limits hold)
    check_feasibility: true
    thrust_fraction: 0.8         # share of the maximum collective thrust for the feed-forward
    rotor_speed_fraction: 0.9    # share of the maximum rotor speed for the feed-forward
    feasibility_samples_per_segment: 64
    scale_tolerance: 0.001       # relative resolution of the stretch's bisection
    max_time_scale: 100.0        # largest stretch tried before reporting ERROR_INFEASIBLE
    # Collision check and repair against the inflated map
    collision_sample_fraction: 0.25  # [voxels] sample spacing along the path
    max_repair_rounds: 8         # midpoint-insertion rounds before reporting ERROR_COLLISION
    collision_check: true        # against the planner's /occupancy_map (its resolution, margin)
    vehicle: meam620             # preset or vehicle file for the limits; = the simulated one
    # Node
    start_delay_s: 0.5           # [s] /trajectory starts this long after it is published
    path_sample_step_s: 0.05     # [s] time step of the /trajectory_path samples
    recovery_wait_s: 1.0         # [s] wall: a path waits for /control/status at start-up (restart)
    map_wait_s: 10.0             # [s] wall: a path waits for /occupancy_map when it came first
    vehicles: []                 # a swarm's namespaces (cf1, ...); [] = one vehicle, global topics
    deconfliction: true          # a swarm: plan the vehicles deconflicted; false: each on its own
    separation_radius_xy: 0.12   # [m] a swarm: the downwash ellipsoid kept (the world's separation)
    separation_radius_z: 0.3     # [m] likewise, along z
