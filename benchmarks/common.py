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


def rotorpy_python(argument=None):
    """An interpreter that imports rotorpy: this one if it does, else --rotorpy-python, else
    $ROTORPY_PYTHON; None (and a line saying the comparison is skipped) otherwise."""
    if importlib.util.find_spec('rotorpy') is not None:
        return sys.executable
    for candidate in (argument, os.environ.get('ROTORPY_PYTHON')):
        if candidate and pathlib.Path(candidate).exists():
            env = {k: v for k, v in os.environ.items() if k != 'PYTHONPATH'}
            probe = subprocess.run([candidate, '-c', 'import rotorpy'], capture_output=True,
                                   env=env, timeout=120)
            if probe.returncode == 0:
                return candidate
    print('rotorpy: no interpreter with it (--rotorpy-python or ROTORPY_PYTHON): comparison '
          'skipped')
    return None
