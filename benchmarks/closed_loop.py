"""Benchmark of the closed loop: quad_sim + quad_control in pure Python, against rotorpy, and
the lock-step real-time factor over ROS 2.

1. Core: the issue's flight (7th-order min-snap square (0,0,0) -> (2.5,0,0) -> (2.5,5,0) ->
   (0,5,0) in 8 s, from hover) at 500 Hz control / 1 kHz physics on the MEAM 620 vehicle:
   closed-loop steps per second, real-time factor and tracking error, geometric law and seed
   law, each stepped three ways: the whole loop compiled (quad_bringup.compiled_loop), the
   Python loop `fly` with the compiled law, and `fly` with the Python law (the baseline); the
   per-step cost of each part, the Python law's as the controller's baseline; issue 16's
   targets (controller <= 3 us, closed loop >= 100,000 steps/s, no per-step copy dearer than
   the physics step).
2. rotorpy side by side (its own venv, in a subprocess): the same flight at 100 Hz on rotorpy's
   Crazyflie (X layout, 72 ms motor lag; rotorpy with its aerodynamics and SE3Control, ours with
   motor lag, rotor drag and config/controller_crazyflie.yaml); ratio of the wall times.
3. ROS 2 lock-step at 500 Hz, the vehicle tracking the same square 1 m up: sim and controller
   as separate processes (their console scripts), and both nodes in one process; the baseline
   measured in the same run is a bare ping-pong of the same message types between two
   processes (the rclpy round-trip limit), so the ratio says how much of it the nodes keep.

    .venv/bin/python benchmarks/closed_loop.py [--rotorpy-python PATH] [--ros-seconds 8]
                                              [--skip-ros]

Prints the figures and writes benchmarks/results/closed_loop.json. Timings are wall times on a
shared machine: compare the ratios, not the absolute numbers, between runs.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import pathlib
import platform
import subprocess
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # tests.quad_control.references: the flight of the tests

from common import rotorpy_python, run_rotorpy, write_results  # noqa: E402
from quad_bringup.closed_loop import fly  # noqa: E402
from quad_bringup.compiled_loop import fly_compiled  # noqa: E402
from quad_bringup.topic import DISCOVERY_ROUND_S  # noqa: E402
from quad_control.config import ControllerGains  # noqa: E402
from quad_control.controller import SE3Controller  # noqa: E402
from quad_model.flat_outputs import TrajectoryEvaluator  # noqa: E402
from quad_model.vehicle import load_vehicle  # noqa: E402
from quad_sim.simulator import QuadrotorSimulator, SimulatorConfig  # noqa: E402
from quad_model.state import VehicleState  # noqa: E402
from tests.quad_control.references import (crazyflie_vehicle_and_gains,  # noqa: E402
                                           square_trajectory)

MEAM620 = load_vehicle('meam620')

BIN = pathlib.Path(sys.executable).parent
CONTROL_RATE_HZ = 500.0
ROTORPY_RATE_HZ = 100.0
REPEATS = 3  # best of, for the pure-Python timings
ROS_START = (0.0, 0.0, 1.0)   # the ROS runs fly the square 1 m above the floor
TRAJECTORY_DELAY_S = 2.0      # [s] of sim time from publishing the trajectory to its start
WORKER_START_S = 20.0         # [s] wall time a worker may take to find its peers

ROTORPY_RUNNER = r'''
import json, sys, time
import numpy as np
from rotorpy.controllers.quadrotor_control import SE3Control
from rotorpy.vehicles.crazyflie_params import quad_params
from rotorpy.vehicles.multirotor import Multirotor
job = json.load(sys.stdin)
hover = float(job['hover'])
state = {'x': np.zeros(3), 'v': np.zeros(3), 'q': np.array([0, 0, 0, 1.0]), 'w': np.zeros(3),
         'wind': np.zeros(3), 'rotor_speeds': np.full(4, hover)}
vehicle = Multirotor(quad_params, initial_state=state, control_abstraction='cmd_motor_speeds')
controller = SE3Control(quad_params)
names = ('x', 'x_dot', 'x_ddot', 'x_dddot', 'x_ddddot')
flats = [{**{n: np.array(f[n]) for n in names}, 'yaw': f['yaw'], 'yaw_dot': f['yaw_dot']}
         for f in job['flats']]
period = job['period']
errors = []
started = time.perf_counter()
for k, flat in enumerate(flats):
    errors.append(float(np.linalg.norm(state['x'] - flat['x'])))
    control = controller.update(k * period, state, flat)
    state = vehicle.step(state, control, period)
elapsed = time.perf_counter() - started
json.dump({'elapsed_s': elapsed, 'errors': errors}, sys.stdout)
'''


# -- 1. pure-Python core ----------------------------------------------------------------------

def hovering_simulator(params, config, position=(0.0, 0.0, 0.0)):
    start = VehicleState(position=position, rotor_speeds=[params.hover_rotor_speed] * 4)
    return QuadrotorSimulator(params, config, initial_state=start)


def timed_flight(params, gains, config, rate_hz, compiled=True, whole_loop=False):
    """(best wall time [s], FlightLog) of the square from hover at `rate_hz`, with the compiled
    law or the Python reference, stepped by `fly` (a Python loop) or, `whole_loop`, by
    `fly_compiled` (the loop compiled too; its kernels loaded by a first flight)."""
    evaluator = TrajectoryEvaluator(square_trajectory())
    best, log = math.inf, None
    for repeat in range(REPEATS + whole_loop):
        simulator = hovering_simulator(params, config)
        controller = SE3Controller(params, gains, compiled=compiled)
        began = time.perf_counter()
        if whole_loop:
            log = fly_compiled(simulator, controller, evaluator, evaluator.duration, rate_hz)
        else:
            log = fly(simulator, controller, evaluator.at, evaluator.duration, rate_hz)
        if repeat or not whole_loop:
            best = min(best, time.perf_counter() - began)
    return best, log


def per_call_us(function, count=5000) -> float:
    best = math.inf
    for _ in range(REPEATS):
        began = time.perf_counter()
        for _ in range(count):
            function()
        best = min(best, (time.perf_counter() - began) / count)
    return best * 1e6


# The implementations of the core: (compiled law, whole loop compiled).
LAWS = {'compiled_loop': (True, True), 'compiled': (True, False), 'python': (False, False)}


def core_benchmark() -> dict:
    """The closed loop with the compiled law and with the Python law (the baseline), both
    moment laws; the per-step parts; the targets and the ratios."""
    params = MEAM620
    config = SimulatorConfig(physics_rate_hz=1000.0, ground=False)
    result = {}
    for law in ('geometric', 'seed'):
        for implementation, (compiled, whole_loop) in LAWS.items():
            wall, log = timed_flight(params, ControllerGains(law=law), config, CONTROL_RATE_HZ,
                                     compiled, whole_loop)
            steps = len(log.times)
            name = f'{law}_{implementation}'
            result[name] = {'wall_s': wall, 'steps_per_s': steps / wall,
                            'real_time_factor': log.times[-1] / wall,
                            'position_error_rms_m': log.position_error_rms(),
                            'position_error_max_m': log.position_error_max()}
            print(f'core {name:23s}: {steps} steps in {wall * 1e3:6.1f} ms = '
                  f'{steps / wall:7.0f} steps/s, RTF {log.times[-1] / wall:5.1f}; error RMS '
                  f'{log.position_error_rms() * 1e3:.4f} mm, max '
                  f'{log.position_error_max() * 1e3:.4f} mm')
    result['seed_over_geometric_rms'] = (result['seed_compiled']['position_error_rms_m']
                                         / result['geometric_compiled']['position_error_rms_m'])
    result['parts_us'] = parts = step_parts(params, config)
    print('per step [us]: ' + ', '.join(f'{k} {v:.1f}' for k, v in parts.items()))
    steps_per_s = result['geometric_compiled_loop']['steps_per_s']
    result['targets'] = {
        'controller_us': {'target': CONTROLLER_TARGET_US, 'value': parts['controller'],
                          'met': parts['controller'] <= CONTROLLER_TARGET_US},
        'closed_loop_steps_per_s': {'target': CLOSED_LOOP_TARGET_STEPS_PER_S,
                                    'value': steps_per_s,
                                    'met': steps_per_s >= CLOSED_LOOP_TARGET_STEPS_PER_S},
        'state_copy_within_physics_step': {
            'target': 1.0, 'value': parts['simulator_state_copy'] / parts['simulator_step'],
            'met': parts['simulator_state_copy'] <= parts['simulator_step']}}
    for name, target in result['targets'].items():
        print(f'target {name}: {target["value"]:.3g} against {target["target"]:.3g}: '
              f'{"met" if target["met"] else "NOT met"} (absolute figures: under load they '
              'say little; the ratios do)')
    return result


# Issue 16's targets for the core (absolute: hold them on an idle machine).
CONTROLLER_TARGET_US = 3.0
CLOSED_LOOP_TARGET_STEPS_PER_S = 100_000.0


def step_parts(params, config) -> dict:
    """Cost of each part of one closed-loop step [us]; the Python law's as its baseline."""
    evaluator = TrajectoryEvaluator(square_trajectory())
    controller = SE3Controller(params)
    reference_law = SE3Controller(params, compiled=False)
    simulator = hovering_simulator(params, config)
    state = simulator.state
    reference = evaluator.at(3.21)
    command = controller.compute(state, reference).rotor_speeds
    body = simulator.rigid_body
    motion = (body[0:3], body[3:6], body[6:10], body[10:13])
    return {
        'reference': per_call_us(lambda: evaluator.at(3.21)),
        'controller': per_call_us(lambda: controller.compute_motion(*motion, reference, 1.0)),
        'controller_python': per_call_us(
            lambda: reference_law.compute_motion(*motion, reference, 1.0), count=2000),
        'controller_from_state': per_call_us(lambda: controller.compute(state, reference)),
        'simulator_step': per_call_us(
            lambda: simulator.step(command, 1.0 / CONTROL_RATE_HZ), count=2000),
        'simulator_state_copy': per_call_us(lambda: simulator.state),
        'simulator_rigid_body': per_call_us(lambda: simulator.rigid_body),
    }


