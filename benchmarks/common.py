"""What the benchmarks share: where results go, and which interpreter has rotorpy.

Every benchmark writes benchmarks/results/<name>.json with its figures and, under 'ratios', its
figures over baselines measured in the same run (higher is better: a speed-up, a fraction of a
limit), which benchmarks/compare.py holds against benchmarks/reference_ratios.json.

rotorpy is not a dependency of the project (its MinSnap and simulator are the baselines some
benchmarks compare against); install it in a venv of its own and name its interpreter with
--rotorpy-python or ROTORPY_PYTHON.
"""
import importlib.util
import json
import os
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
RESULTS_DIR = ROOT / 'benchmarks' / 'results'


def write_results(name: str, results: dict, ratios=None) -> pathlib.Path:
    """benchmarks/results/<name>.json, announced on stdout. `ratios`: a function of `results`
    giving {name: figure over its same-run baseline, higher is better}, stored under 'ratios'
    and printed; it runs once the figures are on disk, so that an error in it loses none (and
    still fails the benchmark)."""
    path = RESULTS_DIR / f'{name}.json'
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(results, indent=2) + '\n')
    if ratios is not None:
        results['ratios'] = {key: float(value) for key, value in ratios(results).items()}
        path.write_text(json.dumps(results, indent=2) + '\n')
        print('ratios to same-run baselines: ' + ', '.join(
            f'{key} {value:.3g}' for key, value in results['ratios'].items()))
    print(f'wrote {path.relative_to(ROOT)}')
    return path


class RotorpyError(RuntimeError):
    """A script run in rotorpy's interpreter failed; the message is its last stderr line."""


def _foreign_environment() -> dict:
    """This environment without PYTHONPATH, so another venv's interpreter sees only its own."""
    return {k: v for k, v in os.environ.items() if k != 'PYTHONPATH'}


def run_rotorpy(python: str, script: str, job: dict, timeout_s: float) -> dict:
    """Run `script` with `python` (an interpreter that has rotorpy), `job` as JSON on stdin;
    the JSON it prints, or RotorpyError."""
    done = subprocess.run([python, '-c', script], input=json.dumps(job), text=True,
                          capture_output=True, env=_foreign_environment(), timeout=timeout_s)
    if done.returncode != 0:
        raise RotorpyError(f'rotorpy run failed: {done.stderr.strip().splitlines()[-1:]}')
    return json.loads(done.stdout)


def rotorpy_python(argument=None):
    """An interpreter that imports rotorpy: this one if it does, else --rotorpy-python, else
    $ROTORPY_PYTHON; None (and a line saying the comparison is skipped) when neither is given.
    One that is given but cannot import rotorpy is a RotorpyError: `make bench` gives one, and
    a benchmark that cannot measure must fail, not skip."""
    if importlib.util.find_spec('rotorpy') is not None:
        return sys.executable
    given = [c for c in (argument, os.environ.get('ROTORPY_PYTHON')) if c]
    for candidate in given:
        if pathlib.Path(candidate).exists():
            probe = subprocess.run([candidate, '-c', 'import rotorpy'], capture_output=True,
                                   env=_foreign_environment(), timeout=120)
            if probe.returncode == 0:
                return candidate
    if given:
        raise RotorpyError(f'rotorpy: none of {given} imports rotorpy (make bench builds '
                           '.venv-rotorpy)')
    print('rotorpy: no interpreter with it (--rotorpy-python or ROTORPY_PYTHON): comparison '
          'skipped')
    return None
