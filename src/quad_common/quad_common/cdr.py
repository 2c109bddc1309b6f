"""Reading nav_msgs/Odometry straight from its CDR bytes (no rclpy).

rclpy's deserialize_message builds a nav_msgs/Odometry as a dozen nested Python objects and two
36-element numpy covariance arrays: 37 us on this project's machines, paid by the controller on
the critical path of every lock-step step. The controller and the orchestrator need only the
stamp, the frames, the pose and the twist, which sit at offsets the CDR rules fix (XCDR1, as
rmw_fastrtps writes it: a 4-byte encapsulation header, then each primitive aligned to its size
relative to the end of that header).
"""
import struct
import typing

from quad_common.stamps import NANOSECONDS_PER_SECOND

ENCAPSULATION_SIZE = 4
COVARIANCE_SIZE = 36


class CdrError(ValueError):
    """Bytes that are not a CDR-serialized message of the expected type."""


class OdometryFields(typing.NamedTuple):
    """The fields of a nav_msgs/Odometry the graph uses; tuples of floats."""

    stamp_ns: int        # [ns] header.stamp
    frame_id: str        # header.frame_id
    child_frame_id: str
    position: tuple      # pose.pose.position x, y, z
    orientation: tuple   # pose.pose.orientation x, y, z, w
    linear: tuple        # twist.twist.linear x, y, z
    angular: tuple       # twist.twist.angular x, y, z


def _aligned(offset: int, size: int) -> int:
    return offset + (-(offset - ENCAPSULATION_SIZE)) % size


def _string(data, order: str, offset: int):
    """(text, offset after it) of a CDR string at `offset` (4-aligned length with its NUL)."""
    offset = _aligned(offset, 4)
    (length,) = struct.unpack_from(order + 'I', data, offset)
    offset += 4
    if length == 0 or offset + length > len(data):
        raise CdrError(f'bad string length {length} at byte {offset - 4}')
    return bytes(data[offset:offset + length - 1]).decode('utf-8'), offset + length


def _byte_order(data) -> str:
    """'<' or '>' from the encapsulation header (its second byte is odd for little endian)."""
    return '<' if data[1] & 1 else '>'


def header_stamp_ns(data) -> int:
    """[ns] header.stamp of a serialized message whose first field is a std_msgs/Header."""
    try:
        seconds, nanoseconds = struct.unpack_from(_byte_order(data) + 'iI', data,
                                                  ENCAPSULATION_SIZE)
    except (IndexError, struct.error) as error:
        raise CdrError(f'no header stamp: {error}') from None
    return seconds * NANOSECONDS_PER_SECOND + nanoseconds


def odometry_fields(data) -> OdometryFields:
    """The stamp, frames, pose and twist of a serialized nav_msgs/Odometry; CdrError if the
    bytes are too short or malformed."""
    try:
        stamp_ns = header_stamp_ns(data)
        order = _byte_order(data)
        frame_id, offset = _string(data, order, ENCAPSULATION_SIZE + 8)
        child_frame_id, offset = _string(data, order, offset)
        offset = _aligned(offset, 8)
        pose = struct.unpack_from(order + '7d', data, offset)
        offset += 8 * (7 + COVARIANCE_SIZE)
        twist = struct.unpack_from(order + '6d', data, offset)
        end = offset + 8 * (6 + COVARIANCE_SIZE)
        if len(data) < end:
            raise CdrError(f'{len(data)} bytes, but the twist covariance ends at byte {end}')
    except (CdrError, IndexError, struct.error, UnicodeDecodeError) as error:
        raise CdrError(f'not a serialized nav_msgs/Odometry: {error}') from None
    return OdometryFields(stamp_ns, frame_id, child_frame_id, pose[:3], pose[3:], twist[:3],
                          twist[3:])
