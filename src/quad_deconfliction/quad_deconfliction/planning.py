"""Deconflicted planning of a swarm, and its live replanning (pure: no ROS).

The method: prioritized planning with space-time reservations (Silver 2005; Hönig et al. 2018 use
the same decoupling before their refinement). In priority order, each vehicle is searched on the
lattice of the inflated map (lattice.search: A* in time, against the envelopes of every vehicle
planned before it and of every trajectory in force), its path turned into timed waypoints and
smoothed by the caller's Smoother (the trajectory server's min-snap through those waypoints at
those times), and the smooth trajectory verified on the exact polynomials: against the map
(quad_world.collision) and against every other motion (separation_check, with its proven bound).
A trajectory that fails the verification is repaired: first with a waypoint at every node (the
smooth curve then hugs the polyline and its schedule), then by searching again with the envelope
grown. A vehicle that still has no plan holds where it is (hovering at rest, braking along its
velocity when moving), and the ones after it plan around its hold. When some held, the order
restarts with them first, within the budget, and the attempt with fewest holds is kept. A
vehicle planned before one that then had to hold may conflict with that hold: it is planned again
against it, or holds too. So no returned trajectory conflicts with another; a hold may, and the
result names with which vehicles.

Replanning (replan): one vehicle's new goal or a changed map takes effect at the switch time t_s:
the vehicle's new trajectory starts at its old reference's state at t_s (position, velocity,
acceleration, jerk: the trajectory server's replanning rule), against the others' motions in
force, which do not change. If it fails, the vehicles of lower priority are replanned from t_s as
well (their references unchanged before t_s); if that fails too, the vehicle holds from t_s.
"""
from __future__ import annotations

import dataclasses
import math
import time
import typing

import numpy as np

from quad_deconfliction import kernels
from quad_deconfliction import lattice as lattice_module
from quad_deconfliction.config import DeconflictionConfig
from quad_deconfliction.motion import Motion, hover_trajectory
from quad_deconfliction.separation_check import SeparationReport, check_separation
from quad_model.polynomial import PiecewisePolynomial
from quad_model.separation import SeparationModel
from quad_world.collision import first_collision

PLANNED = 'planned'
TIME_SCALE_MARGIN = 0.01
"""[-] the uniform slow-down of a plan from rest goes this much beyond what its samples need"""
HELD = 'held'
UNCHANGED = 'unchanged'


class Smoother(typing.Protocol):
    """Smooths timed waypoints: the trajectory through `waypoints` (w, 3) [m] with
    `segment_durations` (w - 1,) [s], starting with `start_derivatives` (3, 3) (velocity,
    acceleration, jerk; None: at rest) and ending at rest. Raises ValueError when it cannot."""

    def __call__(self, waypoints: np.ndarray, segment_durations: np.ndarray,
                 start_derivatives: typing.Optional[np.ndarray]) -> PiecewisePolynomial: ...


@dataclasses.dataclass(frozen=True)
class VehicleRequest:
    """One vehicle to plan: from `start` [m] (3,) at rest to `goal` [m] (3,). Vehicles of higher
    `priority` are planned first (ties: in the order given)."""

    name: str
    start: np.ndarray
    goal: np.ndarray
    priority: float = 0.0


@dataclasses.dataclass(frozen=True)
class VehiclePlan:
    """name          the vehicle
    status          'planned' (a verified trajectory), 'held' (no plan: it holds where it is)
                    or 'unchanged' (a replan left its motion as it was)
    motion          its reference for all time (what to fly; for a hold, the hold)
    conflicts_with  names of the vehicles its motion conflicts with ('held' only; () else)
    arrival_time    [s] when its motion ends (for a hold: when it is at rest)
    expansions      space-time states its searches expanded
    repairs         smoothing or search rounds beyond the first
    """

    name: str
    status: str
    motion: Motion
    conflicts_with: tuple = ()
    arrival_time: float = 0.0
    expansions: int = 0
    repairs: int = 0


