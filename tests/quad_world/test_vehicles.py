"""The `vehicles` of a world file: parsed into VehicleSpec, every malformed item refused at load
naming the item and the field; a world without vehicles is today's one unnamed vehicle."""
import json

import hypothesis
import hypothesis.strategies as st
import numpy as np
import pytest

from quad_config.paths import VEHICLES, resolve
from quad_model.separation import SeparationModel
from quad_world.updates import load_scene
from quad_world.vehicles import is_vehicle_name
from quad_world.world import World, WorldFileError, load_world

BOUNDS = {'extents': [0, 6, 0, 6, 0, 3]}
PILLAR = {'extents': [2, 3, 2, 3, 0, 3]}


def swarm(*vehicles, **extra):
    data = {'bounds': BOUNDS, 'blocks': [PILLAR], 'vehicles': list(vehicles)}
    data.update(extra)
    return data


CF1 = {'name': 'cf1', 'start': [0.5, 0.5, 1.0], 'goal': [5.5, 0.5, 1.0]}
CF2 = {'name': 'cf2', 'start': [5.5, 0.5, 2.0], 'goals': [[5.5, 5.5, 1.0], [0.5, 5.5, 1.0]],
       'vehicle': 'crazyflie'}


def test_vehicles_parse_with_their_goals_and_vehicle():
    world = World.from_dict(swarm(CF1, CF2), 'swarm')
    assert world.vehicle_names == ('cf1', 'cf2')
    cf1, cf2 = world.vehicles
    assert cf1.start.tolist() == [0.5, 0.5, 1.0] and [g.tolist() for g in cf1.goals] == [
        [5.5, 0.5, 1.0]]
    assert len(cf2.goals) == 2 and cf2.goal.tolist() == [5.5, 5.5, 1.0]
    assert cf1.vehicle is None and cf2.vehicle == 'crazyflie'
    assert world.separation == SeparationModel()
    with pytest.raises(ValueError):
        cf1.start[0] = 1.0


def test_a_world_without_vehicles_is_one_unnamed_vehicle():
    world = World.from_dict({'bounds': BOUNDS, 'start': [1, 1, 1], 'goal': [5, 5, 1]}, 'one')
    assert world.vehicles == () and world.vehicle_names == (None,)
    (spec,) = world.vehicle_specs
    assert spec.start.tolist() == [1, 1, 1] and spec.goal.tolist() == [5, 5, 1]
    assert 'vehicles' not in world.to_dict() and 'separation' not in world.to_dict()
    bare = World.from_dict({'bounds': BOUNDS}, 'bare').vehicle_specs[0]
    assert bare.name is None and bare.start is None and bare.goals == ()


def test_round_trip_keeps_vehicles_and_separation():
    world = World.from_dict(swarm(CF1, CF2, separation={'radius_xy': 0.2}), 'swarm')
    again = World.from_dict(world.to_dict(), 'again')
    assert again.to_dict() == world.to_dict()
    assert again.separation == SeparationModel(radius_xy=0.2)
    assert [spec.name for spec in again.vehicles] == ['cf1', 'cf2']


def with_field(base, **changes):
    item = dict(base)
    for key, value in changes.items():
        if value is None:
            item.pop(key, None)
        else:
            item[key] = value
    return item


@pytest.mark.parametrize('data, words', [
    (swarm(), ['vehicles', 'non-empty list']),
    ({'bounds': BOUNDS, 'vehicles': {'cf1': {}}}, ['vehicles', 'non-empty list']),
    (swarm('cf1'), ['vehicles[0]', 'expected an object']),
    (swarm(with_field(CF1, colour=1)), ['vehicles[0].colour', 'unknown key']),
    (swarm(with_field(CF1, name=None)), ['vehicles[0].name', 'missing']),
    (swarm(with_field(CF1, start=None)), ['vehicles[0].start', 'missing']),
    (swarm(with_field(CF1, name='1cf')), ['vehicles[0].name', "'1cf'", 'namespace']),
    (swarm(with_field(CF1, name='cf/1')), ['vehicles[0].name', 'namespace']),
    (swarm(with_field(CF1, name='_cf1')), ['vehicles[0].name']),
    (swarm(with_field(CF1, name='cf__1')), ['vehicles[0].name']),
    (swarm(with_field(CF1, name='all')), ['vehicles[0].name', 'all']),
    (swarm(with_field(CF1, name=7)), ['vehicles[0].name']),
    (swarm(CF1, with_field(CF2, name='cf1')),
     ['vehicles[1].name', "'cf1'", 'vehicles[0]', 'unique']),
    (swarm(with_field(CF1, start=[7, 0.5, 1])), ['vehicles[0].start', 'out of the world']),
    (swarm(with_field(CF1, start=[2.5, 2.5, 1])), ['vehicles[0].start', 'inside blocks[0]']),
    (swarm(with_field(CF1, start=[0.5, 1])), ['vehicles[0].start', '3 numbers']),
    (swarm(with_field(CF1, goal=[2.5, 2.5, 1])), ['vehicles[0].goal', 'inside blocks[0]']),
    (swarm(with_field(CF2, goals=[[1, 5, 1], [2.5, 2.9, 2]])),
     ['vehicles[0].goals[1]', 'inside blocks[0]']),
    (swarm(with_field(CF2, goals=[[1, 5, 1], [1, 5, -1]])),
     ['vehicles[0].goals[1]', 'out of the world']),
    (swarm(with_field(CF2, goals='up')), ['vehicles[0].goals', 'list']),
    (swarm(with_field(CF1, goals=[[1, 1, 1]])), ['vehicles[0].goals', 'not both']),
    (swarm(with_field(CF1, vehicle='balloon')), ['vehicles[0].vehicle', 'balloon']),
    (swarm(with_field(CF1, vehicle=3)), ['vehicles[0].vehicle', 'preset']),
    # 0.1 m apart in x: 0.83 of the 0.12 m radius.
    (swarm(CF1, with_field(CF2, start=[0.6, 0.5, 1.0])), ['vehicles[1].start', '0.833',
                                                          'vehicles[0] (cf1)']),
    # 0.25 m apart in z: inside the 0.3 m downwash radius.
    (swarm(CF1, with_field(CF2, start=[0.5, 0.5, 1.25])), ['vehicles[1].start', 'separation']),
    (swarm(CF1, CF2, separation={'radius_xy': -1}), ['separation', 'radius_xy']),
    (swarm(CF1, CF2, separation={'radius': 1}), ['separation', 'unknown']),
    (swarm(CF1, start=[1, 1, 1]), ['start', 'each vehicle its own']),
])
def test_malformed_vehicles_are_refused_naming_item_and_field(data, words):
    with pytest.raises(WorldFileError) as caught:
        World.from_dict(data, 'swarm.json')
    message = str(caught.value)
    assert message.startswith('swarm.json: ') and '\n' not in message
    for word in words:
        assert word in message, message


