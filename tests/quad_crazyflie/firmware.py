"""The Crazyflie firmware's own pptraj.c, compiled for the tests, and the pinned Crazyswarm2
client (crazyflie_py) beside it.

Both come from the workplace's pinned copies in shared/peers (never part of the project): a
test that needs them skips, saying why, where that folder or a C compiler is absent. The driver
below is the tests' own: it reads raw poly4d pieces (the 132-byte struct poly4d of pptraj.h,
the bytes of our raw export), evaluates them with piecewise_eval / piecewise_eval_reversed at
the given times, or plans with piecewise_plan_7th_order_no_jerk, and writes float32 results.

It is compiled with -ffp-contract=off so that no a*b+c is fused into one rounding, on any CPU:
then each float32 operation rounds once, as numpy's do, and the project's evaluator must agree
bit for bit except where a libm function (sinf, cosf) enters.
"""
import functools
import os
import pathlib
import shutil
import struct
import subprocess
import sys
import tempfile

import numpy as np
import pytest

REPOSITORY = pathlib.Path(__file__).resolve().parents[2]


def _peers() -> pathlib.Path:
    """$QUADFLIGHT_PEERS, else shared/peers beside the checkout (or beside a folder above it,
    for a git worktree kept below the workplace)."""
    if os.environ.get('QUADFLIGHT_PEERS'):
        return pathlib.Path(os.environ['QUADFLIGHT_PEERS'])
    for folder in REPOSITORY.parents:
        if (folder / 'shared' / 'peers').is_dir():
            return folder / 'shared' / 'peers'
    return REPOSITORY.parent / 'shared' / 'peers'


PEERS = _peers()
FIRMWARE = PEERS / 'crazyflie-firmware'
CRAZYFLIE_PY = PEERS / 'crazyswarm2' / 'crazyflie_py'

DRIVER = r'''
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "pptraj.h"

static struct poly4d pieces[256];
static struct poly4d planned[1];

static long read_all(const char *path, void *buffer, long capacity) {
  FILE *file = fopen(path, "rb");
  if (!file) { perror(path); exit(3); }
  long count = (long)fread(buffer, 1, capacity, file);
  fclose(file);
  return count;
}

static void write_point(FILE *out, struct traj_eval ev) {
  float row[16] = {ev.pos.x, ev.pos.y, ev.pos.z, ev.vel.x, ev.vel.y, ev.vel.z,
                   ev.acc.x, ev.acc.y, ev.acc.z, ev.jerk.x, ev.jerk.y, ev.jerk.z,
                   ev.omega.x, ev.omega.y, ev.omega.z, ev.yaw};
  fwrite(row, sizeof(float), 16, out);
}

int main(int argc, char **argv) {
  if (argc == 4 && strcmp(argv[1], "plan") == 0) {
    /* plan: duration, p0 xyz, yaw0, v0 xyz, dyaw0, a0 xyz, p1 xyz, yaw1, v1 xyz, dyaw1, a1 xyz */
    float in[23];
    if (read_all(argv[2], in, sizeof in) != (long)sizeof in) return 4;
    struct piecewise_traj traj;
    traj.pieces = planned;
    piecewise_plan_7th_order_no_jerk(&traj, in[0],
      mkvec(in[1], in[2], in[3]), in[4], mkvec(in[5], in[6], in[7]), in[8],
      mkvec(in[9], in[10], in[11]),
      mkvec(in[12], in[13], in[14]), in[15], mkvec(in[16], in[17], in[18]), in[19],
      mkvec(in[20], in[21], in[22]));
    FILE *out = fopen(argv[3], "wb");
    fwrite(&planned[0], sizeof(struct poly4d), 1, out);
    fclose(out);
    return 0;
  }
  if (argc != 6 || strcmp(argv[1], "eval") != 0) return 2;
  /* eval PIECES PARAMS TIMES OUT; PARAMS: t_begin, timescale, shift xyz, shift_yaw, reversed */
  long size = read_all(argv[2], pieces, sizeof pieces);
  if (size % sizeof(struct poly4d) != 0) return 5;
  float params[7];
  if (read_all(argv[3], params, sizeof params) != (long)sizeof params) return 6;
  static float times[1 << 20];
  long count = read_all(argv[4], times, sizeof times) / (long)sizeof(float);
  struct piecewise_traj traj;
  traj.t_begin = params[0];
  traj.timescale = params[1];
  traj.shift = mkvec(params[2], params[3], params[4]);
  traj.shift_yaw = params[5];
  traj.n_pieces = (unsigned char)(size / sizeof(struct poly4d));
  traj.pieces = pieces;
  FILE *out = fopen(argv[5], "wb");
  for (long i = 0; i < count; ++i) {
    struct traj_eval ev = params[6] != 0.0f ? piecewise_eval_reversed(&traj, times[i])
                                            : piecewise_eval(&traj, times[i]);
    write_point(out, ev);
  }
  fclose(out);
  return 0;
}
'''


