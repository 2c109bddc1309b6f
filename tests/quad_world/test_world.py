"""quad_planner.world: parsing MEAM 620 world files, errors naming file and field, distances."""
# Tolerances: the distance to a box is a sqrt of a sum of three squared clipped differences of
# metre-size coordinates, computed two ways: a few eps of 10 m, checked at 1e-12.
import json
import pathlib

import numpy as np
import pytest

from quad_world.world import Block, World, WorldFileError, load_world
from tests.fixtures import BLOCK_FIELD

REPOSITORY = pathlib.Path(__file__).resolve().parents[2]


def minimal(**extra):
    data = {'bounds': {'extents': [0, 4, 0, 3, 0, 2]},
            'blocks': [{'extents': [1, 2, 1, 2, 0, 1], 'color': [1, 0, 0]}]}
    data.update(extra)
    return data


def test_fixture_world_loads_with_its_settings():
    world = load_world(BLOCK_FIELD)
    assert world.bounds.tolist() == [0, 5, 0, 5, 0, 5]
    assert len(world.blocks) == 13
    assert world.start.tolist() == [0.4, 0.4, 1.0]
    assert world.resolution == 0.1 and world.margin == 0.2
    assert world.source == str(BLOCK_FIELD)


def test_round_trip_through_dict_and_unknown_keys_ignored():
    world = World.from_dict(minimal(start=[0.5, 0.5, 0.5], flavour='vanilla'), 'test')
    again = World.from_dict(world.to_dict(), 'again')
    assert again.to_dict() == world.to_dict()
    assert again.start.tolist() == [0.5, 0.5, 0.5] and again.goal is None


def test_missing_blocks_and_color_take_defaults():
    world = World.from_dict({'bounds': {'extents': [0, 1, 0, 1, 0, 1]}}, 'bare')
    assert world.blocks == ()
    block = World.from_dict(minimal(blocks=[{'extents': [0, 1, 0, 1, 0, 1]}]), 'x').blocks[0]
    assert block.color.shape == (3,)


def test_arrays_are_read_only():
    world = World.from_dict(minimal(), 'test')
    with pytest.raises(ValueError):
        world.bounds[0] = 5.0
    with pytest.raises(ValueError):
        world.blocks[0].extents[0] = 5.0


@pytest.mark.parametrize('data, words', [
    ({'blocks': []}, ['bounds', 'missing']),
    ({'bounds': [0, 1, 0, 1, 0, 1]}, ['bounds', 'extents']),
    ({'bounds': {'extents': [0, 1, 0, 1, 0]}}, ['bounds.extents', '6 numbers', 'got 5']),
    ({'bounds': {'extents': [2, 1, 0, 1, 0, 1]}}, ['bounds.extents', 'xmin', 'xmax']),
    ({'bounds': {'extents': [0, 1, 0, 1, 1, 1]}}, ['bounds.extents', 'zmin']),
    ({'bounds': {'extents': [0, '1', 0, 1, 0, 1]}}, ['bounds.extents[1]', 'number']),
    ({'bounds': {'extents': [0, True, 0, 1, 0, 1]}}, ['bounds.extents[1]', 'number']),
    ({'bounds': {'extents': [0, float('inf'), 0, 1, 0, 1]}}, ['bounds.extents[1]', 'finite']),
    (minimal(blocks={'extents': [0, 1]}), ['blocks', 'list']),
    (minimal(blocks=[{'color': [1, 1, 1]}]), ['blocks[0]', 'extents']),
    (minimal(blocks=[{'extents': [0, 1, 3, 2, 0, 1]}]), ['blocks[0].extents', 'ymin']),
    (minimal(blocks=[{'extents': [0, 1, 0, 1, 0, 1], 'color': [1, 0]}]),
     ['blocks[0].color', '3 numbers']),
    (minimal(start=[0, 0]), ['start', '3 numbers']),
    (minimal(goal=[0, 'a', 0]), ['goal[1]', 'number']),
    (minimal(goal=[0, float('nan'), 0]), ['goal[1]', 'finite']),
    (minimal(resolution=0), ['resolution', '> 0']),
    (minimal(margin=-0.1), ['margin', '>= 0']),
    ([1, 2, 3], ['top level', 'object']),
])
def test_malformed_world_names_source_and_field(data, words):
    with pytest.raises(WorldFileError) as error:
        World.from_dict(data, 'my_world.json')
    message = str(error.value)
    assert message.startswith('my_world.json: ')
    for word in words:
        assert word in message


