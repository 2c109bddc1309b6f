"""The report of a swarm's flight: each vehicle's record as a one-vehicle flight's, and the
swarm's own figures and pictures (no rclpy).

The swarm's figures are the closest two vehicles came over the flight, as the normalised distance
of quad_model.separation (the downwash ellipsoid: < 1 is a conflict), which pair and when, and the
makespan (from the first goal sent to the last vehicle's last goal reached). The vehicles' ground
truths are compared at common stamps: the simulator steps every vehicle at once, so their samples
share stamps; a sample another vehicle lacks is compared with that vehicle's track interpolated
linearly in time (at most one control period apart at 500 Hz, a few mm at the swarm's speeds).
"""
from __future__ import annotations

import dataclasses
import typing

import numpy as np

from quad_bringup.mission.report import (FlightRecord, StreamSamples, build_report,
                                         _flown_samples, _plot_world)
from quad_deconfliction.motion import Motion
from quad_deconfliction.separation_check import check_separation
from quad_model.separation import SeparationModel

# Samples of the separation timeline compared at once: (chunk, N, N, 3) float64 offsets, 28 MB
# for 49 vehicles.
SEPARATION_CHUNK = 500
# [ns] the separation is judged at this period of sim time at most (100 Hz): the vehicles move
# under 2 cm between two judgements at the swarm's speeds, small against the 0.24 m ellipsoid.
SEPARATION_PERIOD_NS = 10_000_000
# Top-level figures of a flight, kept where a one-vehicle report has them.
TOP_LEVEL = ('world', 'mode', 'environment', 'reached_goal', 'crashed', 'failure',
             'flight_sim_time_s', 'flight_wall_time_s', 'real_time_factor', 'bag', 'processes',
             'restarts', 'ignored_messages')


@dataclasses.dataclass
class SwarmRecord:
    """A swarm's flight: one FlightRecord per vehicle (in the world's order) and the swarm's."""

    vehicles: typing.Dict[str, FlightRecord]
    """vehicle name -> its record (its goals, trajectories and ground truth)"""
    control: str
    """'onboard' or 'offboard'"""
    separation: SeparationModel = SeparationModel()
    reached_goal: bool = False
    """every vehicle reached its last goal"""
    failure: str = ''
    """why the flight failed, naming the vehicle"""
    failed_vehicle: typing.Optional[str] = None
    first_goal_ns: typing.Optional[int] = None
    end_ns: typing.Optional[int] = None
    flight_wall_time_s: float = 0.0
    bag: typing.Optional[dict] = None
    processes: dict = dataclasses.field(default_factory=dict)
    restarts: list = dataclasses.field(default_factory=list)


@dataclasses.dataclass(frozen=True)
class SeparationTimeline:
    """The closest pair of the swarm at each compared stamp."""

    stamps_ns: np.ndarray
    """(n,) [ns]"""
    distances: np.ndarray
    """(n,) [1] the normalised distance of the closest pair (< 1: a conflict)"""
    pairs: np.ndarray
    """(n, 2) indices of the closest pair into the vehicles' order"""


