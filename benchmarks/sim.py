"""Benchmark of the quad_sim core: steps per second and real-time factor, against rotorpy.

The flight: 10 s of a fixed open-loop rotor-speed command sequence (hover speeds with a slow
climb, a common heave sinusoid and small different sinusoids per rotor, so that the vehicle
climbs, bobs, tilts, yaws and drifts a few metres) held at 100 Hz and at 500 Hz, on rotorpy's
Crazyflie (the crazyflie preset, config/vehicles/crazyflie.yaml: X layout, motor lag).
quad_sim integrates it with fixed 1 kHz RK4; rotorpy (the baseline, measured in the same run)
with its Multirotor.step (scipy solve_ivp RK45 per command period) in its own venv, run in a
subprocess. A second rotorpy run with tight tolerances and no aerodynamics checks that both
simulators fly the same trajectory (the same physics, rotor numbering and signs).

Then the node: the lock-step real-time factor of quad-sim-node (500 Hz control, 1 kHz physics)
in its own process against a minimal controller in this process that answers every /odom with
hover speeds, next to the baseline of the same run: a bare rclpy ping-pong of the same message
types (Odometry out, RotorSpeeds back) between two processes, with no simulation at all. And
the cost of one publish of /clock and of /odom, to show what /clock adds per period.

    .venv/bin/python benchmarks/sim.py [--rotorpy-python PATH] [--skip-ros] [--ros-seconds S]

Prints the figures and writes benchmarks/results/sim.json.
"""
from __future__ import annotations

import argparse
import math
import os
import pathlib
import platform
import subprocess
import sys
import time

import numpy as np

from common import rotorpy_python, run_rotorpy, write_results
from quad_model.vehicle import load_vehicle
from quad_sim.simulator import QuadrotorSimulator, SimulatorConfig
from quad_model.state import VehicleState

MEAM620 = load_vehicle('meam620')

VEHICLE = 'crazyflie'
FLIGHT_S = 10.0
START = (0.0, 0.0, 1.0)
# Relative rotor speed changes [-]: a constant climb, a common heave sinusoid (amplitude, Hz) and
# per-rotor sinusoids (amplitudes, Hz). Open loop the attitude drifts, so the differential part
# is tiny.
CLIMB = 0.002
HEAVE = (0.01, 0.5)
AMPLITUDES = (5e-5, -4e-5, 6e-5, -5e-5)
FREQUENCIES = (0.5, 0.7, 0.9, 1.1)
REPEATS = 3  # best of, for the timings of this side (rotorpy runs once: it is slow)

# Runs in rotorpy's own interpreter: JSON in on stdin, JSON out on stdout.
ROTORPY_RUNNER = r'''
import json, sys, time
import numpy as np
from rotorpy.vehicles.crazyflie_params import quad_params
from rotorpy.vehicles.multirotor import Multirotor
job = json.load(sys.stdin)
commands = np.array(job['commands'])
kwargs = {'method': 'RK45', 'rtol': 1e-10, 'atol': 1e-12} if job['tight'] else None
hover = float(job['hover'])
state = {'x': np.array(job['start'], float), 'v': np.zeros(3), 'q': np.array([0, 0, 0, 1.0]),
         'w': np.zeros(3), 'wind': np.zeros(3), 'rotor_speeds': np.full(4, hover)}
vehicle = Multirotor(quad_params, initial_state=state, control_abstraction='cmd_motor_speeds',
                     aero=job['aero'], integrator_kwargs=kwargs)
positions = []
started = time.perf_counter()
for command in commands:
    state = vehicle.step(state, {'cmd_motor_speeds': command}, job['period'])
    positions.append(state['x'].tolist())
elapsed = time.perf_counter() - started
json.dump({'elapsed_s': elapsed, 'positions': positions,
           'orientation': state['q'].tolist()}, sys.stdout)
'''


