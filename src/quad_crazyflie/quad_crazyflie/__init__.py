"""quad_crazyflie: the Crazyflie's firmware side of a trajectory (pure: numpy and quad_model, no
ROS).

`memory`: the high-level commander's trajectory memory (4096 bytes, 132-byte float32 poly4d
pieces, at most 31) and the packing cflib's TrajectoryMemory writes; `pptraj`: the firmware's
float32 evaluation of piecewise polynomials (pptraj.c: piece-local time, Horner); `export`: a
trajectory as a Crazyflie flies it (the uav_trajectories CSV, the raw upload, the report of
pieces, bytes and float32 error); `planner`: the firmware's 7th-order rest-to-rest plans
(takeoff, land, go_to); `commander`: the high-level commander, steppable by a simulator.
"""
