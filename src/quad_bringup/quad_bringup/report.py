"""The flight report: numbers (report.json) and pictures (PNG) of one mission (no rclpy).

Tracking error pairs each ground-truth sample (/sim/ground_truth: /odom without its noise and
latency) with the reference of the same stamp. The controller publishes that reference on
/reference, stamped with the odometry time it answers: the trajectory in force then (each from
the start it actually used, until the next takes over at its switch time) evaluated at that
time, at the first one's start before and holding the last one's end after. The orchestrator
recomputes it from the trajectories rather than subscribing to /reference (a second
control-rate stream would slow the lock-step loop); the whole-graph tests check the two agree
against a recorded /reference. Clearance is measured to the true, uninflated obstacle boxes of
the world at each sample's time (the world updates applied by then).
"""
from __future__ import annotations

import dataclasses
import functools
import json
import pathlib
import typing

import numpy as np

from quad_model.polynomial import PiecewisePolynomial
from quad_trajectory.trajectory_io import trajectory_to_dict
from quad_world.updates import WorldUpdateError
from quad_world.world import World

REPORT_FILE = 'report.json'
# [s] time step of the smoothed trajectory drawn in the plots
PLOT_SAMPLE_STEP_S = 0.02


@dataclasses.dataclass
class StreamSamples:
    """One recorded stream: stamps [ns] (n,), positions [m] (n, 3), velocities [m/s] (n, 3)."""

    stamps_ns: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray

    @classmethod
    def empty(cls) -> StreamSamples:
        return cls(np.zeros(0, dtype=np.int64), np.zeros((0, 3)), np.zeros((0, 3)))

    def between(self, start_ns: int, end_ns: int) -> StreamSamples:
        keep = (self.stamps_ns >= start_ns) & (self.stamps_ns <= end_ns)
        return StreamSamples(self.stamps_ns[keep], self.positions[keep], self.velocities[keep])


@dataclasses.dataclass(frozen=True)
class FlownSpan:
    """One trajectory as it was flown: in force from `start_s` until `until_s` [s] sim time."""

    trajectory: PiecewisePolynomial
    start_s: float
    until_s: float
    """[s] when the next one took over (inf for the last one)"""
    stamp_ns: int
    """[ns] its message stamp, the switch time it was planned for"""

    @property
    def end_s(self) -> float:
        """[s] the end of its time in force or of the trajectory itself, the earlier."""
        return min(self.until_s, self.start_s + self.trajectory.duration)


@dataclasses.dataclass
class FlightRecord:
    """Everything one mission produced that the report uses. Sim times in ns, wall in s."""

    world: World
    world_file: str
    vehicle: str
    """the vehicle preset or file every node flew"""
    start: np.ndarray
    goal: typing.Optional[np.ndarray]
    """[m] the goal the mission ended on; None when no goal came (quad-fly --wait-for-goal)"""
    mode: str
    """'separate processes' or 'in-process', and 'lock-step' or 'real-time xF'"""
    odom: StreamSamples
    """the ground truth"""
    flown: typing.Sequence[FlownSpan] = ()
    """the trajectories in force, in order"""
    world_updates: typing.Sequence = ()
    """(stamp [ns], quad_world.updates.WorldUpdate) seen on /world_updates"""
    goals: list = dataclasses.field(default_factory=list)
    """quad_bringup.flight_log.GoalRecord.as_dict() of every goal"""
    events: list = dataclasses.field(default_factory=list)
    replans: list = dataclasses.field(default_factory=list)
    ignored_messages: list = dataclasses.field(default_factory=list)
    ignored_count: int = 0
    planner_status: typing.Optional[dict] = None
    """the last successful plan's /planner/status"""
    trajectory_status: typing.Optional[dict] = None
    """the last successful build's /trajectory/status"""
    grid_path: typing.Optional[np.ndarray] = None
    waypoints: typing.Optional[np.ndarray] = None
    first_goal_ns: typing.Optional[int] = None
    end_ns: typing.Optional[int] = None
    flight_wall_time_s: float = 0.0
    reached_goal: bool = False
    crashed: bool = False
    failure: str = ''
    odom_lost: int = 0
    """ground-truth messages lost before the orchestrator took them (a starved orchestrator)"""
    bag: typing.Optional[dict] = None
    """{'path': the bag directory, 'lost_messages': topic -> count} when recorded"""
    processes: dict = dataclasses.field(default_factory=dict)
    """node name -> {'pid': process id (separate processes only), 'ended': how it stopped}"""
    environment: dict = dataclasses.field(default_factory=dict)
    """the wind and odometry noise settings of the sim (quad-fly --wind-speed, --turbulence,
    --seed, --odom-noise, --odom-latency)"""

    @functools.cached_property
    def reference(self) -> StreamSamples:
        """The controller's reference at every ground-truth stamp."""
        return reference_samples(self.flown, self.odom.stamps_ns)

    @property
    def tracked_ns(self) -> typing.Optional[tuple]:
        """(first trajectory's start, last one's end) [ns], or None before any."""
        if not self.flown:
            return None
        return (round(self.flown[0].start_s * 1e9), round(self.flown[-1].end_s * 1e9))


