"""Reference trajectories of the closed-loop tests and the benchmark (the issue's flights)."""
import functools
import math

import numpy as np

from quad_config.paths import config_file
from quad_control.attitude import desired_attitude
from quad_control.config import ControllerGains, load_controller_config
from quad_model.flat_outputs import FlatOutputs
from quad_model.polynomial import PiecewisePolynomial
from quad_model.rotations import quaternion_from_rotation
from quad_model.state import VehicleState
from quad_model.vehicle import VehicleParams, load_vehicle
from quad_trajectory.builder import build_trajectory
from quad_trajectory.config import TrajectoryConfig
from quad_trajectory.minsnap import MinSnapProblem, solve_min_snap

# The flight: (0,0,0) -> (2.5,0,0) -> (2.5,5,0) -> (0,5,0) in 8 s, built by the
# trajectory server's own pipeline (min-snap, segment durations optimised at the fixed total time:
# 2.626, 2.748, 2.626 s). No feasibility stretch: the 8 s are the issue's.
SQUARE_WAYPOINTS = ((0.0, 0.0, 0.0), (2.5, 0.0, 0.0), (2.5, 5.0, 0.0), (0.0, 5.0, 0.0))
SQUARE_TIME_S = 8.0


@functools.lru_cache(maxsize=None)
def square_trajectory() -> PiecewisePolynomial:
    config = TrajectoryConfig(total_time_s=SQUARE_TIME_S, check_feasibility=False)
    return build_trajectory(np.array(SQUARE_WAYPOINTS), config).trajectory


def min_snap_through(waypoints, durations) -> PiecewisePolynomial:
    """The minimum-snap trajectory through `waypoints` with fixed segment `durations` [s], at
    rest at both ends (quad_trajectory's solver)."""
    return solve_min_snap(MinSnapProblem(np.asarray(waypoints, float)), durations).trajectory


# The 'crazyflie' preset (rotorpy's Crazyflie, with motor lag), and the gains shipped for it.
CRAZYFLIE_CONTROLLER = config_file('controller_crazyflie.yaml')


def crazyflie_vehicle_and_gains() -> tuple[VehicleParams, ControllerGains]:
    gains, node = load_controller_config(CRAZYFLIE_CONTROLLER)
    return load_vehicle(node.vehicle), gains


class Helix:
    """Climbing helix of `radius` [m] at `rate` [rad/s] about (0, 0), climbing `climb` [m/s],
    with the heading turning at `yaw_rate` [rad/s]: analytic flat outputs."""

    def __init__(self, radius=1.0, rate=1.5, climb=0.2, yaw_rate=0.5):
        self.radius, self.rate, self.climb, self.yaw_rate = radius, rate, climb, yaw_rate

    def at(self, t: float) -> FlatOutputs:
        r, w = self.radius, self.rate
        c, s = math.cos(w * t), math.sin(w * t)
        return FlatOutputs(
            position=(r * c, r * s, self.climb * t), velocity=(-r * w * s, r * w * c, self.climb),
            acceleration=(-r * w ** 2 * c, -r * w ** 2 * s, 0.0),
            jerk=(r * w ** 3 * s, -r * w ** 3 * c, 0.0),
            snap=(r * w ** 4 * c, r * w ** 4 * s, 0.0),
            yaw=self.yaw_rate * t, yaw_rate=self.yaw_rate)


def state_on(reference: FlatOutputs, params: VehicleParams) -> VehicleState:
    """The vehicle state exactly on a flat reference: position, velocity, the attitude of the
    required thrust and the body rates of its feed-forward."""
    force = tuple(a + g for a, g in zip(reference.acceleration, (0.0, 0.0, params.gravity)))
    identity = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    desired = desired_attitude(force, reference.jerk, reference.snap, reference.yaw,
                               reference.yaw_rate, reference.yaw_acceleration, identity,
                               1e-3, 1e-3)
    # Rotor speeds at hover so that a motor-lag model starts near the needed thrust.
    return VehicleState(position=reference.position, velocity=reference.velocity,
                        orientation=quaternion_from_rotation(desired.rotation),
                        angular_velocity=desired.angular_velocity,
                        rotor_speeds=[params.hover_rotor_speed] * 4)


__all__ = ['Helix', 'CRAZYFLIE_CONTROLLER', 'SQUARE_TIME_S', 'SQUARE_WAYPOINTS',
           'min_snap_through', 'crazyflie_vehicle_and_gains', 'square_trajectory', 'state_on']
