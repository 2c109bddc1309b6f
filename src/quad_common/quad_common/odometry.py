"""Decoding nav_msgs/Odometry: the one implementation every subscriber of /odom uses (no rclpy).

rclpy's deserialize_message builds an Odometry as a dozen nested Python objects and two
36-element covariance arrays (37 us on this project's machines), paid on the critical path of
every lock-step step. The graph's subscribers take /odom raw and read the stamp, frame, pose and
twist straight from the CDR bytes (quad_common.cdr, 2 us). The layout is the one quad_sim
publishes (nav_msgs/Odometry's convention): the pose in header.frame_id, the twist in
child_frame_id, so the linear velocity is rotated back into the world frame here.
"""
import math
import typing

from quad_common.cdr import CdrError, odometry_fields
from quad_common.names import MAP_FRAME
from quad_model.rotations import body_to_world


class OdometryError(ValueError):
    """Bytes that are not a usable nav_msgs/Odometry: malformed, another frame, not finite."""


class OdometryMotion(typing.NamedTuple):
    """The motion one /odom message describes, as tuples of floats."""

    stamp_ns: int                  # [ns] header.stamp
    position: tuple                # [m] (3,) world frame
    velocity: tuple                # [m/s] (3,) world frame (rotated out of the body frame)
    orientation: tuple             # (4,) unit quaternion x, y, z, w, body to world
    angular_velocity: tuple        # [rad/s] (3,) body rates


def decode_odometry(data, frame_id: str = MAP_FRAME) -> OdometryMotion:
    """The motion in a serialized nav_msgs/Odometry whose pose is in `frame_id`; OdometryError
    for malformed bytes, another frame, a non-finite value or a zero quaternion."""
    try:
        fields = odometry_fields(data)
    except CdrError as error:
        raise OdometryError(str(error)) from None
    if fields.frame_id != frame_id:
        raise OdometryError(f'odometry frame {fields.frame_id!r} is not {frame_id!r}')
    values = fields.position + fields.orientation + fields.linear + fields.angular
    if not all(map(math.isfinite, values)):
        raise OdometryError(f'odometry has non-finite values: {values}')
    x, y, z, w = fields.orientation
    quaternion_norm = math.sqrt(x * x + y * y + z * z + w * w)
    if quaternion_norm < 1e-9:
        raise OdometryError('odometry orientation is a zero quaternion')
    scale = 1.0 / quaternion_norm
    unit = (x * scale, y * scale, z * scale, w * scale)
    return OdometryMotion(fields.stamp_ns, fields.position, body_to_world(unit, fields.linear),
                          unit, fields.angular)
