"""Benchmark: tracking under a real Crazyflie's physics, side by side with rotorpy, in one run.

Who: the project's controller (config/controller_crazyflie.yaml: integral action, rotor-drag
feed-forward, motor-lag lead, disturbance observer), the same without its disturbance observer
('today': issue 11's law) and rotorpy's SE3Control (its own gains for its Crazyflie).
Plant: each in rotorpy's Multirotor (aero on, RK45 per control period) and in quad_sim (RK4 at
1 kHz, aerodynamics and motor lag on), the same vehicle (rotorpy's Crazyflie, our 'crazyflie'
preset). Tracks: seeded min-snap tracks through random waypoints at 1 and 2 m/s average.
Wind: none, 2 m/s constant along x, Dryden turbulence (sigma 0.5, 1.0 and 1.5 m/s on the 2 m/s
mean, quad_sim.wind, the same seeded series in both plants), sinusoidal gusts of 2 m/s amplitude
along x at 0.2, 0.5, 1 and 2 Hz (no mean), and a 2 m/s step along y 1 s into the track (the
gust cases: every one but the first three, GUST_WINDS). Control at 500 Hz; the vehicle starts
at the track's start hovering for 2 s (the integral action settles in the wind), then flies
it. Figures: tracking RMS and max per case (|p - p_d| over the track), the issue's targets in
rotorpy's plant, and the ratios to rotorpy's SE3Control and to 'today' in the same case; then,
in quad_sim's plant with rotorpy's motion-capture noise on the odometry (quad-fly --odom-noise
mocap), the rotor-command jitter (RMS of the command's change per period) of ours and today's.

First the physics itself: tools/make_rotorpy_fixture.py is re-run live in rotorpy's
interpreter; its derivatives must equal the stored fixture and quad_sim's (1e-9).

    .venv/bin/python benchmarks/robustness.py [--rotorpy-python PATH] [--tracks N]
        [--winds NAME,...] [--speeds 1,2] [--plants rotorpy,quad_sim] [--quick]

A flight costs ~5 s on an idle 2-core machine (issue 11's 48 flights took 262 s; ten times that
under load, SE3Control's RK45 in rotorpy's plant the slowest): the whole run (ten winds, both
speeds, both plants, three controllers: 120 flights) ~10 minutes; --quick flies the gust cases
at both speeds in rotorpy's plant only (the targets, 42 flights), ~4 minutes.

rotorpy runs in its own interpreter (`make bench` builds .venv-rotorpy and passes it); without
one this benchmark fails rather than skip. Writes benchmarks/results/robustness.json.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import subprocess
import sys
import time

import numpy as np

from common import ROOT, RotorpyError, rotorpy_python, write_results
from quad_config.files import read_ros_parameters
from quad_control.config import load_controller_config
from quad_control.controller import SE3Controller
from quad_model.flat_outputs import TrajectoryEvaluator
from quad_model.state import VehicleState
from quad_model.vehicle import load_vehicle
from quad_sim.sensors import MOCAP_DENSITIES, OdometryNoiseConfig, OdometrySensor
from quad_sim.simulator import QuadrotorSimulator, SimulatorConfig
from quad_sim.wind import Wind, WindConfig
from quad_trajectory.minsnap import MinSnapProblem, solve_min_snap

sys.path.insert(0, str(ROOT))
from tests.fixtures.rotorpy_cases import relative_errors, stored  # noqa: E402

CONTROL_RATE_HZ = 500.0
SPEEDS = (1.0, 2.0)            # [m/s] average speed of the tracks
WINDS = {'none': WindConfig(),
         'constant 2 m/s': WindConfig(wind_speed=(2.0, 0.0, 0.0)),
         'dryden 0.5 m/s': WindConfig(wind_speed=(2.0, 0.0, 0.0), turbulence=0.5),
         'dryden 1.0 m/s': WindConfig(wind_speed=(2.0, 0.0, 0.0), turbulence=1.0),
         'dryden 1.5 m/s': WindConfig(wind_speed=(2.0, 0.0, 0.0), turbulence=1.5),
         'sine 0.2 Hz': (0.2, 2.0), 'sine 0.5 Hz': (0.5, 2.0), 'sine 1 Hz': (1.0, 2.0),
         'sine 2 Hz': (2.0, 2.0), 'step 2 m/s': 2.0}
GUST_WINDS = tuple(list(WINDS)[3:])
STEP_DELAY_S = 1.0             # [s] into the track, the wind step
QUICK_WINDS = GUST_WINDS
CONTROLLERS = ('ours', 'today', 'rotorpy_se3')
SEED = 20261111
WAYPOINTS = 3                  # per track, SEGMENT_M apart in random horizontal directions
SEGMENT_M = 5.0                # [m]
HOVER_S = 2.0                  # [s] hover at the start before the track (not measured)
TARGETS = {(1.0, 'none'): 0.010, (1.0, 'constant 2 m/s'): 0.015}  # [m] RMS, rotorpy's plant
TARGET_2 = 0.025               # [m] RMS at 2 m/s, every case
TARGET_RATIO = 0.3             # every case vs rotorpy's SE3Control (issue 11)
# Issue 22, in rotorpy's plant: gust cases at 1 and 2 m/s, every case vs SE3Control, gust cases
# vs today's law, and no regression (calm, steady wind) beyond 10 % of today's.
GUST_TARGETS = {1.0: 0.008, 2.0: 0.015}  # [m] RMS
GUST_RATIO_SE3 = 0.15
GUST_RATIO_TODAY = 0.5
REGRESSION = 1.10
GAINS = ROOT / 'config' / 'controller_crazyflie.yaml'
NOISE_GAINS = ROOT / 'config' / 'controller_odom_noise_mocap.yaml'
JITTER_CONTROLLERS = ('today', 'ours', 'ours_noise')
JITTER_WINDS = ('none', 'dryden 1.5 m/s')
PROJECT_SOURCES = [str(ROOT / 'src' / name)
                   for name in ('quad_config', 'quad_model', 'quad_common', 'quad_control')]

# The rotorpy side: a worker in rotorpy's interpreter answering one JSON line per request.
# 'fly' runs a whole flight in rotorpy's Multirotor with either controller (the project's is
# imported from src/: pure Python, numpy and PyYAML); 'command' answers one SE3Control step for
# the quad_sim plant.
WORKER = r'''
import dataclasses, json, sys
import numpy as np
from rotorpy.vehicles.crazyflie_params import quad_params
from rotorpy.vehicles.multirotor import Multirotor
from rotorpy.controllers.quadrotor_control import SE3Control
sys.path[:0] = json.loads(sys.argv[1])
from quad_control.config import load_controller_config
from quad_control.controller import SE3Controller
from quad_model.flat_outputs import FlatOutputs
from quad_model.vehicle import load_vehicle

def flat_dict(f):
    return {'x': np.array(f[0:3]), 'x_dot': np.array(f[3:6]), 'x_ddot': np.array(f[6:9]),
            'x_dddot': np.array(f[9:12]), 'x_ddddot': np.array(f[12:15]), 'yaw': f[15],
            'yaw_dot': f[16], 'yaw_ddot': f[17]}

def flat_outputs(f):
    return FlatOutputs(f[0:3], f[3:6], f[6:9], f[9:12], f[12:15], f[15], f[16], f[17])

def fly(job):
    vehicle = Multirotor(quad_params, aero=True, enable_ground=False)
    gains, node = load_controller_config(job['gains'])
    if job['controller'] == 'today':
        gains = dataclasses.replace(gains, disturbance_observer=False)
    ours = SE3Controller(load_vehicle(node.vehicle), gains)
    theirs = SE3Control(quad_params)
    state = {k: np.array(v, dtype=float) for k, v in job['initial'].items()}
    dt = job['period']
    positions = []
    for k, (flat, wind) in enumerate(zip(job['flats'], job['winds'])):
        t = k * dt
        positions.append(state['x'].tolist())
        if job['controller'] != 'rotorpy_se3':
            output = ours.compute_motion(state['x'].tolist(), state['v'].tolist(),
                                         state['q'].tolist(), state['w'].tolist(),
                                         flat_outputs(flat), t)
            command = np.array(output.rotor_speeds)
        else:
            command = theirs.update(t, state, flat_dict(flat))['cmd_motor_speeds']
        state['wind'] = np.array(wind)
        state = vehicle.step(state, {'cmd_motor_speeds': command}, dt)
    return {'positions': positions}

theirs = SE3Control(quad_params)
for line in sys.stdin:
    job = json.loads(line)
    if job['op'] == 'fly':
        answer = fly(job)
    else:
        state = {k: np.array(v, dtype=float) for k, v in job['state'].items()}
        answer = {'command': theirs.update(job['t'], state, flat_dict(job['flat']))[
            'cmd_motor_speeds'].tolist()}
    sys.stdout.write(json.dumps(answer) + '\n')
    sys.stdout.flush()
'''


class RotorpyWorker:
    """The worker process: `ask(job)` sends one request and returns its answer."""

    def __init__(self, python: str):
        env = {k: v for k, v in __import__('os').environ.items() if k != 'PYTHONPATH'}
        self.process = subprocess.Popen([python, '-c', WORKER, json.dumps(PROJECT_SOURCES)],
                                        stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                        text=True, env=env)

    def ask(self, job: dict) -> dict:
        self.process.stdin.write(json.dumps(job) + '\n')
        self.process.stdin.flush()
        line = self.process.stdout.readline()
        if not line:
            raise RotorpyError(f'the rotorpy worker stopped (exit {self.process.poll()})')
        return json.loads(line)

    def close(self):
        self.process.stdin.close()
        self.process.wait(timeout=30)


# -- tracks and winds ---------------------------------------------------------------------------

def tracks(speed: float, count: int, seed: int) -> list:
    """`count` min-snap tracks through seeded waypoints (SEGMENT_M apart, turning by random
    angles) at `speed` [m/s] average: segment durations proportional to their lengths, at
    rest at both ends."""
    rng = np.random.default_rng([seed, int(speed * 10)])
    out = []
    for _ in range(count):
        headings = rng.uniform(-np.pi, np.pi, WAYPOINTS - 1)
        steps = np.column_stack([SEGMENT_M * np.cos(headings), SEGMENT_M * np.sin(headings),
                                 rng.uniform(-0.5, 0.5, WAYPOINTS - 1)])
        waypoints = np.vstack([(0.0, 0.0, 1.5), (0.0, 0.0, 1.5) + np.cumsum(steps, axis=0)])
        lengths = np.linalg.norm(np.diff(waypoints, axis=0), axis=1)
        trajectory = solve_min_snap(MinSnapProblem(waypoints), lengths / speed).trajectory
        out.append(trajectory)
    return out


def flat_rows(trajectory) -> list:
    """The flat outputs at every control period of HOVER_S at the start, then of the track,
    18 floats each."""
    evaluator = TrajectoryEvaluator(trajectory)
    lead = int(round(HOVER_S * CONTROL_RATE_HZ))
    steps = int(round(trajectory.duration * CONTROL_RATE_HZ))
    rows = []
    for k in range(-lead, steps):
        f = evaluator.at(max(k, 0) / CONTROL_RATE_HZ)
        rows.append([*f.position, *f.velocity, *f.acceleration, *f.jerk, *f.snap, f.yaw,
                     f.yaw_rate, f.yaw_acceleration])
    return rows


def wind_rows(config, steps: int, seed: int) -> list:
    """The wind [m/s] of each control period: a WindConfig's (quad_sim.wind), a sine
    (frequency [Hz], amplitude [m/s]) along x, or a step of that speed [m/s] along y
    STEP_DELAY_S into the track."""
    times = (np.arange(steps) / CONTROL_RATE_HZ - HOVER_S)
    if isinstance(config, tuple):
        frequency, amplitude = config
        return [[amplitude * float(np.sin(2 * np.pi * frequency * t)), 0.0, 0.0]
                for t in times]
    if isinstance(config, float):
        return [[0.0, config if t >= STEP_DELAY_S else 0.0, 0.0] for t in times]
    wind = Wind(WindConfig(**{**config.__dict__, 'seed': seed}), 1.0 / CONTROL_RATE_HZ,
                np.random.default_rng(seed))
    return [list(wind.advance()) for _ in range(steps)]


def initial_state(first, params) -> dict:
    """At the track's start, level, at rest, the rotors at hover (rotorpy's state layout)."""
    return {'x': first[0:3], 'v': [0.0, 0.0, 0.0], 'q': [0.0, 0.0, 0.0, 1.0],
            'w': [0.0, 0.0, 0.0], 'wind': [0.0, 0.0, 0.0],
            'rotor_speeds': [params.hover_rotor_speed] * 4}


# -- flights ------------------------------------------------------------------------------------

def project_controller(controller_name, params) -> SE3Controller:
    """'ours' (the shipped gains), 'today' (the same without the disturbance observer) or
    'ours_noise' (with what quad-fly --odom-noise mocap adds, NOISE_GAINS)."""
    gains, _ = load_controller_config(GAINS)
    if controller_name == 'today':
        gains = dataclasses.replace(gains, disturbance_observer=False)
    if controller_name == 'ours_noise':
        gains = dataclasses.replace(gains, **read_ros_parameters(NOISE_GAINS, 'quad_control'))
    return SE3Controller(params, gains)


def fly_quad_sim(controller_name, flats, winds, params, worker, sensor=None,
                 commands=None) -> np.ndarray:
    """The positions [m] of a flight in quad_sim's plant; `sensor` an OdometrySensor between
    the plant and the controller (None: the truth), `commands` a list the rotor commands are
    appended to."""
    ours = (project_controller(controller_name, params)
            if controller_name != 'rotorpy_se3' else None)
    start = initial_state(flats[0], params)
    simulator = QuadrotorSimulator(
        params, SimulatorConfig(ground=False, motor_lag=True, drag=True),
        initial_state=VehicleState(position=start['x'], rotor_speeds=start['rotor_speeds']))
    period = 1.0 / CONTROL_RATE_HZ
    positions = []
    for k, (flat, wind) in enumerate(zip(flats, winds)):
        body = simulator.rigid_body
        positions.append(body[0:3])
        if sensor is not None:
            body = sensor.measure(body)
        if ours is not None:
            command = ours.compute_motion(body[0:3], body[3:6], body[6:10], body[10:13],
                                          _flat_outputs(flat), k * period).rotor_speeds
        else:
            state = {'x': body[0:3], 'v': body[3:6], 'q': body[6:10], 'w': body[10:13],
                     'wind': wind, 'rotor_speeds': list(simulator.rotor_speeds)}
            command = worker.ask({'op': 'command', 't': k * period, 'state': state,
                                  'flat': flat})['command']
        if commands is not None:
            commands.append(command)
        simulator.step(command, period, wind)
    return np.array(positions)


def _flat_outputs(row):
    from quad_model.flat_outputs import FlatOutputs
    return FlatOutputs(row[0:3], row[3:6], row[6:9], row[9:12], row[12:15], row[15], row[16],
                       row[17])


def fly_rotorpy(controller_name, flats, winds, params, worker) -> np.ndarray:
    job = {'op': 'fly', 'controller': controller_name, 'gains': str(GAINS),
           'initial': initial_state(flats[0], params), 'period': 1.0 / CONTROL_RATE_HZ,
           'flats': flats, 'winds': winds}
    return np.array(worker.ask(job)['positions'])


def errors_of(positions, flats) -> tuple:
    """(RMS, max) [m] of |p - p_d| over the track (after the hover)."""
    lead = int(round(HOVER_S * CONTROL_RATE_HZ))
    errors = np.linalg.norm(positions[lead:] - np.array(flats)[lead:, 0:3], axis=1)
    return float(np.sqrt(np.mean(errors ** 2))), float(errors.max())


# -- physics check ------------------------------------------------------------------------------

def check_physics(python: str) -> dict:
    """Re-run the fixture script in rotorpy's interpreter and compare."""
    env = {k: v for k, v in __import__('os').environ.items() if k != 'PYTHONPATH'}
    done = subprocess.run([python, str(ROOT / 'tools' / 'make_rotorpy_fixture.py')],
                          capture_output=True, text=True, env=env, timeout=300, check=True)
    live = json.loads(done.stdout)
    fixture = stored()
    same = ([a['derivative'] for a in live['cases']]
            == [b['derivative'] for b in fixture['cases']])
    worst = float(relative_errors(live['cases']).max())
    print(f'physics: rotorpy {live["rotorpy_version"]} live: {len(live["cases"])} cases, '
          f'{"equal to" if same else "DIFFERENT FROM"} the stored fixture; quad_sim within '
          f'{worst:.1e} of it (bound 1e-9)')
    return {'rotorpy_version': live['rotorpy_version'], 'cases': len(live['cases']),
            'live_equals_fixture': same, 'max_relative_error': worst,
            'passed': same and worst < 1e-9}


