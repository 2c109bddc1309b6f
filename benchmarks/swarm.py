"""Benchmark of a swarm in one graph: the lock-step real-time factor against the number of
vehicles, control on board and off, beside Crazyswarm2's figures.

For N = 1, 4, 16 and 49 Crazyflies (the crazyflie preset and config/controller_crazyflie.yaml's
gains) on a grid 0.5 m apart, 1 m up, each case two flights: hovering (no trajectory), and
flying crossing-free tracks (every vehicle the same 2 m leg along +y in 4 s, a min-snap
trajectory on its /cfN/trajectory, so that the swarm keeps its spacing). Two modes:
- onboard: quad-onboard-node's simulator (quad_onboard) stepping every vehicle's law inside its
  step, lock-step, in a process of its own; /cfN/odom and /cfN/pose go up at 100 Hz;
- offboard: the swarm's quad_sim node in lock-step with one quad-controller-node serving every
  namespace, two processes: 2 N messages per control period between them.
One process per mode and N measures the hover, then sends the legs and measures the flight.
The real-time factor is sim time over wall time after a warm-up; the cost per vehicle-step is
wall time per control period over N [us]. The cores alone (SwarmSimulator.step and
OnboardLaws.commands, no ROS) give the compiled share of that cost. Crazyswarm2's issue #890
measured its crazyflie_sim (1 vehicle 0.70, 5: 0.15, 16: 0.05; after PR #891 7.99, 1.77,
0.60); the targets of issue 17: onboard 16 vehicles >= 4x, 49 >= 1x; offboard 4 >= 1x.

    .venv/bin/python benchmarks/swarm.py [--seconds 2] [--counts 1,4,16,49]

Prints the figures and writes benchmarks/results/swarm.json. Timings are wall times on a shared
machine: the ratios (onboard over offboard, same run) say more than the absolute figures.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import pathlib
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # tests.quad_control.references: the min-snap helper

from common import write_results  # noqa: E402

BIN = pathlib.Path(sys.executable).parent
CONTROLLER_CRAZYFLIE = ROOT / 'config' / 'controller_crazyflie.yaml'
SPACING_M = 0.5
HEIGHT_M = 1.0
LEG_M, LEG_S = 2.0, 4.0
WARM_UP_S = 0.5
START_TIMEOUT_S = 60.0
CONTROL_PERIOD_S = 0.002  # quad_sim's default 500 Hz
# Crazyswarm2 issue #890: vehicles -> real-time factor before and after its PR #891.
CRAZYSWARM2 = {1: (0.70, 7.99), 5: (0.15, 1.77), 16: (0.05, 0.60)}
TARGETS = {('onboard', 16): 4.0, ('onboard', 49): 1.0, ('offboard', 4): 1.0}


def starts(count: int) -> list:
    side = math.ceil(math.sqrt(count))
    return [[0.5 + SPACING_M * (i % side), 0.5 + SPACING_M * (i // side), HEIGHT_M]
            for i in range(count)]


def world_file(count: int, folder: pathlib.Path) -> str:
    points = starts(count)
    side = math.ceil(math.sqrt(count))
    extent = 1.0 + SPACING_M * side
    vehicles = [{'name': f'cf{i + 1}', 'start': p, 'goal': [p[0], p[1] + LEG_M, p[2]]}
                for i, p in enumerate(points)]
    path = folder / f'swarm{count}.json'
    path.write_text(json.dumps({'bounds': {'extents': [0, extent, 0, extent + LEG_M, 0, 3]},
                                'vehicles': vehicles}))
    return str(path)


def leg_messages(count: int, switch_s: float) -> list:
    """Every vehicle's leg from its start, switching in at `switch_s` [s of sim time]."""
    from quad_common.stamp_messages import seconds_to_stamp
    from quad_common.trajectories import trajectory_to_msg
    from tests.quad_control.references import min_snap_through
    messages = []
    for point in starts(count):
        end = [point[0], point[1] + LEG_M, point[2]]
        leg = min_snap_through(np.array([point, end]), [LEG_S])
        messages.append(trajectory_to_msg(leg, seconds_to_stamp(switch_s)))
    return messages


def gains_parameters() -> list:
    from rclpy.parameter import Parameter
    from quad_config.files import read_ros_parameters
    values = read_ros_parameters(CONTROLLER_CRAZYFLIE, 'quad_control')
    return [Parameter(k, value=v) for k, v in values.items() if k != 'vehicle']


# -- workers (each a fresh process, its own rclpy) -----------------------------------------------

def measure(executor, sim, seconds: float) -> dict:
    """The real-time factor over `seconds` of wall time after a warm-up."""
    spin_for(executor, WARM_UP_S)
    loop = sim.swarm.loop
    sim_began, steps_began, began = loop.time_ns, loop.steps, time.monotonic()
    spin_for(executor, seconds)
    wall = time.monotonic() - began
    if loop.crashed():
        raise RuntimeError(f'crashed: {loop.report(wall).message}')
    periods = loop.steps - steps_began
    return {'real_time_factor': (loop.time_ns - sim_began) * 1e-9 / wall,
            'periods': periods, 'wall_s': wall,
            'us_per_vehicle_step': wall / max(periods, 1) / len(loop) * 1e6,
            'spread_m': spread(sim)}