def test_a_larger_separation_refuses_starts_the_default_accepts():
    near = swarm(CF1, with_field(CF2, start=[0.8, 0.5, 1.0]))  # 0.3 m apart in x
    assert len(World.from_dict(near, 'near').vehicles) == 2
    with pytest.raises(WorldFileError, match=r'vehicles\[1\]\.start'):
        World.from_dict(dict(near, separation={'radius_xy': 0.4}), 'near')


def test_a_vehicle_file_beside_the_world_is_found_there(tmp_path):
    (tmp_path / 'light.yaml').write_text(resolve('crazyflie', VEHICLES).read_text())
    path = tmp_path / 'swarm.json'
    path.write_text(json.dumps(swarm(with_field(CF1, vehicle='light.yaml'))))
    assert load_world(path).vehicles[0].vehicle == str(tmp_path / 'light.yaml')


@hypothesis.settings(max_examples=200, deadline=None)
@hypothesis.given(st.text(alphabet='ab_1/-. ', min_size=0, max_size=6))
def test_a_name_is_a_vehicle_name_exactly_when_it_is_a_plain_namespace_token(name):
    plain = (bool(name) and name[0].isalpha() and all(c.isalnum() or c == '_' for c in name)
             and '__' not in name)
    assert is_vehicle_name(name) == plain


@hypothesis.settings(max_examples=100, deadline=None)
@hypothesis.given(st.lists(st.tuples(st.floats(0.2, 5.8), st.floats(0.2, 5.8),
                                     st.floats(0.2, 2.8)), min_size=2, max_size=6))
def test_starts_are_accepted_exactly_when_every_pair_is_separated(starts):
    vehicles = [{'name': f'cf{i + 1}', 'start': list(p)} for i, p in enumerate(starts)]
    data = {'bounds': BOUNDS, 'vehicles': vehicles}
    positions = np.array(starts)
    offsets = (positions[:, None, :] - positions[None, :, :]) / SeparationModel().radii
    distance = np.linalg.norm(offsets, axis=-1) + np.diag(np.full(len(starts), np.inf))
    if distance.min() >= 1.0:
        assert len(World.from_dict(data, 'starts').vehicles) == len(starts)
    else:
        with pytest.raises(WorldFileError, match='separation'):
            World.from_dict(data, 'starts')


def scene_file(tmp_path, events, vehicles=(CF1, CF2)):
    path = tmp_path / 'scene.json'
    data = swarm(*vehicles) if vehicles else {'bounds': BOUNDS}
    path.write_text(json.dumps(dict(data, events=events)))
    return path


def test_events_may_name_a_vehicle_for_its_goal(tmp_path):
    scene = load_scene(scene_file(tmp_path, [
        {'time': 2.0, 'vehicle': 'cf2', 'goal': [1, 5, 1]},
        {'time': 1.0, 'add_blocks': [{'extents': [4, 4.5, 4, 4.5, 0, 1]}]}]))
    assert scene.events[0].vehicle == 'cf2' and scene.events[1].vehicle is None
    assert scene.events[0].describe() == 'cf2 goal (1, 5, 1)'


@pytest.mark.parametrize('events, vehicles, words', [
    ([{'time': 1, 'vehicle': 'cf9', 'goal': [1, 5, 1]}], (CF1, CF2),
     ['events[0].vehicle', "'cf9'", 'cf1, cf2']),
    ([{'time': 1, 'goal': [1, 5, 1]}], (CF1, CF2), ['events[0].vehicle', 'missing']),
    ([{'time': 1, 'vehicle': 'cf1', 'remove_blocks': ['x']}], (CF1, CF2),
     ['events[0].goal', 'missing']),
    ([{'time': 1, 'vehicle': 'cf1', 'goal': [1, 5, 1]}], (), ['events[0].vehicle', 'no']),
])
def test_events_naming_vehicles_wrongly_are_refused(tmp_path, events, vehicles, words):
    with pytest.raises(WorldFileError) as caught:
        load_scene(scene_file(tmp_path, events, vehicles))
    for word in words:
        assert word in str(caught.value), str(caught.value)


def test_the_shipped_swarm_world_loads():
    world = load_world('swarm4')
    assert world.vehicle_names == ('cf1', 'cf2', 'cf3', 'cf4')
    assert all(spec.goals for spec in world.vehicles)
