"""Why a trajectory build failed: codes equal to quad_msgs/TrajectoryStatus ERROR_* (no rclpy).

The core cannot import quad_msgs; tests/quad_trajectory/test_conversions.py checks that every
value here equals the message constant of the same name.
"""
import enum


class TrajectoryErrorCode(enum.IntEnum):
    """Failure codes of a trajectory build (TrajectoryStatus.error_code)."""

    NONE = 0
    INVALID_PATH = 1   # fewer than two distinct waypoints, NaN, repeated waypoints, wrong frame
    SOLVER = 2         # the min-snap problem could not be solved
    INFEASIBLE = 3     # no time scaling meets the vehicle limits
    COLLISION = 4      # still in collision after the allowed repair rounds
    INTERNAL = 5
    NO_MAP = 6              # collision checking is on, but no occupancy map has come yet
    VEHICLE_MISMATCH = 7    # the node's vehicle differs from the simulated one
    LATE = 8                # not ready by its switch time: the old trajectory stays in force


class TrajectoryError(Exception):
    """A trajectory that cannot be built; `code` says which stage failed."""

    def __init__(self, code: TrajectoryErrorCode, message: str):
        super().__init__(message)
        self.code = TrajectoryErrorCode(code)
        self.message = message
