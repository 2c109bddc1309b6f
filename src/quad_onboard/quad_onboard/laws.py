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
uploaded one, and one that comes late to a vehicle at rest starts on arrival.
"""
from __future__ import annotations

import bisect
import typing

import numpy as np

from quad_control import kernels
from quad_control.config import ControllerGains
from quad_control.controller import SE3Controller
from quad_control.reference import ReferenceSchedule
from quad_control.status import ControlMode
from quad_model.vehicle import VehicleParams

_SPEEDS = slice(kernels.ROTOR_SPEEDS, kernels.ROTOR_SPEEDS + 4)


# quad_model.flat_outputs.TrajectoryEvaluator.tables' 20 values (derivative d of axis a at
# 4 d + a, axes x, y, z, yaw) in quad_control.kernels' reference layout (18).
_REFERENCE_OF_TABLE = [4 * d + a for d in range(5) for a in range(3)] + [3, 7, 11]


class _Tables:
    """A scheduled trajectory's evaluation tables: its reference rows inside its span."""

    def __init__(self, entry):
        self.entry = entry
        self.matrices, breakpoints, _, _ = entry.evaluator.tables()
        self.breakpoints = breakpoints.tolist()
        self.exponents = np.arange(self.matrices.shape[2], dtype=np.float64)
        self.last = len(self.breakpoints) - 2

    def row(self, t: float) -> np.ndarray:
        """The reference row at t [s] from the trajectory's start, t in [0, duration]: the
        evaluator's `at`, operation for operation (the same matrix product)."""
        index = min(max(bisect.bisect_right(self.breakpoints, t) - 1, 0), self.last)
        tau = t - self.breakpoints[index]
        return (self.matrices[index] @ (tau ** self.exponents))[_REFERENCE_OF_TABLE]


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
        self._last_references = [None] * count
        self._evaluators = {}

    def __len__(self) -> int:
        return len(self.schedules)

    def submit(self, index: int, trajectory, stamp_ns: int, now_ns: int):
        """Schedule `trajectory` (a PiecewisePolynomial) for vehicle `index` from its stamp
        [ns], the switch time, or from `now_ns` when it comes after its switch time to a
        vehicle at rest (hovering or holding): joining it part-way would make the reference jump
        to where it is by now, as the controller node rules offboard. The ScheduledTrajectory."""
        schedule = self.schedules[index]
        start_ns = stamp_ns
        if now_ns > stamp_ns and schedule.mode != ControlMode.TRACKING:
            start_ns = now_ns
        return schedule.submit(trajectory, start_ns * 1e-9, stamp_ns)

    @property
    def modes(self) -> list:
        """Each vehicle's ControlMode after the last step (WAITING before any)."""
        return [schedule.mode for schedule in self.schedules]

    @property
    def outputs(self) -> np.ndarray:
        """(n, kernels.OUTPUT_SIZE) the last step's outputs (kernels' output layout)."""
        return self._outputs

    def _tables(self, entry) -> _Tables:
        tables = self._evaluators.get(id(entry))
        if tables is None or tables.entry is not entry:
            if len(self._evaluators) > 4 * len(self):
                self._evaluators.clear()  # trajectories no longer in force
            tables = self._evaluators[id(entry)] = _Tables(entry)
        return tables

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
        last = self._last_references
        for index, (schedule, body) in enumerate(zip(self.schedules, self._states.tolist())):
            entry = schedule.trajectories.in_force(t)
            if (entry is not None and entry is schedule.active
                    and entry.start_time <= t <= entry.end_time):
                # Tracking the trajectory in force (ReferenceSchedule.reference_at's case with
                # nothing to update): its row straight from the evaluator's tables, without
                # building a FlatOutputs (half the cost of a period on board).
                self._references[index] = self._tables(entry).row(t - entry.start_time)
                last[index] = None
                continue
            reference = schedule.reference_at(t, body[0:3], body[6:10])
            if reference is not last[index]:
                # A hover or a held end is the same object period after period: its row stays.
                self._references[index] = kernels.reference_row(reference)
                last[index] = reference
        self._times[:] = t
        kernels.control(self._states, self._references, self._parameters, self._integrators,
                        self._times, self._outputs)
        self.commands_computed += 1
        return self._outputs[:, _SPEEDS]
