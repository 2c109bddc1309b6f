"""quad_crazyswarm: a Crazyswarm2 crazyflie_server for the simulator (`quad-fly --crazyswarm2`).

`config`: Crazyswarm2's crazyflies.yaml (pure); `vehicle`: a simulated Crazyflie with the
firmware's high-level commander (quad_crazyflie), the SE(3) controller (quad_control) and the
Crazyflie dynamics (quad_sim) on board, and a swarm of them (pure); `conversions` and `node`:
the crazyflie_server node crazyflie_py talks to; `server`: the command.
"""
