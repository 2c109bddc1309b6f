"""Why a planning request failed: codes equal to quad_msgs/PlannerStatus ERROR_* (no rclpy).

The core cannot import quad_msgs; tests/quad_planner/test_conversions.py checks that every value
here equals the message constant of the same name.
"""
import enum


class PlanningErrorCode(enum.IntEnum):
    """Failure codes of a planning request (PlannerStatus.error_code)."""

    NONE = 0
    INVALID_GOAL = 1          # NaN/inf coordinates or a frame other than the map frame
    NO_ODOMETRY = 2           # a goal arrived before any /odom gave the start
    START_OUT_OF_BOUNDS = 3   # outside the world bounds, or not a finite point
    START_OCCUPIED = 4        # inside an obstacle inflated by the margin
    GOAL_OUT_OF_BOUNDS = 5
    GOAL_OCCUPIED = 6         # inside an obstacle inflated by the margin
    UNREACHABLE = 7           # no collision-free grid path joins start and goal
    INTERNAL = 8
    INVALID_UPDATE = 9        # a world update that cannot be applied; the world is unchanged
    LATE = 10                 # every attempt missed its switch time: the old plan goes on


class PlanningError(Exception):
    """A planning request that cannot be answered; `code` says which check failed."""

    def __init__(self, code: PlanningErrorCode, message: str):
        super().__init__(message)
        self.code = PlanningErrorCode(code)
        self.message = message
