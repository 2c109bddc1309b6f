"""Every vehicle's controller on board, stepped in one compiled call (pure: no rclpy).

`OnboardLaws` is what the Crazyflie's firmware runs on each vehicle, for all of a swarm at once:
per vehicle the reference schedule of quad_control.reference (hover at the first position seen,
then each trajectory from its switch time, then its end) and the SE3Controller law with its
integral state; per control period one call of quad_control.kernels.control for every vehicle,
the same compiled law as the controller node's (rows built by SE3Controller, so the gains, the
vehicle and the mixer are those of an offboard controller of the same vehicle).

Offboard, the controller node also drops a trajectory that comes late while moving or that does
not start at the reference; on board the trajectory server's trajectory is taken as it comes
(scheduled from its stamp, the switch time), as the firmware's high-level commander takes an
uploaded one.
"""
from __future__ import annotations

import typing

import numpy as np

from quad_control import kernels
from quad_control.config import ControllerGains
from quad_control.controller import SE3Controller
from quad_control.reference import ReferenceSchedule
from quad_model.vehicle import VehicleParams

_SPEEDS = slice(kernels.ROTOR_SPEEDS, kernels.ROTOR_SPEEDS + 4)


class OnboardLaws:
    """The SE(3) law of n vehicles, each with its own VehicleParams and reference schedule."""

    def __init__(self, params: typing.Sequence[VehicleParams],
                 gains: ControllerGains = ControllerGains()):
        count = len(params)
        self.controllers = [SE3Controller(vehicle, gains) for vehicle in params]
        self.schedules = [ReferenceSchedule() for _ in params]
        self._parameters = np.array([c.parameter_row for c in self.controllers])
        self._integrators = kernels.new_integrators(count)
        self._states = np.zeros((count, kernels.STATE_SIZE))
        self._references = np.zeros((count, kernels.REFERENCE_SIZE))
        self._times = np.zeros(count)
        self._outputs = np.zeros((count, kernels.OUTPUT_SIZE))
        self.commands_computed = 0

    def __len__(self) -> int:
        return len(self.schedules)

    def submit(self, index: int, trajectory, stamp_ns: int):
        """Schedule `trajectory` (a PiecewisePolynomial) for vehicle `index` from its stamp
        [ns], the switch time: the ScheduledTrajectory."""
        return self.schedules[index].submit(trajectory, stamp_ns * 1e-9, stamp_ns)

    @property
    def modes(self) -> list:
        """Each vehicle's ControlMode after the last step (WAITING before any)."""
        return [schedule.mode for schedule in self.schedules]

    @property
    def outputs(self) -> np.ndarray:
        """(n, kernels.OUTPUT_SIZE) the last step's outputs (kernels' output layout)."""
        return self._outputs

    def position_error_norm(self, index: int) -> float:
        """[m] |p - p_d| of vehicle `index` at the last step (0 before any)."""
        error = self._outputs[index, kernels.POSITION_ERROR:kernels.POSITION_ERROR + 3]
        return float(np.linalg.norm(error))

    def commands(self, time_ns: int, rigid_bodies) -> np.ndarray:
        """(n, 4) [rad/s] every vehicle's rotor speeds at `time_ns` for its state (n rows of 13
        floats: position, velocity, quaternion x y z w, body rates): one stateful step each
        (integral action), in one compiled call. The array is reused by the next call."""
        t = time_ns * 1e-9
        self._states[:] = rigid_bodies
        for index, (schedule, body) in enumerate(zip(self.schedules, self._states.tolist())):
            reference = schedule.reference_at(t, body[0:3], body[6:10])
            self._references[index] = kernels.reference_row(reference)
        self._times[:] = t
        kernels.control(self._states, self._references, self._parameters, self._integrators,
                        self._times, self._outputs)
        self.commands_computed += 1
        return self._outputs[:, _SPEEDS]
