"""The set-up delivers what the README promises: every console script exists and imports, each
ament package builds on its own and declares exactly what its code imports, the configuration
is found through the ament index when the code is installed, and CI runs `make test`."""
import importlib
import os
import pathlib
import shutil
import subprocess
import sys
import tomllib
import xml.etree.ElementTree as ElementTree

import pytest

from tests.foundation.test_layers import PYTHON_PACKAGES, imported_top_levels, modules_of

REPOSITORY = pathlib.Path(__file__).resolve().parents[2]
SRC = REPOSITORY / 'src'
SCRIPTS = tomllib.loads((REPOSITORY / 'pyproject.toml').read_text())['project']['scripts']
CONFIG_PACKAGE = 'quadflight_config'
# CMake packages built by tools/build_msgs.sh
INTERFACE_PACKAGES = ('quad_msgs', 'tf2_msgs', 'crazyflie_interfaces')
# The manifest key of each third-party module the code imports (rosdep's python3-* keys; osqp,
# numba's llvmlite, rosbags, foxglove-sdk (module foxglove), cflib, ray and pyarrow come
# from pip where the distribution lacks them: docs/development.md).
THIRD_PARTY_KEYS = {
    'numpy': 'python3-numpy', 'scipy': 'python3-scipy', 'yaml': 'python3-yaml',
    'matplotlib': 'python3-matplotlib', 'mpl_toolkits': 'python3-matplotlib',
    'numba': 'python3-numba', 'osqp': 'python3-osqp', 'rosbags': 'python3-rosbags',
    'foxglove': 'python3-foxglove-sdk',
    'cflib': 'python3-cflib',
    'ray': 'python3-ray', 'pyarrow': 'python3-pyarrow',
}
# Run-time dependencies that are not imports: quad_config finds the shipped configuration, the
# quadflight_config package (config/), through the ament index.
DATA_DEPENDENCIES = {'quad_config': {CONFIG_PACKAGE}}
# ROS packages the code may import, each its own manifest key.
ROS_PACKAGES = {'rclpy', 'builtin_interfaces', 'nav_msgs', 'geometry_msgs', 'std_msgs',
                'visualization_msgs', 'rosgraph_msgs', 'std_srvs', 'rcl_interfaces',
                'ament_index_python', 'rosidl_parser', 'quad_msgs', 'tf2_msgs',
                'crazyflie_interfaces'}


def manifest(package: str, directory: pathlib.Path = SRC):
    return ElementTree.parse(directory / package / 'package.xml').getroot()


@pytest.mark.parametrize('script', sorted(SCRIPTS))
def test_console_script_is_installed_and_imports(script):
    module_name, function_name = SCRIPTS[script].split(':')
    module = importlib.import_module(module_name)
    assert callable(getattr(module, function_name))
    assert (pathlib.Path(sys.prefix) / 'bin' / script).exists(), f'{script} not in the venv'


@pytest.mark.parametrize('package', PYTHON_PACKAGES + list(INTERFACE_PACKAGES))
def test_package_manifest_names_the_package(package):
    root = manifest(package)
    assert root.get('format') == '3'
    assert root.findtext('name') == package
    assert root.findtext('description').strip()
    build_type = root.find('export/build_type').text
    assert build_type == ('ament_cmake' if package in INTERFACE_PACKAGES else 'ament_python')
    if build_type == 'ament_python':
        assert (SRC / package / 'resource' / package).exists()
        assert (SRC / package / package / '__init__.py').exists()


@pytest.mark.parametrize('package', PYTHON_PACKAGES)
def test_the_manifest_declares_exactly_what_the_code_imports(package):
    stdlib = set(sys.stdlib_module_names) | {'__future__'}
    project = set(PYTHON_PACKAGES)
    needed = set()
    for _, path in modules_of(package):
        for name in imported_top_levels(path) - stdlib - {package}:
            assert name in project | ROS_PACKAGES | set(THIRD_PARTY_KEYS), \
                f'{path}: imports {name}, which has no manifest key here'
            needed.add(THIRD_PARTY_KEYS.get(name, name))
    needed |= DATA_DEPENDENCIES.get(package, set())
    declared = {e.text for e in manifest(package) if e.tag in ('depend', 'exec_depend')}
    assert declared == needed, (f'{package}/package.xml: missing {sorted(needed - declared)}, '
                                f'not imported {sorted(declared - needed)}')


