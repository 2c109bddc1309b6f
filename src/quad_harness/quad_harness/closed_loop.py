"""Closed-loop flight in pure Python: the quad_sim simulator driven by the SE3 controller.

The same loop as the ROS lock-step (state at t -> command -> step to t + dt with the command
held) without messages, for the closed-loop tests and benchmarks/closed_loop.py.
"""
from __future__ import annotations

import dataclasses
import math
import typing

import numpy as np

from quad_control.controller import SE3Controller
from quad_model.flat_outputs import FlatOutputs
from quad_sim.simulator import QuadrotorSimulator

# A reference: the flat outputs for sim time t [s], e.g. TrajectoryEvaluator.at.
Reference = typing.Callable[[float], FlatOutputs]


@dataclasses.dataclass(frozen=True)
class FlightLog:
    """One sample per control period, taken when the command was computed.

    times [s] (n,); positions, desired_positions [m] (n, 3); orientations (n, 4) x y z w;
    rotor_speed_commands [rad/s] (n, 4); saturated (n,) the mixer reduced the demand;
    force_limited (n,) the controller limited the desired force (max_tilt, maximum thrust);
    crashed: the simulator reported a crash (the flight stopped there).
    """

    times: np.ndarray
    positions: np.ndarray
    desired_positions: np.ndarray
    orientations: np.ndarray
    rotor_speed_commands: np.ndarray
    saturated: np.ndarray
    force_limited: np.ndarray
    crashed: bool

    @property
    def position_errors(self) -> np.ndarray:
        """[m] (n,) |p - p_d| per sample."""
        return np.linalg.norm(self.positions - self.desired_positions, axis=1)

    def position_error_rms(self, since: float = -math.inf) -> float:
        """[m] RMS of |p - p_d| over the samples at t >= since."""
        errors = self.position_errors[self.times >= since]
        return float(np.sqrt(np.mean(errors ** 2))) if errors.size else 0.0

    def position_error_max(self, since: float = -math.inf) -> float:
        """[m] max of |p - p_d| over the samples at t >= since."""
        errors = self.position_errors[self.times >= since]
        return float(errors.max()) if errors.size else 0.0

    def tilt_angles(self) -> np.ndarray:
        """[rad] (n,) angle between body z and world z."""
        x, y = self.orientations[:, 0], self.orientations[:, 1]
        return np.arccos(np.clip(1.0 - 2.0 * (x * x + y * y), -1.0, 1.0))


def flight_periods(duration: float, control_rate_hz: float) -> tuple[float, int]:
    """(control period [s], number of periods) of a flight of `duration` [s]; ValueError naming
    the argument that is not a finite number > 0."""
    if not (math.isfinite(duration) and duration > 0):
        raise ValueError(f'duration must be a finite number > 0, got {duration!r}')
    if not (math.isfinite(control_rate_hz) and control_rate_hz > 0):
        raise ValueError(f'control_rate_hz must be a finite number > 0, got {control_rate_hz!r}')
    return 1.0 / control_rate_hz, int(round(duration * control_rate_hz))


def fly(simulator: QuadrotorSimulator, controller: SE3Controller, reference: Reference,
        duration: float, control_rate_hz: float = 500.0, wind=None) -> FlightLog:
    """Run `duration` [s] of closed-loop flight from the simulator's current state, the
    controller's stateful step at every period; `wind` (a quad_sim.wind.Wind at this control
    period, None: calm) gives the wind of each period."""
    period, steps = flight_periods(duration, control_rate_hz)
    times, positions, desired, orientations, commands = [], [], [], [], []
    saturated, limited = [], []
    crashed = False
    for _ in range(steps):
        time = simulator.time
        # The 13-float accessor: building a VehicleState would cost more than the physics.
        body = simulator.rigid_body
        position, orientation = body[0:3], body[6:10]
        target = reference(time)
        output = controller.compute_motion(position, body[3:6], orientation, body[10:13],
                                           target, time)
        times.append(time)
        positions.append(position)
        desired.append(target.position)
        orientations.append(orientation)
        commands.append(output.rotor_speeds)
        saturated.append(output.saturated)
        limited.append(output.force_limited)
        air = wind.advance() if wind is not None else (0.0, 0.0, 0.0)
        if simulator.step(output.rotor_speeds, period, air).crashed:
            crashed = True
            break
    return FlightLog(np.array(times), np.array(positions), np.array(desired),
                     np.array(orientations), np.array(commands), np.array(saturated, dtype=bool),
                     np.array(limited, dtype=bool), crashed)