def reference_samples(flown: typing.Sequence[FlownSpan], stamps_ns) -> StreamSamples:
    """The controller's reference at each of `stamps_ns`: the trajectory in force then, at the
    first one's start before it and holding the last one's end after (what /reference
    carries)."""
    stamps = np.asarray(stamps_ns, dtype=np.int64)
    positions, velocities = np.zeros((len(stamps), 3)), np.zeros((len(stamps), 3))
    if not flown:
        return StreamSamples(stamps, positions * np.nan, velocities * np.nan)
    starts = np.array([round(span.start_s * 1e9) for span in flown], dtype=np.int64)
    which = np.maximum(np.searchsorted(starts, stamps, side='right') - 1, 0)
    for index, span in enumerate(flown):
        chosen = which == index
        times = np.clip((stamps[chosen] - starts[index]) * 1e-9, 0.0, span.trajectory.duration)
        positions[chosen] = span.trajectory.evaluate(times)[:, :3]
        velocities[chosen] = span.trajectory.evaluate(times, 1)[:, :3]
    return StreamSamples(stamps, positions, velocities)


def worlds_over_time(world: World, updates) -> list:
    """[(from [ns], World)]: the world as the updates changed it, in stamp order (an update
    the world refused is left out, as every node leaves it out)."""
    timeline, current = [(-2 ** 63, world)], world
    for stamp_ns, update in sorted(updates, key=lambda item: item[0]):
        try:
            current = update.applied_to(current)
        except WorldUpdateError:
            continue
        timeline.append((stamp_ns, current))
    return timeline


def clearances(world: World, updates, samples: StreamSamples) -> np.ndarray:
    """[m] the distance of each sample to the blocks of the world at its time."""
    result = np.zeros(len(samples.stamps_ns))
    timeline = worlds_over_time(world, updates)
    bounds = [stamp for stamp, _ in timeline[1:]] + [2 ** 63 - 1]
    for (since, current), until in zip(timeline, bounds):
        chosen = (samples.stamps_ns >= since) & (samples.stamps_ns < until)
        if chosen.any():
            result[chosen] = current.distance_to_blocks(samples.positions[chosen])
    return result


def paired_tracking_errors(odom: StreamSamples, reference: StreamSamples):
    """(stamps [ns], |p - p_d| [m]) for every odom sample that has a reference of equal stamp."""
    common, odom_index, reference_index = np.intersect1d(
        odom.stamps_ns, reference.stamps_ns, assume_unique=False, return_indices=True)
    errors = np.linalg.norm(odom.positions[odom_index] - reference.positions[reference_index],
                            axis=1)
    return common, errors


def _stage_timings(planner: dict, trajectory: dict) -> dict:
    planner, trajectory = planner or {}, trajectory or {}
    stages = {
        'map': planner.get('map_time_s'),
        'search': planner.get('search_time_s'),
        'pruning': planner.get('pruning_time_s'),
        'min_snap': trajectory.get('min_snap_time_s'),
        'time_optimization': trajectory.get('time_optimization_time_s'),
        'feasibility': trajectory.get('feasibility_time_s'),
        'repair': trajectory.get('repair_time_s'),
    }
    known = [v for v in stages.values() if v is not None]
    stages['total'] = sum(known) if len(known) == len(stages) else None
    stages['total_without_map'] = (stages['total'] - stages['map']
                                   if stages['total'] is not None else None)
    return stages


def _seconds(nanoseconds) -> typing.Optional[float]:
    return None if nanoseconds is None else nanoseconds * 1e-9


