"""quad_msgs/WorldUpdate <-> quad_world WorldUpdate: what every node that holds the world
receives on /world_updates, and what quad-fly publishes for a world file's events."""
from quad_msgs.msg import Block as BlockMsg
from quad_msgs.msg import WorldUpdate as WorldUpdateMsg

from quad_common.names import MAP_FRAME
from quad_common.stamps import set_stamp, stamp_to_nanoseconds
from quad_world.updates import WorldUpdate, WorldUpdateError, checked_block


def world_update_to_msg(update: WorldUpdate, frame_id: str = MAP_FRAME) -> WorldUpdateMsg:
    msg = WorldUpdateMsg()
    set_stamp(msg.header.stamp, update.stamp_ns)
    msg.header.frame_id = frame_id
    for block in update.add_blocks:
        entry = BlockMsg(name=block.name, extents=[float(v) for v in block.extents])
        entry.color.r, entry.color.g, entry.color.b = (float(v) for v in block.color)
        entry.color.a = 1.0
        msg.add_blocks.append(entry)
    msg.remove_blocks = list(update.remove_blocks)
    return msg


def world_update_from_msg(msg: WorldUpdateMsg, frame_id: str = MAP_FRAME) -> WorldUpdate:
    """The update a message describes; WorldUpdateError naming the field that is wrong."""
    if msg.header.frame_id not in ('', frame_id):
        raise WorldUpdateError(f"world update in frame '{msg.header.frame_id}', the world is in "
                               f"'{frame_id}'")
    blocks = tuple(
        checked_block(entry.extents, None if entry.color.a == 0 else
                      (entry.color.r, entry.color.g, entry.color.b), entry.name,
                      f'add_blocks[{index}]')
        for index, entry in enumerate(msg.add_blocks))
    return WorldUpdate(stamp_to_nanoseconds(msg.header.stamp), blocks,
                       tuple(msg.remove_blocks))