def closed_loop_ratios(results: dict) -> dict:
    """Every ratio of this benchmark to its same-run baselines (higher is better)."""
    ratios = core_ratios(results['core'])
    if 'rotorpy' in results:
        ratios['rotorpy_wall_over_ours'] = results['rotorpy']['speedup']
    for mode in ('separate_processes', 'one_process'):
        if 'ros' in results:
            ratios[f'ros_{mode}_fraction_of_ping_pong'] = \
                results['ros'][mode]['fraction_of_ping_pong']
    return ratios


def core_ratios(core: dict) -> dict:
    """The core's figures as ratios to baselines of the same run (higher is better)."""
    parts = core['parts_us']
    return {
        'controller_speedup_over_python': parts['controller_python'] / parts['controller'],
        'closed_loop_speedup_over_python': (core['geometric_compiled']['steps_per_s']
                                            / core['geometric_python']['steps_per_s']),
        'compiled_loop_speedup_over_python': (core['geometric_compiled_loop']['steps_per_s']
                                              / core['geometric_python']['steps_per_s']),
        'physics_step_over_state_copy': parts['simulator_step'] / parts['simulator_state_copy'],
    }


# -- 2. rotorpy side by side -------------------------------------------------------------------

def rotorpy_benchmark(python: str) -> dict:
    params, gains = crazyflie_vehicle_and_gains()  # config/controller_rotorpy.yaml
    config = SimulatorConfig(physics_rate_hz=1000.0, ground=False, motor_lag=True, drag=True)
    wall, log = timed_flight(params, gains, config, ROTORPY_RATE_HZ)
    evaluator = TrajectoryEvaluator(square_trajectory())
    period = 1.0 / ROTORPY_RATE_HZ
    flats = []
    for k in range(len(log.times)):
        f = evaluator.at(k * period)
        flats.append({'x': f.position, 'x_dot': f.velocity, 'x_ddot': f.acceleration,
                      'x_dddot': f.jerk, 'x_ddddot': f.snap, 'yaw': f.yaw,
                      'yaw_dot': f.yaw_rate})
    job = {'flats': flats, 'period': period, 'hover': params.hover_rotor_speed}
    theirs = run_rotorpy(python, ROTORPY_RUNNER, job, timeout_s=900)
    errors = np.array(theirs['errors'])
    result = {'rate_hz': ROTORPY_RATE_HZ, 'quad_wall_s': wall, 'rotorpy_wall_s':
              theirs['elapsed_s'], 'speedup': theirs['elapsed_s'] / wall,
              'quad_position_error_rms_m': log.position_error_rms(),
              'quad_position_error_max_m': log.position_error_max(),
              'rotorpy_position_error_rms_m': float(np.sqrt(np.mean(errors ** 2))),
              'rotorpy_position_error_max_m': float(errors.max())}
    print(f'rotorpy side by side at {ROTORPY_RATE_HZ:.0f} Hz (rotorpy Crazyflie): quad '
          f'{wall * 1e3:.0f} ms, rotorpy {theirs["elapsed_s"] * 1e3:.0f} ms: '
          f'{result["speedup"]:.0f}x faster; error RMS/max quad '
          f'{result["quad_position_error_rms_m"] * 1e3:.2f}/'
          f'{result["quad_position_error_max_m"] * 1e3:.2f} mm, rotorpy SE3Control '
          f'{result["rotorpy_position_error_rms_m"] * 1e3:.2f}/'
          f'{result["rotorpy_position_error_max_m"] * 1e3:.2f} mm')
    return result