def _rounded(values) -> list:
    return [round(float(v), 6) for v in values]


def _span_dict(span: FlownSpan) -> dict:
    return {'switch_time_s': span.stamp_ns * 1e-9, 'start_time_s': span.start_s,
            'in_force_until_s': span.until_s if np.isfinite(span.until_s) else None,
            'duration_s': span.trajectory.duration,
            # the whole trajectory (quad-traj --output's document): quad-cf export reads it
            'polynomial': trajectory_to_dict(span.trajectory)}


def _tracking(record: FlightRecord) -> np.ndarray:
    window = record.tracked_ns
    if window is None:
        return np.zeros(0)
    _, errors = paired_tracking_errors(record.odom.between(*window), record.reference)
    return errors


def _flight_window(record: FlightRecord) -> StreamSamples:
    if record.first_goal_ns is None:
        return record.odom
    return record.odom.between(record.first_goal_ns, record.end_ns or 2 ** 63 - 1)


def build_report(record: FlightRecord) -> dict:
    """The report.json content."""
    planner, trajectory = record.planner_status or {}, record.trajectory_status or {}
    last = record.flown[-1] if record.flown else None
    errors = _tracking(record)
    clearance = clearances(record.world, record.world_updates, _flight_window(record))
    flight_sim_s = (_seconds(record.end_ns - record.first_goal_ns)
                    if record.end_ns is not None and record.first_goal_ns is not None else None)
    final = record.odom.positions[-1] if len(record.odom.positions) else None
    return {
        'world': record.world_file,
        'vehicle': record.vehicle,
        'mode': record.mode,
        'environment': record.environment,
        'start': _rounded(record.start),
        'goal': None if record.goal is None else _rounded(record.goal),
        'reached_goal': bool(record.reached_goal),
        'crashed': bool(record.crashed),
        'failure': record.failure,
        'final_position': None if final is None else _rounded(final),
        'final_distance_to_goal_m': (None if final is None or record.goal is None
                                     else float(np.linalg.norm(final - record.goal))),
        'goals': record.goals,
        'events': record.events,
        'replans': record.replans,
        'trajectories': [_span_dict(span) for span in record.flown],
        'stage_timings_s': _stage_timings(record.planner_status, record.trajectory_status),
        'path_length_m': planner.get('path_length_m'),
        'waypoints_length_m': planner.get('waypoints_length_m'),
        'num_path_cells': planner.get('num_path_cells'),
        'num_waypoints': planner.get('num_waypoints'),
        'expanded_nodes': planner.get('expanded_nodes'),
        'segment_durations': trajectory.get('segment_times_s'),
        'snap_cost': {axis: trajectory.get(f'cost_{axis}') for axis in ('x', 'y', 'z', 'mean')},
        'time_optimization_iterations': trajectory.get('iterations'),
        'repair_rounds': trajectory.get('repair_rounds'),
        'time_scale': trajectory.get('time_scale'),
        'binding_limit': trajectory.get('binding_limit'),
        'trajectory_duration_s': None if last is None else last.trajectory.duration,
        'trajectory_start_time_s': None if last is None else last.start_s,
        'trajectory_max_speed_mps': trajectory.get('max_speed_mps'),
        'tracking_error_rms_m': float(np.sqrt(np.mean(errors ** 2))) if errors.size else None,
        'tracking_error_max_m': float(errors.max()) if errors.size else None,
        'tracking_samples': int(errors.size),
        'min_clearance_m': float(clearance.min()) if clearance.size else None,
        'odom_samples': int(len(record.odom.stamps_ns)),
        'odom_messages_lost': record.odom_lost,
        'ignored_messages': {'count': record.ignored_count, 'first': record.ignored_messages},
        'flight_sim_time_s': flight_sim_s,
        'flight_wall_time_s': record.flight_wall_time_s,
        'real_time_factor': (flight_sim_s / record.flight_wall_time_s
                             if flight_sim_s and record.flight_wall_time_s > 0 else None),
        'bag': record.bag,
        'processes': record.processes,
    }


def write_report(report: dict, out_dir) -> pathlib.Path:
    path = pathlib.Path(out_dir) / REPORT_FILE
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(report, indent=2) + '\n')
    return path


# -- plots ------------------------------------------------------------------------------------