def wait_for_start(executor, sim) -> None:
    deadline = time.monotonic() + START_TIMEOUT_S
    while sim.swarm.loop.steps == 0:
        if time.monotonic() > deadline:
            raise RuntimeError('the swarm never started: ' + sim.swarm.loop.report(0).message)
        executor.spin_once(timeout_sec=0.05)


def spread(sim) -> float:
    """[m] the largest distance of a vehicle from where the formation says it is (its start
    shifted by the first vehicle's displacement): the tracks stayed crossing-free."""
    positions = sim.swarm.loop.swarm.positions
    shift = positions[0] - np.array(starts(len(positions))[0])
    return float(np.abs(positions - np.array(starts(len(positions))) - shift).max())


def spin_for(executor, seconds: float) -> None:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.01)


def run_worker(mode: str, count: int, seconds: float) -> None:
    """One process: the swarm hovering, then flying its legs; the figures of both."""
    import rclpy
    from quad_msgs.msg import PolynomialTrajectory
    from rclpy.experimental import EventsExecutor
    from rclpy.parameter import Parameter

    from quad_common import names
    from quad_common.qos import LATCHED
    rclpy.init()
    folder = pathlib.Path(tempfile.mkdtemp(prefix='swarm-bench-'))
    vehicle_names = [f'cf{i + 1}' for i in range(count)]
    publisher_node = rclpy.create_node('bench_trajectories')
    publishers = [publisher_node.create_publisher(
        PolynomialTrajectory, names.vehicle_topic(name, names.TRAJECTORY), LATCHED)
        for name in vehicle_names]
    overrides = [Parameter('world_file', value=world_file(count, folder)),
                 Parameter('vehicle', value='crazyflie')]
    controller = None
    if mode == 'onboard':
        from quad_onboard.node import OnboardSimulatorNode
        sim = OnboardSimulatorNode(parameter_overrides=overrides + gains_parameters())
    else:
        from quad_sim.node import SimulatorNode
        controller = subprocess.Popen(
            [str(BIN / 'quad-controller-node'), '--ros-args', '--params-file',
             str(CONTROLLER_CRAZYFLIE), '-p', 'vehicle:=crazyflie',
             '-p', f'vehicles:=[{",".join(vehicle_names)}]'], env=os.environ.copy())
        sim = SimulatorNode(parameter_overrides=overrides)
    executor = EventsExecutor()
    for node in (publisher_node, sim):
        executor.add_node(node)
    try:
        wait_for_start(executor, sim)
        result = {'hover': measure(executor, sim, seconds)}
        # The legs switch in about 0.1 s of wall time from now, at the hover's pace.
        rate = result['hover']['real_time_factor']
        switch_s = sim.swarm.loop.time_ns * 1e-9 + max(0.1 * rate, 0.05)
        for publisher, msg in zip(publishers, leg_messages(count, switch_s)):
            publisher.publish(msg)
        while sim.swarm.loop.time_ns * 1e-9 < switch_s:
            executor.spin_once(timeout_sec=0.01)
        result['fly'] = measure(executor, sim, seconds)
    finally:
        if controller is not None:
            controller.terminate()
            controller.wait(timeout=10)
        sim.close()
    print(json.dumps(result))


# -- the cores alone -----------------------------------------------------------------------------

def core_cost(count: int, periods: int = 500) -> dict:
    """[us] per vehicle-step of SwarmSimulator.step and OnboardLaws.commands, no ROS."""
    from quad_control.config import load_controller_config
    from quad_model.vehicle import load_vehicle
    from quad_onboard.laws import OnboardLaws
    from quad_sim.swarm import SwarmSimulator, SwarmVehicle
    from quad_sim.swarm_loop import start_state
    params = load_vehicle('crazyflie')
    gains, _ = load_controller_config(CONTROLLER_CRAZYFLIE)
    fleet = [SwarmVehicle(f'cf{i + 1}', params, start_state(p, 0.0, params, 0.0, True))
             for i, p in enumerate(starts(count))]
    swarm = SwarmSimulator(fleet)
    laws = OnboardLaws([params] * count, gains)
    for _ in range(20):  # compiled and warm
        swarm.step(laws.commands(swarm.time_ns, swarm.bodies), CONTROL_PERIOD_S)
    began = time.perf_counter()
    for _ in range(periods):
        commands = laws.commands(swarm.time_ns, swarm.bodies)
    law_s = time.perf_counter() - began
    began = time.perf_counter()
    for _ in range(periods):
        swarm.step(commands, CONTROL_PERIOD_S)
    sim_s = time.perf_counter() - began
    return {'simulator_us_per_vehicle_step': sim_s / periods / count * 1e6,
            'law_us_per_vehicle_step': law_s / periods / count * 1e6}