# -- 3. ROS 2 lock-step ------------------------------------------------------------------------

def run_ping_pong(role: str, seconds: float) -> None:
    """Worker: the bare round trip of the lock-step message types, nothing computed."""
    import rclpy
    from nav_msgs.msg import Odometry
    from quad_msgs.msg import RotorSpeeds
    from rclpy.experimental import EventsExecutor

    from quad_common.qos import STREAM
    rclpy.init()
    node = rclpy.create_node('ping_pong_' + role)
    executor = EventsExecutor()
    executor.add_node(node)
    if role == 'responder':
        answer = RotorSpeeds()
        publisher = node.create_publisher(RotorSpeeds, '/ping_pong/cmd', STREAM)

        def on_odom(msg):
            answer.header.stamp = msg.header.stamp
            publisher.publish(answer)
        node.create_subscription(Odometry, '/ping_pong/odom', on_odom, STREAM)
        spin_for(executor, seconds + WORKER_START_S)  # bounded: never outlives the run
        return
    odom = Odometry()
    publisher = node.create_publisher(Odometry, '/ping_pong/odom', STREAM)
    count = [0]

    def send():
        odom.header.stamp.nanosec = (odom.header.stamp.nanosec + 2_000_000) % 1_000_000_000
        publisher.publish(odom)

    def on_cmd(msg):
        # Like the lock-step: only the answer to the latest state counts, so the start-up
        # retries below cannot leave two round trips in flight.
        if msg.header.stamp.nanosec != odom.header.stamp.nanosec:
            return
        count[0] += 1
        send()
    node.create_subscription(RotorSpeeds, '/ping_pong/cmd', on_cmd, STREAM)
    deadline = time.monotonic() + WORKER_START_S
    while count[0] == 0:
        # Until the first answer: discovery may match one direction before the other.
        if time.monotonic() > deadline:
            raise RuntimeError('ping-pong: no answer from the responder')
        send()
        spin_for(executor, 0.1)
    spin_for(executor, 1.0)
    counted, began = count[0], time.monotonic()
    spin_for(executor, seconds)
    print(json.dumps({'round_trips_per_s': (count[0] - counted) / (time.monotonic() - began)}))


