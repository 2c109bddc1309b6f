"""`quad-fly`: start the graph, fly from start to goal, record, and report.

    quad-fly [--world WORLD] [--vehicle NAME|FILE.yaml] [--start X Y Z]
             [--goal X Y Z | --wait-for-goal] [--total-time T] [--out DIR] [--record]
             [--in-process] [--realtime [FACTOR] | --lock-step] [--foxglove [PORT]]
             [--params FILE.yaml]

Exit code 0 only when the vehicle settled at the goal without a crash; 1 for a failed flight
(the report says why), 2 for a mission that cannot start (bad world, goal, parameters), 130 when
interrupted (Ctrl-C or SIGTERM: the nodes are still stopped and the bag and report written).
"""
from __future__ import annotations

import argparse
import datetime
import signal
import sys

from quad_bringup.foxglove_layout import layout_path
from quad_bringup.foxglove_view import DEFAULT_PORT
from quad_bringup.mission import MissionError, build_mission, write_parameters
from quad_common.cli import ArgumentParser, UsageError, bad_input


class Interrupted(BaseException):
    """SIGINT or SIGTERM: stop everything cleanly and still write what was recorded."""


def _interrupt(signum, frame):
    raise Interrupted(signal.Signals(signum).name)


def parse_arguments(argv):
    parser = ArgumentParser(prog='quad-fly', description=__doc__.splitlines()[0],
                            formatter_class=argparse.RawDescriptionHelpFormatter,
                            epilog='\n'.join(__doc__.splitlines()[6:]))
    parser.add_argument('--world', help='world JSON file or the name of a shipped world '
                        '(config/worlds/: default, maze, forest, window; default: default)')
    parser.add_argument('--vehicle', metavar='NAME|FILE.yaml',
                        help='the vehicle of every node: a preset (config/vehicles/: meam620, '
                        'crazyflie) or a vehicle file (default: meam620)')
    parser.add_argument('--start', type=float, nargs=3, metavar=('X', 'Y', 'Z'),
                        help='[m] start (default: the world file\'s)')
    parser.add_argument('--goal', type=float, nargs=3, metavar=('X', 'Y', 'Z'),
                        help='[m] goal (default: the world file\'s)')
    parser.add_argument('--wait-for-goal', action='store_true',
                        help='send no goal: fly the first one another node publishes on '
                        '/goal_pose (RViz\'s 2D Goal Pose tool, quad-topic pub, ros2 topic pub)')
    parser.add_argument('--total-time', type=float, metavar='T',
                        help='[s] trajectory duration (default: the world file\'s total_time, '
                        'else from the speed limits)')
    stamp = datetime.datetime.now().strftime('%Y%m%d-%H%M%S')
    parser.add_argument('--out', default=f'out/flight-{stamp}',
                        help='output directory (report, plots, logs, bag)')
    parser.add_argument('--record', action='store_true', help='record a rosbag2 bag in DIR/bag')
    parser.add_argument('--in-process', action='store_true',
                        help='all nodes in this process on one executor')
    parser.add_argument('--realtime', type=float, nargs='?', const=1.0, metavar='FACTOR',
                        help='pace the sim by the wall clock (default lock-step, but real time '
                        'with --foxglove or --wait-for-goal)')
    parser.add_argument('--lock-step', action='store_true',
                        help='lock-step even with --foxglove or --wait-for-goal')
    parser.add_argument('--foxglove', type=int, nargs='?', const=DEFAULT_PORT, metavar='PORT',
                        help='serve a live Foxglove view on ws://localhost:PORT (default '
                        f'{DEFAULT_PORT}; layout: config/foxglove/quadflight.json)')
    parser.add_argument('--params', metavar='FILE.yaml',
                        help='ROS parameter file applied after config/<node>.yaml')
    return parser.parse_args(argv)


def main(argv=None) -> int:
    try:
        args = parse_arguments(sys.argv[1:] if argv is None else argv)
        mission = build_mission(args.world, args.start, args.goal, args.total_time, args.out,
                                args.record, args.in_process, args.realtime, args.params,
                                args.wait_for_goal, args.vehicle, args.foxglove,
                                args.lock_step)
    except (UsageError, MissionError) as error:
        return bad_input('quad-fly', error)
    if mission.foxglove_port is not None:
        print(f'quad-fly: Foxglove view on ws://localhost:{mission.foxglove_port} (Foxglove app '
              f'or browser: open a connection to it; layout: {layout_path()})', flush=True)
    from quad_bringup.flight import run_flight
    previous = {sig: signal.signal(sig, _interrupt) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        return run_flight(mission, write_parameters(mission), Interrupted)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


if __name__ == '__main__':
    sys.exit(main())