@dataclasses.dataclass(frozen=True)
class SwarmPlan:
    """vehicles        a VehiclePlan per requested (or replanned) vehicle, by name
    separation         the check of every motion returned and in force, over the whole window
    planning_time_s    [s] wall time
    order              the priority order of the kept attempt
    attempts           priority orders tried
    budget_exhausted   the budget ran out before every vehicle had a plan
    checked            the vehicles' names in the order of the separation's pair indices
    time_scale         [-] the uniform slow-down applied for the speed and acceleration limits
                       (1: none; replans are not slowed: the others are in force)"""

    vehicles: dict
    separation: SeparationReport
    planning_time_s: float
    order: tuple
    attempts: int
    budget_exhausted: bool
    checked: tuple = ()
    time_scale: float = 1.0

    @property
    def closest(self) -> tuple:
        """(name, name, time [s], normalised distance) of the closest approach checked."""
        approach = self.separation.closest
        if approach is None:
            return ()
        i, j = approach.pair
        return (self.checked[i], self.checked[j], approach.time, approach.distance)

    @property
    def held(self) -> tuple:
        return tuple(name for name, plan in self.vehicles.items() if plan.status == HELD)

    @property
    def motions(self) -> dict:
        return {name: plan.motion for name, plan in self.vehicles.items()}

    @property
    def makespan(self) -> float:
        """[s] from the earliest start to the last arrival of the vehicles planned."""
        return max(p.arrival_time for p in self.vehicles.values()) - self.separation.since


@dataclasses.dataclass(frozen=True)
class _Start:
    """Where a vehicle's new trajectory begins: position [m], its derivatives (None: at rest),
    the time [s], and the motion it continues (None: a first plan)."""

    position: np.ndarray
    derivatives: typing.Optional[np.ndarray]
    time: float
    previous: typing.Optional[Motion]

    def motion(self, trajectory: PiecewisePolynomial) -> Motion:
        if self.previous is None:
            return Motion.single(trajectory, self.time)
        return self.previous.switched(self.time, trajectory)

    @property
    def speed(self) -> float:
        return 0.0 if self.derivatives is None else float(np.linalg.norm(self.derivatives[0]))


