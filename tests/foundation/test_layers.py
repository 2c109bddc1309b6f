"""The package layers (docs/architecture.md) hold: each package imports only the layers below it,
the four node packages never import one another, the cores import without any ROS wheel, and a
node module loads only what it needs (a controller-only install needs no solver or planner;
numba it needs, for the compiled control law). The rooms hold too: the generic ROS tools
(quad_tools) know no quadrotor, the closed-loop harness (quad_harness) runs without ROS, and the
bring-up's live view imports nothing of its mission."""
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
PURE = ('quad_config', 'quad_model', 'quad_world', 'quad_crazyflie', 'quad_deconfliction')
NODE_PACKAGES = ('quad_planner', 'quad_trajectory', 'quad_control', 'quad_sim')
BELOW_THE_NODES = ({'quad_config', 'quad_model', 'quad_world', 'quad_crazyflie', 'quad_common',
                    'quad_deconfliction'} | INTERFACES)
# What the generic ROS tools may use of quad_common: its ROS helpers that know no quadrotor (not
# its topic names, messages, odometry, world or trajectory conversions).
GENERIC_COMMON = {'quad_common.cli', 'quad_common.qos', 'quad_common.stamps',
                  'quad_common.stamp_messages', 'quad_common.ros_env', 'quad_common.node_main',
                  'quad_common.parameters', 'quad_common.decimation', 'quad_common.cdr',
                  'quad_common.heartbeat'}
NODE_LAYER_AND_BELOW = BELOW_THE_NODES | set(NODE_PACKAGES)
# What each Python package may import of the project (besides itself).
ALLOWED = {
    'quad_config': set(),
    'quad_model': {'quad_config'},
    'quad_world': {'quad_config', 'quad_model'},
    # the Crazyflie firmware's side (trajectory memory, float32 evaluation, high-level
    # commander): vehicle-side logic a simulator or an onboard composition steps
    'quad_crazyflie': {'quad_config', 'quad_model'},
    # the swarm's deconfliction: separation on the exact polynomials and space-time planning on
    # the inflated map, below the node packages so that the planner and the trajectory server
    # may both call it (the trajectory server hands it its min-snap as the smoother)
    'quad_deconfliction': {'quad_config', 'quad_model', 'quad_world'},
    'quad_common': {'quad_config', 'quad_model', 'quad_world'} | INTERFACES,
    **{name: BELOW_THE_NODES for name in NODE_PACKAGES},
    # Beside the node packages: imported by the bring-up only, and never by a node.
    'quad_tools': {'quad_common'},
    # The pure cores chained without ROS, for the tests, the benchmarks and a batch engine.
    'quad_harness': set(PURE) | set(NODE_PACKAGES),
    # the bring-up level: compositions of the cores. quad_crazyswarm composes the commander, the
    # controller and the simulator into Crazyswarm2's crazyflie_server (quad-fly --crazyswarm2
    # starts it: quad_bringup may use it, never the other way)
    'quad_crazyswarm': NODE_LAYER_AND_BELOW,
    # quad_onboard composes the simulator node and the controller's cores: a swarm's
    # simulator with every vehicle's law on board (quad-fly --control onboard starts it)
    'quad_onboard': NODE_LAYER_AND_BELOW,
    'quad_bringup': set(PROJECT) | INTERFACES,
    # above the bring-up: quad-cf, real Crazyflies through cflib, exports of recorded flights
    'quad_hardware': set(PROJECT) | INTERFACES,
    # above the bring-up: quad-batch, matrices of missions on Ray
    'quad_batch': set(PROJECT) | INTERFACES,
}
# The rooms of quad_bringup, and what each may import of the others.
BRINGUP_ROOMS = {'quad_bringup.view': set(), 'quad_bringup.mission': {'quad_bringup.view'}}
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


