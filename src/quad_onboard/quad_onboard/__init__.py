"""Control on board: every vehicle's SE(3) law inside the swarm simulator's step (issue 17).

`laws` is the pure composition (no rclpy): the controller cores' reference schedules and the
compiled batch law of quad_control.kernels for every vehicle at once; `node` runs quad_sim's
simulator node with it injected (console script quad-onboard-node).
"""
