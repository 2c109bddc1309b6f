"""Conversions between builtin_interfaces/Time and seconds, exact to the nanosecond."""
from builtin_interfaces.msg import Time

NANOSECONDS_PER_SECOND = 1_000_000_000


def stamp_to_nanoseconds(stamp: Time) -> int:
    return stamp.sec * NANOSECONDS_PER_SECOND + stamp.nanosec


def nanoseconds_to_stamp(nanoseconds: int) -> Time:
    if nanoseconds < 0:
        raise ValueError(f'a ROS stamp cannot be negative: {nanoseconds} ns')
    seconds, remainder = divmod(int(nanoseconds), NANOSECONDS_PER_SECOND)
    return Time(sec=seconds, nanosec=remainder)


def stamp_to_seconds(stamp: Time) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def seconds_to_stamp(seconds: float) -> Time:
    """The stamp nearest to `seconds` (rounded to whole nanoseconds)."""
    return nanoseconds_to_stamp(round(seconds * NANOSECONDS_PER_SECOND))
