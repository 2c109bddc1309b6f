"""The deconfliction's scenes, built without a world file (the swarm's world format is another
issue's): each a World, the requests of its vehicles and what happens mid-flight."""
from __future__ import annotations

import dataclasses

import numpy as np

from quad_deconfliction.planning import VehicleRequest
from quad_world.world import Block, World

ROOM = (-4.0, 4.0, -4.0, 4.0, 0.0, 3.0)
"""[m] an open room, 8 x 8 x 3 m"""
CRUISE_HEIGHT_M = 1.5
MAP_RESOLUTION_M = 0.1
MAP_MARGIN_M = 0.2


@dataclasses.dataclass(frozen=True)
class Scene:
    name: str
    world: World
    requests: tuple


def swap(count: int, radius: float = 3.0, pillar: bool = False) -> Scene:
    """`count` vehicles evenly on a circle, each flying to the antipodal point, so that every
    straight line crosses the centre; around a 1 x 1 m pillar there with `pillar`."""
    blocks = (Block([-0.5, 0.5, -0.5, 0.5, 0.0, 3.0], name='pillar'),) if pillar else ()
    requests = []
    for i in range(count):
        angle = 2.0 * np.pi * i / count
        start = np.array([radius * np.cos(angle), radius * np.sin(angle), CRUISE_HEIGHT_M])
        goal = np.array([-start[0], -start[1], CRUISE_HEIGHT_M])
        requests.append(VehicleRequest(f'cf{i + 1}', start, goal))
    name = f'swap-{count}' + ('-pillar' if pillar else '')
    return Scene(name, World(ROOM, blocks), tuple(requests))


def door(per_group: int = 4) -> Scene:
    """Two groups facing each other across a wall with one door 0.8 m wide and 0.8 m high
    (0.4 x 0.4 m once inflated by the margin: one vehicle at a time), each flying to the
    other's side."""
    wall = [Block([-0.1, 0.1, -4.0, -0.4, 0.0, 3.0]), Block([-0.1, 0.1, 0.4, 4.0, 0.0, 3.0]),
            Block([-0.1, 0.1, -0.4, 0.4, 1.9, 3.0]), Block([-0.1, 0.1, -0.4, 0.4, 0.0, 1.1])]
    requests = []
    ys = np.linspace(-1.5, 1.5, per_group)
    for side, x in (('w', -2.5), ('e', 2.5)):
        for k, y in enumerate(ys):
            start = np.array([x, y, CRUISE_HEIGHT_M])
            goal = np.array([-x, -y, CRUISE_HEIGHT_M])
            requests.append(VehicleRequest(f'{side}{k + 1}', start, goal))
    return Scene(f'door-{2 * per_group}', World(ROOM, tuple(wall)), tuple(requests))


def with_block(scene: Scene, block: Block) -> World:
    """The scene's world once `block` has appeared."""
    return dataclasses.replace(scene.world, blocks=scene.world.blocks + (block,))
