"""What a mission did, as the orchestrator saw it (no rclpy): its goals, its scripted events and
the replans of the graph, in the form the report writes them.

The monitor fills these from the graph's status topics; they never trust a message further than
its fields checked here, so that any message another node puts on the graph leaves the record
intact.
"""
from __future__ import annotations

import dataclasses
import enum
import typing

import numpy as np


class Outcome(str, enum.Enum):
    """What became of a goal."""

    PENDING = 'pending'      # queued, or sent and not yet answered
    FLYING = 'flying'        # planned: the graph flies it
    REACHED = 'reached'      # the vehicle settled at it
    REFUSED = 'refused'      # the planner or the trajectory server refused it (see reason)
    REPLACED = 'replaced'    # a newer goal took over before it was reached
    BLOCKED = 'blocked'      # no path remained: the vehicle braked to a hover
    FAILED = 'failed'        # flown, but the vehicle did not settle at it


@dataclasses.dataclass(eq=False)
class GoalRecord:
    """One goal of the mission, or one another node sent; compared by identity."""

    position: np.ndarray
    """[m] (3,), as received (a refused goal may hold NaN)"""
    source: str
    """'mission' (--goal, the world file), 'event' (the world file's events) or 'graph'"""
    sent_ns: typing.Optional[int] = None
    """[ns] sim time quad-fly sent it, or the planner first answered it"""
    sent_wall_s: typing.Optional[float] = None
    """[s] time.monotonic() then"""
    outcome: Outcome = Outcome.PENDING
    reason: str = ''
    switch_ns: typing.Optional[int] = None
    """[ns] the switch time of its first plan"""
    reached_ns: typing.Optional[int] = None
    hovering: bool = False
    """blocked, and come to a hover"""

    def matches(self, position) -> bool:
        return bool(np.allclose(self.position, position, rtol=0.0, atol=1e-9))

    def describe(self) -> str:
        return '(' + ', '.join(f'{v:g}' for v in self.position) + ')'

    def as_dict(self) -> dict:
        return {'position': _finite_or_none(self.position), 'source': self.source,
                'sent_time_s': _seconds(self.sent_ns), 'outcome': self.outcome.value,
                'reason': self.reason, 'reached_time_s': _seconds(self.reached_ns)}


@dataclasses.dataclass
class EventRecord:
    index: int
    time_s: float
    description: str
    published_ns: typing.Optional[int] = None
    outcome: str = 'pending'
    """'pending' (not due yet), 'published', then for a world update 'applied' or 'refused:
    <why>' (the planner's answer)"""

    def as_dict(self) -> dict:
        return {'index': self.index, 'time_s': self.time_s, 'description': self.description,
                'published_time_s': _seconds(self.published_ns), 'outcome': self.outcome}


@dataclasses.dataclass
class ReplanRecord:
    """One plan the graph flew or tried to, from its trigger to the trajectory in force."""

    trigger: str
    """'goal', 'map', 'retry'"""
    trigger_ns: int
    """[ns] sim time of the trigger (when quad-fly published it, or the planner answered)"""
    trigger_wall_s: float
    """[s] time.monotonic() of the trigger"""
    switch_ns: int
    """[ns] the switch time t_s, the plan's identity across the graph"""
    attempt: int = 1
    answered_wall_s: typing.Optional[float] = None
    """[s] time.monotonic() when the planner's answer came"""
    search_s: float = 0.0
    """[s] wall time of the planner's search and pruning"""
    build_s: typing.Optional[float] = None
    """[s] wall time of the trajectory build"""
    in_force_wall_s: typing.Optional[float] = None
    """[s] time.monotonic() when the controller accepted it (in force from the switch time)"""
    outcome: str = 'planned'
    """'planned', 'stop' (braking: no path), 'in force', or why not ('late: ...', 'failed:
    ...', 'dropped: ...')"""
    kind: str = ''
    """what the trajectory server built: 'plan', 'hold' or 'stop'"""
    start_adjustment_m: typing.Optional[float] = None
    """[m] the start lay inside the margin: the search began this far away"""

    @property
    def latency_s(self) -> typing.Optional[float]:
        """[s] wall time from the trigger to the trajectory in force at the controller."""
        return None if self.in_force_wall_s is None else self.in_force_wall_s - self.trigger_wall_s

    def as_dict(self) -> dict:
        return {'trigger': self.trigger, 'sim_time_s': _seconds(self.trigger_ns),
                'switch_time_s': _seconds(self.switch_ns), 'attempt': self.attempt,
                'latency_s': self.latency_s,
                'planning_time_s': None if self.build_s is None else self.search_s + self.build_s,
                'kind': self.kind, 'start_adjustment_m': self.start_adjustment_m,
                'outcome': self.outcome}


def _finite_or_none(values) -> typing.Optional[list]:
    values = np.asarray(values, dtype=np.float64)
    return [round(float(v), 6) for v in values] if np.all(np.isfinite(values)) else None


def _seconds(nanoseconds) -> typing.Optional[float]:
    return None if nanoseconds is None else nanoseconds * 1e-9
