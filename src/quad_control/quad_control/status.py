"""Running tracking-error statistics and the controller's status report (no rclpy)."""
from __future__ import annotations

import dataclasses
import math

from quad_control.reference import ControlMode


class TrackingStatistics:
    """RMS and maximum of the position error norm over the samples since the last reset."""

    def __init__(self):
        self.reset()

    def reset(self) -> None:
        self.count = 0
        self._sum_of_squares = 0.0
        self.maximum = 0.0

    def add(self, error_norm: float) -> None:
        """One sample of |p - p_d| [m]."""
        self.count += 1
        self._sum_of_squares += error_norm * error_norm
        if error_norm > self.maximum:
            self.maximum = error_norm

    @property
    def rms(self) -> float:
        """[m] root mean square of the samples (0 without samples)."""
        return math.sqrt(self._sum_of_squares / self.count) if self.count else 0.0


@dataclasses.dataclass(frozen=True)
class ControlStatusReport:
    """What /control/status carries (quad_msgs/ControlStatus), on the sim clock."""

    time: float                   # [s] sim time of the state it describes
    mode: ControlMode
    message: str
    trajectory_stamp_ns: int      # [ns] header stamp of the trajectory in force (0 if none)
    trajectory_start_s: float     # [s] start of the current trajectory (0 if none)
    trajectory_end_s: float       # [s] its end (0 if none)
    position_error_norm: float    # [m] latest |p - p_d|
    position_error_rms: float     # [m] over the current trajectory (or hover) so far
    position_error_max: float     # [m]
    commands: int                 # commands published since start
    saturated_commands: int       # commands the mixer had to reduce
    dropped_trajectories: int = 0   # late while moving, or not starting at the reference
    last_dropped_stamp_ns: int = 0  # [ns] header stamp of the last one dropped
    accepted_stamp_ns: int = 0      # [ns] header stamp of the last one accepted (scheduled)
    accepted_start_s: float = 0.0   # [s] when that one takes over