def test_load_world_file_errors_name_the_file(tmp_path):
    missing = tmp_path / 'absent.json'
    with pytest.raises(WorldFileError, match='absent.json: cannot read'):
        load_world(missing)
    broken = tmp_path / 'broken.json'
    broken.write_text('{"bounds": ')
    with pytest.raises(WorldFileError, match='broken.json: not valid JSON'):
        load_world(broken)
    inverted = tmp_path / 'inverted.json'
    inverted.write_text(json.dumps({'bounds': {'extents': [0, 1, 0, 1, 3, 2]}}))
    with pytest.raises(WorldFileError, match='inverted.json: bounds.extents: zmin'):
        load_world(inverted)


def brute_force_distance(point, extents):
    """Distance to a box through its nearest point (clamping), independent of the module."""
    nearest = np.clip(point, extents[0::2], extents[1::2])
    return float(np.linalg.norm(point - nearest))


def test_distance_to_blocks_is_exact():
    world = World.from_dict(minimal(blocks=[{'extents': [1, 2, 1, 2, 0, 1]},
                                            {'extents': [3, 3.5, 0, 3, 0, 2]}]), 'two')
    rng = np.random.default_rng(7)
    points = rng.uniform([-1, -1, -1], [5, 4, 3], size=(200, 3))
    expected = [min(brute_force_distance(p, b.extents) for b in world.blocks) for p in points]
    np.testing.assert_allclose(world.distance_to_blocks(points), expected, atol=1e-12)
    # Known values: a face, an edge and a corner of the first block, and a point inside.
    probes = [[1.5, 1.5, 1.5], [0.0, 0.0, 0.5], [0.0, 0.0, 2.0], [1.5, 1.5, 0.5]]
    np.testing.assert_allclose(world.distance_to_blocks(probes),
                               [0.5, np.sqrt(2), np.sqrt(3), 0.0])


def test_distance_without_blocks_is_infinite_and_single_point_accepted():
    world = World(bounds=[0, 1, 0, 1, 0, 1])
    assert world.distance_to_blocks([0.5, 0.5, 0.5]).tolist() == [np.inf]
    with pytest.raises(ValueError, match='shape'):
        world.distance_to_blocks([[1, 2]])


def test_block_containing_and_in_bounds():
    world = World(bounds=[0, 4, 0, 3, 0, 2],
                  blocks=(Block([1, 2, 1, 2, 0, 1]), Block([3, 4, 0, 1, 0, 1])))
    assert world.block_containing([1.5, 1.5, 0.5]) == 0
    assert world.block_containing([3.0, 0.0, 1.0]) == 1  # closed box: the corner counts
    assert world.block_containing([2.5, 1.5, 0.5]) is None
    assert World(bounds=[0, 1, 0, 1, 0, 1]).block_containing([0.5, 0.5, 0.5]) is None
    inside = world.in_bounds([[0, 0, 0], [4, 3, 2], [4.01, 1, 1], [np.nan, 1, 1]])
    assert inside.tolist() == [True, True, False, False]


def test_blocks_may_be_named_once_each():
    data = {'bounds': {'extents': [0, 5, 0, 5, 0, 3]},
            'blocks': [{'extents': [1, 2, 1, 2, 0, 3], 'name': 'door'},
                       {'extents': [3, 4, 1, 2, 0, 3]}]}
    world = World.from_dict(data, 'named.json')
    assert [b.name for b in world.blocks] == ['door', '']
    assert World.from_dict(world.to_dict()).blocks[0].name == 'door'
    data['blocks'][1]['name'] = 'door'
    with pytest.raises(WorldFileError, match=r"named.json: blocks\[1\].name: 'door' is also"):
        World.from_dict(data, 'named.json')
    data['blocks'][1]['name'] = 7
    with pytest.raises(WorldFileError, match=r'blocks\[1\].name: expected a string'):
        World.from_dict(data, 'named.json')