def _common_stamps(tracks: typing.Sequence[StreamSamples]) -> np.ndarray:
    """[ns] the stamps of the first track where every track has samples, at most one per
    SEPARATION_PERIOD_NS."""
    low = max(int(track.stamps_ns[0]) for track in tracks)
    high = min(int(track.stamps_ns[-1]) for track in tracks)
    stamps = tracks[0].stamps_ns[(tracks[0].stamps_ns >= low) & (tracks[0].stamps_ns <= high)]
    if not len(stamps):
        return stamps
    keep = np.concatenate([[True], np.diff(stamps // SEPARATION_PERIOD_NS) > 0])
    return stamps[keep]


def _positions_at(track: StreamSamples, stamps: np.ndarray) -> np.ndarray:
    """(n, 3) [m] the track at `stamps`: its own samples where it has them, else interpolated."""
    times = (track.stamps_ns - track.stamps_ns[0]).astype(np.float64)
    wanted = (stamps - track.stamps_ns[0]).astype(np.float64)
    return np.stack([np.interp(wanted, times, track.positions[:, axis]) for axis in range(3)],
                    axis=1)


def separation_timeline(tracks: typing.Sequence[StreamSamples],
                        model: SeparationModel) -> SeparationTimeline:
    """The closest pair of `tracks` (two or more ground truths) at their common stamps."""
    empty = SeparationTimeline(np.zeros(0, dtype=np.int64), np.zeros(0),
                               np.zeros((0, 2), dtype=int))
    if len(tracks) < 2 or any(not len(track.stamps_ns) for track in tracks):
        return empty
    stamps = _common_stamps(tracks)
    if not len(stamps):
        return empty
    positions = np.stack([_positions_at(track, stamps) for track in tracks], axis=1)
    count = len(tracks)
    distances, pairs = np.zeros(len(stamps)), np.zeros((len(stamps), 2), dtype=int)
    upper = np.triu_indices(count, 1)
    for begin in range(0, len(stamps), SEPARATION_CHUNK):
        chunk = positions[begin:begin + SEPARATION_CHUNK]
        offsets = chunk[:, :, None, :] - chunk[:, None, :, :]
        pairwise = model.normalised_distance(offsets)[:, upper[0], upper[1]]
        closest = np.argmin(pairwise, axis=1)
        distances[begin:begin + len(chunk)] = pairwise[np.arange(len(chunk)), closest]
        pairs[begin:begin + len(chunk)] = np.stack([upper[0][closest], upper[1][closest]], 1)
    return SeparationTimeline(stamps, distances, pairs)


def _makespan_s(record: SwarmRecord) -> typing.Optional[float]:
    """[s] from the first goal sent to the last vehicle's last goal reached; None unless every
    vehicle reached its goals."""
    reached = []
    for vehicle in record.vehicles.values():
        if not vehicle.reached_goal or not vehicle.goals:
            return None
        reached.append(vehicle.goals[-1]['reached_time_s'])
    if record.first_goal_ns is None or any(t is None for t in reached):
        return None
    return max(reached) - record.first_goal_ns * 1e-9


def planned_separation(record: SwarmRecord) -> typing.Optional[dict]:
    """The closest approach of the references the vehicles were given (their trajectories in
    force, one after another, each waiting at its start before and hovering at its end after),
    checked on the exact polynomials over the flight (quad_deconfliction.separation_check): the
    pair, when, the closest sampled normalised distance and the proven lower bound."""
    names = [name for name, vehicle in record.vehicles.items() if vehicle.flown]
    if len(names) < 2 or record.first_goal_ns is None:
        return None
    motions = [Motion(tuple((span.start_s, span.trajectory)
                            for span in record.vehicles[name].flown)) for name in names]
    since = record.first_goal_ns * 1e-9
    until = max(since, max(m.end_time for m in motions),
                since if record.end_ns is None else record.end_ns * 1e-9)
    report = check_separation(motions, record.separation, since=since, until=until)
    if report.closest is None:
        return None
    first, second = report.closest.pair
    return {'pair': [names[first], names[second]],
            'normalised_distance': round(float(report.closest.distance), 6),
            'sim_time_s': float(report.closest.time),
            'proven_lower_bound': round(float(report.lower_bound), 6),
            'conflict': not report.separated}


def solo_delays(record: SwarmRecord) -> typing.Optional[dict]:
    """{name: {'planned_s', 'solo_s', 'delay_s'}}: each vehicle's first trajectory against its
    solo plan, the same first goal from its start planned alone by the planner and trajectory
    cores on the world's map with the shipped settings (what a swarm flown without deconfliction
    would have flown: a vehicle alone takes the shortest way at the limits, so the delay is what
    keeping clear of the others cost it). Every vehicle's first trajectory starts at the same
    time, so the difference of durations is the difference of arrivals. None when no vehicle
    flew; a vehicle's entry None when it had no trajectory, or alone it cannot be planned."""
    flown = {name: v for name, v in record.vehicles.items() if v.flown and v.goals
             and v.goals[0]['position'] is not None}
    if not flown:
        return None
    from quad_planner.errors import PlanningError
    from quad_planner.planner import Planner
    from quad_trajectory.builder import build_trajectory
    from quad_trajectory.config import TrajectoryConfig
    from quad_trajectory.errors import TrajectoryError
    planner = Planner(next(iter(flown.values())).world)
    delays = dict.fromkeys(record.vehicles)
    for name, vehicle in flown.items():
        try:
            path = planner.plan(vehicle.start, np.asarray(vehicle.goals[0]['position']))
            solo = build_trajectory(path.waypoints, TrajectoryConfig(),
                                    occupancy_map=planner.map).trajectory.duration
        except (PlanningError, TrajectoryError):
            continue
        planned = vehicle.flown[0].trajectory.duration
        delays[name] = {'planned_s': round(planned, 4), 'solo_s': round(solo, 4),
                        'delay_s': round(planned - solo, 4)}
    return delays


def swarm_figures(record: SwarmRecord) -> dict:
    """The swarm's figures of the report: its closest approach and its makespan."""
    names = list(record.vehicles)
    timeline = separation_timeline([v.odom for v in record.vehicles.values()],
                                   record.separation)
    closest = None
    if len(timeline.stamps_ns):
        index = int(np.argmin(timeline.distances))
        first, second = timeline.pairs[index]
        closest = {'pair': [names[first], names[second]],
                   'normalised_distance': round(float(timeline.distances[index]), 6),
                   'sim_time_s': timeline.stamps_ns[index] * 1e-9,
                   'conflict': bool(timeline.distances[index] < 1.0)}
    reached = sum(1 for v in record.vehicles.values() if v.reached_goal)
    return {'vehicles': len(names), 'control': record.control, 'reached': reached,
            'failed_vehicle': record.failed_vehicle,
            'separation_model': {'radius_xy_m': record.separation.radius_xy,
                                 'radius_z_m': record.separation.radius_z},
            'min_separation': closest, 'separation_samples': int(len(timeline.stamps_ns)),
            'planned_min_separation': planned_separation(record),
            'delay_against_solo': solo_delays(record),
            'makespan_s': _makespan_s(record)}


def build_swarm_report(record: SwarmRecord) -> dict:
    """The report.json of a swarm: the top-level figures where a one-vehicle report has them,
    then `swarm` (its figures) and `vehicles` (each vehicle's report, as a one-vehicle
    flight's)."""
    vehicles = {name: build_report(vehicle) for name, vehicle in record.vehicles.items()}
    flight_sim_s = (None if record.end_ns is None or record.first_goal_ns is None
                    else (record.end_ns - record.first_goal_ns) * 1e-9)
    first = next(iter(vehicles.values()))
    report = {key: first.get(key) for key in ('world', 'mode', 'environment')}
    report.update({
        'reached_goal': bool(record.reached_goal),
        'crashed': any(v['crashed'] for v in vehicles.values()),
        'failure': record.failure,
        'flight_sim_time_s': flight_sim_s,
        'flight_wall_time_s': record.flight_wall_time_s,
        'real_time_factor': (flight_sim_s / record.flight_wall_time_s
                             if flight_sim_s and record.flight_wall_time_s > 0 else None),
        'bag': record.bag, 'processes': record.processes, 'restarts': record.restarts,
        'swarm': swarm_figures(record), 'vehicles': vehicles})
    return report


# -- plots ------------------------------------------------------------------------------------

def plot_swarm_3d(record: SwarmRecord, path) -> None:
    """The obstacles and every vehicle's trajectories as far as they were in force, its flown
    track, start and goals, one colour per vehicle."""
    import matplotlib.pyplot as plt
    figure = plt.figure(figsize=(9, 8))
    axes = figure.add_subplot(projection='3d')
    first = next(iter(record.vehicles.values()))
    _plot_world(axes, first.world, first.world_updates)
    colors = plt.get_cmap('tab20' if len(record.vehicles) > 10 else 'tab10')
    labelled = len(record.vehicles) <= 16
    for index, (name, vehicle) in enumerate(record.vehicles.items()):
        color = colors(index % colors.N)
        for span in vehicle.flown:
            axes.plot(*_flown_samples(span).T, color=color, linewidth=1.0, alpha=0.6)
        if len(vehicle.odom.positions):
            axes.plot(*vehicle.odom.positions.T, '--', color=color, linewidth=1.2,
                      label=name if labelled else None)
        axes.scatter(*vehicle.start, color=color, s=25, marker='o')
        goals = np.array([g['position'] for g in vehicle.goals if g['position'] is not None])
        if len(goals):
            axes.scatter(*goals.T, color=color, marker='*', s=60)
    if labelled:
        axes.legend(loc='upper left', fontsize=8, title='flown (dashed), planned (solid)')
    axes.set_title(f'quadflight: a swarm of {len(record.vehicles)} ({record.control} control)')
    figure.savefig(path, dpi=110, bbox_inches='tight')
    plt.close(figure)


def plot_separation(record: SwarmRecord, path) -> None:
    """The closest pair's normalised distance against sim time since the first goal, with the
    conflict line (1) and the minimum marked."""
    import matplotlib.pyplot as plt
    names = list(record.vehicles)
    timeline = separation_timeline([v.odom for v in record.vehicles.values()],
                                   record.separation)
    origin = record.first_goal_ns or (int(timeline.stamps_ns[0]) if len(timeline.stamps_ns)
                                      else 0)
    figure, axes = plt.subplots(figsize=(11, 3.8))
    times = (timeline.stamps_ns - origin) * 1e-9
    axes.plot(times, timeline.distances, color='tab:blue', label='closest pair')
    axes.axhline(1.0, color='tab:red', linestyle='--', label='conflict (downwash ellipsoid)')
    if len(times):
        index = int(np.argmin(timeline.distances))
        first, second = timeline.pairs[index]
        axes.plot(times[index], timeline.distances[index], 'o', color='black',
                  label=f'minimum {timeline.distances[index]:.2f}: {names[first]}, '
                        f'{names[second]} at {times[index]:.2f} s')
    axes.set_xlabel('sim time since the first goal [s]')
    axes.set_ylabel('normalised separation [1]')
    axes.set_yscale('log')
    axes.grid(alpha=0.3, which='both')
    axes.legend(fontsize=8, loc='upper right')
    figure.savefig(path, dpi=110, bbox_inches='tight')
    plt.close(figure)


SWARM_PLOTS = {'flight_3d.png': plot_swarm_3d, 'separation.png': plot_separation}


def write_swarm_plots(record: SwarmRecord, out_dir) -> list:
    import pathlib

    import matplotlib
    matplotlib.use('Agg')
    written = []
    for name, plot in SWARM_PLOTS.items():
        written.append(pathlib.Path(out_dir) / name)
        plot(record, written[-1])
    return written
