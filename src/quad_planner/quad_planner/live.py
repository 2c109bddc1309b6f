"""The planner in a world that changes during the flight (pure core).

`LivePlanner` wraps a Planner with the world updates applied in stamp order (the map updated
from them), with plans that start where the reference is at the switch time even inside the
inflated margin (the vehicle skimming an obstacle that just appeared: the search starts from the
nearest free voxel, and the result says so), and with the check of the trajectories in force
against the current map that decides whether a world update calls for a replan.
"""
from __future__ import annotations

import collections
import dataclasses
import enum
import math
import time
import typing

import numpy as np

from quad_model.schedule import TrajectorySchedule
from quad_planner.errors import PlanningError, PlanningErrorCode
from quad_planner.planner import Planner, PlanResult
from quad_world.collision import DEFAULT_SPACING_FRACTION, first_collision
from quad_world.occupancy import OccupancyMap
from quad_world.updates import LiveWorld, WorldUpdate

ESCAPE_SEARCH_VOXELS = 2
"""Voxels beyond the margin searched for a free one around a start inside the margin."""


class Trigger(enum.IntEnum):
    """What started a planning request; the values are PlannerStatus's TRIGGER_*."""

    GOAL = 0      # a new goal
    MAP = 1       # a world update touched the rest of the trajectory, or may have freed a path
    RETRY = 2     # the previous attempt missed its switch time
    SERVICE = 3   # a GetPlan request: answered, not flown


@dataclasses.dataclass(frozen=True)
class PlanRequest:
    """One plan the graph is to fly: to `goal`, taking over at the switch time."""

    goal: np.ndarray
    """[m] (3,)"""
    trigger: Trigger
    switch_time_ns: int
    """[ns] sim time t_s: the /planned_path and /trajectory stamp"""
    attempt: int = 1
    """1, then 2, ... for the retries of a plan that missed its switch time"""


class SimRate:
    """Sim seconds per wall second over the last `window_s` of wall time: it turns the latency
    budget, wall time that planning takes, into sim time ahead of now."""

    def __init__(self, window_s: float = 1.0):
        self.window_s = window_s
        self._samples = collections.deque()

    def sample(self, wall_s: float, sim_s: float) -> None:
        self._samples.append((wall_s, sim_s))
        while len(self._samples) > 2 and wall_s - self._samples[0][0] > self.window_s:
            self._samples.popleft()

    @property
    def rate(self) -> float:
        """Sim seconds per wall second; 1 until the window holds some motion of both clocks."""
        if len(self._samples) < 2:
            return 1.0
        (wall_a, sim_a), (wall_b, sim_b) = self._samples[0], self._samples[-1]
        if wall_b - wall_a <= 0.0 or sim_b <= sim_a:
            return 1.0
        return (sim_b - sim_a) / (wall_b - wall_a)


class LatencyBudget:
    """[s] the wall time a plan is given from its request to its trajectory in force: the
    configured least, widened to `margin` times the slowest of the last `history` plans (from
    the request to their trajectory's arrival), so that a graph slower than the configured
    budget (a loaded machine, a large world) is not late plan after plan."""

    def __init__(self, least_s: float, margin: float, history: int = 10):
        self.least_s, self.margin = least_s, margin
        self._observed = collections.deque(maxlen=history)

    def observe(self, latency_s: float) -> None:
        self._observed.append(latency_s)

    @property
    def seconds(self) -> float:
        return max([self.least_s] + [self.margin * s for s in self._observed])


def switch_time_ns(now_ns: int, latency_budget_s: float, rate: float, attempt: int = 1) -> int:
    """[ns] t_s = now + the latency budget at the sim's rate; doubled for each retry."""
    return now_ns + round(latency_budget_s * rate * 2 ** (attempt - 1) * 1e9)


@dataclasses.dataclass(frozen=True)
class LivePlan:
    """A plan and how its start was treated."""

    result: PlanResult
    start_adjustment_m: float = 0.0
    """[m] > 0 when the start lay inside the margin: the distance to the free voxel the search
    started from (the path's second point)"""

    @property
    def start_adjusted(self) -> bool:
        return self.start_adjustment_m > 0.0


