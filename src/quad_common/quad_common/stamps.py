"""Stamp arithmetic in integer nanoseconds, exact to the nanosecond: the one home of it.

Pure (no message package): these read and write the `sec` and `nanosec` fields of any
builtin_interfaces/Time (or a rosgraph Clock's `clock`) without importing it, so that the cores
that reach this module (through quad_common.decimation) import without a ROS wheel. Building a
new Time message is in quad_common.stamp_messages, for node code only.
"""

NANOSECONDS_PER_SECOND = 1_000_000_000


def stamp_to_nanoseconds(stamp) -> int:
    """[ns] of a builtin_interfaces/Time."""
    return stamp.sec * NANOSECONDS_PER_SECOND + stamp.nanosec


def set_stamp(stamp, nanoseconds: int) -> None:
    """Write `nanoseconds` [ns, an int] into an existing builtin_interfaces/Time (or a rosgraph
    Clock's `clock`): the per-step messages are refilled, not rebuilt."""
    stamp.sec, stamp.nanosec = divmod(nanoseconds, NANOSECONDS_PER_SECOND)


def stamp_to_seconds(stamp) -> float:
    """[s] of a builtin_interfaces/Time."""
    return stamp.sec + stamp.nanosec * 1e-9
