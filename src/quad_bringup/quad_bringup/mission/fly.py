"""`quad-fly`: start the graph, fly from start to goal, record, and report.

    quad-fly [--world WORLD] [--vehicle NAME|FILE.yaml] [--start X Y Z] [--goal X Y Z ...]
             [--wait-for-goal] [--total-time T] [--out DIR] [--record] [--in-process]
             [--realtime [FACTOR] | --lock-step] [--foxglove [PORT]] [--params FILE.yaml]
             [--wind-speed VX VY VZ] [--turbulence SIGMA] [--seed N] [--odom-noise mocap]
             [--odom-latency PERIODS] [--restarts N] [--hang-timeout S]
             [--control onboard|offboard] [--no-deconfliction]
    quad-fly --crazyswarm2 [crazyflies.yaml] [--record] [--out DIR] [--realtime [FACTOR]]

Goals are flown in order (--goal may be given several times; default: the world file's, unless
its events give goals); a goal from any other node replaces the current one. The world file's
events are published at their times. With --wait-for-goal quad-fly keeps flying the goals other
nodes publish until Ctrl-C. Exit code 0 when the last goal accepted was reached without a crash
(a refused goal leaves the goal in force unchanged; the report lists it); 1 for a failed flight
(the report says why); 2 for a mission that cannot start (bad world, events, goal, parameters);
130 when interrupted (Ctrl-C or SIGTERM: the nodes are still stopped and the bag and report
written), except with --wait-for-goal, where Ctrl-C ends the session with the outcome of its
last goal accepted. A world with "vehicles" flies every vehicle's goals at once and ends when
all are reached (exit 0) or one fails (exit 1, the report names it): docs/swarm.md.
"""
from __future__ import annotations

import argparse
import datetime
import signal
import sys

from quad_bringup.view.foxglove_layout import layout_path, write_swarm_layout
from quad_tools.foxglove_view import DEFAULT_PORT
from quad_bringup.mission.mission import Mission, MissionError, build_mission, write_parameters
from quad_bringup.mission.supervision import DEFAULT_HANG_TIMEOUT_S, DEFAULT_RESTART_LIMIT
from quad_common.cli import ArgumentParser, UsageError, bad_input


class Interrupted(BaseException):
    """SIGINT or SIGTERM: stop everything cleanly and still write what was recorded."""


def _interrupt(signum, frame):
    raise Interrupted(signal.Signals(signum).name)


def parse_arguments(argv):
    parser = ArgumentParser(prog='quad-fly', description=__doc__.splitlines()[0],
                            formatter_class=argparse.RawDescriptionHelpFormatter,
                            epilog='\n'.join(__doc__.splitlines()[10:]))
    parser.add_argument('--world', help='world JSON file or the name of a shipped world '
                        '(config/worlds/: default, maze, forest, window; default: default)')
    parser.add_argument('--vehicle', metavar='NAME|FILE.yaml',
                        help='the vehicle of every node: a preset (config/vehicles/: meam620, '
                        'crazyflie) or a vehicle file (default: meam620)')
    parser.add_argument('--start', type=float, nargs=3, metavar=('X', 'Y', 'Z'),
                        help='[m] start (default: the world file\'s)')
    parser.add_argument('--goal', type=float, nargs=3, metavar=('X', 'Y', 'Z'), action='append',
                        help='[m] a goal; give it several times for goals flown in order '
                        '(default: the world file\'s)')
    parser.add_argument('--wait-for-goal', action='store_true',
                        help='keep flying the goals other nodes publish on /goal_pose (RViz\'s '
                        '2D Goal Pose tool, quad-topic pub, ros2 topic pub) until Ctrl-C')
    parser.add_argument('--total-time', type=float, metavar='T',
                        help='[s] duration of the first trajectory, from the start (default: '
                        'the world file\'s total_time with its own goal, else from the speed '
                        'limits; later plans always take theirs from the limits)')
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
    parser.add_argument('--wind-speed', type=float, nargs=3, metavar=('VX', 'VY', 'VZ'),
                        help='[m/s] mean wind, world frame (default: calm)')
    parser.add_argument('--turbulence', type=float, metavar='SIGMA',
                        help='[m/s] Dryden turbulence intensity (MIL-HDBK-1797); 0: none')
    parser.add_argument('--seed', type=int, metavar='N',
                        help='seed of the turbulence and the odometry noise (default 0)')
    parser.add_argument('--odom-noise', choices=('mocap',),
                        help="noise on /odom: 'mocap', rotorpy's motion-capture densities "
                        '(ground truth stays on /sim/ground_truth, which the report uses)')
    parser.add_argument('--odom-latency', type=int, metavar='PERIODS',
                        help='[control periods] latency of /odom')
    parser.add_argument('--restarts', type=int, default=DEFAULT_RESTART_LIMIT, metavar='N',
                        help='restart a planner, trajectory server or controller that dies or '
                        f'hangs up to N times each (default {DEFAULT_RESTART_LIMIT}; 0: a '
                        "node's death ends the mission; separate processes only)")
    parser.add_argument('--hang-timeout', type=float, default=DEFAULT_HANG_TIMEOUT_S,
                        metavar='S', help="[s] wall time without a node's heartbeat after "
                        f'which it counts as hung (default {DEFAULT_HANG_TIMEOUT_S:g})')
    parser.add_argument('--control', choices=('onboard', 'offboard'),
                        help="where each vehicle's controller runs: 'offboard', a controller "
                        "node over /cmd_rotor_speeds (a one-vehicle world's only mode), or "
                        "'onboard', inside the simulator's step as on a Crazyflie (a world with "
                        'vehicles: its default; docs/swarm.md)')
    parser.add_argument('--no-deconfliction', dest='deconfliction', action='store_false',
                        help="a world with vehicles: plan each vehicle on its own, blind to the "
                        'others (by default the trajectory server deconflicts them; '
                        'docs/deconfliction.md)')
    parser.add_argument('--crazyswarm2', nargs='?', const='', metavar='crazyflies.yaml',
                        help="serve the file's enabled robots as Crazyswarm2's crazyflie_server "
                        'until Ctrl-C, in real time (default: config/crazyflies.yaml; '
                        'docs/crazyswarm2.md); --record, --out and --realtime apply')
    return parser.parse_args(argv)