def spin_for(executor, seconds: float) -> None:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.05)


def run_one_process(seconds: float) -> None:
    """Worker: quad_sim and quad_control nodes on one EventsExecutor in this process."""
    import rclpy
    from quad_msgs.msg import PolynomialTrajectory
    from rclpy.experimental import EventsExecutor
    from rclpy.parameter import Parameter

    from quad_common import names
    from quad_common.qos import LATCHED
    from quad_control.node import ControllerNode
    from quad_sim.node import SimulatorNode
    rclpy.init()
    publisher_node = rclpy.create_node('bench_trajectory')
    publisher = publisher_node.create_publisher(PolynomialTrajectory, names.TRAJECTORY,
                                                LATCHED)
    sim = SimulatorNode(parameter_overrides=[
        Parameter('initial_position', value=list(ROS_START))])
    controller = ControllerNode()
    executor = EventsExecutor()
    for node in (publisher_node, controller, sim):
        executor.add_node(node)
    deadline = time.monotonic() + WORKER_START_S
    while sim.loop.steps == 0 or publisher.get_subscription_count() == 0:
        if time.monotonic() > deadline:
            raise RuntimeError('the sim never started or the controller never subscribed')
        executor.spin_once(timeout_sec=0.05)
    publisher.publish(square_message(sim.loop.time_ns * 1e-9 + TRAJECTORY_DELAY_S))
    spin_for(executor, 1.0)
    sim_began, began = sim.loop.time_ns, time.monotonic()
    spin_for(executor, seconds)
    wall = time.monotonic() - began
    if controller.schedule.active is None or controller.dropped_trajectories:
        raise RuntimeError('the controller did not track the trajectory: '
                           + controller.status_report().message)
    accepted = controller.status_report()
    print(json.dumps({'real_time_factor': (sim.loop.time_ns - sim_began) * 1e-9 / wall,
                      'command_timeouts': sim.loop.command_timeouts,
                      'sim_time_s': sim.loop.time_ns * 1e-9,
                      'position_error_rms_m': controller.statistics.rms,
                      'position_error_max_m': controller.statistics.maximum,
                      'mode': int(controller.schedule.mode),
                      # Late at rest is the same flight, started on arrival (start_delay).
                      'trajectory_late_s': max(accepted.accepted_start_s
                                               - accepted.accepted_stamp_ns * 1e-9, 0.0)}))
    sim.close()