def colcon_style_install(package: str, tmp_path: pathlib.Path) -> pathlib.Path:
    """Copy the package's folder alone and install it the way colcon's ament_python build does;
    returns the install prefix. Fails if setup.py needs anything outside its folder."""
    alone = tmp_path / 'alone' / package
    shutil.copytree(SRC / package, alone, ignore=shutil.ignore_patterns('__pycache__'))
    prefix = tmp_path / 'install'
    done = subprocess.run(
        [sys.executable, 'setup.py', '-q', 'egg_info', '--egg-base', str(tmp_path), 'build',
         '--build-base', str(tmp_path / 'build'), 'install', '--prefix', str(prefix),
         '--record', str(tmp_path / 'record.txt'), '--single-version-externally-managed'],
        cwd=alone, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    return prefix


@pytest.mark.parametrize('package', PYTHON_PACKAGES)
def test_each_python_package_builds_on_its_own_with_its_scripts(package, tmp_path):
    prefix = colcon_style_install(package, tmp_path)
    assert (prefix / 'share/ament_index/resource_index/packages' / package).exists()
    assert (prefix / 'share' / package / 'package.xml').exists()
    site = next(prefix.glob('lib/python3*/site-packages'))
    assert (site / package / '__init__.py').exists()
    mine = {name for name, target in SCRIPTS.items() if target.split('.')[0] == package}
    installed = {p.name for p in (prefix / 'lib' / package).glob('*')} if mine else set()
    assert installed == mine, 'pip (pyproject.toml) and colcon must offer the same scripts'


def test_every_console_script_belongs_to_a_package():
    assert {target.split('.')[0] for target in SCRIPTS.values()} <= set(PYTHON_PACKAGES)


@pytest.fixture(scope='module')
def installed_config(tmp_path_factory):
    """The config/ ament package built and installed with cmake into a fresh prefix."""
    work = tmp_path_factory.mktemp('config_package')
    env = dict(os.environ, CMAKE_PREFIX_PATH=sys.prefix, AMENT_PREFIX_PATH=sys.prefix,
               PATH=f'{pathlib.Path(sys.executable).parent}{os.pathsep}{os.environ["PATH"]}')
    for command in (['cmake', '-S', REPOSITORY / 'config', '-B', work / 'build',
                     f'-DCMAKE_INSTALL_PREFIX={work / "install"}',
                     f'-DPython3_EXECUTABLE={sys.executable}'],
                    ['cmake', '--install', work / 'build']):
        done = subprocess.run([str(c) for c in command], capture_output=True, text=True,
                              env=env, timeout=180)
        assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    return work / 'install'


def test_the_config_package_installs_every_shipped_file(installed_config):
    root = manifest('config', REPOSITORY)
    assert root.findtext('name') == CONFIG_PACKAGE
    share = installed_config / 'share' / CONFIG_PACKAGE
    shipped = {p.relative_to(REPOSITORY / 'config') for p in (REPOSITORY / 'config').rglob('*')
               if p.suffix in ('.yaml', '.json')}
    assert shipped and all((share / name).is_file() for name in shipped)
    assert (installed_config / 'share/ament_index/resource_index/packages' /
            CONFIG_PACKAGE).exists()


FIND_CONFIG = '''
from quad_config.paths import config_dir
from quad_world.world import load_world
from quad_model.vehicle import load_vehicle
print(config_dir())
print(load_world('default').source)
print(load_vehicle('crazyflie').name)
'''


def test_installed_code_finds_the_configuration_through_the_ament_index(
        installed_config, tmp_path):
    # The pure packages copied elsewhere, as a non-symlink colcon install leaves them: no
    # checkout around them, so only the ament index can lead to the configuration.
    site = tmp_path / 'site-packages'
    for package in ('quad_config', 'quad_model', 'quad_world'):
        shutil.copytree(SRC / package / package, site / package,
                        ignore=shutil.ignore_patterns('__pycache__'))
    env = {k: v for k, v in os.environ.items() if k != 'QUADFLIGHT_CONFIG_DIR'}
    env.update(PYTHONPATH=str(site), AMENT_PREFIX_PATH=str(installed_config))
    done = subprocess.run([sys.executable, '-c', FIND_CONFIG], capture_output=True, text=True,
                          env=env, cwd=tmp_path, timeout=120)
    assert done.returncode == 0, done.stderr
    share = installed_config / 'share' / CONFIG_PACKAGE
    assert done.stdout.split() == [str(share), str(share / 'worlds' / 'default.json'),
                                   'crazyflie']
    env['AMENT_PREFIX_PATH'] = str(tmp_path)
    done = subprocess.run([sys.executable, '-c', FIND_CONFIG], capture_output=True, text=True,
                          env=env, cwd=tmp_path, timeout=120)
    assert done.returncode != 0 and f'the package {CONFIG_PACKAGE} is not installed' in \
        done.stderr


def test_ci_runs_the_readme_test_command():
    lines = [line.strip() for line in (REPOSITORY / '.ci/run').read_text().splitlines()
             if line.strip() and not line.startswith('#')]
    assert lines[-1] == 'make test'
    assert 'make test' in (REPOSITORY / 'README.md').read_text()


TOOLS = sorted(name for name in SCRIPTS if not name.endswith('-node'))


@pytest.mark.parametrize('script', TOOLS)
def test_tool_usage_errors_are_one_line_with_exit_code_2(script):
    executable = str(pathlib.Path(sys.prefix) / 'bin' / script)
    bad = subprocess.run([executable, '--no-such-option'], capture_output=True, text=True,
                         timeout=60)
    assert bad.returncode == 2, bad.stderr
    assert bad.stderr.startswith(f'{script}: ') and len(bad.stderr.strip().splitlines()) == 1
    helped = subprocess.run([executable, '--help'], capture_output=True, text=True, timeout=60)
    assert helped.returncode == 0 and 'usage:' in helped.stdout
