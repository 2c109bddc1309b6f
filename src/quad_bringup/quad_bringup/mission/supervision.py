"""Which nodes quad-fly restarts, how often, and what it tells of each restart (no rclpy).

A planner, trajectory server or controller that dies (or hangs: its heartbeat stops) is started
again, up to `restart_limit` times each; the simulator's death ends the mission, as the world
ending would. A restart is over when the node's status comes again: its downtime runs from when
quad-fly found it dead to then, in wall time and in sim time (in lock-step the sim waits for a
controller that is down, so no sim time passes).
"""
from __future__ import annotations

import dataclasses
import typing

from quad_common import names

RESTARTABLE = (names.PLANNER_NODE, names.TRAJECTORY_NODE, names.CONTROLLER_NODE)
DEFAULT_RESTART_LIMIT = 3
# [s] wall time without a heartbeat after which a node counts as hung (and is killed, then
# restarted): a node's heartbeat runs on its own executor, so a callback that blocks it stops the
# beats; 10 s is three times the longest planning this project measured (a 100 M-voxel world,
# 3.2 s), so a long search is not taken for a hang.
DEFAULT_HANG_TIMEOUT_S = 10.0
# The status topic each node publishes (latched) at start-up: the sign that it is back.
STATUS_TOPICS = {names.PLANNER_NODE: names.PLANNER_STATUS,
                 names.TRAJECTORY_NODE: names.TRAJECTORY_STATUS,
                 names.CONTROLLER_NODE: names.CONTROL_STATUS, names.SIM_NODE: names.SIM_STATUS}


@dataclasses.dataclass
class RestartRecord:
    """One restart of one node; wall times are time.monotonic() [s], sim times [s]."""

    node: str
    reason: str
    """how it ended: 'exited with code -9', 'hung: no heartbeat for 10.1 s'"""
    died_wall_s: float
    died_sim_s: float
    pid: int
    """the new process"""
    back_wall_s: typing.Optional[float] = None
    back_sim_s: typing.Optional[float] = None

    def as_dict(self) -> dict:
        back = self.back_wall_s is not None
        return {'node': self.node, 'reason': self.reason, 'pid': self.pid,
                'died_sim_time_s': self.died_sim_s,
                'back_sim_time_s': self.back_sim_s,
                'downtime_s': self.back_wall_s - self.died_wall_s if back else None,
                'sim_time_down_s': self.back_sim_s - self.died_sim_s if back else None}


class Supervisor:
    """The restart limit and the record of every restart."""

    def __init__(self, restart_limit: int = DEFAULT_RESTART_LIMIT):
        if restart_limit < 0:
            raise ValueError(f'a restart limit must be >= 0, got {restart_limit}')
        self.restart_limit = restart_limit
        self.restarts: list = []
        self._kill_reasons: dict = {}

    def count(self, node: str) -> int:
        return sum(record.node == node for record in self.restarts)

    def may_restart(self, node: str) -> bool:
        return node in RESTARTABLE and self.count(node) < self.restart_limit

    def killed(self, node: str, reason: str) -> None:
        """quad-fly killed `node` for `reason` (a hang): its exit is told with that reason."""
        self._kill_reasons[node] = reason

    def reason(self, node: str, exit_code: int) -> str:
        return self._kill_reasons.pop(node, f'exited with code {exit_code}')

    def why_not(self, node: str, reason: str) -> str:
        """The mission's failure when `node` ended for `reason` and may not come back."""
        if node not in RESTARTABLE:
            return f'{node} {reason}'
        return (f'{node} {reason} after {self.count(node)} restarts (limit {self.restart_limit}, '
                'quad-fly --restarts)')

    def restarted(self, node: str, reason: str, wall_s: float, sim_s: float,
                  pid: int) -> RestartRecord:
        record = RestartRecord(node, reason, wall_s, sim_s, pid)
        self.restarts.append(record)
        return record

    def pending(self) -> list:
        """The restarts whose node has not said it is back yet."""
        return [record for record in self.restarts if record.back_wall_s is None]

    def back(self, record: RestartRecord, wall_s: float, sim_s: float) -> None:
        record.back_wall_s, record.back_sim_s = wall_s, sim_s


class Heartbeats:
    """When each node last beat (quad_common.heartbeat); which went silent too long."""

    def __init__(self, timeout_s: float = DEFAULT_HANG_TIMEOUT_S):
        self.timeout_s = timeout_s
        self._last: dict = {}

    def beat(self, node: str, wall_s: float) -> None:
        self._last[node] = wall_s

    def forget(self, node: str) -> None:
        """A new process of `node`: watched again once it beats."""
        self._last.pop(node, None)

    def hung(self, wall_s: float) -> list:
        """(node, silent for [s]) of every node that beat once and then not for timeout_s."""
        return [(node, wall_s - last) for node, last in self._last.items()
                if wall_s - last > self.timeout_s]
