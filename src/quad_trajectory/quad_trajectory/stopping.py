"""Trajectories that end the motion (pure core): a stop along the trajectory in force, where no
path remains; and a hold at a point, for a goal at the current position.

Both start from the reference at the switch time, so the controller's reference stays smooth,
and go through the same repair and limits as any build (builder.build_with_durations).

- Stop: the vehicle brakes along the path it is already flying, which is free except where the
  new obstacle blocks it: points along that path up to the braking distance at
  STOP_DECELERATION_SHARE of the acceleration limit, or short of the first occupied voxel ahead
  when that comes first (then harder), timed by a constant deceleration to rest. A stop that
  starts inside the margin (the obstacle appeared close ahead) brakes at the whole limit.
- Hold: a goal within the merge distance of the start. At rest, the vehicle holds the point
  for HOLD_DURATION_S; moving, one segment takes it back there to rest.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from quad_model.flat_outputs import FlatOutputs
from quad_model.schedule import ScheduledTrajectory
from quad_trajectory.builder import TrajectoryResult, build_with_durations
from quad_trajectory.config import TrajectoryConfig

HOLD_DURATION_S = 1.0
"""[s] how long a hold at the current point lasts (it is then held as any trajectory's end)"""
AT_REST_SPEED_MPS = 1e-3
"""[m/s] below this speed (and the same in m/s^2 of acceleration) a start counts as at rest"""
STOP_POINTS = 4
"""points along the path a stop goes through, start and end included"""
STOP_SAMPLE_STEP_S = 0.005
"""[s] time step of the samples along the trajectory in force that measure the stop"""
STOP_MIN_DURATION_S = 0.5
"""[s] the shortest stop in open space: a slow start still needs time to blend out of its
acceleration, so it brakes more gently rather than over a shorter time"""
STOP_DECELERATION_SHARE = 0.5
"""[-] share of the acceleration limit a stop brakes with in open space: the rest is for the
blend from the start's own acceleration and for the feedback"""


def at_rest(start: FlatOutputs) -> bool:
    return (math.hypot(*start.velocity) < AT_REST_SPEED_MPS
            and math.hypot(*start.acceleration) < AT_REST_SPEED_MPS)


def _derivatives(start: FlatOutputs) -> dict:
    return dict(start_velocity=start.velocity, start_acceleration=start.acceleration,
                start_jerk=start.jerk)


def _ending(config: TrajectoryConfig) -> TrajectoryConfig:
    """A stop or a hold ends at rest and keeps its own timing, chosen from the acceleration
    limit: stretching it would only carry a moving start further before it stops."""
    return dataclasses.replace(config, free_end=False, optimize_durations=False,
                               check_feasibility=False)


def build_hold(start: FlatOutputs, point, config: TrajectoryConfig, occupancy_map=None,
               vehicle=None) -> TrajectoryResult:
    """To `point` [m] (3,) and rest there, from the reference `start` at the switch time."""
    point = np.asarray(point, dtype=np.float64)
    here = np.asarray(start.position)
    if at_rest(start):
        return build_with_durations([point, point], [HOLD_DURATION_S], _ending(config),
                                    occupancy_map, vehicle)
    speed = math.hypot(*start.velocity)
    # Out and back: twice the braking time each way, at least long enough for the distance.
    duration = max(4.0 * speed / config.max_acceleration_mps2,
                   2.0 * math.sqrt(float(np.linalg.norm(point - here))
                                   / config.max_acceleration_mps2), HOLD_DURATION_S)
    return build_with_durations([here, point], [duration], _ending(config), occupancy_map,
                                vehicle, **_derivatives(start))


@dataclasses.dataclass(frozen=True)
class StopPlan:
    """Where and how fast a stop along the trajectory in force goes."""

    waypoints: np.ndarray
    """(k, 3) [m] along the path, from the reference at the switch time to the stop"""
    segment_durations: np.ndarray
    """[s] (k - 1,) of a constant deceleration to rest"""
    distance_m: float
    """[m] along the path"""
    braking_distance_m: float
    """[m] the distance in open space: more than distance_m when an obstacle ahead forces a
    harder stop"""


def plan_stop(entry: ScheduledTrajectory, switch_time: float, occupancy_map,
              max_acceleration: float) -> StopPlan:
    """The stop along `entry`'s path from its reference at `switch_time` [s] (sim time)."""
    start = entry.reference_at(switch_time)
    here = np.asarray(start.position)
    speed = math.hypot(*start.velocity)
    inside = occupancy_map is not None and bool(occupancy_map.is_occupied([here])[0])
    # In open space at most a share of the limit, and gently enough to take STOP_MIN_DURATION_S;
    # inside the margin already (the obstacle appeared close ahead), as hard as the limit.
    open_deceleration = max_acceleration if inside else min(
        STOP_DECELERATION_SHARE * max_acceleration, speed / STOP_MIN_DURATION_S)
    braking = speed ** 2 / (2.0 * open_deceleration) if speed > 0 else 0.0
    local = min(max(switch_time - entry.start_time, 0.0), entry.trajectory.duration)
    times = np.append(np.arange(local, entry.trajectory.duration, STOP_SAMPLE_STEP_S),
                      entry.trajectory.duration)
    positions = entry.trajectory.evaluate(times)[:, :3]
    steps = np.linalg.norm(np.diff(positions, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(steps)])
    reach = min(braking, arc[-1])
    if occupancy_map is not None and not inside:
        ahead = np.flatnonzero(occupancy_map.is_occupied(positions) & (arc > 0))
        if ahead.size:  # stop a voxel short of the first occupied sample ahead
            reach = min(reach, max(arc[ahead[0]] - occupancy_map.resolution, 0.0))
    if speed < AT_REST_SPEED_MPS or reach <= 0.0:
        return StopPlan(np.array([here, here]), np.array([HOLD_DURATION_S]), 0.0, braking)
    # Inside the margin, one segment: the way out of the margin is the start's first segment.
    targets = np.linspace(0.0, reach, 2 if inside else STOP_POINTS)
    waypoints = np.column_stack([np.interp(targets, arc, positions[:, axis])
                                 for axis in range(3)])
    waypoints[0] = here
    # Constant deceleration d = v^2 / (2 reach): arc s is reached at (v - sqrt(v^2 - 2 d s)) / d.
    deceleration = speed ** 2 / (2.0 * reach)
    at = (speed - np.sqrt(np.maximum(speed ** 2 - 2.0 * deceleration * targets, 0.0))) \
        / deceleration
    return StopPlan(waypoints, np.diff(at), float(reach), float(braking))


def build_stop(entry: ScheduledTrajectory, switch_time: float, config: TrajectoryConfig,
               occupancy_map=None, vehicle=None, escape_radius: float = 0.0):
    """(TrajectoryResult, StopPlan): brake to a hover along `entry` from `switch_time` [s]."""
    plan = plan_stop(entry, switch_time, occupancy_map, config.max_acceleration_mps2)
    start = entry.reference_at(switch_time)
    if escape_radius > 0.0:  # braking inside the margin: the whole stop is the way out
        escape_radius = max(escape_radius, plan.distance_m + occupancy_map.resolution)
    result = build_with_durations(plan.waypoints, plan.segment_durations, _ending(config),
                                  occupancy_map, vehicle, escape_radius=escape_radius,
                                  **_derivatives(start))
    return result, plan
