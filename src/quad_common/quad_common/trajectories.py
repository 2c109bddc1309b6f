"""quad_msgs/PolynomialTrajectory <-> quad_model PiecewisePolynomial: the conversion the trajectory
server, the controller and the tools share (the layout the .msg documents: coefficients
segment-major, lowest order first, one flat float64[] per axis x, y, z, yaw)."""
import numpy as np
from builtin_interfaces.msg import Time
from quad_msgs.msg import PolynomialTrajectory

from quad_common.arrays import as_double_array
from quad_common.names import MAP_FRAME
from quad_model.polynomial import AXES_XYZ_YAW, PiecewisePolynomial


class TrajectoryMessageError(ValueError):
    """A PolynomialTrajectory message whose fields do not describe a valid trajectory."""


def trajectory_to_msg(trajectory: PiecewisePolynomial, start: Time,
                      frame_id: str = MAP_FRAME) -> PolynomialTrajectory:
    """The message for `trajectory` starting at `start`; axes beyond x, y, z, yaw are dropped
    and a missing yaw axis is sent as zeros."""
    if trajectory.num_axes < 3:
        raise ValueError('a PolynomialTrajectory needs at least the x, y and z axes')
    msg = PolynomialTrajectory()
    msg.header.stamp = start
    msg.header.frame_id = frame_id
    msg.order = trajectory.order
    msg.segment_durations = as_double_array(trajectory.segment_durations)
    coefficients = trajectory.coefficients
    for axis_index, axis in enumerate(AXES_XYZ_YAW):
        if axis_index < trajectory.num_axes:
            values = coefficients[:, axis_index, :]
        else:
            values = np.zeros(coefficients[:, 0, :].shape)
        setattr(msg, axis, as_double_array(values))
    return msg


def trajectory_from_msg(msg: PolynomialTrajectory) -> PiecewisePolynomial:
    """The four-axis (x, y, z, yaw) trajectory of a message, or TrajectoryMessageError."""
    durations = np.asarray(msg.segment_durations, dtype=np.float64)
    count = durations.size * (msg.order + 1)
    if durations.size == 0:
        raise TrajectoryMessageError('PolynomialTrajectory has no segments')
    axes = []
    for axis in AXES_XYZ_YAW:
        values = np.asarray(getattr(msg, axis), dtype=np.float64)
        if values.size != count:
            raise TrajectoryMessageError(
                f'PolynomialTrajectory.{axis} has {values.size} coefficients; '
                f'{durations.size} segments of order {msg.order} need {count}')
        axes.append(values.reshape(durations.size, msg.order + 1))
    try:
        return PiecewisePolynomial(durations, np.stack(axes, axis=1))
    except ValueError as error:
        raise TrajectoryMessageError(f'PolynomialTrajectory: {error}') from None
