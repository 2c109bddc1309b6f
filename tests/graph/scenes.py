"""Worlds of the scenario tests, written as world files (with their events) where a test wants.

FIELD is an open 8 x 4 x 3 m room flown along its length, with a pillar beside the line and a
sealed vault in one corner (a goal inside it is unreachable).
"""
import json
import pathlib

from quad_config.paths import WORLDS, resolve

FIELD_START = (0.5, 2.0, 1.0)
FIELD_GOAL = (7.5, 2.0, 1.0)
PILLAR = (5.5, 6.0, 3.0, 3.5, 0.0, 3.0)
# A box shell whose inside (x 1-2, y 3-4, z 2-3 less the margin) is cut off from the room by its
# walls and the world's far faces.
VAULT = ((0.8, 2.2, 2.8, 4.0, 1.8, 2.0), (0.8, 1.0, 2.8, 4.0, 1.8, 3.0),
         (2.0, 2.2, 2.8, 4.0, 1.8, 3.0), (0.8, 2.2, 2.8, 3.0, 1.8, 3.0))
IN_THE_VAULT = (1.5, 3.5, 2.5)
IN_THE_PILLAR = (5.75, 3.25, 1.5)


def field(events=()) -> dict:
    blocks = [{'extents': list(PILLAR)}] + [{'extents': list(box)} for box in VAULT]
    return {'bounds': {'extents': [0.0, 8.0, 0.0, 4.0, 0.0, 3.0]}, 'blocks': blocks,
            'start': list(FIELD_START), 'goal': list(FIELD_GOAL), 'resolution': 0.1,
            'margin': 0.2, 'events': list(events)}


def shipped(name: str) -> dict:
    return json.loads(pathlib.Path(resolve(name, WORLDS)).read_text())


def write_scene(directory, name: str, scene: dict) -> pathlib.Path:
    path = pathlib.Path(directory) / f'{name}.json'
    path.write_text(json.dumps(scene, indent=1))
    return path
