"""Ground, obstacle and bounds tests of the simulated vehicle against a world (pure, no rclpy).

The world is quad_planner.world.World (`bounds` (6,) and `blocks`, each with `extents` (6,):
xmin, xmax, ymin, ymax, zmin, zmax, in metres, map frame). The simulator asks these questions at
every physics sub-step, so the boxes are kept as tuples of floats and tested with plain
comparisons: a numpy call per sub-step would cost more than the whole test.
"""
from __future__ import annotations

import dataclasses
import enum
import math


class Contact(enum.Enum):
    """What the vehicle's centre of mass touches after a sub-step."""

    FREE = 'free'
    OBSTACLE = 'obstacle'            # inside a block (boundary included)
    OUT_OF_BOUNDS = 'out_of_bounds'  # outside the world's bounds


@dataclasses.dataclass(frozen=True)
class WorldGeometry:
    """The boxes of a world as plain floats: bounds and obstacle blocks [m].

    `floor` is the height that stops a descent (the world's z minimum; 0 with no world).
    `bounds` None: unbounded, no obstacles (free space above the floor).
    """

    floor: float = 0.0
    bounds: tuple | None = None
    blocks: tuple = ()

    @classmethod
    def from_world(cls, world) -> WorldGeometry:
        """The geometry of a quad_planner World (or anything with `bounds` and `blocks`)."""
        bounds = _box(world.bounds, 'world bounds')
        blocks = tuple(_box(block.extents, f'block {index}')
                       for index, block in enumerate(world.blocks))
        return cls(floor=bounds[4], bounds=bounds, blocks=blocks)

    def classify(self, x: float, y: float, z: float):
        """(Contact, block index or None) of the point (x, y, z) [m].

        Below the floor is OUT_OF_BOUNDS too: with ground handling on, the simulator puts a
        descending vehicle back on the floor before asking.
        """
        bounds = self.bounds
        if bounds is None:
            return Contact.FREE, None
        if not (bounds[0] <= x <= bounds[1] and bounds[2] <= y <= bounds[3]
                and bounds[4] <= z <= bounds[5]):
            return Contact.OUT_OF_BOUNDS, None
        for index, (x0, x1, y0, y1, z0, z1) in enumerate(self.blocks):
            if x0 <= x <= x1 and y0 <= y <= y1 and z0 <= z <= z1:
                return Contact.OBSTACLE, index
        return Contact.FREE, None


def _box(extents, what: str) -> tuple:
    values = tuple(float(v) for v in extents)
    if len(values) != 6 or not all(math.isfinite(v) for v in values):
        raise ValueError(f'{what} must be 6 finite numbers xmin, xmax, ymin, ymax, zmin, zmax, '
                         f'got {extents!r}')
    if not (values[0] <= values[1] and values[2] <= values[3] and values[4] <= values[5]):
        raise ValueError(f'{what} must have min <= max on each axis, got {values}')
    return values