def _box_faces(extents):
    x0, x1, y0, y1, z0, z1 = extents
    corners = np.array([[x, y, z] for z in (z0, z1) for y in (y0, y1) for x in (x0, x1)])
    faces = ((0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5))
    return [corners[list(face)] for face in faces]


APPEARED_COLOR = (0.85, 0.2, 0.1)  # blocks that world updates added during the flight


def _add_box(axes, extents, color, alpha: float, label=None) -> None:
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection
    axes.add_collection3d(Poly3DCollection(_box_faces(extents), facecolor=tuple(color),
                                           edgecolor='k', linewidths=0.2, alpha=alpha,
                                           label=label))


def _plot_world(axes, world: World, updates=()) -> None:
    for block in world.blocks:
        _add_box(axes, block.extents, block.color, 0.25)
    for index, block in enumerate(b for _, update in updates for b in update.add_blocks):
        _add_box(axes, block.extents, APPEARED_COLOR, 0.35,
                 'appeared in flight' if index == 0 else None)
    low, high = world.low, world.high
    axes.set_xlim(low[0], high[0])
    axes.set_ylim(low[1], high[1])
    axes.set_zlim(low[2], high[2])
    axes.set_box_aspect(tuple(high - low))
    axes.set_xlabel('x [m]')
    axes.set_ylabel('y [m]')
    axes.set_zlabel('z [m]')


def _flown_samples(span: FlownSpan) -> np.ndarray:
    """(n, 3) [m] the part of a trajectory that was in force."""
    length = max(span.end_s - span.start_s, 0.0)
    times = np.linspace(0.0, length, max(int(length / PLOT_SAMPLE_STEP_S), 1) + 1)
    return span.trajectory.evaluate(times)[:, :3]


def plot_flight_3d(record: FlightRecord, path) -> None:
    """Obstacles (those that appeared in their own colour), the last A* path and waypoints,
    each trajectory as far as it was in force, the flown track and the goals."""
    import matplotlib.pyplot as plt
    figure = plt.figure(figsize=(9, 8))
    axes = figure.add_subplot(projection='3d')
    _plot_world(axes, record.world, record.world_updates)
    if record.grid_path is not None:
        axes.plot(*record.grid_path.T, color='0.4', linewidth=1, label='A* path (last)')
    if record.waypoints is not None and len(record.waypoints):
        axes.plot(*record.waypoints.T, 'o', color='tab:orange', markersize=4,
                  label='waypoints (last)')
    colors = plt.get_cmap('tab10')
    for index, span in enumerate(record.flown):
        axes.plot(*_flown_samples(span).T, color=colors(index % 10), linewidth=1.5,
                  label=f'trajectory {index + 1} (t_s {span.stamp_ns * 1e-9:.2f} s)'
                  if index < 8 else None)
    if len(record.odom.positions):
        axes.plot(*record.odom.positions.T, '--', color='tab:red', linewidth=1, label='flown')
    axes.scatter(*record.start, color='green', s=40, label='start')
    goals = np.array([g['position'] for g in record.goals if g['position'] is not None])
    if len(goals):
        axes.scatter(*goals.T, color='black', marker='*', s=80, label='goals')
    axes.legend(loc='upper left', fontsize=8)
    axes.set_title('quadflight: planned, smoothed and flown')
    figure.savefig(path, dpi=110, bbox_inches='tight')
    plt.close(figure)


def _relative_seconds(stamps_ns, origin_ns) -> np.ndarray:
    return (np.asarray(stamps_ns) - origin_ns) * 1e-9


def _origin_ns(record: FlightRecord) -> int:
    """[ns] the plots' time origin: the first trajectory's start, else the first sample."""
    if record.flown:
        return round(record.flown[0].start_s * 1e9)
    return int((record.odom.stamps_ns[:1].tolist() or [0])[0])


def plot_profiles(record: FlightRecord, path) -> None:
    """Position and velocity per axis against sim time: flown (solid) and desired (dashed)."""
    import matplotlib.pyplot as plt
    origin = _origin_ns(record)
    reference = record.reference
    figure, axes = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    for row, (label, attribute) in enumerate((('position [m]', 'positions'),
                                              ('velocity [m/s]', 'velocities'))):
        for axis, color in zip(range(3), ('tab:red', 'tab:green', 'tab:blue')):
            name = 'xyz'[axis]
            axes[row].plot(_relative_seconds(record.odom.stamps_ns, origin),
                           getattr(record.odom, attribute)[:, axis], color=color, label=name)
            axes[row].plot(_relative_seconds(reference.stamps_ns, origin),
                           getattr(reference, attribute)[:, axis], '--', color=color,
                           linewidth=0.8, label=f'{name} desired')
        axes[row].set_ylabel(label)
        axes[row].grid(alpha=0.3)
    axes[0].legend(ncol=6, fontsize=8)
    axes[1].set_xlabel('time since the trajectory start [s]')
    figure.savefig(path, dpi=110, bbox_inches='tight')
    plt.close(figure)


