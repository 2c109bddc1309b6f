"""rotorpy's equations of motion on seeded states, commands and winds: the reference that
quad_sim's physics is pinned against (tests/quad_sim/test_rotorpy_fixture.py, and live in
benchmarks/robustness.py).

Runs in an interpreter that has rotorpy (not the project's: rotorpy is no dependency of it;
`make bench` builds .venv-rotorpy) and imports nothing of the project:

    .venv-rotorpy/bin/python tools/make_rotorpy_fixture.py \
        --out tests/fixtures/rotorpy_derivatives.json
    .venv-rotorpy/bin/python tools/make_rotorpy_fixture.py     # the same JSON on stdout

Each case is a state of rotorpy's Crazyflie (any attitude, body rates, rotor speeds), a rotor
speed command (a quarter beyond the limits, so that the clipping is compared too) and a wind;
a third of the cases give the frame a parasitic drag (rotorpy's c_Dx, c_Dy, c_Dz, 0 for the
Crazyflie), so that term is compared as well. The derivative is rotorpy's Multirotor right-hand
side with aero on and the ground off, after its own clipping of the command.
"""
import argparse
import json
import math
import sys

import numpy as np
import rotorpy
from rotorpy.vehicles.crazyflie_params import quad_params
from rotorpy.vehicles.multirotor import Multirotor

SEED = 20261111
COUNT = 200
GRID = 2.0 ** -20
FRAME_DRAG = {'c_Dx': 1.2e-3, 'c_Dy': 1.2e-3, 'c_Dz': 2.5e-3}  # [kg/m], for a third of the cases


def cases(seed: int = SEED, count: int = COUNT) -> list:
    """The seeded cases, the same on every machine: draws rounded to a grid of 2^-20 (a last-bit
    difference in the normal sampler's libm moves a value across a grid point with probability
    ~2^-32) and the quaternion normalised by a correctly rounded norm (math.fsum), not BLAS."""
    rng = np.random.default_rng(seed)

    def draw(values) -> list:
        return (np.round(np.asarray(values) / GRID) * GRID).tolist()

    out = []
    for index in range(count):
        quaternion = draw(rng.normal(size=4))
        norm = math.sqrt(math.fsum(v * v for v in quaternion))
        low, high = quad_params['rotor_speed_min'], quad_params['rotor_speed_max']
        beyond = rng.random() < 0.25
        command = rng.uniform(low - 300.0, high + 300.0, 4) if beyond else rng.uniform(
            low, high, 4)
        out.append({
            'position': draw(rng.uniform(-5.0, 5.0, 3)),
            'velocity': draw(rng.normal(0.0, 2.0, 3)),
            'orientation': [v / norm for v in quaternion],  # x, y, z, w
            'angular_velocity': draw(rng.normal(0.0, 3.0, 3)),
            'rotor_speeds': draw(rng.uniform(low, high, 4)),
            'command': draw(command),
            'wind': draw(rng.normal(0.0, 3.0, 3)),
            'frame_drag': dict(FRAME_DRAG) if index % 3 == 2 else {},
        })
    return out


def derivative(case: dict) -> list:
    """rotorpy's d/dt of (x, v, q, w, rotor speeds): 3 + 3 + 4 + 3 + 4 entries."""
    params = dict(quad_params, **case['frame_drag'])
    vehicle = Multirotor(params, aero=True, enable_ground=False)
    state = {'x': np.array(case['position']), 'v': np.array(case['velocity']),
             'q': np.array(case['orientation']), 'w': np.array(case['angular_velocity']),
             'wind': np.array(case['wind']), 'rotor_speeds': np.array(case['rotor_speeds'])}
    command = np.clip(np.array(case['command']), vehicle.rotor_speed_min,
                      vehicle.rotor_speed_max)
    rates = vehicle._s_dot_fn(0.0, Multirotor._pack_state(state), command)
    # rotorpy's layout: x, v, q, w, wind (3, always 0 here), rotor speeds.
    return np.concatenate([rates[0:13], rates[16:20]]).tolist()


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--out', help='write the JSON here instead of stdout')
    args = parser.parse_args(argv)
    records = [dict(case, derivative=derivative(case)) for case in cases()]
    text = json.dumps({'rotorpy_version': getattr(rotorpy, '__version__', None) or _version(),
                       'written_by': _writer(), 'seed': SEED, 'cases': records}, indent=0) + '\n'
    if args.out:
        with open(args.out, 'w') as file:
            file.write(text)
        print(f'wrote {len(records)} cases to {args.out}', file=sys.stderr)
    else:
        sys.stdout.write(text)
    return 0


def _writer() -> dict:
    """The CPU and the libraries that computed the derivatives: their last bits differ on
    another CPU or BLAS kernel, which the test's tolerance (1e-9 of each quantity) allows for."""
    import platform
    cpu = platform.processor() or platform.machine()
    try:
        with open('/proc/cpuinfo') as info:
            cpu = next((line.split(':', 1)[1].strip() for line in info
                        if line.startswith('model name')), cpu)
    except OSError:
        pass
    import scipy
    return {'cpu': cpu, 'python': platform.python_version(), 'numpy': np.__version__,
            'scipy': scipy.__version__}


def _version():
    from importlib.metadata import version
    return version('rotorpy')


if __name__ == '__main__':
    raise SystemExit(main())