# -- the run -------------------------------------------------------------------------------------

def ros_environment() -> dict:
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(100 + os.getpid() % 100)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['PYTHONUNBUFFERED'] = '1'
    return env


def case(mode: str, count: int, seconds: float, env: dict) -> dict:
    command = [sys.executable, __file__, '--worker', mode, '--count', str(count),
               '--seconds', str(seconds)]
    done = subprocess.run(command, env=env, capture_output=True, text=True,
                          timeout=4 * seconds + 2 * START_TIMEOUT_S)
    if done.returncode != 0:
        error = {'error': done.stderr.strip().splitlines()[-1] if done.stderr.strip() else
                 f'exit {done.returncode}'}
        return {'hover': error, 'fly': error}
    return json.loads(done.stdout.strip().splitlines()[-1])


def ratios(results: dict) -> dict:
    """Onboard over offboard at the same N and flight, measured in the same run."""
    out = {}
    for count in (4, 16):
        on = results['ros'].get(f'onboard/{count}/fly', {}).get('real_time_factor')
        off = results['ros'].get(f'offboard/{count}/fly', {}).get('real_time_factor')
        if on and off:
            out[f'onboard_speedup_over_offboard_{count}'] = on / off
    return out


def print_table(results: dict, counts) -> None:
    print(f'{"vehicles":>8} {"flight":>6} {"onboard RTF":>12} {"us/veh-step":>12} '
          f'{"offboard RTF":>13} {"us/veh-step":>12}   Crazyswarm2 #890 (before -> after #891)')
    for count in counts:
        for flight in ('hover', 'fly'):
            cells = []
            for mode in ('onboard', 'offboard'):
                figures = results['ros'].get(f'{mode}/{count}/{flight}', {})
                if 'error' in figures:
                    cells += ['failed', '']
                else:
                    cells += [f'{figures["real_time_factor"]:.2f}',
                              f'{figures["us_per_vehicle_step"]:.1f}']
            peer = CRAZYSWARM2.get(count)
            peer_text = f'{peer[0]:.2f} -> {peer[1]:.2f}' if peer and flight == 'fly' else ''
            print(f'{count:>8} {flight:>6} {cells[0]:>12} {cells[1]:>12} {cells[2]:>13} '
                  f'{cells[3]:>12}   {peer_text}')
    print('Crazyswarm2 #890 at 5 vehicles: 0.15 -> 1.77 (no 5-vehicle case here)')
    for count in counts:
        core = results['core'][str(count)]
        print(f'cores alone, {count:>2} vehicles: simulator '
              f'{core["simulator_us_per_vehicle_step"]:.2f} us, onboard law '
              f'{core["law_us_per_vehicle_step"]:.2f} us per vehicle-step')


def check_targets(results: dict) -> None:
    for (mode, count), target in TARGETS.items():
        figures = results['ros'].get(f'{mode}/{count}/fly')
        if figures is None or 'real_time_factor' not in figures:
            continue
        factor = figures['real_time_factor']
        met = 'met' if factor >= target else 'NOT met'
        results.setdefault('targets', {})[f'{mode}_{count}'] = {
            'real_time_factor': factor, 'target': target, 'met': factor >= target}
        print(f'target {mode} {count} vehicles >= {target:g}x: {factor:.2f}: {met} (under load)')


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--seconds', type=float, default=2.0,
                        help='wall seconds measured per flight after a 0.5 s warm-up (default 2)')
    parser.add_argument('--counts', default='1,4,16,49', help='vehicle counts (default 1,4,16,49)')
    parser.add_argument('--worker', choices=('onboard', 'offboard'), help=argparse.SUPPRESS)
    parser.add_argument('--count', type=int, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        run_worker(args.worker, args.count, args.seconds)
        return 0
    try:
        counts = [int(v) for v in args.counts.split(',')]
    except ValueError:
        print(f'swarm.py: --counts must be integers separated by commas, got {args.counts!r}',
              file=sys.stderr)
        return 2
    env = ros_environment()
    results = {'date': time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime()),
               'cpu_count': os.cpu_count(), 'load_average': os.getloadavg()[0],
               'seconds_per_case': args.seconds, 'crazyswarm2_890': {
                   str(k): {'before': v[0], 'after_891': v[1]} for k, v in CRAZYSWARM2.items()},
               'core': {str(count): core_cost(count) for count in counts}, 'ros': {}}
    for count in counts:
        for mode in ('onboard', 'offboard'):
            figures = case(mode, count, args.seconds, env)
            for flight in ('hover', 'fly'):
                results['ros'][f'{mode}/{count}/{flight}'] = figures[flight]
            print(f'  {mode} {count}: ' + ', '.join(
                f'{flight} {figures[flight].get("real_time_factor", "failed")}'
                for flight in ('hover', 'fly')), flush=True)
    print_table(results, counts)
    check_targets(results)
    write_results('swarm', results, ratios)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
