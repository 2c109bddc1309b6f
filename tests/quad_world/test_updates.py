"""World updates and scripted events: applied in stamp order, refused with a reason, events
checked at load time by replaying them."""
import json

import numpy as np
import pytest

from quad_world.updates import (LiveWorld, WorldUpdate, WorldUpdateError, checked_block,
                                in_time_order, load_scene)
from quad_world.world import Block, World, WorldFileError

BASE = World.from_dict({'bounds': {'extents': [0, 5, 0, 5, 0, 3]},
                        'blocks': [{'extents': [1, 2, 1, 2, 0, 3], 'name': 'wall'},
                                   {'extents': [3, 4, 3, 4, 0, 1]}]})
DOOR = Block(extents=[2, 2.5, 0, 5, 0, 3], name='door')


def names(world):
    return [block.name for block in world.blocks]


def test_an_update_removes_then_adds_and_reports_what_changed():
    live = LiveWorld(BASE)
    world, changed = live.apply(WorldUpdate(10, add_blocks=[DOOR], remove_blocks=['wall']))
    assert names(world) == ['', 'door'] and live.version == 1
    assert {block.name for block in changed} == {'wall', 'door'}
    assert world.blocks[0] is BASE.blocks[1], 'untouched blocks are the same objects'
    world, changed = live.apply(WorldUpdate(20, remove_blocks=['door']))
    assert names(world) == [''] and changed == (DOOR,)


@pytest.mark.parametrize('update, words', [
    (WorldUpdate(1, remove_blocks=['gate']), "no block named 'gate'"),
    (WorldUpdate(1, add_blocks=[Block(extents=[0, 1, 0, 1, 0, 1], name='wall')]),
     "'wall' is taken"),
    (WorldUpdate(1), 'add or remove at least one block'),
    (WorldUpdate(1, remove_blocks=['']), 'empty name'),
])
def test_a_bad_update_is_refused_and_changes_nothing(update, words):
    live = LiveWorld(BASE)
    with pytest.raises(WorldUpdateError, match=words):
        live.apply(update)
    assert live.world is BASE and live.version == 0


def test_a_late_update_takes_its_place_in_stamp_order():
    # The door is added at t = 2 but removed at t = 1 arrives first: applied in stamp order the
    # removal comes before the door exists, so the late addition is refused.
    live = LiveWorld(BASE)
    live.apply(WorldUpdate(2_000, add_blocks=[DOOR]))
    with pytest.raises(WorldUpdateError, match="no block named 'door'"):
        live.apply(WorldUpdate(1_000, remove_blocks=['door']))
    assert names(live.world) == ['wall', '', 'door']
    # An earlier addition of another block goes before the door and both remain.
    gate = Block(extents=[0, 1, 4, 5, 0, 3], name='gate')
    world, changed = live.apply(WorldUpdate(500, add_blocks=[gate]))
    assert names(world) == ['wall', '', 'gate', 'door'] and changed == (gate,)
    assert live.latest_stamp_ns == 2_000 and live.version == 2


@pytest.mark.parametrize('extents, color, words', [
    ([0, 1, 0, 1, 0], None, '6 finite numbers'),
    ([0, 1, 0, float('nan'), 0, 1], None, '6 finite numbers'),
    ([0, 1, 2, 1, 0, 1], None, 'ymin 2 > ymax 1'),
    ([0, 1, 0, 1, 0, 1], [1.0, 2.0, 0.0], 'color'),
])
def test_received_blocks_are_checked(extents, color, words):
    with pytest.raises(WorldUpdateError, match=words):
        checked_block(extents, color, 'x', 'add_blocks[0]')
    assert np.array_equal(checked_block([0, 1, 0, 1, 0, 1]).extents, [0, 1, 0, 1, 0, 1])


def scene_file(tmp_path, events, blocks=None):
    path = tmp_path / 'scene.json'
    path.write_text(json.dumps({'bounds': {'extents': [0, 6, 0, 5, 0, 3]},
                                'blocks': blocks or [{'extents': [0, 1, 0, 1, 0, 2],
                                                      'name': 'wall'}],
                                'events': events}))
    return path


def test_the_issues_scene_loads_in_time_order(tmp_path):
    scene = load_scene(scene_file(tmp_path, [
        {'time': 1.5, 'add_blocks': [{'name': 'door', 'extents': [5, 5.6, 1.2, 2.8, 0, 3]}]},
        {'time': 6.0, 'remove_blocks': ['door']},
        {'time': 4.0, 'goal': [5.0, 3.5, 2.0]}]))
    assert [e.index for e in in_time_order(scene.events)] == [0, 2, 1]
    door, removal, goal = scene.events
    assert door.update(7).add_blocks[0].name == 'door' and door.update(7).stamp_ns == 7
    assert removal.update(0).remove_blocks == ('door',) and goal.update(0) is None
    assert goal.goal == (5.0, 3.5, 2.0) and 'goal (5, 3.5, 2)' in goal.describe()
    assert load_scene('default').events == ()


@pytest.mark.parametrize('events, words', [
    ([{'add_blocks': []}], r'events\[0\].time: missing'),
    ([{'time': -1, 'goal': [1, 1, 1]}], r'events\[0\].time: expected a number >= 0'),
    ([{'time': 1}], r'events\[0\]: does nothing'),
    ([{'time': 1, 'goal': [1, 1]}], r'events\[0\].goal: expected 3 numbers'),
    ([{'time': 1, 'remove_block': ['wall']}], r'events\[0\].remove_block: unknown key'),
    ([{'time': 1, 'remove_blocks': 'wall'}], r'events\[0\].remove_blocks: expected a list'),
    ([{'time': 1, 'add_blocks': [{'extents': [0, 1]}]}],
     r'events\[0\].add_blocks\[0\].extents: expected 6 numbers'),
    ([{'time': 2, 'remove_blocks': ['door']},
      {'time': 1, 'add_blocks': [{'name': 'door', 'extents': [2, 3, 0, 5, 0, 3]}]},
      {'time': 3, 'remove_blocks': ['door']}], r"events\[2\]: at 3 s: .*no block named 'door'"),
    ([{'time': 1, 'add_blocks': [{'name': 'wall', 'extents': [2, 3, 0, 5, 0, 3]}]}],
     r"events\[0\]: at 1 s: .*'wall' is taken"),
    ('soon', 'events: expected a list'),
])
def test_malformed_events_name_the_file_the_event_and_the_field(tmp_path, events, words):
    with pytest.raises(WorldFileError, match=f'scene.json: {words}'):
        load_scene(scene_file(tmp_path, events))
