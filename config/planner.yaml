# Parameters of the quad_planner node (quad-planner-node), ROS 2 --params-file format:
#   quad-planner-node --ros-args --params-file config/planner.yaml
# Every key is a field of quad_planner.config.PlannerConfig (units and meaning there). The CLI
# quad-plan takes the same options as flags. Relative paths are from the working directory. The
# planner is the one home of the map's resolution and margin: it shares the inflated map on
# /occupancy_map, and the trajectory server checks against that.
quad_planner:
  ros__parameters:
    world_file: default     # world JSON file, or a shipped world's name (config/worlds/)
    resolution: 0.0         # [m] voxel edge; 0 = the world file's "resolution", else 0.1
    margin: -1.0            # [m] obstacle inflation; negative = the world file's "margin", else 0.2
    algorithm: jps          # jps (jump point search) | astar (3-D octile) | dijkstra; same cost
    pruning: line-of-sight  # line-of-sight | every-third (the seed paper's) | none
    frame_id: map           # frame of goals, odometry, /planned_path and /world_markers
    odometry_timeout_s: 2.0 # [s] wall time a goal waits for the next /odom (its start)
    latency_budget_s: 0.05  # [s] wall time from a replan's trigger to its trajectory in force
    budget_margin: 2.0      # the budget is >= this x the slowest of the last 10 plans' wall time
    max_attempts: 3         # plans tried for a new goal when late (budget doubled each); a late
                            # replan around a changed map brakes instead
