"""The package layers (docs/architecture.md) hold: each package imports only the layers below it,
the four node packages never import one another, the cores import without any ROS wheel, and a
node module loads only what it needs (a controller-only install needs no solver, numba or
planner)."""
import ast
import pathlib
import subprocess
import sys

import pytest

REPOSITORY = pathlib.Path(__file__).resolve().parents[2]
SRC = REPOSITORY / 'src'
PROJECT = sorted(p.name for p in SRC.iterdir() if (p / 'package.xml').exists())
PYTHON_PACKAGES = sorted(p.parent.name for p in SRC.glob('*/setup.py'))
INTERFACES = {'quad_msgs', 'tf2_msgs'}
PURE = ('quad_config', 'quad_model', 'quad_world')
NODE_PACKAGES = ('quad_planner', 'quad_trajectory', 'quad_control', 'quad_sim')
BELOW_THE_NODES = {'quad_config', 'quad_model', 'quad_world', 'quad_common'} | INTERFACES
# What each Python package may import of the project (besides itself).
ALLOWED = {
    'quad_config': set(),
    'quad_model': {'quad_config'},
    'quad_world': {'quad_config', 'quad_model'},
    'quad_common': {'quad_config', 'quad_model', 'quad_world'} | INTERFACES,
    **{name: BELOW_THE_NODES for name in NODE_PACKAGES},
    'quad_bringup': set(PROJECT) | INTERFACES,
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


# The project's own interface packages, built like the ROS message packages.
PROJECT_INTERFACES = sorted(INTERFACES)
# Names every ROS install has: if the scan below misses one of them, the scan is broken.
KNOWN_ROS = {'rclpy', 'builtin_interfaces', 'std_msgs', 'geometry_msgs', 'nav_msgs',
             'rosgraph_msgs', 'rosidl_runtime_c', 'rmw_implementation', 'rcl_interfaces',
             'ament_index_python'}


def ros_top_levels() -> list:
    """The top-level import names of every installed ROS wheel (distributions named ros-*,
    as the pinned ros-jazzy-* wheels install them) and of the project's interface packages."""
    import importlib.metadata
    names = set(PROJECT_INTERFACES)
    for distribution in importlib.metadata.distributions():
        if not (distribution.metadata['Name'] or '').lower().startswith('ros-'):
            continue
        top_level = distribution.read_text('top_level.txt')
        if top_level:
            names.update(top_level.split())
        else:
            names.update(str(f).split('/')[0].removesuffix('.py') for f in distribution.files or ()
                         if '/' in str(f) and not str(f).startswith(('..', '__'))
                         and '.dist-info' not in str(f).split('/')[0])
    return sorted(n for n in names if n.isidentifier())


# Run with `python -S` (no .pth file runs, so nothing is imported before the finder is in
# place): sys.path gets the test's site-packages (numpy, PyYAML, numba...) and the project's
# src/ packages, and a meta path finder makes every hidden name (and everything under it)
# unimportable, as in an install that has no ROS wheel. Prints what failed and which hidden names
# were loaded all the same.
WITHOUT_ROS = '''
import importlib, importlib.abc, json, pathlib, sys
setting = json.loads(sys.argv[1])
hidden = set(setting['hidden'])
class HideRos(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path, target=None):
        if name.split('.')[0] in hidden:
            raise ImportError(f'{name} is unimportable in this test')
        return None
sys.meta_path.insert(0, HideRos())
sys.path[1:1] = [str(p) for p in sorted(pathlib.Path('src').iterdir()) if p.is_dir()]
sys.path.extend(setting['site_packages'])
failed = []
for module in sys.argv[2:]:
    try:
        importlib.import_module(module)
    except ImportError as error:
        failed.append(f'{module}: {error}')
loaded = sorted(hidden & {name.split('.')[0] for name in sys.modules})
print(json.dumps({'failed': failed, 'loaded': loaded}))
'''


def test_the_ros_wheels_are_found():
    hidden = set(ros_top_levels())
    assert KNOWN_ROS <= hidden, f'not found among the ROS wheels: {sorted(KNOWN_ROS - hidden)}'
    assert not hidden & set(PYTHON_PACKAGES), 'a project package counted as a ROS wheel'


def test_every_core_module_imports_without_any_ros_wheel():
    import json
    import site
    modules = list(core_modules())
    assert len(modules) > 40
    setting = {'hidden': ros_top_levels(), 'site_packages': site.getsitepackages()}
    done = subprocess.run([sys.executable, '-S', '-c', WITHOUT_ROS, json.dumps(setting), *modules],
                          capture_output=True, text=True, timeout=300, cwd=REPOSITORY)
    assert done.returncode == 0, done.stderr
    outcome = json.loads(done.stdout)
    assert outcome['failed'] == [], 'cores that need ROS:\n' + '\n'.join(outcome['failed'])
    assert outcome['loaded'] == [], f'ROS packages loaded all the same: {outcome["loaded"]}'


LOADED = '''
import importlib, json, sys
importlib.import_module(sys.argv[1])
print(json.dumps(sorted({name.split('.')[0] for name in sys.modules})))
'''
SOLVERS_AND_PLANNING = {'osqp', 'scipy', 'numba', 'quad_trajectory', 'quad_planner', 'quad_sim'}


@pytest.mark.parametrize('module, forbidden', [
    ('quad_control.node', SOLVERS_AND_PLANNING),
    ('quad_sim.node', {'osqp', 'quad_trajectory', 'quad_control', 'quad_planner'}),
    ('quad_planner.node', {'osqp', 'quad_trajectory', 'quad_control', 'quad_sim'}),
    ('quad_trajectory.node', {'quad_planner', 'quad_control', 'quad_sim'}),
])
def test_a_node_module_loads_only_what_it_needs(module, forbidden):
    import json
    done = subprocess.run([sys.executable, '-c', LOADED, module], capture_output=True,
                          text=True, timeout=300, cwd=REPOSITORY)
    assert done.returncode == 0, done.stderr
    loaded = set(json.loads(done.stdout))
    assert module.split('.')[0] in loaded and 'rclpy' in loaded
    assert not loaded & forbidden, f'{module} loads {sorted(loaded & forbidden)}'
