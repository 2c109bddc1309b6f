"""The world as the simulator sees it: floor, bounds and obstacle boxes (pure, no rclpy).

The world is quad_world.world.World (`bounds` (6,) and `blocks`, each with `extents` (6,):
xmin, xmax, ymin, ymax, zmin, zmax, in metres, map frame). The boxes are kept as float arrays for
the compiled per-sub-step test (quad_sim.dynamics.classify), which `classify` here also uses.
"""
from __future__ import annotations

import enum

import numpy as np

from quad_sim import dynamics


class Contact(enum.Enum):
    """What the vehicle's centre of mass touches after a sub-step."""

    FREE = dynamics.FREE
    OBSTACLE = dynamics.OBSTACLE            # inside a block (boundary included)
    OUT_OF_BOUNDS = dynamics.OUT_OF_BOUNDS  # outside the world's bounds
    VEHICLE = dynamics.VEHICLE              # inside another vehicle's separation (a swarm)


class WorldGeometry:
    """Floor height, bounds and blocks [m] of a world (or of free space above z = 0).

    `floor` stops a descent: the world's z minimum, 0 with no world. Without a world there are
    no bounds and no obstacles.
    """

    def __init__(self, floor: float = 0.0, bounds=None, blocks=()):
        self.floor = float(floor)
        self.bounded = bounds is not None
        self.bounds = _box(bounds, 'world bounds') if bounds is not None else np.zeros(6)
        self.blocks = np.array([_box(b, f'block {i}') for i, b in enumerate(blocks)],
                               dtype=np.float64).reshape(-1, 6)

    @classmethod
    def from_world(cls, world) -> WorldGeometry:
        """The geometry of a quad_world World (or anything with `bounds` and `blocks`)."""
        bounds = _box(world.bounds, 'world bounds')
        return cls(floor=bounds[4], bounds=bounds,
                   blocks=[block.extents for block in world.blocks])

    @property
    def options(self) -> int:
        """The dynamics option bit of this geometry (BOUNDED or 0)."""
        return dynamics.BOUNDED if self.bounded else 0

    def classify(self, x: float, y: float, z: float):
        """(Contact, block index or None) of the point (x, y, z) [m]; boxes are closed.

        Below the floor is OUT_OF_BOUNDS too: with ground handling on, the simulator puts a
        descending vehicle back on the floor before asking.
        """
        code, index = dynamics.classify(self.bounds, self.blocks, self.options,
                                        float(x), float(y), float(z))
        return Contact(code), (int(index) if index >= 0 else None)


def _box(extents, what: str) -> np.ndarray:
    values = np.asarray(extents, dtype=np.float64).reshape(-1)
    if values.size != 6 or not np.all(np.isfinite(values)):
        raise ValueError(f'{what} must be 6 finite numbers xmin, xmax, ymin, ymax, zmin, zmax, '
                         f'got {extents!r}')
    if not np.all(values[0::2] <= values[1::2]):
        raise ValueError(f'{what} must have min <= max on each axis, got {values.tolist()}')
    return values
