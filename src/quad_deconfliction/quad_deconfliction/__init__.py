"""quad_deconfliction: swarm planning without collisions (pure: numpy, numba, quad_model and
quad_world; no ROS).

`motion`: a vehicle's reference for all time (the trajectories in force, waits and hovers);
`separation_check`: the separation of motions in space-time on the exact polynomials, with a
proven bound on what its samples miss; `lattice` and `kernels`: the space-time search on the
inflated map against the others' reserved ellipsoids; `planning`: prioritized planning with
smoothing, verification and repair, holds when no plan is found, and live replanning from a
switch time. The smoothing is the caller's (a `Smoother`: the trajectory server's min-snap
through timed waypoints), so that both node packages can call this one below them.
"""
