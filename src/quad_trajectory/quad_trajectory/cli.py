"""quad-traj: a minimum-snap trajectory through waypoints from the command line (no ROS).

    quad-traj --waypoints FILE.json [--total-time T]
              [--optimize-durations | --no-optimize-durations]
              [--gradient analytic|finite-difference] [--solver direct|osqp]
              [--max-speed V] [--max-acceleration A] [--world WORLD] [--resolution R]
              [--margin M] [--vehicle NAME|FILE.yaml] [--config config/trajectory.yaml]
              [--output FILE.json] [--csv FILE.csv] [--poly4d FILE.poly4d] [--max-pieces N]

FILE.json is a JSON list of [x, y, z] (or [x, y, z, yaw]) waypoints [m, rad]. Prints one JSON
object: segment_durations, total_time, cost (per axis and mean over x, y, z), iterations,
solve_time_s and the rest of the build's figures. --output writes the trajectory (see
quad_trajectory.trajectory_io); --csv the Crazyflie uav_trajectories CSV and --poly4d the raw
upload cflib writes into the trajectory memory (quad_crazyflie.export), and the summary then
carries `crazyflie`: pieces, bytes against the 4096-byte memory and the float32 evaluation's
largest position error. A trajectory of more than 31 pieces is refused for them, unless
--max-pieces N plans it into at most N segments (dropping waypoints; a lone segment is written
as two pieces, so N >= 2). --world (a file or a
shipped world's name) turns on the collision check and repair against the world's inflated map,
built as the planner builds it (--resolution and --margin, else the world file's, else 0.1 m and
0.2 m). --vehicle is a preset or a vehicle file (default meam620). Options default to
quad_trajectory.config's TrajectoryConfig, or to the quad_trajectory section of --config; the time
optimisation is off unless --optimize-durations (or the config file) turns it on. Any error: exit
code 2 and one line on stderr.
"""
import argparse
import json
import math
import sys

from quad_common.cli import ArgumentParser, UsageError, bad_input
from quad_common.names import TRAJECTORY_NODE
from quad_config.fields import ConfigError
from quad_config.files import load_config, read_json
from quad_crazyflie.export import CrazyflieExport
from quad_crazyflie.memory import MAX_PIECES, TrajectoryMemoryError
from quad_model.vehicle import load_vehicle
from quad_trajectory.builder import build_trajectory
from quad_trajectory.config import GRADIENTS, TrajectoryConfig
from quad_trajectory.errors import TrajectoryError
from quad_trajectory.minsnap import METHODS
from quad_trajectory.segment_budget import build_within_segments
from quad_trajectory.trajectory_io import TrajectoryFileError, result_summary, write_json
from quad_world.occupancy import OccupancyMapError, load_occupancy_map
from quad_world.world import WorldFileError

PROGRAM = 'quad-traj'


def _parser() -> argparse.ArgumentParser:
    parser = ArgumentParser(
        prog=PROGRAM, description='Build a minimum-snap trajectory through waypoints '
        '(optionally with optimised segment durations and a collision check) and print its '
        'figures as JSON.')
    parser.add_argument('--waypoints', required=True, metavar='FILE.json',
                        help='JSON list of [x, y, z] (or [x, y, z, yaw]) waypoints [m, rad]')
    parser.add_argument('--total-time', type=float, metavar='T',
                        help='[s] duration before the feasibility stretch (default: from the '
                        'speed and acceleration limits)')
    parser.add_argument('--optimize-durations', action=argparse.BooleanOptionalAction,
                        default=None, help='optimise the segment durations at fixed total time '
                        '(default: off)')
    parser.add_argument('--gradient', choices=GRADIENTS, help='time-optimisation gradient')
    parser.add_argument('--solver', choices=METHODS, help='min-snap solver')
    parser.add_argument('--max-speed', type=float, metavar='V', help='[m/s] speed limit')
    parser.add_argument('--max-acceleration', type=float, metavar='A',
                        help='[m/s^2] acceleration limit')
    parser.add_argument('--world', metavar='WORLD',
                        help='check and repair collisions against this world (file or name)')
    parser.add_argument('--resolution', type=float, metavar='R',
                        help="[m] voxel edge of the collision map (default: the world file's, "
                        'else 0.1)')
    parser.add_argument('--margin', type=float, metavar='M',
                        help="[m] obstacle inflation (default: the world file's, else 0.2)")
    parser.add_argument('--vehicle', metavar='NAME|FILE.yaml',
                        help='vehicle preset or file for the limits (default: meam620)')
    parser.add_argument('--config', metavar='FILE.yaml',
                        help='ROS parameter file whose quad_trajectory section sets the defaults')
    parser.add_argument('--output', metavar='FILE.json', help='write the trajectory as JSON')
    parser.add_argument('--csv', metavar='FILE.csv',
                        help='write the Crazyflie uav_trajectories CSV (Crazyswarm2, cflib)')
    parser.add_argument('--poly4d', metavar='FILE.poly4d',
                        help="write the raw poly4d upload (cflib's TrajectoryMemory bytes)")
    parser.add_argument('--max-pieces', type=int, metavar='N',
                        help=f'plan into at most N segments, 2..{MAX_PIECES} (the Crazyflie '
                        'trajectory memory holds 31 pieces), dropping waypoints')
    return parser


