"""New builtin_interfaces/Time messages from nanoseconds or seconds (for node code: it imports
the message package; the arithmetic itself is quad_common.stamps, which is pure)."""
from builtin_interfaces.msg import Time

from quad_common.stamps import NANOSECONDS_PER_SECOND, set_stamp


def nanoseconds_to_stamp(nanoseconds: int) -> Time:
    if nanoseconds < 0:
        raise ValueError(f'a ROS stamp cannot be negative: {nanoseconds} ns')
    stamp = Time()
    set_stamp(stamp, int(nanoseconds))
    return stamp


def seconds_to_stamp(seconds: float) -> Time:
    """The stamp nearest to `seconds` (rounded to whole nanoseconds)."""
    return nanoseconds_to_stamp(round(seconds * NANOSECONDS_PER_SECOND))
