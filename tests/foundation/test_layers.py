"""The package layers (docs/architecture.md) hold: each package imports only the layers below it,
the four node packages never import one another, the cores import no rclpy, and a node module
loads only what it needs (a controller-only install needs no solver or planner; numba it needs,
for the compiled control law)."""
import ast
import pathlib
import subprocess
import sys

import pytest

REPOSITORY = pathlib.Path(__file__).resolve().parents[2]
SRC = REPOSITORY / 'src'
PROJECT = sorted(p.name for p in SRC.iterdir() if (p / 'package.xml').exists())
PYTHON_PACKAGES = sorted(p.parent.name for p in SRC.glob('*/setup.py'))
INTERFACES = {'quad_msgs', 'tf2_msgs', 'crazyflie_interfaces'}
PURE = ('quad_config', 'quad_model', 'quad_world', 'quad_crazyflie')
NODE_PACKAGES = ('quad_planner', 'quad_trajectory', 'quad_control', 'quad_sim')
BELOW_THE_NODES = ({'quad_config', 'quad_model', 'quad_world', 'quad_crazyflie', 'quad_common'}
                   | INTERFACES)
NODE_LAYER_AND_BELOW = BELOW_THE_NODES | set(NODE_PACKAGES)
# What each Python package may import of the project (besides itself).
ALLOWED = {
    'quad_config': set(),
    'quad_model': {'quad_config'},
    'quad_world': {'quad_config', 'quad_model'},
    # the Crazyflie firmware's side (trajectory memory, float32 evaluation, high-level
    # commander): vehicle-side logic a simulator or an onboard composition steps
    'quad_crazyflie': {'quad_config', 'quad_model'},
    'quad_common': {'quad_config', 'quad_model', 'quad_world'} | INTERFACES,
    **{name: BELOW_THE_NODES for name in NODE_PACKAGES},
    # the bring-up level: compositions of the cores. quad_crazyswarm composes the commander, the
    # controller and the simulator into Crazyswarm2's crazyflie_server (quad-fly --crazyswarm2
    # starts it: quad_bringup may use it, never the other way)
    'quad_crazyswarm': NODE_LAYER_AND_BELOW,
    'quad_bringup': set(PROJECT) | INTERFACES,
    # above the bring-up: quad-cf, real Crazyflies through cflib, exports of recorded flights
    'quad_hardware': set(PROJECT) | INTERFACES,
}
# Node package modules that may talk ROS: the node and its one conversions module.
ROS_MODULES = ('node', 'conversions')


def modules_of(package: str):
    """(module name, path) of every module of a Python package under src/."""
    root = SRC / package / package
    for path in sorted(root.rglob('*.py')):
        relative = path.relative_to(root).with_suffix('')
        parts = [package, *relative.parts]
        if parts[-1] == '__init__':
            parts.pop()
        yield '.'.join(parts), path


def imported_top_levels(path: pathlib.Path) -> set:
    """The top-level names of every absolute import in a module, wherever it stands."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(alias.name.split('.')[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            names.add(node.module.split('.')[0])
    return names


def test_the_layers_cover_every_python_package():
    assert set(ALLOWED) == set(PYTHON_PACKAGES)
    assert set(PROJECT) - set(PYTHON_PACKAGES) == {'quad_msgs'} | (INTERFACES & set(PROJECT))


@pytest.mark.parametrize('package', PYTHON_PACKAGES)
def test_the_static_import_graph_follows_the_layers(package):
    known = set(PROJECT) | INTERFACES
    wrong = {}
    for module, path in modules_of(package):
        project = (imported_top_levels(path) & known) - {package}
        extra = project - ALLOWED[package]
        if extra:
            wrong[module] = sorted(extra)
    assert not wrong, f'{package} imports outside its layer: {wrong}'


def core_modules():
    """Every module that must import without ROS: all of the pure packages, and all of a node
    package except its node and conversions modules."""
    for package in PURE + NODE_PACKAGES:
        for module, _ in modules_of(package):
            if package in PURE or module.split('.')[-1] not in ROS_MODULES:
                yield module


# A meta path finder that makes rclpy (and everything under it) unimportable.
WITHOUT_RCLPY = '''
import importlib.abc, sys
class NoRclpy(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path, target=None):
        if name == 'rclpy' or name.startswith('rclpy.'):
            raise ImportError(f'{name} is unimportable in this test')
        return None
sys.meta_path.insert(0, NoRclpy())
import importlib
failed = []
for module in sys.argv[1:]:
    try:
        importlib.import_module(module)
    except ImportError as error:
        failed.append(f'{module}: {error}')
print('\\n'.join(failed))
'''


def test_every_core_module_imports_with_rclpy_unimportable():
    modules = list(core_modules())
    assert len(modules) > 40
    done = subprocess.run([sys.executable, '-c', WITHOUT_RCLPY, *modules], capture_output=True,
                          text=True, timeout=300, cwd=REPOSITORY)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == '', f'cores that need rclpy:\n{done.stdout}'


LOADED = '''
import importlib, json, sys
importlib.import_module(sys.argv[1])
print(json.dumps(sorted(sys.modules)))
'''
SOLVERS_AND_PLANNING = {'osqp', 'scipy', 'quad_trajectory', 'quad_planner', 'quad_sim'}


def loaded_by(module: str) -> set:
    """Every module (full names) that importing `module` loads, in a fresh interpreter."""
    import json
    done = subprocess.run([sys.executable, '-c', LOADED, module], capture_output=True,
                          text=True, timeout=300, cwd=REPOSITORY)
    assert done.returncode == 0, done.stderr
    return set(json.loads(done.stdout))


@pytest.mark.parametrize('module, forbidden', [
    # numba is allowed: quad_control.kernels, the compiled control law of the per-step path.
    ('quad_control.node', SOLVERS_AND_PLANNING),
    ('quad_sim.node', {'osqp', 'quad_trajectory', 'quad_control', 'quad_planner'}),
    ('quad_planner.node', {'osqp', 'quad_trajectory', 'quad_control', 'quad_sim'}),
    ('quad_trajectory.node', {'quad_planner', 'quad_control', 'quad_sim'}),
    ('quad_crazyswarm.node', {'osqp', 'quad_trajectory', 'quad_planner', 'quad_bringup'}),
])
def test_a_node_module_loads_only_what_it_needs(module, forbidden):
    loaded = loaded_by(module)
    if 'numba' in loaded:
        # `import numba` imports scipy's top level, when installed, for a version check only:
        # that much is numba's, not the node's (the next test: no scipy is needed).
        loaded -= loaded_by('numba')
    top_levels = {name.split('.')[0] for name in loaded}
    assert module.split('.')[0] in top_levels and 'rclpy' in top_levels
    assert not top_levels & forbidden, f'{module} loads {sorted(top_levels & forbidden)}'


# A meta path finder that makes scipy unimportable, then the controller node imported.
WITHOUT_SCIPY = '''
import importlib, importlib.abc, sys
class NoScipy(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path, target=None):
        if name == 'scipy' or name.startswith('scipy.'):
            raise ImportError(f'{name} is unimportable in this test')
        return None
sys.meta_path.insert(0, NoScipy())
importlib.import_module('quad_control.node')
'''


def test_the_controller_node_imports_without_scipy():
    """A controller-only install needs no scipy (numba only probes for it)."""
    done = subprocess.run([sys.executable, '-c', WITHOUT_SCIPY], capture_output=True, text=True,
                          timeout=300, cwd=REPOSITORY)
    assert done.returncode == 0, done.stderr
