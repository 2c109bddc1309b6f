"""quad-cf: trajectories to and for a real Crazyflie.

    quad-cf fly TRAJECTORY --uri URI [--dry-run] [--id N] [--piece-offset K] [--timescale S]
                [--absolute | --relative] [--relative-yaw] [--reversed] [--height H]
                [--takeoff-duration T] [--land-height H] [--land-duration T]
                [--approach-duration T]
    quad-cf export FLIGHT --out DIR

`fly` flies an exported trajectory (a uav_trajectories .csv, or a raw .poly4d upload, as
quad-traj --csv/--poly4d and `quad-cf export` write them) on the Crazyflie at URI through cflib:
upload, define, arm, take off, start (relative to the hover point by default), land; Ctrl-C
sends the emergency stop. --dry-run checks everything without a radio: the same sequence runs
through cflib's own commander and memory classes on a recorder (quad_hardware.dry_run), and
the packets it would send are printed. `export` writes every trajectory a flight used (from
quad-fly --record's bag, else from its report.json) as .csv and .poly4d, with a JSON summary of
pieces, bytes and float32 error (quad_hardware.flight_export). Any error: exit code 2 (1 for
a radio that fails) and one line on stderr.
"""
from __future__ import annotations

import argparse
import json
import re
import sys
import time

from quad_common.cli import ArgumentParser, UsageError, bad_input
from quad_crazyflie.export import read_poly4d, read_uav_csv
from quad_crazyflie.memory import TRAJECTORY_IDS, TrajectoryMemoryError
from quad_hardware.flight import FlightError, FlightPlan, fly

PROGRAM = 'quad-cf'
URI = re.compile(r'^(radio|usb|udp|tcp|debug)://\S+$')


def _parser() -> argparse.ArgumentParser:
    parser = ArgumentParser(prog=PROGRAM, description='Fly exported trajectories on a real '
                            'Crazyflie through cflib, and export those a flight used.')
    commands = parser.add_subparsers(dest='command', required=True)
    flying = commands.add_parser('fly', help='fly an exported trajectory')
    flying.add_argument('trajectory', metavar='TRAJECTORY',
                        help='uav_trajectories .csv or raw .poly4d')
    flying.add_argument('--uri', required=True, help='the Crazyflie, e.g. '
                        'radio://0/80/2M/E7E7E7E7E7')
    flying.add_argument('--dry-run', action='store_true',
                        help='check everything and print the packets, without a radio')
    flying.add_argument('--id', type=int, default=1, dest='trajectory_id',
                        help=f'trajectory id, 0..{TRAJECTORY_IDS - 1} (default 1)')
    flying.add_argument('--piece-offset', type=int, default=0, metavar='K',
                        help='write the pieces from piece K of the memory (default 0)')
    flying.add_argument('--timescale', type=float, default=1.0, metavar='S',
                        help='> 1: slower (default 1)')
    where = flying.add_mutually_exclusive_group()
    where.add_argument('--relative', dest='relative', action='store_true', default=True,
                       help='start where the vehicle hovers (default)')
    where.add_argument('--absolute', dest='relative', action='store_false',
                       help="fly it where it is: go to its first point first")
    flying.add_argument('--relative-yaw', action='store_true',
                        help='also turn it to the hover yaw (cflib >= 0.1.29)')
    flying.add_argument('--reversed', action='store_true', help='fly it backwards')
    flying.add_argument('--height', type=float, default=1.0, metavar='H',
                        help='[m] takeoff height (default 1)')
    flying.add_argument('--takeoff-duration', type=float, default=2.0, metavar='T',
                        help='[s] (default 2)')
    flying.add_argument('--land-height', type=float, default=0.0, metavar='H',
                        help='[m] (default 0)')
    flying.add_argument('--land-duration', type=float, default=2.0, metavar='T',
                        help='[s] (default 2)')
    flying.add_argument('--approach-duration', type=float, default=3.0, metavar='T',
                        help="[s] --absolute: the go_to to its first point (default 3)")
    exporting = commands.add_parser('export', help='export every trajectory a flight used')
    exporting.add_argument('flight', metavar='FLIGHT',
                           help='a quad-fly output folder, or a bag folder')
    exporting.add_argument('--out', required=True, metavar='DIR', help='where to write')
    return parser


