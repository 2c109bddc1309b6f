"""quad_sim: Crazyflie rigid-body dynamics (pure core) and the simulator node."""
