"""The commander is vehicle-side logic a simulator or an onboard composition can load alone:
importing it loads numpy and quad_model, and none of ROS, the solvers or the node packages."""
import json
import subprocess
import sys

from tests.foundation.test_layers import LOADED, REPOSITORY

FORBIDDEN = {'rclpy', 'scipy', 'osqp', 'numba', 'cflib', 'rosbags', 'quad_common',
             'quad_trajectory', 'quad_planner', 'quad_control', 'quad_sim', 'quad_bringup',
             'quad_world', 'quad_msgs'}


def test_the_commander_loads_only_numpy_and_quad_model():
    done = subprocess.run([sys.executable, '-c', LOADED, 'quad_crazyflie.commander'],
                          capture_output=True, text=True, timeout=300, cwd=REPOSITORY)
    assert done.returncode == 0, done.stderr
    loaded = set(json.loads(done.stdout))
    assert {'numpy', 'quad_model', 'quad_crazyflie'} <= loaded
    assert not loaded & FORBIDDEN, f'the commander loads {sorted(loaded & FORBIDDEN)}'