def imported_modules(path: pathlib.Path) -> set:
    """The dotted names of every absolute import in a module, wherever it stands: 'a.b' for
    `import a.b` and `from a.b import c`, and 'a.b' for `from a import b`."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            names.add(node.module)
            names.update(f'{node.module}.{alias.name}' for alias in node.names)
    return names


def imported_top_levels(path: pathlib.Path) -> set:
    """The top-level names of every absolute import in a module, wherever it stands."""
    return {name.split('.')[0] for name in imported_modules(path)}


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


def project_modules_imported_by(package: str) -> set:
    """The project modules (dotted, as named by the import) that any module of `package` imports,
    outside the package itself."""
    known = set(PROJECT) | INTERFACES
    return {name for _, path in modules_of(package) for name in imported_modules(path)
            if name.split('.')[0] in known - {package}}


def test_the_generic_tools_use_only_the_generic_helpers_of_quad_common():
    used = {'.'.join(name.split('.')[:2]) for name in project_modules_imported_by('quad_tools')}
    assert used <= GENERIC_COMMON, f'quad_tools imports {sorted(used - GENERIC_COMMON)}'
    # ... and those helpers themselves reach nothing quadrotor-specific.
    for module, path in modules_of('quad_common'):
        if module in GENERIC_COMMON:
            reached = {'.'.join(n.split('.')[:2]) for n in imported_modules(path)
                       if n.split('.')[0] in set(PROJECT) | INTERFACES}
            assert reached <= GENERIC_COMMON | {'quad_config.fields'}, (module, reached)


def test_the_harness_uses_the_node_packages_cores_only():
    used = project_modules_imported_by('quad_harness')
    # A bare package name ('from quad_sim import x') hides which module it is: name the module.
    nodes = {name for name in used if name.split('.')[0] in NODE_PACKAGES and
             (name.count('.') == 0 or name.split('.')[1] in ROS_MODULES)}
    assert not nodes, f'quad_harness imports node modules (or a package whole) {sorted(nodes)}'


@pytest.mark.parametrize('room', sorted(BRINGUP_ROOMS))
def test_each_room_of_the_bringup_imports_only_the_rooms_it_may(room):
    others = set(BRINGUP_ROOMS) - {room} - BRINGUP_ROOMS[room]
    wrong = {}
    for module, path in modules_of('quad_bringup'):
        if module == room or module.startswith(room + '.'):
            into = {name for name in imported_modules(path)
                    if any(name == o or name.startswith(o + '.') for o in others)}
            if into:
                wrong[module] = sorted(into)
    assert not wrong, f'{room} imports from the rooms it may not: {wrong}'


def test_every_module_of_the_bringup_is_in_a_room():
    loose = [module for module, _ in modules_of('quad_bringup')
             if module != 'quad_bringup' and module.split('.')[:2] not in
             [room.split('.') for room in BRINGUP_ROOMS]]
    assert not loose, f'quad_bringup modules outside its rooms: {loose}'


def core_modules():
    """Every module that must import without ROS: all of the pure packages and of the harness,
    and all of a node package except its node and conversions modules."""
    for package in PURE + NODE_PACKAGES + ('quad_harness',):
        for module, _ in modules_of(package):
            if package in PURE + ('quad_harness',) or module.split('.')[-1] not in ROS_MODULES:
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
for module in sys.argv[1:]:
    importlib.import_module(module)
print(json.dumps(sorted(sys.modules)))
'''
SOLVERS_AND_PLANNING = {'osqp', 'scipy', 'quad_trajectory', 'quad_planner', 'quad_sim'}


def loaded_by(*modules: str) -> set:
    """Every module (full names) that importing `modules` loads, in a fresh interpreter."""
    import json
    done = subprocess.run([sys.executable, '-c', LOADED, *modules], capture_output=True,
                          text=True, timeout=300, cwd=REPOSITORY)
    assert done.returncode == 0, done.stderr
    return set(json.loads(done.stdout))


QUADROTOR = {'quad_msgs', 'quad_model', 'quad_world', 'quad_bringup', 'quad_harness',
             'quad_crazyflie', 'quad_hardware', *NODE_PACKAGES}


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


def test_the_generic_tools_load_nothing_of_a_quadrotor():
    modules = [module for module, _ in modules_of('quad_tools')]
    loaded = {name.split('.')[0] for name in loaded_by(*modules)}
    assert 'quad_tools' in loaded and not loaded & QUADROTOR, sorted(loaded & QUADROTOR)