def _skip_unless(condition: bool, reason: str) -> None:
    if not condition:
        pytest.skip(reason)


@functools.lru_cache(maxsize=1)
def _compiled() -> pathlib.Path:
    directory = pathlib.Path(tempfile.mkdtemp(prefix='pptraj-'))
    (directory / 'driver.c').write_text(DRIVER)
    for name in ('pptraj.c', 'pptraj.h', 'math3d.h'):
        shutil.copy(FIRMWARE / name, directory / name)
    binary = directory / 'driver'
    subprocess.run([shutil.which('gcc') or 'cc', '-std=c11', '-O2', '-ffp-contract=off',
                    '-fno-strict-aliasing', '-I.', 'driver.c', 'pptraj.c', '-lm', '-o',
                    str(binary)], cwd=directory, check=True, capture_output=True, timeout=120)
    return binary


def firmware_driver() -> pathlib.Path:
    """The compiled driver, or a skip naming what is missing."""
    _skip_unless((FIRMWARE / 'pptraj.c').exists(),
                 f'the firmware\'s pinned pptraj.c is not at {FIRMWARE} (shared/peers is '
                 'the workplace\'s, absent from a plain clone)')
    _skip_unless(shutil.which('gcc') is not None, 'no gcc to compile the firmware\'s pptraj.c')
    return _compiled()


def firmware_eval(raw_pieces: bytes, times, start_time=0.0, timescale=1.0, shift=(0, 0, 0),
                  shift_yaw=0.0, reversed_=False) -> np.ndarray:
    """(m, 16) float32 rows of pptraj.c's evaluation: pos, vel, acc, jerk, omega, yaw."""
    binary = firmware_driver()
    with tempfile.TemporaryDirectory() as directory:
        directory = pathlib.Path(directory)
        (directory / 'pieces').write_bytes(raw_pieces)
        params = [start_time, timescale, *shift, shift_yaw, 1.0 if reversed_ else 0.0]
        (directory / 'params').write_bytes(struct.pack('<7f', *params))
        (directory / 'times').write_bytes(np.asarray(times, dtype='<f4').tobytes())
        subprocess.run([str(binary), 'eval', str(directory / 'pieces'),
                        str(directory / 'params'), str(directory / 'times'),
                        str(directory / 'out')], check=True, timeout=120)
        return np.frombuffer((directory / 'out').read_bytes(), dtype='<f4').reshape(-1, 16)


def firmware_plan(duration, start, start_yaw, start_velocity, start_yaw_rate,
                  start_acceleration, end, end_yaw, end_velocity=(0, 0, 0), end_yaw_rate=0.0,
                  end_acceleration=(0, 0, 0)) -> bytes:
    """The 132 raw bytes of the piece piecewise_plan_7th_order_no_jerk plans."""
    binary = firmware_driver()
    values = [duration, *start, start_yaw, *start_velocity, start_yaw_rate,
              *start_acceleration, *end, end_yaw, *end_velocity, end_yaw_rate,
              *end_acceleration]
    with tempfile.TemporaryDirectory() as directory:
        directory = pathlib.Path(directory)
        (directory / 'in').write_bytes(struct.pack('<23f', *values))
        subprocess.run([str(binary), 'plan', str(directory / 'in'), str(directory / 'out')],
                       check=True, timeout=120)
        return (directory / 'out').read_bytes()


def uav_trajectory():
    """Crazyswarm2's crazyflie_py.uav_trajectory (the pinned copy), or a skip."""
    _skip_unless((CRAZYFLIE_PY / 'crazyflie_py' / 'uav_trajectory.py').exists(),
                 f'Crazyswarm2\'s pinned crazyflie_py is not at {CRAZYFLIE_PY} '
                 '(shared/peers is the workplace\'s, absent from a plain clone)')
    import importlib.util
    spec = importlib.util.spec_from_file_location(
        'pinned_uav_trajectory', CRAZYFLIE_PY / 'crazyflie_py' / 'uav_trajectory.py')
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault(spec.name, module)
    spec.loader.exec_module(module)
    return module
