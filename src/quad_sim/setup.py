"""colcon/ament_python entry point of quad_sim; shared logic in src/colcon_setup.py."""
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))
from colcon_setup import setup_package  # noqa: E402

setup_package('quad_sim')
