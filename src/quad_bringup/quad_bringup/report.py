"""The flight report: numbers (report.json) and pictures (PNG) of one mission (no rclpy).

Tracking error pairs each ground-truth sample (/sim/ground_truth: /odom without its noise and
latency) with the reference of the same stamp. The controller
publishes that reference on /reference, stamped with the odometry time it answers: the trajectory
it follows (from the start it actually used) evaluated at that time, hovering at its start
before and holding its end after. The orchestrator recomputes it from the trajectory rather than
subscribing to /reference (a second control-rate stream would slow the lock-step loop); the
whole-graph tests check the two agree against a recorded /reference. Clearance is measured to
the true, uninflated obstacle boxes.
"""
from __future__ import annotations

import dataclasses
import json
import pathlib
import typing

import numpy as np

from quad_model.polynomial import PiecewisePolynomial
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


@dataclasses.dataclass
class FlightRecord:
    """Everything one mission produced that the report uses. Sim times in ns, wall in s."""

    world: World
    world_file: str
    vehicle: str
    """the vehicle preset or file every node flew"""
    start: np.ndarray
    goal: typing.Optional[np.ndarray]
    """None when no goal came (quad-fly --wait-for-goal)"""
    mode: str
    """'separate processes' or 'in-process', and 'lock-step' or 'real-time xF'"""
    odom: StreamSamples
    reference: StreamSamples
    planner_status: typing.Optional[dict] = None
    trajectory_status: typing.Optional[dict] = None
    grid_path: typing.Optional[np.ndarray] = None
    waypoints: typing.Optional[np.ndarray] = None
    trajectory: typing.Optional[PiecewisePolynomial] = None
    trajectory_start_ns: typing.Optional[int] = None
    goal_sent_ns: typing.Optional[int] = None
    end_ns: typing.Optional[int] = None
    flight_wall_time_s: float = 0.0
    reached_goal: bool = False
    crashed: bool = False
    failure: str = ''
    odom_lost: int = 0
    """/odom messages lost before the orchestrator took them (a starved orchestrator)"""
    bag: typing.Optional[dict] = None
    """{'path': the bag directory, 'lost_messages': topic -> count} when recorded"""
    processes: dict = dataclasses.field(default_factory=dict)
    """node name -> {'pid': process id (separate processes only), 'ended': how it stopped}"""
    environment: dict = dataclasses.field(default_factory=dict)
    """the wind and odometry noise settings of the sim (quad-fly --wind-speed, --turbulence,
    --seed, --odom-noise, --odom-latency)"""


def reference_samples(trajectory: PiecewisePolynomial, start_ns: int,
                      stamps_ns: np.ndarray) -> StreamSamples:
    """The controller's reference at each of `stamps_ns`: `trajectory` from `start_ns`, at its
    start before and at its end after (what /reference carries)."""
    times = np.clip((np.asarray(stamps_ns, dtype=np.int64) - start_ns) * 1e-9, 0.0,
                    trajectory.duration)
    return StreamSamples(np.asarray(stamps_ns, dtype=np.int64),
                         trajectory.evaluate(times)[:, :3], trajectory.evaluate(times, 1)[:, :3])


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


def build_report(record: FlightRecord) -> dict:
    """The report.json content."""
    planner, trajectory = record.planner_status or {}, record.trajectory_status or {}
    duration = record.trajectory.duration if record.trajectory is not None else None
    errors = np.zeros(0)
    if record.trajectory_start_ns is not None and duration is not None:
        window = record.odom.between(record.trajectory_start_ns,
                                     record.trajectory_start_ns + round(duration * 1e9))
        _, errors = paired_tracking_errors(window, record.reference)
    flown = record.odom.positions
    if record.goal_sent_ns is not None:
        flown = record.odom.between(record.goal_sent_ns, record.end_ns or 2 ** 63 - 1).positions
    clearance = record.world.distance_to_blocks(flown) if len(flown) else np.zeros(0)
    flight_sim_s = (_seconds(record.end_ns - record.goal_sent_ns)
                    if record.end_ns is not None and record.goal_sent_ns is not None else None)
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
        'trajectory_duration_s': duration,
        'trajectory_start_time_s': _seconds(record.trajectory_start_ns),
        'trajectory_max_speed_mps': trajectory.get('max_speed_mps'),
        'tracking_error_rms_m': float(np.sqrt(np.mean(errors ** 2))) if errors.size else None,
        'tracking_error_max_m': float(errors.max()) if errors.size else None,
        'tracking_samples': int(errors.size),
        'min_clearance_m': float(clearance.min()) if clearance.size else None,
        'odom_samples': int(len(record.odom.stamps_ns)),
        'odom_messages_lost': record.odom_lost,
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