# -- main ---------------------------------------------------------------------------------------

def parse_args(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--rotorpy-python', help='interpreter that has rotorpy')
    parser.add_argument('--tracks', type=int, default=1, help='tracks per speed (default 1)')
    parser.add_argument('--winds', help='comma-separated wind names (default: all): '
                        + ', '.join(WINDS))
    parser.add_argument('--speeds', default='1,2', help='track speeds [m/s] (default 1,2)')
    parser.add_argument('--plants', default='rotorpy,quad_sim',
                        help='plants (default rotorpy,quad_sim)')
    parser.add_argument('--results', default='robustness',
                        help='name of the results file under benchmarks/results/ (default '
                        'robustness; another name for a partial run keeps the full one)')
    parser.add_argument('--quick', action='store_true',
                        help='the gust cases in rotorpy\'s plant only (the targets)')
    args = parser.parse_args(argv)
    winds = QUICK_WINDS if args.quick else (
        tuple(w.strip() for w in args.winds.split(',')) if args.winds else tuple(WINDS))
    plants = ('rotorpy',) if args.quick else tuple(args.plants.split(','))
    try:
        speeds = tuple(float(v) for v in args.speeds.split(','))
    except ValueError:
        parser.error(f'--speeds must be numbers, got {args.speeds!r}')
    unknown = [w for w in winds if w not in WINDS] + [
        p for p in plants if p not in ('rotorpy', 'quad_sim')] + [
        str(v) for v in speeds if v not in SPEEDS]
    if unknown or args.tracks < 1:
        parser.error(f'unknown winds, plants or speeds (or --tracks < 1): {unknown}')
    return args, winds, plants, speeds


def main(argv=None) -> int:
    args, winds, plants, speeds = parse_args(argv)
    python = rotorpy_python(args.rotorpy_python)
    if python is None:
        print('robustness: rotorpy is required (make bench builds .venv-rotorpy)')
        return 1
    physics = check_physics(python)
    params = load_vehicle('crazyflie')
    worker = RotorpyWorker(python)
    cases = []
    started = time.perf_counter()
    try:
        for speed in speeds:
            for index, trajectory in enumerate(tracks(speed, args.tracks, SEED)):
                flats = flat_rows(trajectory)
                for wind_name in winds:
                    cases.append(fly_case(speed, index, trajectory, flats, wind_name, plants,
                                          params, worker))
                    print_case(cases[-1], plants)
        jitter = None if args.quick else measure_jitter(params, worker)
    finally:
        worker.close()
    verdict = judge(cases)
    print(f'({time.perf_counter() - started:.0f} s)')
    write_results(args.results, {'control_rate_hz': CONTROL_RATE_HZ, 'seed': SEED,
                                 'physics': physics, 'cases': cases, 'jitter': jitter,
                                 'targets': verdict}, robustness_ratios)
    return 0 if physics['passed'] else 1


def fly_case(speed, index, trajectory, flats, wind_name, plants, params, worker) -> dict:
    winds = wind_rows(WINDS[wind_name], len(flats), SEED + index)
    case = {'speed_m_s': speed, 'track': index, 'wind': wind_name,
            'duration_s': trajectory.duration}
    for plant in plants:
        fly = fly_rotorpy if plant == 'rotorpy' else fly_quad_sim
        for who in CONTROLLERS:
            rms, peak = errors_of(fly(who, flats, winds, params, worker), flats)
            case[f'{plant}/{who}'] = {'rms_m': rms, 'max_m': peak}
    return case


def measure_jitter(params, worker) -> dict:
    """Rotor-command jitter [rad/s] (RMS of the change of each rotor's command per period, over
    the track) and tracking of today's law, ours and ours with quad-fly --odom-noise mocap's
    gains, on the 1 m/s track in quad_sim's plant with rotorpy's motion-capture noise on the
    odometry (the same seeded noise for each), calm and in sigma 1.5 m/s Dryden gusts."""
    flats = flat_rows(tracks(1.0, 1, SEED)[0])
    lead = int(round(HOVER_S * CONTROL_RATE_HZ))
    out = {}
    for wind_name in JITTER_WINDS:
        winds = wind_rows(WINDS[wind_name], len(flats), SEED)
        row = out[wind_name] = {}
        for who in JITTER_CONTROLLERS:
            sensor = OdometrySensor(OdometryNoiseConfig(**MOCAP_DENSITIES), CONTROL_RATE_HZ,
                                    np.random.default_rng(SEED))
            commands = []
            rms, peak = errors_of(fly_quad_sim(who, flats, winds, params, worker, sensor,
                                               commands), flats)
            change = np.diff(np.array(commands)[lead:], axis=0)
            row[who] = {'jitter_rad_s': float(np.sqrt(np.mean(change ** 2))), 'rms_m': rms,
                        'max_m': peak}
        today = row['today']
        print(f'odometry noise (mocap), {wind_name}, 1 m/s, quad_sim: ' + ', '.join(
            f'{who} jitter {row[who]["jitter_rad_s"]:.0f} rad/s '
            f'(x{row[who]["jitter_rad_s"] / today["jitter_rad_s"]:.2f}) RMS '
            f'{row[who]["rms_m"] * 1e3:.2f} mm' for who in JITTER_CONTROLLERS), flush=True)
    return out


def robustness_ratios(results: dict) -> dict:
    """rotorpy's SE3Control's tracking RMS over ours in rotorpy's plant, in the worst case and
    on average over the cases (higher is better), and today's over ours on the gust cases."""
    cases = [c for c in results['cases'] if 'rotorpy/ours' in c]
    if not cases:
        return {}
    ratios = [case['rotorpy/rotorpy_se3']['rms_m'] / case['rotorpy/ours']['rms_m']
              for case in cases]
    out = {'se3control_rms_over_ours_worst': min(ratios),
           'se3control_rms_over_ours_mean': sum(ratios) / len(ratios)}
    gusts = [c['rotorpy/today']['rms_m'] / c['rotorpy/ours']['rms_m'] for c in cases
             if c['wind'] in GUST_WINDS]
    if gusts:
        out['today_rms_over_ours_gusts_worst'] = min(gusts)
    return out


def print_case(case: dict, plants) -> None:
    cells = []
    for plant in plants:
        ours, today, theirs = (case[f'{plant}/{who}'] for who in CONTROLLERS)
        cells.append(f'{plant}: ours {ours["rms_m"] * 1e3:5.2f}/{ours["max_m"] * 1e3:5.2f} mm, '
                     f'today {today["rms_m"] * 1e3:5.2f} (x{ours["rms_m"] / today["rms_m"]:.2f})'
                     f', SE3Control {theirs["rms_m"] * 1e3:6.2f} '
                     f'(x{ours["rms_m"] / theirs["rms_m"]:.3f})')
    print(f'{case["speed_m_s"]:.0f} m/s track {case["track"]} {case["wind"]:>15} '
          f'({case["duration_s"]:4.1f} s), RMS/max: ' + '; '.join(cells), flush=True)


def judge(cases: list) -> dict:
    """The issues' targets, in rotorpy's plant (issue 11's and issue 22's)."""
    failures = []
    for case in (c for c in cases if 'rotorpy/ours' in c):
        ours = case['rotorpy/ours']['rms_m']
        today = case['rotorpy/today']['rms_m']
        ratio = ours / case['rotorpy/rotorpy_se3']['rms_m']
        name = f'{case["speed_m_s"]:.0f} m/s track {case["track"]} {case["wind"]}'
        gust = case['wind'] in GUST_WINDS
        limit = (GUST_TARGETS.get(case['speed_m_s']) if gust else
                 TARGET_2 if case['speed_m_s'] == 2.0 else
                 TARGETS.get((case['speed_m_s'], case['wind'])))
        if limit is not None and ours > limit:
            failures.append(f'{name}: RMS {ours * 1e3:.2f} mm > {limit * 1e3:.1f} mm')
        if ratio > GUST_RATIO_SE3:
            failures.append(f'{name}: x{ratio:.3f} of SE3Control > x{GUST_RATIO_SE3}')
        if gust and ours > GUST_RATIO_TODAY * today:
            failures.append(f'{name}: x{ours / today:.2f} of today > x{GUST_RATIO_TODAY}')
        if not gust and ours > REGRESSION * today:
            failures.append(f'{name}: x{ours / today:.2f} of today > x{REGRESSION} (regression)')
    judged = [c for c in cases if 'rotorpy/ours' in c]
    worst_ratio = max((c['rotorpy/ours']['rms_m'] / c['rotorpy/rotorpy_se3']['rms_m']
                       for c in judged), default=float('nan'))
    print(f'targets (rotorpy plant): {"all met" if not failures else "; ".join(failures)}; '
          f'worst ratio to SE3Control x{worst_ratio:.3f}')
    return {'met': not failures, 'failures': failures, 'worst_ratio': worst_ratio}


if __name__ == '__main__':
    raise SystemExit(main())