def read_waypoints(path) -> list:
    """The waypoint list of a JSON file (shape and values are checked by the builder)."""
    data = read_json(path, UsageError, 'waypoints file')
    if not isinstance(data, list):
        raise UsageError(f'{path}: expected a JSON list of [x, y, z] waypoints')
    return data


def _config(args) -> TrajectoryConfig:
    if args.total_time is not None and not (math.isfinite(args.total_time)
                                            and args.total_time > 0):
        raise UsageError(f'--total-time must be a finite number > 0 s, got {args.total_time}')
    optimize = args.optimize_durations
    if optimize is None and args.config is None:
        optimize = False  # the CLI's default, as the issue specifies; the node's is on
    return load_config(TrajectoryConfig, args.config, TRAJECTORY_NODE,
                       total_time_s=args.total_time, optimize_durations=optimize,
                       gradient=args.gradient, solver=args.solver,
                       max_speed_mps=args.max_speed, max_acceleration_mps2=args.max_acceleration,
                       vehicle=args.vehicle)


def _write(path, writer) -> None:
    try:
        writer(path)
    except OSError as error:
        raise UsageError(f'cannot write {path}: {error.strerror}') from None


def _max_pieces(args):
    if args.max_pieces is not None and not 2 <= args.max_pieces <= MAX_PIECES:
        raise UsageError(f'--max-pieces must be in 2..{MAX_PIECES} (a lone segment is written '
                         f'as two pieces; the memory holds {MAX_PIECES}), got {args.max_pieces}')
    return args.max_pieces


def run(argv) -> dict:
    """Parse `argv`, build, write the files; the printed summary, or an error."""
    args = _parser().parse_args(argv)
    config = _config(args)
    max_pieces = _max_pieces(args)
    waypoints = read_waypoints(args.waypoints)
    occupancy_map = (load_occupancy_map(args.world, args.resolution, args.margin)
                     if args.world else None)
    vehicle = load_vehicle(config.vehicle)
    dropped = 0
    if max_pieces is None:
        result = build_trajectory(waypoints, config, occupancy_map, vehicle)
    else:
        result, dropped = build_within_segments(waypoints, max_pieces, config, occupancy_map,
                                                vehicle)
    summary = result_summary(result)
    if max_pieces is not None:
        summary['waypoints_dropped'] = dropped
    # refused (more than 31 pieces) before any file is written
    export = CrazyflieExport.of(result.trajectory) if args.csv or args.poly4d else None
    if args.output:
        _write(args.output, lambda path: write_json(path, result.trajectory))
    if export is not None:
        if args.csv:
            _write(args.csv, export.write_csv)
        if args.poly4d:
            _write(args.poly4d, export.write_poly4d)
        summary['crazyflie'] = export.report().as_dict()
    return summary


def main(argv=None) -> int:
    try:
        summary = run(sys.argv[1:] if argv is None else argv)
    except (UsageError, ConfigError, TrajectoryError, TrajectoryFileError, WorldFileError,
            OccupancyMapError, TrajectoryMemoryError) as error:
        return bad_input(PROGRAM, error)
    print(json.dumps(summary))
    return 0


if __name__ == '__main__':
    sys.exit(main())