class SwarmPlanner:
    """The inflated map's lattice, built once, and the swarm's plans and replans on it.

    occupancy_map  the inflated quad_world OccupancyMap every vehicle plans on
    smoother       min-snap through timed waypoints (Smoother)
    """

    def __init__(self, occupancy_map, smoother: Smoother,
                 config: DeconflictionConfig = DeconflictionConfig(),
                 model: SeparationModel = SeparationModel()):
        self.map, self.smoother, self.config, self.model = occupancy_map, smoother, config, model
        kernels.warm_up()  # compiling is no plan's budget
        self.lattice = lattice_module.Lattice.of(occupancy_map, config.lattice_spacing_m)
        self.tick_s = self.lattice.pitch / config.cruise_speed_mps
        """[s] a lattice move's duration for a plan from rest"""
        self.replan_time_scale = 1.0
        """[-] the slow-down of the last plan from rest, which its replans' moves take too
        (they cannot be slowed afterwards: the others are in force)"""
        self._tick = self.tick_s

    # --- the swarm from rest -------------------------------------------------------------
    def plan(self, requests, in_force: typing.Optional[dict] = None, start_time: float = 0.0,
             budget_s: typing.Optional[float] = None) -> SwarmPlan:
        """Every request's motion from rest at `start_time` [s], against the motions
        `in_force` ({name: Motion} of vehicles not replanned), within `budget_s` [s]
        (config.budget_s when None). ValueError for requests that cannot be planned at all (a
        duplicate name, a start or goal off the map)."""
        began = time.perf_counter()
        deadline = began + (self.config.budget_s if budget_s is None else budget_s)
        requests = list(requests)
        fixed = dict(in_force or {})
        self._validate(requests, fixed)
        starts = {r.name: _Start(np.asarray(r.start, float), None, start_time, None)
                  for r in requests}
        goals = {r.name: np.asarray(r.goal, float) for r in requests}
        order = [r.name for r in sorted(requests, key=lambda r: -r.priority)]
        # Beside motions in force the plan cannot be slowed afterwards: its moves take the last
        # plan's slow-down, as replans do.
        self._tick = self.tick_s * (self.replan_time_scale if fixed else 1.0)
        plan = self._prioritized(order, starts, goals, fixed, deadline, began)
        if fixed:
            return plan
        plan = self._within_limits(plan, start_time, began)
        self.replan_time_scale = plan.time_scale
        return plan

    def _within_limits(self, plan: 'SwarmPlan', start_time: float, began) -> 'SwarmPlan':
        """The plan slowed uniformly until every trajectory keeps the speed and acceleration
        limits: the lattice's moves and the smoothing overshoot them, and the same stretch of
        every motion about the start keeps every distance, so the separation holds exactly."""
        peaks = [p.motion.peak_speed_and_acceleration() for p in plan.vehicles.values()]
        scale = max([1.0] + [max(speed / self.config.max_speed_mps,
                                 math.sqrt(acceleration / self.config.max_acceleration_mps2))
                             for speed, acceleration in peaks])
        if scale == 1.0:
            return plan
        # A little more than the samples say, for what falls between them (5 ms samples).
        scale *= 1.0 + TIME_SCALE_MARGIN
        vehicles = {name: dataclasses.replace(
            p, motion=p.motion.time_scaled(scale, start_time),
            arrival_time=start_time + scale * (p.arrival_time - start_time))
            for name, p in plan.vehicles.items()}
        report = check_separation([vehicles[n].motion for n in plan.checked], self.model)
        return dataclasses.replace(plan, vehicles=vehicles, separation=report,
                                   planning_time_s=time.perf_counter() - began,
                                   time_scale=scale)

    def _validate(self, requests, fixed) -> None:
        names = [r.name for r in requests]
        if len(set(names)) != len(names) or set(names) & set(fixed):
            raise ValueError(f'vehicle names must be unique and not in force already: {names}')
        for request in requests:
            for what in ('start', 'goal'):
                point = np.asarray(getattr(request, what), dtype=float)
                if point.shape != (3,) or not np.all(np.isfinite(point)):
                    raise ValueError(f'{request.name}: {what} must be 3 finite numbers')
                if self.lattice.nearest_free(point) is None:
                    raise ValueError(f'{request.name}: {what} {point.tolist()} is not within '
                                     'reach of a free lattice node of the map')

    def _prioritized(self, order, starts, goals, fixed, deadline, began) -> SwarmPlan:
        best, attempts, exhausted = None, 0, False
        for _ in range(self.config.max_restarts + 1):
            attempts += 1
            outcome, exhausted = self._attempt(order, starts, goals, fixed, deadline)
            held = [n for n in order if outcome[n].status == HELD]
            if best is None or len(held) < best[2]:
                best = (tuple(order), outcome, len(held))
            if not held or exhausted or time.perf_counter() > deadline:
                break
            order = held + [n for n in order if n not in held]
        order, outcome, _ = best
        return self._result(outcome, fixed, order, attempts, exhausted, began)

    def _attempt(self, order, starts, goals, fixed, deadline) -> tuple:
        """({name: VehiclePlan}, budget exhausted): one pass in `order`, then the passes that
        replan the vehicles conflicting with a later hold."""
        outcome: dict = {}
        exhausted = False
        # The first search round of every vehicle of a pass uses the same envelopes from the
        # same start time: one table, each motion added once as it is decided.
        shared = None
        if len({s.time for s in starts.values()}) == 1:
            shared = lattice_module.Reservations.of(
                self.lattice, fixed.values(), next(iter(starts.values())).time, self._tick,
                self._envelope(0))
        for name in order:
            others = {**fixed, **{n: p.motion for n, p in outcome.items()}}
            exhausted = exhausted or time.perf_counter() > deadline
            outcome[name] = (self._hold(name, starts[name], others) if exhausted else
                             self._plan_one(name, starts[name], goals[name], others, shared))
            if shared is not None:
                shared.add(outcome[name].motion)
        # Each round settles its victims (replanned against everything, or held); only a new hold
        # makes new ones, so this ends within one round per vehicle.
        for _ in range(2 * len(order) + 2):
            victims = self._conflicting_with_holds(outcome, fixed)
            if not victims:
                break
            for name in victims:
                others = {**fixed, **{n: p.motion for n, p in outcome.items() if n != name}}
                exhausted = exhausted or time.perf_counter() > deadline
                plan = None if exhausted else self._plan_one(name, starts[name], goals[name],
                                                             others)
                outcome[name] = plan if plan is not None and plan.status == PLANNED else \
                    self._hold(name, starts[name], others)
        return outcome, exhausted

    def _conflicting_with_holds(self, outcome, fixed) -> list:
        """Planned vehicles whose motion conflicts with a hold or a motion in force."""
        if not fixed and all(p.status == PLANNED for p in outcome.values()):
            return []  # each was verified against every one before it
        names = list(outcome) + list(fixed)
        motions = [outcome[n].motion for n in outcome] + list(fixed.values())
        report = check_separation(motions, self.model)
        victims = []
        for i, j in report.conflicting_pairs:
            for k in (i, j):
                if k < len(outcome) and outcome[names[k]].status == PLANNED:
                    victims.append(names[k])
        return list(dict.fromkeys(victims))

    def _result(self, outcome, fixed, order, attempts, exhausted, began,
                since=None) -> SwarmPlan:
        """The plan of `outcome` with `fixed` in force; from `since` [s] (a replan's switch)
        only the pairs with a vehicle of `outcome` are checked."""
        names = list(outcome) + list(fixed)
        motions = [outcome[n].motion for n in outcome] + list(fixed.values())
        pairs = None
        if since is not None:
            pairs = [(i, j) for i in range(len(outcome)) for j in range(i + 1, len(names))]
        report = check_separation(motions, self.model, pairs=pairs, since=since,
                                  until=None if since is None else max(
                                      [since] + [m.end_time for m in motions]))
        partners: dict = {n: set() for n in names}
        for i, j in report.conflicting_pairs:
            partners[names[i]].add(names[j])
            partners[names[j]].add(names[i])
        vehicles = {}
        for name in order:
            plan = outcome[name]
            vehicles[name] = dataclasses.replace(plan, conflicts_with=tuple(
                sorted(partners[name])))
        return SwarmPlan(vehicles, report, time.perf_counter() - began, tuple(order), attempts,
                         exhausted, tuple(names))

    # --- one vehicle ----------------------------------------------------------------------
    def _envelope(self, round_: int) -> np.ndarray:
        """[m] the radii of the others' envelopes in search round `round_`: the ellipsoid grown
        by half a diagonal move and the smoothing allowance, the growth itself growing by
        allowance_growth per round."""
        growth = 0.5 * math.sqrt(3.0) * self.lattice.pitch + self.config.smoothing_allowance_m
        return self.model.radii + growth * self.config.allowance_growth ** round_

    def _plan_one(self, name, start: _Start, goal, others: dict,
                  shared=None) -> VehiclePlan:
        """The vehicle's verified motion against `others`, or its hold; `shared` the
        reservations of `others` for the first round, when the caller keeps them."""
        config = self.config
        start_node = self.lattice.nearest_free(start.position)
        goal_node = self.lattice.nearest_free(goal)
        if start_node is None or goal_node is None:
            return self._hold(name, start, others)
        others_list = list(others.values())
        expansions = repairs = 0
        ends = np.array(np.unravel_index([start_node, goal_node], self.lattice.shape))
        straight = int(np.abs(ends[:, 0] - ends[:, 1]).max())
        for round_ in range(config.max_repairs + 1):
            reservations = shared if round_ == 0 and shared is not None else \
                lattice_module.Reservations.of(self.lattice, others_list, start.time,
                                               self._tick, self._envelope(round_))
            horizon = reservations.reserved.shape[0] + 3 * straight + config.slack_ticks
            path, spent = lattice_module.search(self.lattice, reservations, start_node,
                                                goal_node, horizon, config.max_expansions,
                                                config.length_weight)
            expansions += spent
            if path is None:
                break
            for run in (config.max_run_ticks, 1):
                motion = self._smooth(path, start, goal, run, others_list)
                if motion is not None:
                    return VehiclePlan(name, PLANNED, motion, arrival_time=motion.end_time,
                                       expansions=expansions, repairs=repairs)
                repairs += 1
        hold = self._hold(name, start, others)
        return dataclasses.replace(hold, expansions=expansions, repairs=repairs)

    def _smooth(self, path, start: _Start, goal, run: int, others) -> typing.Optional[Motion]:
        """The path smoothed and verified (map and separation), or None."""
        waypoints, durations = lattice_module.timed_waypoints(path, self.lattice, self._tick,
                                                              run, self.config.ramp_ticks)
        # The exact start and goal replace their nodes (within half a diagonal move of them,
        # which the envelope allows for); the last segment also takes the time to slow to rest.
        waypoints[0], waypoints[-1] = start.position, goal
        durations[-1] += self.config.cruise_speed_mps / self.config.stop_deceleration_mps2
        if start.speed > 0.0:
            # From a moving start the first segment also turns the velocity round.
            durations[0] = max(durations[0], start.speed / self.config.stop_deceleration_mps2)
        if np.all(np.linalg.norm(np.diff(waypoints, axis=0), axis=1) < 1e-9):
            return None
        try:
            trajectory = self.smoother(waypoints, durations, start.derivatives)
        except ValueError:
            return None
        if first_collision(trajectory, self.map, self.config.obstacle_spacing_fraction):
            return None
        motion = start.motion(trajectory)
        report = check_separation([motion, *others], self.model,
                                  pairs=[(0, k) for k in range(1, len(others) + 1)],
                                  since=start.time, until=max(
                                      [motion.end_time] + [m.end_time for m in others]))
        return motion if report.separated else None

    def _hold(self, name, start: _Start, others: dict) -> VehiclePlan:
        """Hold where it is: hover at a start at rest; brake along the velocity when moving."""
        if start.speed == 0.0:
            motion = (Motion.hover(start.position, start.time) if start.previous is None
                      else start.previous.switched(start.time, hover_trajectory(start.position)))
            return VehiclePlan(name, HELD, motion, arrival_time=start.time)
        velocity = start.derivatives[0]
        duration = max(2.0 * start.speed / self.config.stop_deceleration_mps2, self._tick)
        stop = start.position + 0.5 * velocity * duration
        try:
            trajectory = self.smoother(np.stack([start.position, stop]), np.array([duration]),
                                       start.derivatives)
        except ValueError:  # no smooth stop: the old reference goes on (it never jumps)
            return VehiclePlan(name, HELD, start.previous, arrival_time=start.previous.end_time)
        motion = start.motion(trajectory)
        return VehiclePlan(name, HELD, motion, arrival_time=motion.end_time)

    # --- live ------------------------------------------------------------------------------
    def replan(self, motions: dict, order, name: str, goal, switch_time: float,
               goals: typing.Optional[dict] = None, budget_s: typing.Optional[float] = None,
               occupancy_map=None, time_scale: typing.Optional[float] = None) -> SwarmPlan:
        """Replan vehicle `name` to `goal` [m] from `switch_time` [s].

        motions  {name: Motion} every vehicle's motion in force
        order    the vehicles' names, highest priority first
        goals    {name: goal} of the others (their motions' end points when None), for
                 replanning the lower-priority ones when `name` alone fails
        occupancy_map  a changed map (a new obstacle) to plan on from now on (None: the same)
        time_scale     the slow-down the replanned moves take (the plan's time_scale; None:
                       that of this planner's last plan from rest)
        The vehicles replanned start at their references' state at switch_time; no motion
        changes before it. Vehicles not replanned are returned as 'unchanged'."""
        began = time.perf_counter()
        deadline = began + (self.config.budget_s if budget_s is None else budget_s)
        if name not in motions:
            raise ValueError(f'no motion in force for vehicle {name!r}')
        if occupancy_map is not None and occupancy_map is not self.map:
            self.map = occupancy_map
            self.lattice = self.lattice.updated(occupancy_map)
        self._tick = self.tick_s * (self.replan_time_scale if time_scale is None else time_scale)
        goals = {n: m.end_point for n, m in motions.items()} | dict(goals or {})
        goals[name] = np.asarray(goal, dtype=float)
        starts = {n: self._start_of(m, switch_time) for n, m in motions.items()}
        order = list(order)
        others = {n: m for n, m in motions.items() if n != name}
        alone = self._plan_one(name, starts[name], goals[name], others)
        if alone.status == PLANNED:
            outcome = {name: alone}
            return self._replan_result(outcome, motions, order, 1, False, began, switch_time)
        lower = order[order.index(name) + 1:]
        fixed = {n: m for n, m in motions.items() if n != name and n not in lower}
        outcome, exhausted = self._attempt([name] + lower, starts, goals, fixed, deadline)
        return self._replan_result(outcome, motions, order, 2, exhausted, began, switch_time)

    def _start_of(self, motion: Motion, switch_time: float) -> _Start:
        values = motion.derivatives_at(switch_time, 3)
        moving = bool(np.any(np.abs(values[1:]) > 1e-9))
        return _Start(values[0], values[1:] if moving else None, switch_time, motion)

    def _replan_result(self, outcome, motions, order, attempts, exhausted, began,
                       switch_time) -> SwarmPlan:
        """The replan's result; its separation report covers the pairs with a replanned
        vehicle from the switch on (the others' pairs are as they were)."""
        fixed = {n: m for n, m in motions.items() if n not in outcome}
        result = self._result(outcome, fixed, [n for n in order if n in outcome], attempts,
                              exhausted, began, since=switch_time)
        vehicles = {n: result.vehicles.get(n) or VehiclePlan(
            n, UNCHANGED, motions[n], arrival_time=motions[n].end_time) for n in order}
        return dataclasses.replace(result, vehicles=vehicles)