def read_trajectory(path: str):
    """(durations, coefficients) of an exported file, by its suffix."""
    if path.endswith('.poly4d'):
        pieces = read_poly4d(path)
        return pieces.durations.astype(float), pieces.coefficients.astype(float)
    if path.endswith('.csv'):
        trajectory = read_uav_csv(path)
        return trajectory.segment_durations, trajectory.coefficients
    raise UsageError(f'{path}: expected a .csv (uav_trajectories) or .poly4d file')


def flight_plan(args) -> FlightPlan:
    if not URI.match(args.uri):
        raise UsageError(f'--uri {args.uri!r} is not a cflib URI (radio://0/80/2M/E7E7E7E7E7, '
                         'usb://0, udp://..., tcp://...)')
    durations, coefficients = read_trajectory(args.trajectory)
    plan = FlightPlan(durations, coefficients, trajectory_id=args.trajectory_id,
                      piece_offset=args.piece_offset, timescale=args.timescale,
                      relative=args.relative, relative_yaw=args.relative_yaw,
                      reversed=args.reversed, height_m=args.height,
                      takeoff_duration_s=args.takeoff_duration, land_height_m=args.land_height,
                      land_duration_s=args.land_duration,
                      approach_duration_s=args.approach_duration)
    plan.check()
    return plan


def dry_run(plan: FlightPlan) -> list:
    """The lines the dry run prints: every recorded command, then where the setpoints go on
    the firmware's commander."""
    from quad_hardware.dry_run import DryRunCrazyflie, replay
    crazyflie = DryRunCrazyflie()
    fly(crazyflie, plan, crazyflie.wait)
    return ([command.describe() for command in crazyflie.commands]
            + [replay(crazyflie).describe()])


def fly_radio(uri: str, plan: FlightPlan) -> None:
    """Connect, fly, disconnect (cflib's SyncCrazyflie); RuntimeError for a radio failure."""
    import cflib.crtp
    from cflib.crazyflie import Crazyflie
    from cflib.crazyflie.syncCrazyflie import SyncCrazyflie
    cflib.crtp.init_drivers()
    try:
        with SyncCrazyflie(uri, cf=Crazyflie(rw_cache=None)) as connected:
            fly(connected.cf, plan, time.sleep, lambda line: print(line, flush=True))
    except (FlightError, KeyboardInterrupt):
        raise
    except Exception as error:   # cflib raises bare Exceptions for link failures
        raise RuntimeError(f'{uri}: {error}') from None


def export(flight, out) -> dict:
    """quad-cf export; UsageError naming a flight without trajectories."""
    from quad_hardware.flight_export import FlightExportError, export_flight
    try:
        return export_flight(flight, out)
    except FlightExportError as error:
        raise UsageError(str(error)) from None
    except OSError as error:
        raise UsageError(f'cannot write {out}: {error.strerror}') from None


def main(argv=None) -> int:
    try:
        args = _parser().parse_args(sys.argv[1:] if argv is None else argv)
        if args.command == 'export':
            print(json.dumps(export(args.flight, args.out)))
            return 0
        plan = flight_plan(args)
        if args.dry_run:
            print('\n'.join(dry_run(plan)))
            return 0
        fly_radio(args.uri, plan)
    except (UsageError, FlightError, TrajectoryMemoryError) as error:
        return bad_input(PROGRAM, error)
    except KeyboardInterrupt:
        # fly() has sent the emergency stop if the vehicle was armed
        print(f'{PROGRAM}: interrupted', file=sys.stderr)
        return 130
    except RuntimeError as error:
        print(f'{PROGRAM}: {error}', file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
