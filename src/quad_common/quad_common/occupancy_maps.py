"""quad_msgs/OccupancyMap <-> quad_world OccupancyMap: the planner's map, built once and shared
with every node that checks collisions (the layout the .msg documents: one bit per voxel,
C order, most significant bit first)."""
import array
import math

import numpy as np
from quad_msgs.msg import OccupancyMap as OccupancyMapMsg

from quad_common.names import MAP_FRAME
from quad_common.stamps import set_stamp
from quad_common.world_updates import block_from_msg, block_to_msg
from quad_world.occupancy import OccupancyMap, grid_shape
from quad_world.updates import WorldUpdateError
from quad_world.world import World


class OccupancyMapMessageError(ValueError):
    """An OccupancyMap message whose fields do not describe a map."""


def occupancy_map_to_msg(grid: OccupancyMap, stamp_ns: int, version: int = 0, source: str = '',
                         frame_id: str = MAP_FRAME, blocks=()) -> OccupancyMapMsg:
    """The message of `grid`, the world's `blocks` with it (for receivers that apply updates)."""
    msg = OccupancyMapMsg()
    set_stamp(msg.header.stamp, stamp_ns)
    msg.header.frame_id = frame_id
    msg.resolution = grid.resolution
    msg.margin = grid.margin
    msg.bounds = [float(v) for v in grid.bounds]
    msg.shape = [int(n) for n in grid.shape]
    # array.array is taken as one buffer; a numpy array would be copied element by element.
    msg.occupied = array.array('B', np.packbits(grid.occupied.ravel()).tobytes())
    msg.version = int(version)
    msg.source = source
    msg.blocks = [block_to_msg(block) for block in blocks]
    return msg


def occupancy_map_from_msg(msg: OccupancyMapMsg) -> OccupancyMap:
    """The map of a message; OccupancyMapMessageError naming the inconsistent field."""
    bounds = np.array(msg.bounds, dtype=np.float64)
    resolution, margin = float(msg.resolution), float(msg.margin)
    if not (math.isfinite(resolution) and resolution > 0):
        raise OccupancyMapMessageError(f'OccupancyMap.resolution must be > 0, got {resolution}')
    if not (math.isfinite(margin) and margin >= 0):
        raise OccupancyMapMessageError(f'OccupancyMap.margin must be >= 0, got {margin}')
    if not (np.all(np.isfinite(bounds)) and np.all(bounds[0::2] < bounds[1::2])):
        raise OccupancyMapMessageError(f'OccupancyMap.bounds {bounds.tolist()} is not a box')
    shape = tuple(int(n) for n in msg.shape)
    expected = grid_shape(bounds, resolution)
    if shape != expected:
        raise OccupancyMapMessageError(f'OccupancyMap.shape {list(shape)} does not fit the '
                                       f'bounds at {resolution} m (expected {list(expected)})')
    count = math.prod(shape)
    packed = np.frombuffer(bytes(msg.occupied), dtype=np.uint8)
    if packed.size != (count + 7) // 8:
        raise OccupancyMapMessageError(f'OccupancyMap.occupied has {packed.size} bytes; '
                                       f'{count} voxels need {(count + 7) // 8}')
    # 0/1 bytes, copied once into the map's padded storage (no bool copy in between).
    occupied = np.unpackbits(packed, count=count).reshape(shape)
    return OccupancyMap.from_grid(occupied, resolution, margin, bounds)


def world_from_msg(msg: OccupancyMapMsg) -> World:
    """The world (bounds and blocks) a map message was built from, with its resolution and
    margin; OccupancyMapMessageError for a malformed block."""
    try:
        blocks = tuple(block_from_msg(entry, f'blocks[{i}]') for i, entry in enumerate(msg.blocks))
    except WorldUpdateError as error:
        raise OccupancyMapMessageError(f'OccupancyMap.{error}') from None
    return World(bounds=np.array(msg.bounds, dtype=np.float64), blocks=blocks,
                 resolution=float(msg.resolution), margin=float(msg.margin),
                 source=msg.source or '/occupancy_map')
