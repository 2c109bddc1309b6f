"""Which trajectory is in force when: the schedule every node of the graph keeps (pure: no ROS).

A replan takes over at its switch time t_s: a trajectory is in force from its start time until
the next one's start. Adding a trajectory that starts at s drops the ones that start at or after
s (they were planned before it and would start later), so the controller, the planner, the
trajectory server and the flight report, applying the same additions in the same order, agree
on the reference at any time. After its end the last trajectory in force holds its end point.
"""
from __future__ import annotations

import bisect
import math
import typing

from quad_model.flat_outputs import FlatOutputs, TrajectoryEvaluator
from quad_model.polynomial import PiecewisePolynomial


class ScheduledTrajectory:
    """A trajectory with its start time [s] on the graph's (sim) clock and the stamp [ns] of the
    message that brought it (its identity across the graph)."""

    def __init__(self, trajectory: PiecewisePolynomial, start_time: float,
                 stamp_ns: typing.Optional[int] = None):
        if not math.isfinite(start_time):
            raise ValueError(f'trajectory start time must be finite, got {start_time!r}')
        self.trajectory = trajectory
        self.evaluator = TrajectoryEvaluator(trajectory)
        self.start_time = float(start_time)
        self.end_time = self.start_time + self.evaluator.duration
        self.final_reference = self.evaluator.end()
        self.stamp_ns = round(self.start_time * 1e9) if stamp_ns is None else int(stamp_ns)

    def reference_at(self, t: float) -> FlatOutputs:
        """Its reference at time t [s]: tracking inside its span, holding its end after it."""
        if t > self.end_time:
            return self.final_reference
        return self.evaluator.at(t - self.start_time)


class TrajectorySchedule:
    """The trajectories in force one after another; `in_force(t)` answers which."""

    def __init__(self):
        self._entries: list = []
        self._starts: list = []

    def __len__(self) -> int:
        return len(self._entries)

    def __iter__(self):
        return iter(self._entries)

    @property
    def latest(self) -> typing.Optional[ScheduledTrajectory]:
        """The last trajectory added and not superseded."""
        return self._entries[-1] if self._entries else None

    def add(self, trajectory: PiecewisePolynomial, start_time: float,
            stamp_ns: typing.Optional[int] = None) -> ScheduledTrajectory:
        """Put `trajectory` in force from `start_time` [s]; those starting then or later go."""
        entry = ScheduledTrajectory(trajectory, start_time, stamp_ns)
        keep = bisect.bisect_left(self._starts, entry.start_time)
        self._entries[keep:] = [entry]
        self._starts[keep:] = [entry.start_time]
        return entry

    def remove(self, stamp_ns: int) -> bool:
        """Forget the trajectory of message stamp `stamp_ns` (one the controller dropped)."""
        for index, entry in enumerate(self._entries):
            if entry.stamp_ns == stamp_ns:
                del self._entries[index], self._starts[index]
                return True
        return False

    def move(self, stamp_ns: int, start_time: float) -> bool:
        """Put the trajectory of message stamp `stamp_ns` in force from `start_time` [s] instead
        (a late one the controller started on arrival), as add() would; False if unknown."""
        for entry in self._entries:
            if entry.stamp_ns == stamp_ns:
                if entry.start_time != start_time:
                    self.remove(stamp_ns)
                    self.add(entry.trajectory, start_time, stamp_ns)
                return True
        return False

    def in_force(self, t: float) -> typing.Optional[ScheduledTrajectory]:
        """The trajectory in force at time t [s] (the latest started by then), or None."""
        index = bisect.bisect_right(self._starts, t) - 1
        return self._entries[index] if index >= 0 else None

    def reference_at(self, t: float) -> typing.Optional[FlatOutputs]:
        """The reference at time t [s], or None before the first trajectory starts."""
        entry = self.in_force(t)
        return None if entry is None else entry.reference_at(t)

    def forget_before(self, t: float, keep: int = 0) -> None:
        """Drop the trajectories that were superseded before time t [s] (bounded memory), but
        the last `keep` of them."""
        index = bisect.bisect_right(self._starts, t) - 1 - keep
        if index > 0:
            del self._entries[:index], self._starts[:index]
