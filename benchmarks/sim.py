"""Benchmark of the quad_sim core: steps per second and real-time factor, against rotorpy.

The flight: 10 s of a fixed open-loop rotor-speed command sequence (hover speeds with a slow
climb, a common heave sinusoid and small different sinusoids per rotor, so that the vehicle
climbs, bobs, tilts, yaws and drifts a few metres) held at 100 Hz and at 500 Hz, on rotorpy's
Crazyflie (config/vehicles/crazyflie_rotorpy.yaml: X layout, motor lag).
quad_sim integrates it with fixed 1 kHz RK4; rotorpy (the baseline, measured in the same run)
with its Multirotor.step (scipy solve_ivp RK45 per command period) in its own venv, run in a
subprocess. A second rotorpy run with tight tolerances and no aerodynamics checks that both
simulators fly the same trajectory (the same physics, rotor numbering and signs).

    .venv/bin/python benchmarks/sim.py [--rotorpy-python /work/rotorpy-venv/bin/python]

Prints the figures and writes benchmarks/results/sim.json.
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

from quad_sim.params import CrazyflieParams
from quad_sim.simulator import QuadrotorSimulator, SimulatorConfig
from quad_sim.state import VehicleState

ROOT = pathlib.Path(__file__).resolve().parents[1]
RESULTS = ROOT / 'benchmarks' / 'results' / 'sim.json'
VEHICLE = ROOT / 'config' / 'vehicles' / 'crazyflie_rotorpy.yaml'
DEFAULT_ROTORPY_PYTHON = '/work/rotorpy-venv/bin/python'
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


def command_sequence(params: CrazyflieParams, rate_hz: float) -> np.ndarray:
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
    env = {k: v for k, v in os.environ.items() if k != 'PYTHONPATH'}
    done = subprocess.run([python, '-c', ROTORPY_RUNNER], input=json.dumps(job), text=True,
                          capture_output=True, env=env, timeout=600)
    if done.returncode != 0:
        raise RuntimeError(f'rotorpy run failed: {done.stderr.strip().splitlines()[-1:]}')
    result = json.loads(done.stdout)
    return result['elapsed_s'], np.array(result['positions']), np.array(result['orientation'])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--rotorpy-python', default=DEFAULT_ROTORPY_PYTHON,
                        help='interpreter with rotorpy installed (skipped if missing)')
    args = parser.parse_args(argv)
    params = CrazyflieParams.from_yaml(VEHICLE)
    have_rotorpy = pathlib.Path(args.rotorpy_python).exists()
    results = {'flight_s': FLIGHT_S, 'vehicle': str(VEHICLE.relative_to(ROOT)),
               'machine': platform.processor() or platform.machine(),
               'python': platform.python_version(), 'cases': []}
    lag = SimulatorConfig(motor_lag=True, ground=False)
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
        if have_rotorpy:
            case.update(compare_with_rotorpy(args.rotorpy_python, params, commands, period,
                                             ours_s, ours_drag_s, ours_positions))
        results['cases'].append(case)
    if not have_rotorpy:
        print(f'rotorpy not found at {args.rotorpy_python}: no ratio')
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(results, indent=2) + '\n')
    print(f'wrote {RESULTS.relative_to(ROOT)}')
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


if __name__ == '__main__':
    sys.exit(main())
