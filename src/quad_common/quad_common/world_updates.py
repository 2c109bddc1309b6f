"""quad_msgs/WorldUpdate <-> quad_world WorldUpdate: what every node that holds the world
receives on /world_updates, and what quad-fly publishes for a world file's events."""
from quad_msgs.msg import Block as BlockMsg
from quad_msgs.msg import WorldUpdate as WorldUpdateMsg

from quad_common.names import MAP_FRAME
from quad_common.stamps import set_stamp, stamp_to_nanoseconds
from quad_world.updates import WorldUpdate, WorldUpdateError, checked_block
from quad_world.world import Block


def block_to_msg(block: Block) -> BlockMsg:
    msg = BlockMsg(name=block.name, extents=[float(v) for v in block.extents])
    msg.color.r, msg.color.g, msg.color.b = (float(v) for v in block.color)
    msg.color.a = 1.0
    return msg


def block_from_msg(msg: BlockMsg, where: str) -> Block:
    """The block of a message; WorldUpdateError naming `where` and the bad field."""
    color = None if msg.color.a == 0 else (msg.color.r, msg.color.g, msg.color.b)
    return checked_block(msg.extents, color, msg.name, where)


def world_update_to_msg(update: WorldUpdate, frame_id: str = MAP_FRAME) -> WorldUpdateMsg:
    msg = WorldUpdateMsg()
    set_stamp(msg.header.stamp, update.stamp_ns)
    msg.header.frame_id = frame_id
    msg.add_blocks = [block_to_msg(block) for block in update.add_blocks]
    msg.remove_blocks = list(update.remove_blocks)
    return msg


def world_update_from_msg(msg: WorldUpdateMsg, frame_id: str = MAP_FRAME) -> WorldUpdate:
    """The update a message describes; WorldUpdateError naming the field that is wrong."""
    if msg.header.frame_id not in ('', frame_id):
        raise WorldUpdateError(f"world update in frame '{msg.header.frame_id}', the world is in "
                               f"'{frame_id}'")
    blocks = tuple(block_from_msg(entry, f'add_blocks[{index}]')
                   for index, entry in enumerate(msg.add_blocks))
    return WorldUpdate(stamp_to_nanoseconds(msg.header.stamp), blocks,
                       tuple(msg.remove_blocks))