def mission_of(args) -> Mission:
    """The checked Mission of parsed arguments (MissionError for a bad one)."""
    return build_mission(
        world_file=args.world, start=args.start, goals=args.goal, total_time_s=args.total_time,
        out_dir=args.out, record=args.record, in_process=args.in_process,
        real_time_factor=args.realtime, params_file=args.params,
        wait_for_goal=args.wait_for_goal, vehicle=args.vehicle, wind_speed=args.wind_speed,
        turbulence=args.turbulence, seed=args.seed, odom_noise=args.odom_noise,
        odom_latency=args.odom_latency, foxglove_port=args.foxglove, lock_step=args.lock_step,
        restart_limit=args.restarts, hang_timeout_s=args.hang_timeout, control=args.control,
        deconfliction=args.deconfliction)


# The options of a mission, which a Crazyswarm2 server has none of.
_MISSION_ONLY = ('world', 'vehicle', 'start', 'goal', 'wait_for_goal', 'total_time', 'in_process',
                 'lock_step', 'foxglove', 'params', 'wind_speed', 'turbulence', 'seed',
                 'odom_noise', 'odom_latency', 'control')


def _crazyswarm2(args) -> int:
    given = [name for name in _MISSION_ONLY if getattr(args, name) not in (None, False)]
    if given:
        raise UsageError(f"--crazyswarm2 serves Crazyswarm2's scripts, not a mission: "
                         f"{', '.join('--' + n.replace('_', '-') for n in given)} "
                         f"{'does' if len(given) == 1 else 'do'} not apply")
    from quad_tools.recorder import BagRecorder
    from quad_crazyswarm.server import default_crazyflies, serve
    return serve(args.crazyswarm2 or default_crazyflies(), args.out,
                 BagRecorder if args.record else None, args.realtime)


def main(argv=None) -> int:
    try:
        args = parse_arguments(sys.argv[1:] if argv is None else argv)
        if args.crazyswarm2 is not None:
            return _crazyswarm2(args)
        mission = mission_of(args)
    except (UsageError, MissionError) as error:
        return bad_input('quad-fly', error)
    layout = layout_path()
    if mission.swarm:  # every vehicle in the view: the shipped layout made for the swarm
        layout = write_swarm_layout([spec.name for spec in mission.vehicles], mission.out_dir)
    if mission.foxglove_port is not None:
        print(f'quad-fly: Foxglove view on ws://localhost:{mission.foxglove_port} (Foxglove app '
              f'or browser: open a connection to it; layout: {layout})', flush=True)
    from quad_bringup.mission.flight import run_flight
    previous = {sig: signal.signal(sig, _interrupt) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        return run_flight(mission, write_parameters(mission), Interrupted)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


if __name__ == '__main__':
    sys.exit(main())
