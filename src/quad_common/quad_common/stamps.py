"""Conversions between builtin_interfaces/Time, integer nanoseconds and seconds, exact to the
nanosecond: the one home of stamp arithmetic."""
from builtin_interfaces.msg import Time

NANOSECONDS_PER_SECOND = 1_000_000_000


def stamp_to_nanoseconds(stamp: Time) -> int:
    return stamp.sec * NANOSECONDS_PER_SECOND + stamp.nanosec


def set_stamp(stamp: Time, nanoseconds: int) -> None:
    """Write `nanoseconds` [ns, an int] into an existing builtin_interfaces/Time (or a rosgraph
    Clock's `clock`): the per-step messages are refilled, not rebuilt."""
    stamp.sec, stamp.nanosec = divmod(nanoseconds, NANOSECONDS_PER_SECOND)


def nanoseconds_to_stamp(nanoseconds: int) -> Time:
    if nanoseconds < 0:
        raise ValueError(f'a ROS stamp cannot be negative: {nanoseconds} ns')
    stamp = Time()
    set_stamp(stamp, int(nanoseconds))
    return stamp


def stamp_to_seconds(stamp: Time) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def seconds_to_stamp(seconds: float) -> Time:
    """The stamp nearest to `seconds` (rounded to whole nanoseconds)."""
    return nanoseconds_to_stamp(round(seconds * NANOSECONDS_PER_SECOND))
