"""The code base is flake8-clean at line length 99 (configuration in .flake8)."""
import pathlib
import subprocess
import sys

REPOSITORY = pathlib.Path(__file__).resolve().parents[2]


def test_flake8_is_clean():
    result = subprocess.run([sys.executable, '-m', 'flake8'], cwd=REPOSITORY,
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
