"""The trajectories in force as the controller flies them, kept by every node that plans from
the reference (the planner, the trajectory server) and by quad-fly's report.

Each /trajectory is in force from its stamp, its switch time; /control/status says when the
controller started one later (one that came late while the vehicle was at rest starts on
arrival) and which it dropped (late while moving, or not continuing the reference). Following
both, every node's schedule gives the reference the controller flies.
"""
from __future__ import annotations

import typing

from quad_msgs.msg import ControlStatus, PolynomialTrajectory

from quad_common.stamps import stamp_to_nanoseconds
from quad_common.trajectories import trajectory_from_msg
from quad_model.schedule import TrajectorySchedule


class FlownSchedule:
    """A TrajectorySchedule fed by /trajectory and corrected by /control/status, in whichever
    order the two topics deliver (a status may name a trajectory not received yet)."""

    PENDING_KEPT = 8  # corrections kept for trajectories still to come

    def __init__(self):
        self.schedule = TrajectorySchedule()
        self._dropped = 0  # the controller's count of dropped trajectories
        self._starts: dict = {}    # stamp [ns] -> [s] start, for trajectories to come
        self._drops: set = set()   # stamps [ns] dropped before they came here

    def add(self, msg: PolynomialTrajectory) -> int:
        """Schedule a trajectory message from its stamp (or the start the controller reported
        for it); its stamp [ns]. TrajectoryMessageError for a malformed one (nothing changes)."""
        trajectory = trajectory_from_msg(msg)
        stamp_ns = stamp_to_nanoseconds(msg.header.stamp)
        if stamp_ns in self._drops:
            return stamp_ns
        self.schedule.add(trajectory, self._starts.pop(stamp_ns, stamp_ns * 1e-9), stamp_ns)
        return stamp_ns

    def follow(self, msg: ControlStatus) -> typing.Optional[int]:
        """Apply the controller's status: the start it gave the last trajectory it accepted,
        and its latest drop. Returns the stamp [ns] of a trajectory it newly dropped (None)."""
        accepted = stamp_to_nanoseconds(msg.accepted_stamp)
        if accepted and not self.schedule.move(accepted, msg.accepted_start_s):
            self._keep(self._starts, accepted, msg.accepted_start_s)
        if msg.dropped_trajectories == self._dropped:
            return None
        self._dropped = msg.dropped_trajectories
        dropped = stamp_to_nanoseconds(msg.last_dropped_stamp)
        self.discard(dropped)
        return dropped

    def forget_before(self, t: float) -> None:
        """Bounded memory: forget what was superseded before time t [s], except the trajectory
        before the one in force. That one is in force again if the controller drops the one
        after it (a trajectory that came late): the controller's status says so only later."""
        self.schedule.forget_before(t, keep=1)

    def discard(self, stamp_ns: int) -> None:
        """The trajectory stamped `stamp_ns` [ns] will not be flown (the controller dropped it,
        or the trajectory server reports it late): out of the schedule, now or when it comes.
        A node learning this from /trajectory/status before /control/status plans from the
        same reference as the others."""
        if not self.schedule.remove(stamp_ns):
            self._drops = set(sorted(self._drops | {stamp_ns})[-self.PENDING_KEPT:])

    def _keep(self, pending: dict, stamp_ns: int, start_s: float) -> None:
        pending[stamp_ns] = start_s
        for old in sorted(pending)[:-self.PENDING_KEPT]:
            del pending[old]