def command_sequence(params, rate_hz: float) -> np.ndarray:
    """(n, 4) rotor speeds [rad/s] of the flight at `rate_hz`, zero-order held."""
    times = np.arange(round(FLIGHT_S * rate_hz)) / rate_hz
    phases = 2 * math.pi * np.outer(times, FREQUENCIES)
    heave = HEAVE[0] * np.sin(2 * math.pi * HEAVE[1] * times)
    relative = 1.0 + CLIMB + heave[:, None] + np.array(AMPLITUDES) * np.sin(phases)
    return params.hover_rotor_speed * relative


def fly_quad_sim(params, commands, period, config):
    """(best wall time [s], (n, 3) positions after each command, final quaternion)."""
    best, positions = math.inf, None
    start = VehicleState(position=START, rotor_speeds=[params.hover_rotor_speed] * 4)
    command_rows = [tuple(row) for row in commands.tolist()]
    for _ in range(REPEATS):
        sim = QuadrotorSimulator(params, config, initial_state=start)
        trace = []
        began = time.perf_counter()
        for command in command_rows:
            sim.step(command, period)
            trace.append(sim.rigid_body[0:3])
        best = min(best, time.perf_counter() - began)
        positions = np.array(trace)
    return best, positions, sim.state.orientation


def fly_rotorpy(python, params, commands, period, aero, tight):
    job = dict(commands=commands.tolist(), period=period, aero=aero, tight=tight,
               start=list(START), hover=params.hover_rotor_speed)
    result = run_rotorpy(python, ROTORPY_RUNNER, job, timeout_s=600)
    return result['elapsed_s'], np.array(result['positions']), np.array(result['orientation'])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--rotorpy-python',
                        help='interpreter with rotorpy installed (default $ROTORPY_PYTHON)')
    parser.add_argument('--skip-ros', action='store_true', help='only the core benchmark')
    parser.add_argument('--ros-seconds', type=float, default=5.0,
                        help='[s] wall time of each lock-step measurement')
    args = parser.parse_args(argv)
    params = load_vehicle(VEHICLE)
    rotorpy = rotorpy_python(args.rotorpy_python)
    results = {'flight_s': FLIGHT_S, 'vehicle': VEHICLE,
               'machine': platform.processor() or platform.machine(),
               'python': platform.python_version(), 'cases': []}
    lag = SimulatorConfig(motor_lag=True, drag=False, ground=False)
    lag_drag = SimulatorConfig(motor_lag=True, drag=True, ground=False)
    for rate in (100.0, 500.0):
        commands = command_sequence(params, rate)
        period = 1.0 / rate
        ours_s, ours_positions, _ = fly_quad_sim(params, commands, period, lag)
        ours_drag_s, _, _ = fly_quad_sim(params, commands, period, lag_drag)
        substeps = FLIGHT_S * lag.physics_rate_hz
        case = {'command_rate_hz': rate, 'physics_rate_hz': lag.physics_rate_hz,
                'quad_sim_s': ours_s, 'quad_sim_drag_s': ours_drag_s,
                'quad_sim_substeps_per_s': substeps / ours_s,
                'quad_sim_commands_per_s': len(commands) / ours_s,
                'quad_sim_real_time_factor': FLIGHT_S / ours_s}
        print(f'{rate:5.0f} Hz commands: quad_sim {ours_s * 1e3:7.1f} ms for {FLIGHT_S:.0f} s '
              f'(RTF {FLIGHT_S / ours_s:6.1f}, {substeps / ours_s:8.0f} RK4 sub-steps/s; '
              f'with drag {ours_drag_s * 1e3:.1f} ms)')
        if rotorpy:
            case.update(compare_with_rotorpy(rotorpy, params, commands, period,
                                             ours_s, ours_drag_s, ours_positions))
        results['cases'].append(case)
    if not args.skip_ros:
        results['lock_step'] = measure_lock_step(args.ros_seconds)
    write_results('sim', results, sim_ratios)
    return 0