def ros_environment() -> dict:
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(100 + os.getpid() % 100)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['PYTHONUNBUFFERED'] = '1'
    return env


def worker(name: str, seconds: float, env: dict, background: bool = False):
    """Run a worker of this script in a fresh process (its own rclpy)."""
    command = [sys.executable, __file__, '--worker', name, '--ros-seconds', str(seconds)]
    if background:
        return subprocess.Popen(command, env=env)
    done = subprocess.run(command, env=env, capture_output=True, text=True,
                          timeout=seconds + 60)
    if done.returncode != 0:
        raise RuntimeError(f'{name} failed: {done.stderr.strip()[-500:]}')
    return json.loads(done.stdout.strip().splitlines()[-1])


def ping_pong(seconds: float, env: dict) -> float:
    responder = worker('ping-pong-responder', seconds, env, background=True)
    try:
        return worker('ping-pong-initiator', seconds, env)['round_trips_per_s']
    finally:
        responder.terminate()
        responder.wait(timeout=10)


def square_message(start_s: float):
    """The square 1 m up (ROS_START) as a PolynomialTrajectory starting at `start_s`."""
    from quad_common.stamps import seconds_to_stamp
    from quad_common.trajectories import trajectory_to_msg
    from quad_model.polynomial import PiecewisePolynomial
    trajectory = square_trajectory()
    coefficients = trajectory.coefficients.copy()
    coefficients[:, :3, 0] += ROS_START
    return trajectory_to_msg(PiecewisePolynomial(trajectory.segment_durations, coefficients),
                             seconds_to_stamp(start_s))


