"""How a swarm's mission goes: each vehicle's MissionProgress, and the swarm's phase from them
(no rclpy).

The swarm succeeds when every vehicle has reached its last goal, and fails as soon as one
vehicle fails (a crash, a goal it could not fly, one it did not settle at): the failure names the
vehicle. The orchestrator reads it as it reads one vehicle's MissionProgress (phase, failure,
fail, interrupt, overdue, goals), so its loop is the same for one vehicle and for N.
"""
from __future__ import annotations

import typing

from quad_bringup.mission.progress import MissionProgress, Phase

# The phases of a vehicle still flying, from the furthest from done to the nearest: the swarm's
# phase is its least advanced vehicle's.
ORDER = (Phase.STARTING, Phase.WAITING_FOR_GOAL, Phase.PLANNING, Phase.BRAKING, Phase.FLYING,
         Phase.HOVERING, Phase.SETTLING, Phase.SUCCEEDED)


class SwarmProgress:
    """The MissionProgress of every vehicle (in the world's order) and the swarm's outcome."""

    def __init__(self, vehicles: typing.Dict[str, MissionProgress]):
        self.vehicles = vehicles
        self.failure = ''
        self.failed_vehicle: typing.Optional[str] = None
        self._failed = False
        self.ignored: list = []
        self.ignored_count = 0

    @property
    def phase(self) -> Phase:
        if self._failed or self._first_failed() is not None:
            return Phase.FAILED
        return min((progress.phase for progress in self.vehicles.values()), key=ORDER.index)

    @property
    def finished(self) -> bool:
        return self.phase in (Phase.SUCCEEDED, Phase.FAILED)

    def _first_failed(self):
        """(name, progress) of the first vehicle that failed, else None; the swarm's failure
        says which."""
        for name, progress in self.vehicles.items():
            if progress.phase is Phase.FAILED:
                if not self._failed:
                    self._failed, self.failed_vehicle = True, name
                    self.failure = f'{name}: {progress.failure}'
                return name, progress
        return None

    def fail(self, reason: str) -> None:
        """The whole swarm's flight ends (a node died, a timeout, Ctrl-C)."""
        if not self.finished:
            self._failed, self.failure = True, reason

    def interrupt(self) -> bool:
        """Ctrl-C: the flight is cut short (a swarm flies its world's goals only)."""
        for progress in self.vehicles.values():
            progress.interrupt()
        self.fail('interrupted')
        return False

    def overdue(self, wall_s: float) -> str:
        """Why the graph is stuck ('' when it is not), naming the vehicle."""
        for name, progress in self.vehicles.items():
            why = progress.overdue(wall_s)
            if why:
                return f'{name}: {why}'
        return ''

    def ignore(self, what: str) -> None:
        self.ignored_count += 1
        self.ignored.append(what)

    @property
    def goals(self) -> list:
        """Every vehicle's goals, in the order they were sent (the first sent first)."""
        records = [record for progress in self.vehicles.values() for record in progress.goals]
        return sorted(records, key=lambda r: (r.sent_wall_s is None, r.sent_wall_s or 0.0))

    @property
    def first_goal_ns(self) -> typing.Optional[int]:
        starts = [p.first_goal_ns for p in self.vehicles.values() if p.first_goal_ns is not None]
        return min(starts) if starts else None

    @property
    def crashed(self) -> bool:
        return any(progress.crashed for progress in self.vehicles.values())

    def reached(self) -> list:
        """The vehicles that reached their last goal."""
        return [name for name, progress in self.vehicles.items()
                if progress.phase is Phase.SUCCEEDED]

    def remaining(self, distances: typing.Dict[str, float]) -> typing.Optional[tuple]:
        """(name, goal number, goals, distance [m]) of the slowest vehicle still flying: the
        farthest from its current goal (`distances`, name -> [m]), else None."""
        flying = [(distances.get(name, float('inf')), name) for name, progress
                  in self.vehicles.items() if not progress.finished]
        if not flying:
            return None
        distance, name = max(flying)
        progress = self.vehicles[name]
        current = progress.current
        number = progress.goals.index(current) + 1 if current in progress.goals else 0
        return name, number, len(progress.goals), distance