def _plot_world(axes, world: World) -> None:
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection
    for block in world.blocks:
        axes.add_collection3d(Poly3DCollection(
            _box_faces(block.extents), facecolor=tuple(block.color), edgecolor='k',
            linewidths=0.2, alpha=0.25))
    low, high = world.low, world.high
    axes.set_xlim(low[0], high[0])
    axes.set_ylim(low[1], high[1])
    axes.set_zlim(low[2], high[2])
    axes.set_box_aspect(tuple(high - low))
    axes.set_xlabel('x [m]')
    axes.set_ylabel('y [m]')
    axes.set_zlabel('z [m]')


def plot_flight_3d(record: FlightRecord, path) -> None:
    """Obstacles, the A* path, the waypoints, the smoothed trajectory and the flown track."""
    import matplotlib.pyplot as plt
    figure = plt.figure(figsize=(9, 8))
    axes = figure.add_subplot(projection='3d')
    _plot_world(axes, record.world)
    if record.grid_path is not None:
        axes.plot(*record.grid_path.T, color='0.4', linewidth=1, label='A* path')
    if record.waypoints is not None:
        axes.plot(*record.waypoints.T, 'o', color='tab:orange', markersize=4, label='waypoints')
    if record.trajectory is not None:
        _, samples = record.trajectory.sample(PLOT_SAMPLE_STEP_S)
        axes.plot(*samples[:, :3].T, color='tab:blue', linewidth=1.5, label='min-snap')
    if len(record.odom.positions):
        axes.plot(*record.odom.positions.T, '--', color='tab:red', linewidth=1, label='flown')
    axes.scatter(*record.start, color='green', s=40, label='start')
    if record.goal is not None:
        axes.scatter(*record.goal, color='black', marker='*', s=80, label='goal')
    axes.legend(loc='upper left')
    axes.set_title('quadflight: planned, smoothed and flown')
    figure.savefig(path, dpi=110, bbox_inches='tight')
    plt.close(figure)


def _relative_seconds(stamps_ns, origin_ns) -> np.ndarray:
    return (stamps_ns - origin_ns) * 1e-9


def plot_profiles(record: FlightRecord, path) -> None:
    """Position and velocity per axis against sim time: flown (solid) and desired (dashed)."""
    import matplotlib.pyplot as plt
    origin = record.trajectory_start_ns or (record.odom.stamps_ns[:1].tolist() or [0])[0]
    figure, axes = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    for row, (label, attribute) in enumerate((('position [m]', 'positions'),
                                              ('velocity [m/s]', 'velocities'))):
        for axis, color in zip(range(3), ('tab:red', 'tab:green', 'tab:blue')):
            name = 'xyz'[axis]
            axes[row].plot(_relative_seconds(record.odom.stamps_ns, origin),
                           getattr(record.odom, attribute)[:, axis], color=color, label=name)
            axes[row].plot(_relative_seconds(record.reference.stamps_ns, origin),
                           getattr(record.reference, attribute)[:, axis], '--', color=color,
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
    origin = record.trajectory_start_ns or (record.odom.stamps_ns[:1].tolist() or [0])[0]
    stamps, errors = paired_tracking_errors(record.odom, record.reference)
    figure, axes = plt.subplots(figsize=(10, 3.5))
    axes.plot(_relative_seconds(stamps, origin), errors * 100.0, color='tab:purple')
    axes.set_xlabel('time since the trajectory start [s]')
    axes.set_ylabel('position error [cm]')
    axes.grid(alpha=0.3)
    figure.savefig(path, dpi=110, bbox_inches='tight')
    plt.close(figure)


PLOTS = {'flight_3d.png': plot_flight_3d, 'profiles.png': plot_profiles,
         'tracking_error.png': plot_tracking_error}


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