def separate_processes(seconds: float, env: dict) -> dict:
    """quad-sim-node and quad-controller-node as two processes; this one publishes the
    trajectory and reads /sim/status and /control/status."""
    import rclpy
    from quad_msgs.msg import ControlStatus, PolynomialTrajectory, SimStatus
    from rosgraph_msgs.msg import Clock
    from quad_common import names
    from quad_common.qos import LATCHED

    start = ','.join(str(v) for v in ROS_START)
    processes = [
        subprocess.Popen([str(BIN / 'quad-sim-node'), '--ros-args', '-p',
                          f'initial_position:=[{start}]', '-p', 'status_period_s:=0.5'],
                         env=env),
        subprocess.Popen([str(BIN / 'quad-controller-node')], env=env),
    ]
    os.environ.update({k: env[k] for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')})
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('bench_observer', context=context)
    sim_statuses, control_statuses = [], []
    node.create_subscription(SimStatus, names.SIM_STATUS,
                             lambda m: sim_statuses.append((time.monotonic(), m)), LATCHED)
    node.create_subscription(ControlStatus, names.CONTROL_STATUS, control_statuses.append,
                             LATCHED)
    publisher = node.create_publisher(PolynomialTrajectory, names.TRAJECTORY, LATCHED)
    from rclpy.executors import SingleThreadedExecutor
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    began = time.monotonic()
    try:
        # The trajectory's stamp is absolute sim time and the sim runs several times faster
        # than the wall clock: once the controller's subscription has matched, start it a
        # little after the current /clock (read only now: a /clock subscriber costs the sim).
        clock = []
        clock_sub = node.create_subscription(Clock, names.CLOCK, clock.append, 10)
        deadline = time.monotonic() + WORKER_START_S
        # Our writer matching the controller's reader is not the reader matching our writer: a
        # controller that missed this new participant's first announcements matches it only at
        # the next round (quad_bringup.topic.DISCOVERY_ROUND_S), and then receives the latched
        # trajectory seconds of wall time late, tens of seconds of sim time after its start
        # ("the trajectory arrived after its start"). So wait that round out too.
        while (not clock or publisher.get_subscription_count() == 0
               or time.monotonic() - began < DISCOVERY_ROUND_S):
            if time.monotonic() > deadline:
                raise RuntimeError('no /clock, or the controller never subscribed /trajectory')
            executor.spin_once(timeout_sec=0.05)
        now = clock[-1].clock.sec + clock[-1].clock.nanosec * 1e-9
        message = square_message(now + TRAJECTORY_DELAY_S)
        publisher.publish(message)
        node.destroy_subscription(clock_sub)
        end = time.monotonic() + seconds + 3.0
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
    finally:
        for process in processes:
            process.terminate()
        for process in processes:
            process.wait(timeout=10)
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    running = [(t, m) for t, m in sim_statuses if m.state == SimStatus.RUNNING and m.steps > 0]
    if len(running) < 3:
        raise RuntimeError(f'the sim did not run: {[m.message for _, m in sim_statuses]}')
    (t0, first), (t1, last) = running[1], running[-1]  # skip the start-up status
    final = control_statuses[-1]
    late_s = start_delay(control_statuses, message)
    return {'real_time_factor': (last.sim_time_s - first.sim_time_s) / (t1 - t0),
            'command_timeouts': last.command_timeouts, 'sim_time_s': last.sim_time_s,
            'position_error_rms_m': final.position_error_rms,
            'position_error_max_m': final.position_error_max, 'mode': final.state,
            'trajectory_late_s': late_s}


def start_delay(control_statuses, message) -> float:
    """[s] how late (sim time) the controller started the trajectory `message`: 0 when on
    time. Late is still the same flight: the vehicle hovers at the trajectory's start until it
    comes, and a trajectory that comes late at rest starts from its beginning on arrival.
    RuntimeError when the controller never accepted it (dropped, or never received)."""
    from quad_common.stamps import stamp_to_nanoseconds
    stamp_ns = stamp_to_nanoseconds(message.header.stamp)
    accepted = [s for s in control_statuses
                if stamp_to_nanoseconds(s.accepted_stamp) == stamp_ns]
    if not accepted:
        raise RuntimeError('the controller never accepted the trajectory: '
                           + ' | '.join(s.message for s in control_statuses))
    return max(accepted[-1].accepted_start_s - stamp_ns * 1e-9, 0.0)


def one_process(seconds: float, env: dict) -> dict:
    return worker('one-process', seconds, env)


def ros_benchmark(seconds: float) -> dict:
    env = ros_environment()
    limit = ping_pong(seconds, env)
    result = {'ping_pong_round_trips_per_s': limit,
              'ping_pong_real_time_factor_limit': limit / CONTROL_RATE_HZ}
    print(f'ROS ping-pong baseline: {limit:.0f} round trips/s = RTF limit '
          f'{limit / CONTROL_RATE_HZ:.2f} at {CONTROL_RATE_HZ:.0f} Hz')
    for name, run in (('separate_processes', separate_processes), ('one_process', one_process)):
        figures = run(seconds, env)
        figures['fraction_of_ping_pong'] = (figures['real_time_factor'] * CONTROL_RATE_HZ
                                            / limit)
        result[name] = figures
        print(f'ROS lock-step, {name.replace("_", " ")}: RTF {figures["real_time_factor"]:.2f} '
              f'({figures["fraction_of_ping_pong"] * 100:.0f} % of the ping-pong limit), '
              f'{figures["command_timeouts"]} timeouts, tracking error RMS '
              f'{figures["position_error_rms_m"] * 1e3:.3f} mm, max '
              f'{figures["position_error_max_m"] * 1e3:.3f} mm')
    return result


WORKERS = {
    'ping-pong-responder': lambda seconds: run_ping_pong('responder', seconds),
    'ping-pong-initiator': lambda seconds: run_ping_pong('initiator', seconds),
    'one-process': run_one_process,
}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--rotorpy-python',
                        help='interpreter with rotorpy installed (default $ROTORPY_PYTHON)')
    parser.add_argument('--ros-seconds', type=float, default=8.0,
                        help='wall seconds measured per ROS run')
    parser.add_argument('--skip-ros', action='store_true', help='only the pure-Python parts')
    parser.add_argument('--worker', choices=WORKERS, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        from rclpy.executors import ExternalShutdownException
        try:
            WORKERS[args.worker](args.ros_seconds)
        except (KeyboardInterrupt, ExternalShutdownException):
            pass  # terminated by the parent once its measurement is done
        return 0
    results = {'machine': platform.processor() or platform.machine(),
               'python': platform.python_version(), 'cpus': os.cpu_count(),
               'control_rate_hz': CONTROL_RATE_HZ, 'core': core_benchmark()}
    rotorpy = rotorpy_python(args.rotorpy_python)
    if rotorpy:
        results['rotorpy'] = rotorpy_benchmark(rotorpy)
    if not args.skip_ros:
        results['ros'] = ros_benchmark(args.ros_seconds)
    write_results('closed_loop', results, closed_loop_ratios)
    return 0


if __name__ == '__main__':
    sys.exit(main())