def compare_with_rotorpy(python, params, commands, period, ours_s, ours_drag_s, ours_positions):
    aero_s, _, _ = fly_rotorpy(python, params, commands, period, aero=True, tight=False)
    plain_s, _, _ = fly_rotorpy(python, params, commands, period, aero=False, tight=False)
    _, exact, _ = fly_rotorpy(python, params, commands, period, aero=False, tight=True)
    difference = float(np.max(np.linalg.norm(exact - ours_positions, axis=1)))
    travel = float(np.max(np.linalg.norm(exact - START, axis=1)))
    print(f'       rotorpy default (aero) {aero_s:7.2f} s, no aero {plain_s:7.2f} s: quad_sim is '
          f'{aero_s / ours_drag_s:5.0f}x / {plain_s / ours_s:5.0f}x faster; trajectories '
          f'differ by at most {difference * 1e3:.3g} mm over {travel:.2f} m of travel')
    return {'rotorpy_aero_s': aero_s, 'rotorpy_no_aero_s': plain_s,
            'speedup_vs_rotorpy_aero': aero_s / ours_drag_s,
            'speedup_vs_rotorpy_no_aero': plain_s / ours_s,
            'max_position_difference_m': difference, 'max_travel_m': travel}


# -- the node over ROS 2 ------------------------------------------------------------------------

CONTROL_RATE_HZ = 500.0
# The baseline "simulator": answers each RotorSpeeds with the next Odometry, nothing else.
PING_PONG_RUNNER = r'''
import sys
from nav_msgs.msg import Odometry
from quad_msgs.msg import RotorSpeeds
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from quad_common import names
from quad_common.node_main import run_node
from quad_common.qos import STREAM
PERIOD_NS = int(sys.argv[1])

class PingPong(Node):
    # Structured like quad_sim.node (run_node, steady-clock start-up timer), minus the sim.
    def __init__(self):
        super().__init__('ping_pong_baseline')
        self.odom = Odometry()
        self.t = 0
        self.publisher = self.create_publisher(Odometry, names.ODOM, STREAM)
        self.subscription = self.create_subscription(
            RotorSpeeds, names.CMD_ROTOR_SPEEDS, self.answer, STREAM)
        self.timer = self.create_timer(0.05, self.start,
                                       clock=Clock(clock_type=ClockType.STEADY_TIME))

    def start(self):
        if self.publisher.get_subscription_count() and self.subscription.get_publisher_count():
            self.timer.cancel()
            self.publisher.publish(self.odom)

    def answer(self, msg):
        self.t += PERIOD_NS
        stamp = self.odom.header.stamp
        stamp.sec, stamp.nanosec = divmod(self.t, 1_000_000_000)
        self.publisher.publish(self.odom)

sys.exit(run_node(PingPong))
'''


def sim_ratios(results: dict) -> dict:
    """quad_sim against rotorpy per command rate, and the node's lock-step against the bare
    ping-pong (higher is better)."""
    ratios = {}
    for case in results['cases']:
        rate = f'{case["command_rate_hz"]:.0f}hz'
        for key in ('speedup_vs_rotorpy_aero', 'speedup_vs_rotorpy_no_aero'):
            if key in case:
                ratios[f'{key}_{rate}'] = case[key]
    lock_step = results.get('lock_step')
    if lock_step:
        ratios['lock_step_fraction_of_ping_pong'] = (lock_step['sim_round_trips_per_s']
                                                     / lock_step['baseline_round_trips_per_s'])
    return ratios