def nearest_free_point(occupancy_map: OccupancyMap, point) -> typing.Optional[np.ndarray]:
    """[m] The centre of the free voxel nearest to `point` within the margin and a few voxels,
    or None when there is none."""
    point = np.asarray(point, dtype=np.float64)
    reach = math.ceil(occupancy_map.margin / occupancy_map.resolution) + ESCAPE_SEARCH_VOXELS
    centre = occupancy_map.index_of(point)[0]
    low = np.maximum(centre - reach, 0)
    high = np.minimum(centre + reach, np.array(occupancy_map.shape) - 1)
    box = occupancy_map.occupied[low[0]:high[0] + 1, low[1]:high[1] + 1, low[2]:high[2] + 1]
    free = np.argwhere(~box) + low
    if free.size == 0:
        return None
    centres = occupancy_map.center_of(free)
    return centres[np.argmin(np.linalg.norm(centres - point, axis=1))]


def _from_true_start(result: PlanResult, start: np.ndarray) -> PlanResult:
    """`result` (searched from a free point) with the true start before its first point."""
    path = np.vstack([start, result.path])
    waypoints = np.vstack([start, result.waypoints])
    step = float(np.linalg.norm(result.path[0] - start))
    return dataclasses.replace(result, start=start.copy(), path=path, waypoints=waypoints,
                               path_length_m=result.path_length_m + step,
                               waypoints_length_m=result.waypoints_length_m + step)


class LivePlanner:
    """A Planner whose world changes by updates; see the module docstring."""

    def __init__(self, planner: Planner, spacing_fraction: float = DEFAULT_SPACING_FRACTION):
        self.planner = planner
        self.live = LiveWorld(planner.world)
        self.spacing_fraction = spacing_fraction
        self.update_time_s = 0.0
        """[s] wall time of the last map update"""

    @property
    def map(self) -> OccupancyMap:
        return self.planner.map

    @property
    def version(self) -> int:
        """World updates applied."""
        return self.live.version

    def apply(self, update: WorldUpdate) -> tuple:
        """Apply a world update to the world and the map; the blocks it added or removed.
        WorldUpdateError (nothing changed) for an update that cannot be applied."""
        began = time.perf_counter()
        world, changed = self.live.apply(update)
        self.planner.update_map(world, changed)
        self.update_time_s = time.perf_counter() - began
        return changed

    def plan(self, start, goal) -> LivePlan:
        """Waypoints from `start` to `goal` [m]; a start inside the inflated margin (but not in a
        block) is searched from the nearest free voxel (the path goes there first).
        PlanningError otherwise."""
        start = np.asarray(start, dtype=np.float64)
        grid = self.planner.map
        if (start.shape == (3,) and np.all(np.isfinite(start)) and grid.in_bounds(start)[0]
                and grid.is_occupied(start)[0]):
            if self.planner.world.block_containing(start) is not None:
                raise PlanningError(PlanningErrorCode.START_OCCUPIED,
                                    f'start {np.round(start, 3).tolist()} is inside a block')
            free = nearest_free_point(grid, start)
            if free is None:
                raise PlanningError(PlanningErrorCode.START_OCCUPIED,
                                    f'start {np.round(start, 3).tolist()} is deep inside an '
                                    'obstacle: no free voxel within the margin')
            result = self.planner.plan(free, goal)
            return LivePlan(_from_true_start(result, start),
                            float(np.linalg.norm(free - start)))
        return LivePlan(self.planner.plan(start, goal))

    def first_collision(self, schedule: TrajectorySchedule, since: float):
        """[s] (sim time) the first time at or after `since` at which the trajectories in force
        touch the current map (each only while it is in force), or None."""
        entries = list(schedule)
        for index, entry in enumerate(entries):
            until = entries[index + 1].start_time if index + 1 < len(entries) else math.inf
            if until <= since:
                continue
            local = max(since, entry.start_time) - entry.start_time
            hit = first_collision(entry.trajectory, self.map, self.spacing_fraction,
                                  since=min(local, entry.trajectory.duration))
            if hit is not None and entry.start_time + hit < until:
                return entry.start_time + hit
        return None
