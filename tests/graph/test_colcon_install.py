"""The packages as a ROS user installs them: `colcon build` of src/ and config/ (no symlinks),
then `. install/setup.sh` and quad-fly from the install flies the default world (in one
process), its configuration found through the ament index rather than through this checkout, and
its node executables where ros2 run finds them."""
import json
import os
import pathlib
import subprocess
import sys

import pytest

pytestmark = [pytest.mark.ros, pytest.mark.graph]
REPOSITORY = pathlib.Path(__file__).resolve().parents[2]
BIN = pathlib.Path(sys.executable).parent


@pytest.fixture(scope='module')
def workspace(tmp_path_factory):
    root = tmp_path_factory.mktemp('colcon')
    env = {k: v for k, v in os.environ.items() if not k.startswith('QUADFLIGHT_')}
    env['PATH'] = f'{BIN}{os.pathsep}{env["PATH"]}'
    # quad_msgs stays the venv's (make setup built it): colcon treats it as installed.
    done = subprocess.run(
        [str(BIN / 'colcon'), '--log-base', str(root / 'log'), 'build', '--base-paths',
         str(REPOSITORY / 'src'), str(REPOSITORY / 'config'), '--build-base', str(root / 'build'),
         '--install-base', str(root / 'install'), '--packages-ignore', 'quad_msgs'],
        capture_output=True, text=True, env=env, cwd=root, timeout=600)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    return root / 'install', env


def from_install(install, env, command: str, timeout: float):
    return subprocess.run(['bash', '-c', f'. {install}/setup.sh && {command}'],
                          capture_output=True, text=True, env=env, cwd=install.parent,
                          timeout=timeout)


def test_every_package_is_installed_with_its_scripts(workspace):
    install, _ = workspace
    for package in ('quad_config', 'quad_model', 'quad_world', 'quad_common', 'quad_planner',
                    'quad_trajectory', 'quad_control', 'quad_sim', 'quad_tools', 'quad_harness',
                    'quad_bringup', 'quadflight_config'):
        assert (install / package / 'share' / package / 'package.xml').exists(), package
    assert (install / 'quad_bringup/lib/quad_bringup/quad-fly').exists()
    assert (install / 'quad_tools/lib/quad_tools/quad-topic').exists()
    assert (install / 'quadflight_config/share/quadflight_config/worlds/default.json').exists()


def test_quad_fly_from_the_install_flies_with_the_installed_configuration(workspace, tmp_path):
    install, env = workspace
    out = tmp_path / 'flight'
    # In one process: the installed nodes' code and configuration are what is tested here, and
    # each process of its own would compile the installed control and physics kernels again
    # (numba's cache is per source file). Where the separate processes' executables are found
    # is probed below.
    done = from_install(install, env, f'{install}/quad_bringup/lib/quad_bringup/quad-fly '
                        f'--in-process --out {out}', timeout=300)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    report = json.loads((out / 'report.json').read_text())
    share = install / 'quadflight_config/share/quadflight_config'
    assert report['world'] == str(share / 'worlds' / 'default.json') and report['reached_goal']
    # The nodes' executables are the install's (ros2 run's layout, found through the ament index).
    probe = from_install(install, env, f'{sys.executable} -c "from quad_bringup.mission.'
                         "processes import console_script; print(console_script('quad_sim', "
                         "'quad-sim-node'))\"", timeout=60)
    assert probe.stdout.strip() == str(install / 'quad_sim/lib/quad_sim/quad-sim-node')
