"""Property tests on every file a user writes: world files (with events), vehicle files and
parameter files (batch specs: tests/quad_batch/test_spec_files.py). Each generated file either
loads or is refused with one line that names the file (and, through quad-fly, exit code 2); none
gives a traceback.

Files are valid ones with one part replaced (by any JSON/YAML value: NaN, infinities, huge and
negative numbers, empty and long arrays, strings, nesting), deleted, or added. The pass here is
short (fixed seed); benchmarks/user_files.py runs it long (QUADFLIGHT_PROPERTY_EXAMPLES).
"""
import copy
import json
import os
import pathlib

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from quad_bringup.mission.fly import main as quad_fly
from quad_bringup.mission.fly import mission_of, parse_arguments
from quad_bringup.mission.mission import MissionError, build_mission
from quad_config.fields import ConfigError
from quad_config.files import load_config
from quad_control.config import load_controller_config
from quad_model.vehicle import load_vehicle
from quad_planner.config import PlannerConfig
from quad_sim.config import load_sim_config
from quad_trajectory.config import TrajectoryConfig
from quad_world.updates import load_scene
from quad_world.world import WorldFileError
from tests.graph import scenes

EXAMPLES = int(os.environ.get('QUADFLIGHT_PROPERTY_EXAMPLES', '40'))
PROPERTY = settings(max_examples=EXAMPLES, derandomize=True, deadline=None, database=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture,
                                           HealthCheck.too_slow])
REPOSITORY = pathlib.Path(__file__).resolve().parents[2]

SCALARS = (st.none() | st.booleans() | st.integers(-10**12, 10**12)
           | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=6)
           | st.sampled_from([0, -1, 1e308, -1e-308, 'default', 'meam620', '']))
VALUES = st.recursive(SCALARS, lambda inner: st.lists(inner, max_size=8)
                      | st.dictionaries(st.text(max_size=6), inner, max_size=4), max_leaves=12)


def paths_of(document, prefix=()):
    """Every path (tuple of keys and indices) into a JSON-like document."""
    yield prefix
    if isinstance(document, dict):
        for key, value in document.items():
            yield from paths_of(value, prefix + (key,))
    elif isinstance(document, list):
        for index, value in enumerate(document):
            yield from paths_of(value, prefix + (index,))


@st.composite
def mutated(draw, base):
    """`base` with one part replaced, deleted, or a key added."""
    document = copy.deepcopy(base)
    path = draw(st.sampled_from(list(paths_of(document))))
    if not path:
        return draw(VALUES) if draw(st.booleans()) else document
    parent = document
    for key in path[:-1]:
        parent = parent[key]
    how = draw(st.sampled_from(['replace', 'delete', 'add']))
    if how == 'replace':
        parent[path[-1]] = draw(VALUES)
    elif how == 'delete':
        del parent[path[-1]]
    elif isinstance(parent, dict):
        parent[draw(st.text(max_size=6))] = draw(VALUES)
    else:
        parent.append(draw(VALUES))
    return document


def assert_one_line(error, path):
    message = str(error)
    assert '\n' not in message.strip(), message
    assert str(path) in message or path.name in message, f'the file is not named: {message}'


def assert_quad_fly_exits_2(capsys, *argv):
    """quad-fly refuses the mission before starting anything: exit 2, one line on stderr."""
    argv = [*map(str, argv)]
    with pytest.raises(MissionError):
        mission_of(parse_arguments(argv))  # never start a graph from here
    capsys.readouterr()
    assert quad_fly(argv) == 2
    error = capsys.readouterr().err.strip()
    assert error.startswith('quad-fly: ') and '\n' not in error and 'Traceback' not in error


WORLD = scenes.field([{'time': 1.5, 'add_blocks': [{'name': 'door',
                                                    'extents': [5, 5.6, 1.2, 2.8, 0, 3]}]},
                      {'time': 3.0, 'remove_blocks': ['door']},
                      {'time': 4.0, 'goal': [5.0, 3.5, 2.0]}])
WORLD['blocks'][0].update(name='pillar', color=[0.2, 0.4, 0.6])
WORLD['total_time'] = 14.0


@PROPERTY
@given(document=mutated(WORLD))
def test_a_world_file_loads_or_is_refused_in_one_line(tmp_path_factory, capsys, document):
    directory = tmp_path_factory.mktemp('world')
    path = directory / 'world.json'
    path.write_text(json.dumps(document))
    try:
        load_scene(str(path))
    except WorldFileError as error:
        assert_one_line(error, path)
    try:
        build_mission(world_file=str(path), out_dir=directory / 'out')
    except MissionError as error:
        assert_one_line(error, path)
        assert_quad_fly_exits_2(capsys, '--world', path, '--out', directory / 'out')


VEHICLE = yaml.safe_load((REPOSITORY / 'config' / 'vehicles' / 'crazyflie.yaml').read_text())


@PROPERTY
@given(document=mutated(VEHICLE))
def test_a_vehicle_file_loads_or_is_refused_in_one_line(tmp_path_factory, capsys, document):
    directory = tmp_path_factory.mktemp('vehicle')
    path = directory / 'vehicle.yaml'
    path.write_text(yaml.safe_dump(document))
    try:
        load_vehicle(str(path))
    except ConfigError as error:
        assert_one_line(error, path)
        assert_quad_fly_exits_2(capsys, '--vehicle', path, '--out', directory / 'out')


def node_sections():
    """The shipped parameter files' sections, one document: quad-fly --params takes it."""
    document = {}
    for name in ('planner', 'trajectory', 'controller', 'sim'):
        document.update(yaml.safe_load((REPOSITORY / 'config' / f'{name}.yaml').read_text()))
    return document


PARAMETERS = node_sections()
LOADERS = (
    lambda path: load_config(PlannerConfig, path, 'quad_planner'),
    lambda path: load_config(TrajectoryConfig, path, 'quad_trajectory'),
    lambda path: load_controller_config(path, 'quad_control'),
    lambda path: load_sim_config(path, 'quad_sim'),
)


@PROPERTY
@given(document=mutated(PARAMETERS))
def test_a_parameter_file_loads_or_is_refused_in_one_line(tmp_path_factory, capsys, document):
    directory = tmp_path_factory.mktemp('params')
    path = directory / 'params.yaml'
    path.write_text(yaml.safe_dump(document))
    for load in LOADERS:
        try:
            load(path)
        except ConfigError as error:
            assert_one_line(error, path)
    try:
        build_mission(params_file=str(path), out_dir=directory / 'out')
    except MissionError as error:
        assert_one_line(error, path)
        assert_quad_fly_exits_2(capsys, '--params', path, '--out', directory / 'out')


@pytest.mark.parametrize('text', ['{', '[1, 2', '"a string"', '\x00\xff', '- [a'])
def test_files_that_are_not_json_or_yaml_mappings_are_refused_in_one_line(tmp_path, capsys,
                                                                          text):
    for name, option in (('world.json', '--world'), ('vehicle.yaml', '--vehicle'),
                         ('params.yaml', '--params')):
        path = tmp_path / name
        path.write_bytes(text.encode('latin-1'))
        assert_quad_fly_exits_2(capsys, option, path, '--out', tmp_path / 'out')