def plot_tracking_error(record: FlightRecord, path) -> None:
    """|p - p_d| against sim time."""
    import matplotlib.pyplot as plt
    origin = _origin_ns(record)
    stamps, errors = paired_tracking_errors(record.odom, record.reference)
    figure, axes = plt.subplots(figsize=(10, 3.5))
    axes.plot(_relative_seconds(stamps, origin), errors * 100.0, color='tab:purple')
    axes.set_xlabel('time since the trajectory start [s]')
    axes.set_ylabel('position error [cm]')
    axes.grid(alpha=0.3)
    figure.savefig(path, dpi=110, bbox_inches='tight')
    plt.close(figure)


TRIGGER_COLORS = {'goal': 'tab:green', 'map': 'tab:red', 'retry': 'tab:purple'}


def plot_timeline(record: FlightRecord, path) -> None:
    """Speed and tracking error against sim time since the first goal, with the events, the
    goals (sent, reached) and the replans (from trigger to switch time) marked."""
    import matplotlib.pyplot as plt
    origin = record.first_goal_ns if record.first_goal_ns is not None else _origin_ns(record)
    figure, (speed_axes, error_axes) = plt.subplots(2, 1, figsize=(11, 6), sharex=True)
    times = _relative_seconds(record.odom.stamps_ns, origin)
    speed_axes.plot(times, np.linalg.norm(record.odom.velocities, axis=1), color='tab:blue')
    stamps, errors = paired_tracking_errors(record.odom, record.reference)
    error_axes.plot(_relative_seconds(stamps, origin), errors * 100.0, color='tab:purple')
    for event in record.events:
        if event['published_time_s'] is not None:
            at = event['published_time_s'] - origin * 1e-9
            for axes in (speed_axes, error_axes):
                axes.axvline(at, color='tab:orange', linestyle=':')
            speed_axes.annotate(f"event {event['index']}: {event['description']}", (at, 1.0),
                                xycoords=('data', 'axes fraction'), rotation=90, fontsize=7,
                                va='top', ha='right')
    for replan in record.replans:
        color = TRIGGER_COLORS.get(replan['trigger'], 'black')
        trigger = replan['sim_time_s'] - origin * 1e-9
        switch = replan['switch_time_s'] - origin * 1e-9
        speed_axes.plot([trigger, switch], [0.0, 0.0], '-|', color=color, linewidth=3,
                        label=f"replan ({replan['trigger']})")
    for goal in record.goals:
        for key, marker in (('sent_time_s', '^'), ('reached_time_s', '*')):
            if goal[key] is not None:
                speed_axes.plot(goal[key] - origin * 1e-9, 0.0, marker, color='black',
                                markersize=9, label='goal sent' if marker == '^' else 'reached')
    handles, labels = speed_axes.get_legend_handles_labels()
    unique = dict(zip(labels, handles))
    speed_axes.legend(unique.values(), unique.keys(), fontsize=8, loc='upper right')
    speed_axes.set_ylabel('speed [m/s]')
    error_axes.set_ylabel('position error [cm]')
    error_axes.set_xlabel('sim time since the first goal [s]')
    for axes in (speed_axes, error_axes):
        axes.grid(alpha=0.3)
    figure.savefig(path, dpi=110, bbox_inches='tight')
    plt.close(figure)


PLOTS = {'flight_3d.png': plot_flight_3d, 'profiles.png': plot_profiles,
         'tracking_error.png': plot_tracking_error, 'timeline.png': plot_timeline}


def write_plots(record: FlightRecord, out_dir) -> list:
    """Every plot of PLOTS into out_dir; returns the paths written."""
    import matplotlib
    matplotlib.use('Agg')
    written = []
    for name, plot in PLOTS.items():
        path = pathlib.Path(out_dir) / name
        plot(record, path)
        written.append(path)
    return written
