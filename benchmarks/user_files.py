"""The long pass of the property tests on the files a user writes (tests/quad_bringup/
test_user_files.py, tests/quad_batch/test_spec_files.py): world files with events, vehicle
files, parameter files, batch specs, each generated file loaded or refused in one line (exit 2
through quad-fly or quad-batch), none a traceback.

    python benchmarks/user_files.py [--examples N]

`make test` runs 40 examples of each; this runs N (default 2000) with the same fixed seed
machinery and writes the outcome and the wall time to benchmarks/results/user_files.json (a
count and a pass/fail, not a speed: no same-run baseline is needed).
"""
import argparse
import os
import subprocess
import sys
import time

from common import ROOT, write_results

TESTS = ('tests/quad_bringup/test_user_files.py', 'tests/quad_batch/test_spec_files.py')


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--examples', type=int, default=2000,
                        help='generated files per kind (default 2000)')
    args = parser.parse_args(argv)
    env = {**os.environ, 'QUADFLIGHT_PROPERTY_EXAMPLES': str(args.examples)}
    started = time.monotonic()
    done = subprocess.run([sys.executable, '-m', 'pytest', *TESTS, '-q', '-p', 'no:cacheprovider'],
                          cwd=ROOT, env=env, capture_output=True, text=True)
    wall_s = time.monotonic() - started
    summary = (done.stdout.strip().splitlines() or [''])[-1]
    print(f'user files: {args.examples} generated files per kind: {summary} ({wall_s:.0f} s)')
    write_results('user_files', {'examples_per_kind': args.examples,
                                 'passed': done.returncode == 0, 'summary': summary,
                                 'wall_time_s': round(wall_s, 1)})
    if done.returncode != 0:
        print(done.stdout[-4000:], file=sys.stderr)
    return done.returncode


if __name__ == '__main__':
    raise SystemExit(main())