def measure_lock_step(seconds: float) -> dict:
    """Round trips per second against quad-sim-node and against the bare ping-pong."""
    from quad_common.ros_env import configure_ros_environment
    os.environ.setdefault('ROS_DOMAIN_ID', str(101 + os.getpid() % 100))
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    configure_ros_environment()
    import rclpy
    rclpy.init()
    try:
        period_ns = round(1e9 / CONTROL_RATE_HZ)
        sim_node = [str(pathlib.Path(sys.prefix) / 'bin' / 'quad-sim-node'), '--ros-args',
                    '-p', 'initial_position:=[0.0, 0.0, 1.0]']
        sim_rate, status = _echo_against(sim_node, seconds)
        baseline_cmd = [sys.executable, '-c', PING_PONG_RUNNER, str(period_ns)]
        baseline_rate, _ = _echo_against(baseline_cmd, seconds)
        costs = _publish_costs()
    finally:
        rclpy.try_shutdown()
    result = {'control_rate_hz': CONTROL_RATE_HZ, 'seconds': seconds,
              'sim_round_trips_per_s': sim_rate,
              'sim_real_time_factor': sim_rate / CONTROL_RATE_HZ,
              'sim_status_real_time_factor': status.real_time_factor if status else None,
              'sim_command_timeouts': status.command_timeouts if status else None,
              'baseline_round_trips_per_s': baseline_rate,
              'baseline_real_time_factor': baseline_rate / CONTROL_RATE_HZ,
              'sim_vs_baseline': sim_rate / baseline_rate if baseline_rate else None, **costs}
    print(f'lock-step at {CONTROL_RATE_HZ:.0f} Hz, quad-sim-node and a hover echo in separate '
          f'processes: {sim_rate:.0f} round trips/s = real-time factor {sim_rate / 500:.2f}; '
          f'bare ping-pong baseline {baseline_rate:.0f}/s = {baseline_rate / 500:.2f} '
          f'(sim at {result["sim_vs_baseline"]:.0%} of it)')
    print(f'one publish: /clock {costs["clock_publish_us"]:.1f} us, /odom '
          f'{costs["odom_publish_us"]:.1f} us')
    return result


def _echo_against(command, seconds: float):
    """Start `command` (a lock-step state publisher), answer its /odom with hover speeds for
    `seconds` of wall time after the first one; (round trips per second, last SimStatus)."""
    import rclpy
    from nav_msgs.msg import Odometry
    from quad_msgs.msg import RotorSpeeds, SimStatus
    from rclpy.experimental import EventsExecutor
    from quad_common import names
    from quad_common.qos import LATCHED, STREAM
    process = subprocess.Popen(command)
    node = rclpy.create_node('sim_benchmark_echo')
    executor = EventsExecutor()
    try:
        answer = RotorSpeeds()
        answer.header.frame_id = 'base_link'
        answer.rotor_speeds = [MEAM620.hover_rotor_speed] * 4
        publisher = node.create_publisher(RotorSpeeds, names.CMD_ROTOR_SPEEDS, STREAM)
        count, statuses = [0], []

        def on_odom(msg):
            answer.header.stamp = msg.header.stamp
            publisher.publish(answer)
            count[0] += 1

        node.create_subscription(Odometry, names.ODOM, on_odom, STREAM)
        node.create_subscription(SimStatus, names.SIM_STATUS, statuses.append, LATCHED)
        executor.add_node(node)
        deadline = time.monotonic() + 30.0
        while not count[0] and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        began, first = time.monotonic(), count[0]
        while time.monotonic() - began < seconds:
            executor.spin_once(timeout_sec=0.05)
        rate = (count[0] - first) / (time.monotonic() - began)
        return rate, (statuses[-1] if statuses else None)
    finally:
        process.terminate()
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
        executor.shutdown()
        node.destroy_node()


def _publish_costs(count: int = 5000) -> dict:
    """[us] one publish of the sim's prebuilt Clock and Odometry, with a matched subscriber."""
    import rclpy
    from nav_msgs.msg import Odometry
    from rosgraph_msgs.msg import Clock
    from quad_common.qos import STREAM
    node = rclpy.create_node('sim_benchmark_publisher')
    try:
        costs = {}
        for name, kind, qos in (('clock', Clock, 10), ('odom', Odometry, STREAM)):
            topic = f'/sim_benchmark/{name}'
            publisher = node.create_publisher(kind, topic, qos)
            node.create_subscription(kind, topic, lambda msg: None, qos)
            deadline = time.monotonic() + 5.0
            while not publisher.get_subscription_count() and time.monotonic() < deadline:
                time.sleep(0.01)
            msg = kind()
            began = time.perf_counter()
            for _ in range(count):
                publisher.publish(msg)
            costs[f'{name}_publish_us'] = (time.perf_counter() - began) / count * 1e6
        return costs
    finally:
        node.destroy_node()


if __name__ == '__main__':
    sys.exit(main())
