"""What the benchmarks share: where results go, and which interpreter has rotorpy.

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


def write_results(name: str, results: dict) -> pathlib.Path:
    """benchmarks/results/<name>.json, announced on stdout."""
    path = RESULTS_DIR / f'{name}.json'
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(results, indent=2) + '\n')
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
    $ROTORPY_PYTHON; None (and a line saying the comparison is skipped) otherwise."""
    if importlib.util.find_spec('rotorpy') is not None:
        return sys.executable
    for candidate in (argument, os.environ.get('ROTORPY_PYTHON')):
        if candidate and pathlib.Path(candidate).exists():
            probe = subprocess.run([candidate, '-c', 'import rotorpy'], capture_output=True,
                                   env=_foreign_environment(), timeout=120)
            if probe.returncode == 0:
                return candidate
    print('rotorpy: no interpreter with it (--rotorpy-python or ROTORPY_PYTHON): comparison '
          'skipped')
    return None
