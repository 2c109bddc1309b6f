"""Which reference the controller follows at time t: hover, a trajectory, or its end (no rclpy).

The node's rules, kept here so they are testable without ROS:
- before any trajectory is in force: hover at the first position (and heading) seen;
- a submitted trajectory comes into force at its start time and stays until the next one's
  (quad_model.schedule: one that starts at s replaces those starting at or after s);
- during [start, start + duration]: track it; after its end: hold its final position and yaw.
"""
from __future__ import annotations

import enum

from quad_model.flat_outputs import FlatOutputs
from quad_model.polynomial import PiecewisePolynomial
from quad_model.rotations import heading_of
from quad_model.schedule import ScheduledTrajectory, TrajectorySchedule


class ControlMode(enum.IntEnum):
    """The controller's state; the values are those of quad_msgs/ControlStatus."""

    WAITING = 0   # no odometry yet
    HOVERING = 1  # no trajectory: holding the first position seen
    TRACKING = 2  # following the trajectory
    HOLDING = 3   # the trajectory has ended: holding its final reference
    FAULT = 4     # refusing to fly: no commands (a vehicle mismatch)


class ReferenceSchedule:
    """The reference for each control step; `mode` and `generation` describe the latest one."""

    def __init__(self):
        self.mode = ControlMode.WAITING
        self.trajectories = TrajectorySchedule()
        self.active: ScheduledTrajectory | None = None
        self.hover_reference: FlatOutputs | None = None
        self.generation = 0  # incremented each time another trajectory comes into force

    def submit(self, trajectory: PiecewisePolynomial, start_time: float,
               stamp_ns: int | None = None) -> ScheduledTrajectory:
        """Schedule `trajectory` from `start_time` [s] (quad_model.schedule's rule: the ones
        starting then or later are replaced)."""
        return self.trajectories.add(trajectory, start_time, stamp_ns)

    def reference_at(self, t: float, position, orientation) -> FlatOutputs:
        """The reference at time t [s] for a vehicle at `position` [m] with the unit quaternion
        `orientation` (x, y, z, w): they set the first hover point and heading."""
        entry = self.trajectories.in_force(t)
        if entry is not self.active:
            self.active = entry
            self.generation += 1
            self.trajectories.forget_before(t)
        if entry is None:
            if self.hover_reference is None:
                self.hover_reference = FlatOutputs.hover(position, heading_of(orientation))
            self.mode = ControlMode.HOVERING
            return self.hover_reference
        if t <= entry.end_time:
            self.mode = ControlMode.TRACKING
            return entry.evaluator.at(t - entry.start_time)
        self.mode = ControlMode.HOLDING
        return entry.final_reference
