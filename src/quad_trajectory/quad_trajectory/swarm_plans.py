"""A swarm's deconflicted trajectories, as the trajectory server flies them (pure: no rclpy).

The trajectory server of a swarm answers each vehicle's /cfN/planned_path through
quad_deconfliction's SwarmPlanner, with its own min-snap through timed waypoints as the smoother:
the planner's path gives the vehicle's start (its first pose) and its goal (its last), the
deconfliction gives the trajectory. The first paths of all vehicles are planned together, from
rest (SwarmPlan.plan); a later path (a new goal, or the map changed under the trajectory in force)
replans its vehicle from the path's switch time against every other vehicle's trajectories in
force (SwarmPlanner.replan), which may replan the vehicles of lower priority as well. What comes
out is, per vehicle whose motion changed, the trajectories to publish from the switch on.
"""
from __future__ import annotations

import dataclasses
import typing

import numpy as np

from quad_deconfliction.config import DeconflictionConfig
from quad_deconfliction.motion import Motion
from quad_deconfliction.planning import HELD, UNCHANGED, SwarmPlan, SwarmPlanner, VehicleRequest
from quad_model.polynomial import PiecewisePolynomial
from quad_model.separation import SeparationModel
from quad_trajectory.config import TrajectoryConfig
from quad_trajectory.timed_waypoints import TimedMinSnap


@dataclasses.dataclass(frozen=True)
class VehicleOutcome:
    """What one vehicle of a plan flies from the switch on.

    name            the vehicle
    held            no deconflicted plan: it holds (hovers, or brakes along its velocity)
    conflicts_with  the vehicles its hold conflicts with (held only)
    pieces          ((start_time [s], trajectory), ...) to publish, in order (none when a held
                    vehicle's reference goes on unchanged)
    arrival_time    [s] when its motion ends
    """

    name: str
    held: bool
    conflicts_with: tuple
    pieces: tuple
    arrival_time: float


def shifted(motion: Motion, offset_s: float) -> Motion:
    """The same motion `offset_s` [s] later (a swarm planned from rest, all shifted alike, keeps
    every distance)."""
    return Motion(tuple((start + offset_s, trajectory) for start, trajectory in motion.pieces))


def outcomes(plan: SwarmPlan, since: float) -> dict:
    """{name: VehicleOutcome} of every vehicle whose motion a plan changed, with the pieces
    starting at `since` [s] or later."""
    changed = {}
    for name, vehicle in plan.vehicles.items():
        if vehicle.status == UNCHANGED:
            continue
        pieces = tuple(piece for piece in vehicle.motion.pieces if piece[0] >= since)
        changed[name] = VehicleOutcome(name, vehicle.status == HELD, tuple(vehicle.conflicts_with),
                                       pieces, vehicle.arrival_time)
    return changed


class SwarmPlans:
    """The swarm's deconfliction for the trajectory server: the vehicles' first paths gathered
    until every vehicle has one, then planned together; later paths replanned one at a time.

    names       the swarm's vehicles, highest priority first (the world's order)
    config      the trajectory server's settings (its min-snap and limits)
    separation  the downwash ellipsoid (the world's)
    """

    def __init__(self, names, config: TrajectoryConfig = TrajectoryConfig(),
                 separation: SeparationModel = SeparationModel(),
                 deconfliction: typing.Optional[DeconflictionConfig] = None):
        self.names = tuple(names)
        self.separation = separation
        self.deconfliction = deconfliction or DeconflictionConfig(
            max_speed_mps=config.max_speed_mps, max_acceleration_mps2=config.max_acceleration_mps2)
        self.smoother = TimedMinSnap(config)
        self.planner: typing.Optional[SwarmPlanner] = None
        self.time_scale = 1.0          # the first plan's slow-down, which every replan takes
        self.first: dict = {}          # name -> (start, goal) [m] of a first path, gathering
        self.gathered: dict = {}       # the first paths the first plan was made of
        self.first_plan: typing.Optional[SwarmPlan] = None   # shifted to its start time

    @property
    def started(self) -> bool:
        """Whether the swarm's first plan was made (later paths are replans)."""
        return self.first_plan is not None

    def on_map(self, occupancy_map) -> None:
        """The map to plan on: the lattice is built for the first map; a later one (a world
        update) is handed to the next replan, which updates the lattice where it changed."""
        if self.planner is None:
            self.planner = SwarmPlanner(occupancy_map, self.smoother, self.deconfliction,
                                        self.separation)
        self._map = occupancy_map

    def gather(self, name: str, start, goal) -> bool:
        """Keep a vehicle's first path; True once every vehicle of the swarm has one."""
        self.first[name] = (np.asarray(start, dtype=float), np.asarray(goal, dtype=float))
        return set(self.first) == set(self.names)

    def plan_first(self) -> SwarmPlan:
        """Every gathered vehicle planned together from rest, starting at time 0 (start_at then
        puts it on the graph's clock); ValueError for requests that cannot be planned."""
        requests = [VehicleRequest(name, *self.first[name]) for name in self.names]
        return self.planner.plan(requests, start_time=0.0)

    def start_at(self, plan: SwarmPlan, start_time: float) -> dict:
        """The first plan started at `start_time` [s] on the graph's clock: {name:
        VehicleOutcome}, every vehicle's."""
        motions = {name: shifted(vehicle.motion, start_time)
                   for name, vehicle in plan.vehicles.items()}
        vehicles = {name: dataclasses.replace(
            vehicle, motion=motions[name], arrival_time=vehicle.arrival_time + start_time)
            for name, vehicle in plan.vehicles.items()}
        self.first_plan = dataclasses.replace(plan, vehicles=vehicles)
        self.time_scale = plan.time_scale
        self.gathered, self.first = self.first, {}
        return outcomes(self.first_plan, start_time)

    def replan(self, motions: dict, name: str, goal, switch_time: float,
               changed_map: bool, goals: typing.Optional[dict] = None) -> SwarmPlan:
        """Vehicle `name` replanned to `goal` [m] from `switch_time` [s] against `motions`
        ({name: Motion}: every vehicle's trajectories in force), on the latest map when
        `changed_map`; `goals` {name: goal} of others that want another goal than where their
        motion ends (a held vehicle's), should they be replanned too."""
        return self.planner.replan(
            motions, self.names, name, goal, switch_time, goals=goals,
            occupancy_map=self._map if changed_map else None, time_scale=self.time_scale)


def swarm_note(plan: SwarmPlan, offset_s: float = 0.0) -> str:
    """One line of a plan's figures for the statuses and the log: its planning time, closest
    approach (times `offset_s` [s] later: a first plan is started then), proven bound and
    holds."""
    closest = plan.closest
    approach = ('no pair checked' if not closest else
                f'closest approach {closest[0]}-{closest[1]} at {closest[2] + offset_s:.2f} s: '
                f'{closest[3]:.2f} (proven >= {plan.separation.lower_bound:.2f})')
    held = ', '.join(plan.held) or 'none'
    return (f'deconflicted in {1e3 * plan.planning_time_s:.0f} ms, {approach}, time scale '
            f'{plan.time_scale:.2f}, held: {held}')


def hold_kind_moving(pieces: tuple) -> bool:
    """Whether a hold's first piece brakes (it moves) rather than hovers."""
    if not pieces:
        return False
    trajectory: PiecewisePolynomial = pieces[0][1]
    return bool(np.linalg.norm(trajectory.evaluate(0.0, 1)[:3]) > 0.0)
